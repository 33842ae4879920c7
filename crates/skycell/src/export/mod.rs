//! Flights out of skycell: one evaluation flight of `actions.csv` as the
//! files that autopilots (QGroundControl, MAVLink), maps (KML, GeoJSON) and
//! network simulators (ns-3) read (docs/export.md).
//!
//! A flight is one [`Track`] per ABS: its place at every step, with the
//! time from the start (step x the step's duration) and its height above
//! the ground. The area is geo-referenced by `[area] origin_lat_deg`,
//! `origin_lon_deg` (the point x = 0, y = 0 m) and `rotation_deg` (the
//! bearing of the area's y axis): a local point (x, y) is the point at
//! distance sqrt(x^2 + y^2) from the origin along the WGS 84 geodesic of
//! its bearing (GeographicLib's direct problem; an azimuthal equidistant
//! map of the area, exact in distance and bearing from the origin).
//!
//! Each format is one file of this folder, registered in [`FORMATS`].

mod csv;
mod geojson;
mod kml;
mod mission;
mod ns2;

use geographiclib_rs::{DirectGeodesic, Geodesic};

use crate::config::AreaConfig;
use crate::report::paths::PathRow;
use crate::scenario::Scenario;

/// A format `skycell export` writes.
pub trait Format: Sync {
    /// Its `--format` value.
    fn name(&self) -> &'static str;
    /// One line on what reads it.
    fn about(&self) -> &'static str;
    /// The file name's extension, without the dot.
    fn extension(&self) -> &'static str;
    /// Whether a file holds one vehicle (a mission) rather than every ABS.
    fn per_abs(&self) -> bool {
        false
    }
    /// Whether the format can hold `flight` (else why not).
    fn check(&self, flight: &Flight) -> Result<(), FormatError> {
        let _ = flight;
        Ok(())
    }
    /// The file's bytes: `abs` names the one ABS of a per-ABS format.
    fn write(&self, flight: &Flight, abs: usize) -> Vec<u8>;
}

/// Why a format cannot hold a flight.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FormatError {
    /// The format moves in the plane and an ABS changes height.
    #[error(
        "ABS {abs} changes height at step {step} ({from_m} m to {to_m} m): {format} moves in the plane; \
         export `csv` or `kml` for a flight over several levels"
    )]
    ChangesHeight {
        /// The format, in words ("an ns-2 trace").
        format: &'static str,
        /// The ABS.
        abs: usize,
        /// The first step at another height.
        step: usize,
        /// Its height at the start, m.
        from_m: f64,
        /// Its height at that step, m.
        to_m: f64,
    },
}

/// Every format, in the order of `--help`.
pub static FORMATS: &[&dyn Format] =
    &[&mission::QgcPlan, &mission::Wpl, &kml::Kml, &geojson::GeoJson, &ns2::Ns2, &csv::Csv];

/// The format named `name`.
pub fn format(name: &str) -> Option<&'static dyn Format> {
    FORMATS.iter().copied().find(|f| f.name() == name)
}

/// One ABS's place at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// The step, 0 at the start.
    pub step: usize,
    /// Time from the start, s.
    pub t_s: f64,
    /// Local east-of-origin coordinate of the area, m.
    pub x_m: f64,
    /// Local north-of-origin coordinate of the area, m.
    pub y_m: f64,
    /// Height above the ground, m.
    pub h_m: f64,
    /// Latitude, degrees (WGS 84).
    pub lat_deg: f64,
    /// Longitude, degrees (WGS 84).
    pub lon_deg: f64,
}

impl Point {
    /// Whether `other` is at the same place (position and height).
    pub fn same_place(&self, other: &Point) -> bool {
        self.x_m == other.x_m && self.y_m == other.y_m && self.h_m == other.h_m
    }
}

/// One ABS's flight.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// The ABS, 0-based.
    pub abs: usize,
    /// Its places, step by step from the start to its landing (or step T).
    pub points: Vec<Point>,
    /// Whether it landed at its final cell (else the flight window ended
    /// with it in the air).
    pub landed: bool,
}

/// One evaluation flight of one method, every ABS.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// The method that flew it.
    pub method: String,
    /// The evaluation flight.
    pub flight: usize,
    /// Duration of a step, s.
    pub step_s: f64,
    /// The ABSs' horizontal speed, m/s (one cell per step).
    pub speed_mps: f64,
    /// Side of a cell, m.
    pub cell_m: f64,
    /// Take-off (t = 0) as seconds since 1970-01-01T00:00:00Z, for the
    /// formats that carry clock times (KML).
    pub takeoff_unix_s: i64,
    /// Per ABS.
    pub tracks: Vec<Track>,
    /// Where the area lies.
    pub geo: GeoRef,
}

/// Why a flight cannot be exported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("export: `{what}` = {value}: {rule}")]
pub struct ExportError {
    /// What was asked (`--method`, `--flight`, `--abs`, the flight's rows).
    pub what: String,
    /// The value asked for.
    pub value: String,
    /// Why it cannot be had.
    pub rule: String,
}

/// The geo-reference of the area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoRef {
    lat0: f64,
    lon0: f64,
    rotation_deg: f64,
}

impl GeoRef {
    /// From `[area]` (validated: latitude, longitude and rotation in range).
    pub fn of(area: &AreaConfig) -> Self {
        Self { lat0: area.origin_lat_deg, lon0: area.origin_lon_deg, rotation_deg: area.rotation_deg }
    }

    /// (latitude, longitude) of the local point (x, y), degrees.
    pub fn to_geo(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let r = self.rotation_deg.to_radians();
        let (east, north) = (x_m * r.cos() + y_m * r.sin(), -x_m * r.sin() + y_m * r.cos());
        let distance = east.hypot(north);
        if distance == 0.0 {
            return (self.lat0, self.lon0);
        }
        let azimuth = east.atan2(north).to_degrees();
        Geodesic::wgs84().direct(self.lat0, self.lon0, azimuth, distance)
    }
}

impl Flight {
    /// Flight `flight` of `method` from its places ([`PathRow`]), on the
    /// scenario that flew it.
    pub fn from_rows(
        sc: &Scenario,
        rows: &[PathRow],
        method: &str,
        flight: usize,
        takeoff_unix_s: i64,
    ) -> Result<Self, ExportError> {
        let err = |what: &str, value: String, rule: String| ExportError { what: what.into(), value, rule };
        let mut methods: Vec<&str> = rows.iter().map(|r| r.method.as_str()).collect();
        methods.dedup();
        methods.sort_unstable();
        methods.dedup();
        if !methods.contains(&method) {
            let near = crate::config::did_you_mean(method, methods.iter().copied());
            return Err(err(
                "--method",
                method.into(),
                format!("not in actions.csv{near} (it has: {})", methods.join(", ")),
            ));
        }
        let of_method: Vec<&PathRow> = rows.iter().filter(|r| r.method == method).collect();
        let flights = of_method.iter().map(|r| r.flight).max().map_or(0, |m| m + 1);
        if flight >= flights {
            return Err(err(
                "--flight",
                flight.to_string(),
                format!("out of range: `{method}` has flights 0..={}", flights - 1),
            ));
        }
        let geo = GeoRef::of(&sc.config.area);
        let mut tracks: Vec<Track> =
            (0..sc.num_abs).map(|abs| Track { abs, points: Vec::new(), landed: false }).collect();
        for r in of_method.iter().filter(|r| r.flight == flight) {
            let Some(t) = tracks.get_mut(r.abs) else {
                return Err(err(
                    "the flight",
                    format!("abs {}", r.abs),
                    format!("the scenario has {} ABSs", sc.num_abs),
                ));
            };
            if r.step != t.points.len() {
                return Err(err(
                    "the flight",
                    format!("step {} of ABS {}", r.step, r.abs),
                    "steps must run 0, 1, 2, ...".into(),
                ));
            }
            let (lat_deg, lon_deg) = geo.to_geo(r.x_m, r.y_m);
            t.points.push(Point { step: r.step, t_s: r.t_s, x_m: r.x_m, y_m: r.y_m, h_m: r.h_m, lat_deg, lon_deg });
        }
        for t in &mut tracks {
            let Some(last) = t.points.last() else {
                return Err(err("the flight", format!("ABS {}", t.abs), format!("no rows in flight {flight}")));
            };
            let end = sc.grid.centre(sc.end[t.abs]);
            t.landed = last.x_m == end[0] && last.y_m == end[1];
        }
        let cell_m = (sc.config.area.x_max - sc.config.area.x_min) / sc.grid.m as f64;
        Ok(Flight {
            method: method.into(),
            flight,
            step_s: sc.step_s,
            speed_mps: sc.config.abs.speed_mps,
            cell_m,
            takeoff_unix_s,
            tracks,
            geo,
        })
    }
}

/// A stretch of a track as an autopilot flies it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Leg {
    /// Fly to point `i` of the track.
    Waypoint(usize),
    /// Stay around one place from point `first` to point `last`: a hover
    /// (the same place, `radius_m` 0) or a circling between two
    /// neighbouring places A, B, A, B, ... (centred between them,
    /// `radius_m` half their distance: the circle through both).
    Loiter {
        /// The point where the stretch begins (already reached).
        first: usize,
        /// The point where it ends.
        last: usize,
        /// Centre, local m.
        centre: [f64; 2],
        /// Radius, m.
        radius_m: f64,
    },
}

/// The legs of `points` after the first (the take-off place).
pub fn legs(points: &[Point]) -> Vec<Leg> {
    let mut out = Vec::new();
    let mut i = 1;
    while i < points.len() {
        let a = points[i - 1];
        if points[i].same_place(&a) {
            let mut last = i;
            while last + 1 < points.len() && points[last + 1].same_place(&a) {
                last += 1;
            }
            out.push(Leg::Loiter { first: i - 1, last, centre: [a.x_m, a.y_m], radius_m: 0.0 });
            i = last + 1;
        } else if i + 1 < points.len() && points[i + 1].same_place(&a) && points[i].h_m == a.h_m {
            let b = points[i];
            let mut last = i + 1;
            while last + 1 < points.len() && points[last + 1].same_place(if (last + 1 - i) % 2 == 0 { &b } else { &a })
            {
                last += 1;
            }
            let centre = [(a.x_m + b.x_m) / 2.0, (a.y_m + b.y_m) / 2.0];
            let radius_m = (a.x_m - b.x_m).hypot(a.y_m - b.y_m) / 2.0;
            out.push(Leg::Loiter { first: i - 1, last, centre, radius_m });
            i = last + 1;
        } else {
            out.push(Leg::Waypoint(i));
            i += 1;
        }
    }
    out
}

/// `unix_s` as an ISO 8601 UTC time, `YYYY-MM-DDTHH:MM:SS[.mmm]Z`.
pub fn iso8601(unix_s: f64) -> String {
    let whole = unix_s.floor();
    let millis = ((unix_s - whole) * 1000.0).round() as i64;
    let (whole, millis) = if millis == 1000 { (whole as i64 + 1, 0) } else { (whole as i64, millis) };
    let (days, secs) = (whole.div_euclid(86_400), whole.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    let clock = format!("{:02}:{:02}:{:02}", secs / 3600, secs % 3600 / 60, secs % 60);
    if millis == 0 {
        format!("{y:04}-{m:02}-{d:02}T{clock}Z")
    } else {
        format!("{y:04}-{m:02}-{d:02}T{clock}.{millis:03}Z")
    }
}

/// Parses `YYYY-MM-DDTHH:MM:SSZ` into seconds since 1970-01-01T00:00:00Z.
pub fn parse_utc(s: &str) -> Result<i64, crate::error::ValueError> {
    let bad = || crate::error::ValueError::new(s, "is not a UTC time of the form 2026-06-01T09:30:00Z");
    let b = s.trim().as_bytes();
    if b.len() != 20 || b[4] != b'-' || b[7] != b'-' || b[10] != b'T' || b[13] != b':' || b[16] != b':' || b[19] != b'Z'
    {
        return Err(bad());
    }
    let num = |r: std::ops::Range<usize>| -> Result<i64, crate::error::ValueError> {
        std::str::from_utf8(&b[r])
            .ok()
            .filter(|t| t.bytes().all(|c| c.is_ascii_digit()))
            .and_then(|t| t.parse().ok())
            .ok_or_else(bad)
    };
    let (y, mo, d, h, mi, se) = (num(0..4)?, num(5..7)?, num(8..10)?, num(11..13)?, num(14..16)?, num(17..19)?);
    let days = days_from_civil(y, mo, d);
    if !(1..=12).contains(&mo) || d < 1 || civil_from_days(days) != (y, mo, d) || h > 23 || mi > 59 || se > 59 {
        return Err(bad());
    }
    Ok(days * 86_400 + h * 3600 + mi * 60 + se)
}

/// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's
/// algorithm).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The date of a day since 1970-01-01 (the inverse of [`days_from_civil`]).
fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// A number as the shortest decimal that reads back to it.
fn num(x: f64) -> String {
    format!("{x}")
}

#[cfg(test)]
mod tests;
