use super::*;
use crate::config::Config;

/// A motion over a square of `side` metres with dt = 10 s, the `[users]`
/// keys as `edit` sets them.
fn motion_with(model: &str, side: f64, edit: impl Fn(&mut crate::config::UsersConfig)) -> Motion {
    let mut c = Config::default();
    c.users.mobility = model.into();
    c.area.x_max = side;
    c.area.y_max = side;
    edit(&mut c.users);
    let moving = MODELS.find(model).unwrap().build(&c).unwrap();
    Motion::of(&c, 10.0, moving)
}

/// [`motion_with`] with the default keys.
fn motion(model: &str, side: f64) -> Motion {
    motion_with(model, side, |_| {})
}

fn speeds(u: &mut crate::config::UsersConfig, lo: f64, hi: f64) {
    u.speed_min_mps = lo;
    u.speed_max_mps = hi;
}

fn gm(u: &mut crate::config::UsersConfig, g: [f64; 4]) {
    [u.gm_alpha, u.gm_mean_speed_mps, u.gm_speed_std_mps, u.gm_direction_std_rad] = g;
}

fn paths(m: &Motion, users: usize, steps: usize, which: FlightOf) -> UserPaths {
    let start: Vec<[f64; 2]> =
        (0..users).map(|k| [m.area.max[0] * (k as f64 + 0.5) / users as f64, m.area.max[1] / 2.0]).collect();
    let mut p = UserPaths::new(users, steps);
    m.fill(which, &start, &mut p);
    p
}

/// Mean of |p(t) - p(t-1)| / dt over every user and step.
fn mean_speed(p: &UserPaths, dt: f64) -> f64 {
    let mut sum = 0.0;
    for t in 1..=p.steps {
        for (a, b) in p.at(t - 1).iter().zip(p.at(t)) {
            sum += (b[0] - a[0]).hypot(b[1] - a[1]) / dt;
        }
    }
    sum / (p.steps * p.users) as f64
}

fn inside(p: &UserPaths, area: Area) -> bool {
    p.xy.iter().all(|q| q[0] >= area.min[0] && q[0] <= area.max[0] && q[1] >= area.min[1] && q[1] <= area.max[1])
}

#[test]
fn users_stay_inside_the_area_in_every_model() {
    for model in ["random-waypoint", "random-walk", "gauss-markov"] {
        // A small area and fast users: the edges are hit often.
        let m = motion_with(model, 300.0, |u| {
            speeds(u, 10.0, 20.0);
            gm(u, [0.9, 15.0, 5.0, 0.5]);
        });
        for f in 0..5 {
            let p = paths(&m, 10, 500, FlightOf::Eval(f));
            assert!(inside(&p, m.area), "{model:?}");
            assert!(mean_speed(&p, m.dt) > 1.0, "{model:?} moves");
        }
    }
}

#[test]
fn random_waypoint_s_time_average_speed_is_the_harmonic_one() {
    // No pause: (v_max - v_min) / ln(v_max / v_min), not the draw's mean.
    let m = motion_with("random-waypoint", 3000.0, |u| speeds(u, 0.5, 1.5));
    let p = paths(&m, 50, 4000, FlightOf::Train(0));
    let expected = (1.5 - 0.5) / (1.5f64 / 0.5).ln();
    let got = mean_speed(&p, m.dt);
    assert!((got / expected - 1.0).abs() < 0.05, "{got} vs {expected}");
    assert!((got / 1.0 - 1.0).abs() > 0.05, "below the draw's mean of 1 m/s: {got}");
}

#[test]
fn a_pause_lowers_random_waypoint_s_speed_by_the_time_it_takes() {
    let m = motion_with("random-waypoint", 3000.0, |u| {
        speeds(u, 1.0, 1.0);
        u.pause_s = 500.0;
    });
    let p = paths(&m, 50, 4000, FlightOf::Train(0));
    // Mean leg in a square of side L: 0.5214 L; at 1 m/s it takes as long.
    let leg = 0.5214 * 3000.0;
    let expected = leg / (leg + 500.0);
    let got = mean_speed(&p, m.dt);
    assert!((got / expected - 1.0).abs() < 0.05, "{got} vs {expected}");
}

#[test]
fn random_walk_s_mean_speed_is_the_draw_s_mean() {
    let m = motion_with("random-walk", 100_000.0, |u| speeds(u, 0.5, 1.5));
    let p = paths(&m, 50, 2000, FlightOf::Train(3));
    let got = mean_speed(&p, m.dt);
    assert!((got - 1.0).abs() < 0.05, "{got}");
}

#[test]
fn gauss_markov_at_alpha_1_flies_straight_and_at_0_forgets() {
    let m = motion_with("gauss-markov", 1e7, |u| gm(u, [1.0, 2.0, 0.5, 0.3]));
    let p = paths(&m, 5, 200, FlightOf::Train(0));
    for k in 0..5 {
        let (a, b, c) = (p.at(0)[k], p.at(100)[k], p.at(200)[k]);
        // Constant velocity: equal displacements, at the mean speed.
        assert!(((b[0] - a[0]) - (c[0] - b[0])).abs() < 1e-6 && ((b[1] - a[1]) - (c[1] - b[1])).abs() < 1e-6);
        assert!(((b[0] - a[0]).hypot(b[1] - a[1]) - 2.0 * 10.0 * 100.0).abs() < 1e-6);
    }
    // alpha = 0: speeds i.i.d. around the mean with the given spread.
    let m = motion_with("gauss-markov", 1e7, |u| gm(u, [0.0, 2.0, 0.5, 0.3]));
    let p = paths(&m, 20, 5000, FlightOf::Train(0));
    let speeds: Vec<f64> = (1..=p.steps)
        .flat_map(|t| {
            p.at(t - 1).iter().zip(p.at(t)).map(|(a, b)| (b[0] - a[0]).hypot(b[1] - a[1]) / 10.0).collect::<Vec<_>>()
        })
        .collect();
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    let sd = (speeds.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / speeds.len() as f64).sqrt();
    assert!((mean - 2.0).abs() < 0.02 && (sd - 0.5).abs() < 0.02, "{mean} {sd}");
    // Successive speeds uncorrelated.
    let lag: f64 = speeds.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum::<f64>() / (speeds.len() - 1) as f64;
    assert!(lag.abs() / (sd * sd) < 0.05, "{}", lag / (sd * sd));
    // alpha = 0.75: the mean speed still holds.
    let m = motion_with("gauss-markov", 1e7, |u| gm(u, [0.75, 2.0, 0.5, 0.3]));
    let p = paths(&m, 20, 5000, FlightOf::Train(1));
    let got = mean_speed(&p, m.dt);
    assert!((got - 2.0).abs() / 2.0 < 0.05, "{got}");
}

#[test]
fn paths_repeat_by_seed_and_redraw_says_when_they_change() {
    let mut m = motion("random-waypoint", 3000.0);
    let a = paths(&m, 10, 100, FlightOf::Train(4));
    assert_eq!(a, paths(&m, 10, 100, FlightOf::Train(4)));
    // redraw = "never": every flight the same.
    assert_eq!(a, paths(&m, 10, 100, FlightOf::Eval(9)));
    m.redraw = Redraw::Episode;
    let b = paths(&m, 10, 100, FlightOf::Train(4));
    assert_eq!(b, paths(&m, 10, 100, FlightOf::Train(4)));
    assert_ne!(b, paths(&m, 10, 100, FlightOf::Train(5)));
    assert_ne!(b, paths(&m, 10, 100, FlightOf::Eval(4)), "evaluation draws its own paths");
    m.seed = 2;
    assert_ne!(b, paths(&m, 10, 100, FlightOf::Train(4)));
    // Every path starts at the layout's positions.
    assert_eq!(b.at(0), paths(&m, 10, 0, FlightOf::Train(4)).at(0));
}

#[test]
fn a_trace_round_trips_and_interpolates() {
    let m = motion("gauss-markov", 3000.0);
    let a = paths(&m, 4, 30, FlightOf::Train(0));
    let b = paths(&m, 4, 30, FlightOf::Eval(1));
    let mut bytes = Vec::new();
    trace::write(&mut bytes, m.dt, [&a, &b]).unwrap();
    let tr = trace::Trace::read(bytes.as_slice(), m.area).unwrap();
    assert_eq!((tr.flights(), tr.users()), (2, 4));
    let mut back = UserPaths::new(4, 30);
    tr.fill(0, m.dt, &mut back);
    assert_eq!(back, a);
    tr.fill(1, m.dt, &mut back);
    assert_eq!(back, b);
    // Half a step: half way (linear in time).
    let (p, q) = (a.at(3)[2], a.at(4)[2]);
    let mid = tr.position(0, 2, 3.5 * m.dt);
    assert!((mid[0] - (p[0] + q[0]) / 2.0).abs() < 1e-9 && (mid[1] - (p[1] + q[1]) / 2.0).abs() < 1e-9);
    // Before the first sample and after the last: held.
    assert_eq!(tr.position(0, 1, -5.0), a.at(0)[1]);
    assert_eq!(tr.position(0, 1, 1e9), a.at(30)[1]);
}

#[test]
fn a_bad_trace_is_refused_with_its_row_and_rule() {
    let area = Area { min: [0.0, 0.0], max: [100.0, 100.0] };
    let read = |body: &str| trace::Trace::read(format!("flight,step,t_s,user,x_m,y_m\n{body}").as_bytes(), area);
    assert!(read("0,0,0,0,1,1\n0,1,10,0,2,2\n0,0,0,1,3,3\n").is_ok());
    let e = read("0,0,0,0,1,1\n0,1,10,0,2,2\n0,2,5,0,3,3\n").unwrap_err();
    assert_eq!(e.row, Some(3));
    assert!(e.rule.starts_with("user 0 of flight 0 goes backwards in time"), "{e}");
    let read = |body: &str| read(body).map_err(|e| e.to_string());
    let e = read("0,0,0,0,1,1\n0,0,0,1,300,3\n").unwrap_err();
    assert!(e.contains("row 2") && e.contains("leaves the area"), "{e}");
    let e = read("0,0,0,0,1,1\n0,0,0,1,3,3\n1,0,0,0,1,1\n").unwrap_err();
    assert!(e.contains("flight 1 misses user 1"), "{e}");
    let e = read("0,0,0,0,1,1\n2,0,0,0,1,1\n").unwrap_err();
    assert!(e.contains("flight 1 has no rows"), "{e}");
    let e = read("0,0,zero,0,1,1\n").unwrap_err();
    assert!(e.contains("row 1") && e.contains("t_s"), "{e}");
    let e = trace::Trace::read("user,x\n0,1\n".as_bytes(), area).unwrap_err();
    assert!(e.row.is_none() && e.rule.contains("header"), "{e}");
}

#[test]
fn nearest_picks_the_closest_usable_point() {
    let pts = [[0.0, 0.0], [10.0, 0.0], [4.0, 0.0]];
    assert_eq!(nearest_flying([6.0, 1.0], pts.into_iter(), &[false; 3]), Some(2));
    assert_eq!(nearest_flying([6.0, 1.0], pts.into_iter(), &[false, false, true]), Some(1));
    assert_eq!(nearest_flying([6.0, 1.0], pts.into_iter(), &[true; 3]), None);
}
