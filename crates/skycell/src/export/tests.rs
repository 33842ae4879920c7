use geographiclib_rs::InverseGeodesic;

use super::*;
use crate::report::paths;

fn point(step: usize, x: f64, y: f64, h: f64) -> Point {
    Point { step, t_s: 10.0 * step as f64, x_m: x, y_m: y, h_m: h, lat_deg: 0.0, lon_deg: 0.0 }
}

#[test]
fn a_local_point_lies_at_its_distance_and_bearing_from_the_origin() {
    let mut area = crate::config::Config::default().area;
    (area.origin_lat_deg, area.origin_lon_deg) = (48.137, 11.575);
    let g = Geodesic::wgs84();
    for (rotation, x, y, bearing) in
        [(0.0, 3000.0, 4000.0, 36.869_897_645_844_02), (90.0, 1000.0, 0.0, 180.0), (30.0, 0.0, 500.0, 30.0)]
    {
        area.rotation_deg = rotation;
        let (lat, lon) = GeoRef::of(&area).to_geo(x, y);
        let (s12, azi1, _, _): (f64, f64, f64, f64) = g.inverse(48.137, 11.575, lat, lon);
        assert!((s12 - f64::hypot(x, y)).abs() < 1e-6, "{rotation}: {s12}");
        let d = (azi1 - bearing).rem_euclid(360.0);
        assert!(d.min(360.0 - d) < 1e-9, "{rotation}: azimuth {azi1} vs {bearing}");
    }
    // The origin is itself.
    assert_eq!(GeoRef::of(&area).to_geo(0.0, 0.0), (48.137, 11.575));
}

#[test]
fn hovers_and_circlings_are_loiters_of_their_duration_and_the_rest_waypoints() {
    // A -> B, hover at B for 2 steps, circle B C B C, then up at C, then D.
    let p = [
        point(0, 50.0, 50.0, 100.0),
        point(1, 150.0, 50.0, 100.0),
        point(2, 150.0, 50.0, 100.0),
        point(3, 150.0, 50.0, 100.0),
        point(4, 150.0, 150.0, 100.0),
        point(5, 150.0, 50.0, 100.0),
        point(6, 150.0, 150.0, 100.0),
        point(7, 150.0, 150.0, 200.0),
        point(8, 250.0, 150.0, 200.0),
    ];
    let l = legs(&p);
    assert_eq!(
        l,
        vec![
            Leg::Waypoint(1),
            Leg::Loiter { first: 1, last: 3, centre: [150.0, 50.0], radius_m: 0.0 },
            Leg::Loiter { first: 3, last: 6, centre: [150.0, 100.0], radius_m: 50.0 },
            Leg::Waypoint(7),
            Leg::Waypoint(8),
        ]
    );
    // Every point is covered once, in order.
    let covered: usize = l
        .iter()
        .map(|x| match x {
            Leg::Waypoint(_) => 1,
            Leg::Loiter { first, last, .. } => last - first,
        })
        .sum();
    assert_eq!(covered, p.len() - 1);
    // A straight flight has no loiter; going back once is a circling.
    assert!(legs(&p[..2]).iter().all(|x| matches!(x, Leg::Waypoint(_))));
    let back = [point(0, 50.0, 50.0, 100.0), point(1, 150.0, 50.0, 100.0), point(2, 50.0, 50.0, 100.0)];
    assert_eq!(legs(&back), vec![Leg::Loiter { first: 0, last: 2, centre: [100.0, 50.0], radius_m: 50.0 }]);
}

#[test]
fn utc_times_round_trip_and_impossible_dates_are_refused() {
    assert_eq!(parse_utc("2000-01-01T00:00:00Z"), Ok(946_684_800));
    assert_eq!(parse_utc("1970-01-01T00:00:00Z"), Ok(0));
    let t = parse_utc("2024-02-29T12:34:56Z").unwrap();
    assert_eq!(iso8601(t as f64), "2024-02-29T12:34:56Z");
    assert_eq!(iso8601(t as f64 + 6.6667), "2024-02-29T12:35:02.667Z");
    assert_eq!(iso8601(-1.0), "1969-12-31T23:59:59Z");
    for bad in
        ["2023-02-29T00:00:00Z", "2024-13-01T00:00:00Z", "2024-01-01T24:00:00Z", "2024-01-01 00:00:00Z", "yesterday"]
    {
        assert!(parse_utc(bad).unwrap_err().to_string().contains(bad), "{bad}");
    }
}

/// The tiny scenario's direct flight, as place rows.
fn tiny_rows() -> (std::sync::Arc<crate::scenario::Scenario>, Vec<paths::PathRow>) {
    let sc = crate::config::tiny().validate().unwrap();
    let direct = crate::policy::Direct { grid: &sc.grid, end: &sc.end };
    let (_, all) = crate::training::evaluate(&sc, &direct, 2);
    let p: Vec<Vec<Vec<usize>>> = all.into_iter().map(|f| f.path).collect();
    let rows = paths::rows(&sc, "direct", &p).collect();
    (sc, rows)
}

#[test]
fn a_flight_is_read_from_its_rows_and_a_wrong_method_or_flight_is_named() {
    let (sc, rows) = tiny_rows();
    let f = Flight::from_rows(&sc, &rows, "direct", 1, 0).unwrap();
    assert_eq!(f.tracks.len(), 2);
    for (j, t) in f.tracks.iter().enumerate() {
        assert!(t.landed);
        assert_eq!([t.points[0].x_m, t.points[0].y_m], sc.grid.centre(sc.start[j]));
        assert_eq!(t.points.last().map(|p| [p.x_m, p.y_m]), Some(sc.grid.centre(sc.end[j])));
    }
    let e = Flight::from_rows(&sc, &rows, "dircet", 0, 0).unwrap_err().to_string();
    assert!(e.contains("`--method` = dircet") && e.contains("did you mean `direct`"), "{e}");
    let e = Flight::from_rows(&sc, &rows, "direct", 2, 0).unwrap_err().to_string();
    assert!(e.contains("`--flight` = 2") && e.contains("0..=1"), "{e}");
}

#[test]
fn the_mission_takes_off_flies_each_step_and_lands_at_the_end() {
    let (sc, rows) = tiny_rows();
    let f = Flight::from_rows(&sc, &rows, "direct", 0, 0).unwrap();
    let t = &f.tracks[0];
    let items = mission::items(&f, t);
    let commands: Vec<u16> = items.iter().map(|i| i.command).collect();
    // The direct flight has no stretch to loiter on: a waypoint per step.
    assert_eq!(commands[..2], [mission::TAKEOFF, mission::CHANGE_SPEED]);
    assert_eq!(commands.iter().filter(|&&c| c == mission::WAYPOINT).count(), t.points.len() - 1);
    assert_eq!(*commands.last().unwrap(), mission::LAND);
    assert_eq!(items[1].params[1], sc.config.abs.speed_mps);
    // The WPL file: a header, the home line, then the items.
    let wpl = String::from_utf8(mission::Wpl.write(&f, 0)).unwrap();
    assert!(wpl.starts_with("QGC WPL 110\n0\t1\t0\t16\t"));
    assert_eq!(wpl.lines().count(), 2 + items.len());
}

#[test]
fn an_ns2_trace_refuses_a_flight_that_changes_height() {
    let (sc, rows) = tiny_rows();
    let mut f = Flight::from_rows(&sc, &rows, "direct", 0, 0).unwrap();
    assert!(ns2::Ns2.check(&f).is_ok());
    f.tracks[1].points[3].h_m = 150.0;
    let e = ns2::Ns2.check(&f).unwrap_err();
    assert!(e.to_string().contains("ABS 1 changes height at step 3 (100 m to 150 m)"), "{e}");
    assert_eq!(e, FormatError::ChangesHeight { format: "an ns-2 trace", abs: 1, step: 3, from_m: 100.0, to_m: 150.0 });
    // The formats that keep heights take it.
    for format in FORMATS.iter().filter(|x| x.name() != "ns2") {
        assert!(format.check(&f).is_ok(), "{}", format.name());
    }
}
