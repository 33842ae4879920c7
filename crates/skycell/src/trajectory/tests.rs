use std::sync::Arc;

use super::*;
use crate::channel::fading::FadingRng;
use crate::config::Config;
use crate::environment::Environment;
use crate::experiments::compare::{row, row_along};
use crate::rng::Stream;

/// `policy`'s flights through compare's evaluator, and the same flights
/// given as their places' centres, flown off the grid: equal row for row.
fn centres_fly_as_moves(c: Config, flights: usize) {
    let sc = c.validate().unwrap();
    let moves = row(&sc, "random", &crate::planning::random::RandomMoves, flights, 0.0);
    let trs: Vec<Trajectory> = moves.flight_paths.iter().map(|p| Trajectory::of_places(&sc, p)).collect();
    for (f, tr) in trs.iter().enumerate() {
        tr.check(&sc, f).unwrap();
    }
    let off = row_along(&sc, "random", trs, 0.0);
    assert_eq!(off.avg_sum_rate, moves.avg_sum_rate);
    assert_eq!(off.reward, moves.reward);
    assert_eq!(off.collisions, moves.collisions);
    assert_eq!(off.arrival_rate, moves.arrival_rate);
    for (a, b) in off.per_flight.iter().zip(&moves.per_flight) {
        assert_eq!((a.sum_rate, a.reward, a.arrived, a.collisions), (b.sum_rate, b.reward, b.arrived, b.collisions));
        assert!((a.energy_kj - b.energy_kj).abs() <= 1e-12 * b.energy_kj, "{} vs {}", a.energy_kj, b.energy_kj);
    }
}

#[test]
fn a_grid_flight_given_as_its_centres_scores_as_its_moves() {
    centres_fly_as_moves(crate::config::tiny(), 6);
}

#[test]
fn centres_score_as_moves_over_levels_with_speeds_and_moving_users() {
    let mut c = crate::config::tiny();
    c.abs.altitudes_m = vec![100.0, 150.0, 200.0];
    c.abs.climb_mps = 10.0;
    centres_fly_as_moves(c, 4);
    let mut c = crate::config::tiny();
    c.abs.speeds_mps = vec![0.0, 10.0, 20.0];
    c.reward.distance_unit = crate::config::DistanceUnit::M;
    centres_fly_as_moves(c, 4);
    let mut c = crate::config::tiny();
    c.users.mobility = "random-walk".into();
    c.users.association = crate::config::Association::Rule(crate::config::AssociationRule::Nearest);
    centres_fly_as_moves(c, 4);
}

#[test]
fn off_the_grid_the_gain_is_the_channel_s_at_the_position() {
    // One ABS, one user, no fading, no GBS: N equal channels of P / N.
    let mut c = Config::default();
    c.channel.fading = crate::config::Fading::None;
    c.gbs.enabled = false;
    c.abs.start = vec![[50.0, 50.0]];
    c.abs.end = vec![[2950.0, 2950.0]];
    c.users.positions = vec![[180.0, 90.0]];
    let sc: Arc<_> = c.validate().unwrap();
    let mut env = Environment::new(&sc);
    let mut rng = FadingRng::for_stream(1, Stream::EvalFading, &[0]);
    let at = [123.0, 77.0, 100.0];
    let out = env.step_to(&[at], &mut rng);
    // Al-Hourani's eqs. 5-8 at this position, written out again.
    let c = sc.config();
    let (d, h) = ((180.0f64 - 123.0).hypot(90.0 - 77.0), 100.0f64);
    let theta = h.atan2(d).to_degrees();
    let (a, b) = (c.channel.los_a, c.channel.los_b);
    let p_los = 1.0 / (1.0 + a * (-b * (theta - a)).exp());
    let fspl = (4.0 * std::f64::consts::PI * c.channel.carrier_hz * d.hypot(h) / 299_792_458.0).powi(2);
    let g = 1.0 / (fspl * (p_los * c.channel.eta_los + (1.0 - p_los) * c.channel.eta_nlos));
    let n = sc.subchannels() as f64;
    let expect = n * (1.0 + sc.p_max_w() / n * g / sc.noise_w()).log2();
    assert!((out.rate[0] - expect).abs() < 1e-6 * expect, "{} vs {expect}", out.rate[0]);
    // The energy of the step: P(v) dt at v = the distance over dt.
    let v = (123.0f64 - 50.0).hypot(77.0 - 50.0) / sc.step_s();
    let e = sc.propulsion().power_w(v) * sc.step_s();
    assert!((out.energy_j[0] - e).abs() < 1e-9 * e);
    assert_eq!(env.position(0), at);
}

#[test]
fn the_closest_approach_of_two_straight_flights() {
    use crate::environment::closest2;
    let o = [0.0, 0.0, 100.0];
    // Head on: they meet half-way.
    assert_eq!(closest2(o, [100.0, 0.0, 100.0], [100.0, 0.0, 100.0], o), 0.0);
    // Side by side, 30 m apart all along.
    assert_eq!(closest2(o, [100.0, 0.0, 100.0], [0.0, 30.0, 100.0], [100.0, 30.0, 100.0]), 900.0);
    // Across: one along x from -50, the other along y from -50, both at 50
    // m/step: w(s) = (-50 + 100 s, 50 - 100 s), closest at s = 1/2, 0.
    let closest = closest2([-50.0, 0.0, 0.0], [50.0, 0.0, 0.0], [0.0, -50.0, 0.0], [0.0, 50.0, 0.0]);
    assert!(closest.abs() < 1e-18);
    // Apart and separating: the start is the closest.
    assert_eq!(closest2(o, [-10.0, 0.0, 100.0], [20.0, 0.0, 100.0], [40.0, 0.0, 100.0]), 400.0);
}

#[test]
fn two_abss_that_swap_places_collide_off_the_grid_not_on_it() {
    // Two neighbouring ABSs swap cells: the grid's rule (one speed, the
    // step's end) sees no collision, the flight off the grid passes through
    // the other ABS half-way.
    let mut c = crate::config::tiny();
    c.abs.start = vec![[250.0, 250.0], [350.0, 250.0]];
    c.abs.end = vec![[550.0, 550.0], [50.0, 550.0]];
    let sc = c.validate().unwrap();
    let mut env = Environment::new(&sc);
    let mut rng = FadingRng::for_stream(1, Stream::EvalFading, &[0]);
    let out = env.step(&[crate::geometry::Action::Right as usize, crate::geometry::Action::Left as usize], &mut rng);
    assert_eq!(out.collided, [false, false]);
    let mut env = Environment::new(&sc);
    let mut rng = FadingRng::for_stream(1, Stream::EvalFading, &[0]);
    let out = env.step_to(&[[350.0, 250.0, 100.0], [250.0, 250.0, 100.0]], &mut rng);
    assert_eq!(out.collided, [true, true]);
}

#[test]
fn trajectories_that_break_a_rule_are_refused_by_flight_step_and_abs() {
    let sc = crate::config::tiny().validate().unwrap();
    let direct = crate::policy::Direct { grid: &sc.grid, end: &sc.end };
    let flown = row(&sc, "direct", &direct, 2, 0.0);
    let good: Vec<Trajectory> = flown.flight_paths.iter().map(|p| Trajectory::of_places(&sc, p)).collect();
    let text = String::from_utf8(positions_csv([("d", good.as_slice())])).unwrap();
    assert!(text.starts_with("method,flight,step,abs,x_m,y_m,h_m\nd,0,0,0,50,50,100\n"), "{text}");
    assert_eq!(read_csv(text.as_bytes(), &sc, 2).unwrap(), vec![("d".to_string(), good.clone())]);
    let err = |tr: &Trajectory| tr.check(&sc, 0).unwrap_err().to_string();
    let mut tr = good[0].clone();
    tr.abs[0][3][0] += 1.0;
    let e = err(&tr);
    assert!(e.contains("flight 0, step 3, ABS 0") && e.contains("faster than the speed limit 10 m/s"), "{e}");
    let mut tr = good[0].clone();
    tr.abs[1][0] = [60.0, 50.0, 100.0];
    assert!(err(&tr).contains("step 0, ABS 1") && err(&tr).contains("not the ABS's start"), "{}", err(&tr));
    let mut tr = good[0].clone();
    tr.abs[0][2][2] = 120.0;
    assert!(err(&tr).contains("height 120 m outside 100 m (one level)"), "{}", err(&tr));
    let mut tr = good[0].clone();
    let last = *tr.abs[0].last().unwrap();
    tr.abs[0].push(last);
    assert!(err(&tr).contains("after the ABS landed"), "{}", err(&tr));
    let mut tr = good[0].clone();
    tr.abs[0].pop();
    assert!(err(&tr).contains("missing: the ABS has not landed"), "{}", err(&tr));
    let mut tr = good[0].clone();
    tr.abs[0][1] = [-1.0, 50.0, 100.0];
    assert!(err(&tr).contains("outside the area [0, 600] x [0, 600] m"), "{}", err(&tr));
    let read = |t: &str| read_csv(t.as_bytes(), &sc, 2).unwrap_err().to_string();
    assert!(read("flight,step,abs,x_m,y_m\n").contains("no column h_m"));
    assert!(read(&text.replacen("d,0,0,0,50,50,100", "d,0,0,0,x,50,100", 1)).contains("row 2"));
    assert!(read(&text.replacen("d,0,0,0,", "d,7,0,0,", 1)).contains("flight out of range"));
}
