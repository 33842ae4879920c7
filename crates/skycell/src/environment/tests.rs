//! Environment conformance: determinism, the deadline mask, landing,
//! collisions, interference coupling.

use super::simd::Kernels;
use super::*;
use crate::channel::fading::FadingRng;
use crate::config::{Config, Interference, Method};
use crate::geometry::Action;
use crate::policy::{Direct, Policy};
use crate::rng::{Stream, below, stream_rng};
use crate::training::fly;
use proptest::prelude::*;

fn four_corners() -> Config {
    let mut c = Config::default();
    // One ABS in each corner, each flying to the opposite corner: all start
    // cells have even parity, so they can meet.
    c.abs.start = vec![[50.0, 50.0], [2950.0, 50.0], [50.0, 2950.0], [2950.0, 2950.0]];
    c.abs.end = vec![[2950.0, 2950.0], [50.0, 2950.0], [2950.0, 50.0], [50.0, 50.0]];
    c
}

/// Flies random masked actions; returns (rates, rewards) per step.
fn random_flight(sc: &Arc<Scenario>, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let mut env = Environment::new(sc);
    let mut fading = FadingRng::for_stream(seed, Stream::EvalFading, &[0]);
    let mut pick = stream_rng(seed, Stream::EvalAgent, &[0]);
    let mut actions = vec![0; sc.num_abs];
    let mut rates = Vec::new();
    let mut rewards = Vec::new();
    loop {
        for j in 0..sc.num_abs {
            let m = env.mask(j);
            if !env.landed()[j] {
                assert!(!m.is_empty(), "empty mask for a flying ABS at t = {}", env.t());
                actions[j] = m.nth(below(&mut pick, m.count()) as usize);
            }
        }
        let out = env.step(&actions, &mut fading);
        rates.extend_from_slice(&out.rate);
        rewards.extend_from_slice(&out.reward);
        if out.done {
            break;
        }
    }
    (rates, rewards, env.landed().to_vec())
}

#[test]
fn same_seed_same_flight_other_seed_other_flight() {
    let sc = Scenario::paper();
    let a = random_flight(&sc, 5);
    let b = random_flight(&sc, 5);
    let c = random_flight(&sc, 6);
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
}

#[test]
fn everything_is_finite_and_landed_abss_earn_nothing() {
    let sc = Scenario::paper();
    let (rates, rewards, landed) = random_flight(&sc, 9);
    assert!(rates.iter().chain(&rewards).all(|x| x.is_finite()));
    assert!(landed.iter().all(|&l| l));
    assert!(rates.iter().all(|&r| r >= 0.0));
}

#[test]
fn the_direct_flight_lands_at_the_manhattan_distance() {
    let sc = Scenario::paper();
    let f = fly(&sc, &Direct { grid: &sc.grid, end: &sc.end }, 0);
    assert_eq!(f.steps, 58);
    for j in 0..2 {
        assert_eq!(f.path[j].len(), 59);
        assert_eq!(*f.path[j].last().unwrap(), sc.end[j]);
        assert!(f.abs[j].arrived);
        for w in f.path[j].windows(2) {
            assert_eq!(sc.grid.manhattan(w[0], w[1]), 1);
        }
    }
}

#[test]
fn parity_keeps_the_default_abss_apart_but_not_four_corners() {
    // docs/model.md 1: the two default ABSs start an odd number of moves apart
    // and every move flips the parity of ix + iy, so they never share a cell.
    let sc = Scenario::paper();
    for seed in 0..50 {
        let mut env = Environment::new(&sc);
        let mut fading = FadingRng::for_stream(seed, Stream::EvalFading, &[0]);
        let mut pick = stream_rng(seed, Stream::EvalAgent, &[0]);
        let mut actions = vec![0; 2];
        loop {
            for j in 0..2 {
                let m = env.mask(j);
                if !m.is_empty() {
                    actions[j] = m.nth(below(&mut pick, m.count()) as usize);
                }
            }
            let out = env.step(&actions, &mut fading);
            assert!(out.collided.iter().all(|&c| !c));
            if out.done {
                break;
            }
        }
    }
    // Four corners: ABS 0 (0,0) and ABS 3 (29,29) are 58 moves apart, an
    // even number, so they can meet: in 29 steps ABS 0 goes right 15 and
    // forward 14, ABS 3 left 14 and backward 15, and both reach (15, 14).
    let sc = four_corners().validate().unwrap();
    let mut env = Environment::new(&sc);
    let mut fading = FadingRng::for_stream(1, Stream::EvalFading, &[0]);
    let (r, l, f, b) =
        (Action::Right as usize, Action::Left as usize, Action::Forward as usize, Action::Backward as usize);
    let mut hit = false;
    for s in 0..29 {
        let a0 = if s < 15 { r } else { f };
        let a3 = if s < 14 { l } else { b };
        // ABSs 1 and 2 fly their staircase away from the meeting point.
        let out = env.step(&[a0, f, b, a3], &mut fading);
        if s == 28 {
            assert_eq!(out.cell[0], out.cell[3]);
            assert!(out.collided[0] && out.collided[3]);
            hit = true;
        } else {
            assert!(!out.collided[0], "step {s}");
        }
    }
    assert!(hit);
}

#[test]
fn two_abss_sharing_a_cell_collide() {
    // ABS 0 from (0,0) to (29,29) and ABS 1 from (2,0) to (0,29): two moves
    // apart, so they can share a cell.
    let mut c = Config::default();
    c.abs.start = vec![[50.0, 50.0], [250.0, 50.0]];
    c.abs.end = vec![[2950.0, 2950.0], [50.0, 2950.0]];
    let sc = c.validate().unwrap();
    let mut env = Environment::new(&sc);
    let mut rng = FadingRng::for_stream(1, Stream::EvalFading, &[0]);
    let out = env.step(&[Action::Right as usize, Action::Left as usize], &mut rng).clone();
    assert_eq!(out.cell[0], out.cell[1]);
    assert!(out.collided[0] && out.collided[1]);
    let d2 = sc.distance2(out.cell[0], sc.end[0]);
    let w = RewardWeights::from(&sc.config.reward);
    assert!((out.reward[0] - (w.rate * out.rate[0] - w.distance * d2 - 1000.0)).abs() < 1e-9);
    let out = env.step(&[Action::Forward as usize, Action::Left as usize], &mut rng);
    assert!(!out.collided[0] && !out.collided[1]);
}

/// Two environments of the paper scenario on the same fading stream: one
/// with the paper's reward, one whose F1 is `rate_of`'s.
fn own_and(rate_of: crate::config::RateOf, seed: u64) -> [(Arc<Scenario>, Environment, FadingRng); 2] {
    let mut c = Config::default();
    c.reward.rate_of = rate_of;
    [Config::default(), c].map(|c| {
        let sc = c.validate().unwrap();
        let env = Environment::new(&sc);
        (sc, env, FadingRng::for_stream(seed, Stream::EvalFading, &[0]))
    })
}

#[test]
fn the_team_reward_pays_every_abs_the_total_and_nothing_else_moves() {
    let [(_, mut a, mut ra), (team, mut b, mut rb)] = own_and(crate::config::RateOf::All, 5);
    for _ in 0..5 {
        let moves = [Action::Right as usize, Action::Forward as usize];
        let x = a.step(&moves, &mut ra).clone();
        let y = b.step(&moves, &mut rb).clone();
        // The same flight, fading and rates; only the rewards' F1 differs.
        assert_eq!(x.rate, y.rate);
        let total: f64 = y.rate.iter().sum();
        for j in 0..2 {
            let d2 = team.distance2(y.cell[j], team.end[j]);
            assert_eq!(y.reward[j], 10.0 * total - 0.25 * d2);
            assert_eq!(x.reward[j], 10.0 * x.rate[j] - 0.25 * d2);
        }
    }
}

#[test]
fn the_difference_reward_takes_off_the_rate_the_abs_cost_the_other_users() {
    let [(_, mut a, mut ra), (diff, mut b, mut rb)] = own_and(crate::config::RateOf::Difference, 6);
    let (k, n) = (diff.users.len(), diff.subchannels);
    let gbs = diff.gbs.as_ref().unwrap().power_w;
    for step in 0..20 {
        // Toward each other's side and north, inside the mask.
        let moves = if step % 2 == 0 {
            [Action::Right as usize, Action::Left as usize]
        } else {
            [Action::Forward as usize, Action::Forward as usize]
        };
        let x = a.step(&moves, &mut ra).clone();
        let y = b.step(&moves, &mut rb).clone();
        assert_eq!(x.rate, y.rate, "step {step}: the same flight, fading and rates");
        // By hand: the other ABS's served sub-channels with this ABS's term
        // left out of the interference (noise and the GBS only, J = 2).
        let s = &b.s;
        for j in 0..2 {
            let o = 1 - j;
            let mut alone = 0.0;
            for ch in 0..n {
                let (p, u) = (s.power[o * n + ch], s.user[o * n + ch]);
                if u == NO_USER || p <= 0.0 {
                    continue;
                }
                let u = u as usize;
                let signal = p * s.gain[(o * k + u) * n + ch];
                let i = diff.noise_w + gbs * s.gain[(2 * k + u) * n + ch];
                alone += (1.0 + signal / i).log2();
            }
            let harm = alone - y.rate[o];
            assert!(harm > 0.0, "step {step}: ABS {j} interferes");
            assert!((s.harm[j] - harm).abs() < 1e-9 * alone, "step {step}: {} against {harm}", s.harm[j]);
            let d2 = diff.distance2(y.cell[j], diff.end[j]);
            assert_eq!(y.reward[j], 10.0 * (y.rate[j] - s.harm[j]) - 0.25 * d2);
            assert_eq!(x.reward[j], 10.0 * x.rate[j] - 0.25 * d2);
        }
    }
}

#[test]
fn landing_is_terminal_and_silent() {
    // ABS 0 one move from its end.
    let mut c = Config::default();
    c.abs.start = vec![[50.0, 50.0], [2950.0, 50.0]];
    c.abs.end = vec![[150.0, 50.0], [50.0, 2950.0]];
    let sc = c.validate().unwrap();
    let mut env = Environment::new(&sc);
    let mut rng = FadingRng::for_stream(3, Stream::EvalFading, &[0]);
    let out = env.step(&[Action::Right as usize, Action::Forward as usize], &mut rng).clone();
    assert!(out.landed[0] && !out.landed[1]);
    assert_eq!(out.rate[0], 0.0);
    assert_eq!(out.reward[0], 0.0);
    assert!(env.mask(0).is_empty());
    // The landed ABS puts no power on any sub-channel.
    assert!(env.powers()[..sc.subchannels].iter().all(|&p| p == 0.0));
    assert!(out.rate[1] > 0.0);
}

#[test]
fn without_other_abss_and_gbs_previous_and_best_response_agree() {
    // One ABS, no GBS: no interference coupling at all.
    let mut c = Config::default();
    c.abs.start = vec![[50.0, 50.0]];
    c.abs.end = vec![[2950.0, 2950.0]];
    c.gbs.enabled = false;
    let a = c.validate().unwrap();
    c.allocation.interference = Interference::BestResponse;
    let b = c.validate().unwrap();
    assert_eq!(random_flight(&a, 4).0, random_flight(&b, 4).0);
}

#[test]
fn best_response_reaches_a_fixed_point() {
    let mut c = Config::default();
    c.allocation.interference = Interference::BestResponse;
    let sc = c.validate().unwrap();
    let mut env = Environment::new(&sc);
    let mut rng = FadingRng::for_stream(2, Stream::EvalFading, &[0]);
    let mut capped = 0;
    for _ in 0..20 {
        let out = env.step(&[Action::Forward as usize, Action::Forward as usize], &mut rng);
        capped += usize::from(out.best_response_capped);
    }
    assert_eq!(capped, 0, "best response hit its round cap");
}

#[test]
fn dual_and_exact_give_the_same_flight_rates() {
    let mut c = Config::default();
    let a = c.validate().unwrap();
    c.allocation.method = Method::Dual;
    let b = c.validate().unwrap();
    let (ra, _, _) = random_flight(&a, 8);
    let (rb, _, _) = random_flight(&b, 8);
    for (x, y) in ra.iter().zip(&rb) {
        assert!((x - y).abs() <= 1e-6 * x.max(1.0), "{x} vs {y}");
    }
}

#[test]
fn no_fading_means_mean_gains() {
    let mut c = Config::default();
    c.channel.fading = crate::config::Fading::None;
    c.gbs.enabled = false;
    c.abs.start = vec![[50.0, 50.0]];
    c.abs.end = vec![[2950.0, 2950.0]];
    c.users.positions = vec![[150.0, 50.0]];
    let sc = c.validate().unwrap();
    let mut env = Environment::new(&sc);
    let mut rng = FadingRng::for_stream(1, Stream::EvalFading, &[0]);
    let out = env.step(&[Action::Right as usize], &mut rng);
    // Straight above the only user: N equal channels, each P/N.
    let g = sc.channel.mean_gain([0.0, 0.0, 100.0], [0.0, 0.0]);
    let n = sc.subchannels as f64;
    let expect = n * (1.0 + sc.p_max_w / n * g / sc.noise_w).log2();
    assert!((out.rate[0] - expect).abs() < 1e-9 * expect, "{} vs {expect}", out.rate[0]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The deadline mask always lands: any sequence of allowed moves brings
    /// every ABS to its final cell by step T, from any start and end.
    #[test]
    fn deadline_mask_always_lands(
        m in 2usize..12,
        steps_extra in 0usize..10,
        cells in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..4),
        seed in any::<u64>(),
    ) {
        let mut c = Config::default();
        c.area.grid = m;
        c.abs.start = cells.iter().map(|p| [p.0 * 3000.0, p.1 * 3000.0]).collect();
        c.abs.end = cells.iter().map(|p| [p.2 * 3000.0, p.3 * 3000.0]).collect();
        let grid = crate::geometry::Grid::new(m, 0.0, 3000.0, 0.0, 3000.0);
        let far = c.abs.start.iter().zip(&c.abs.end).map(|(a, b)| grid.manhattan(grid.snap(*a), grid.snap(*b))).max().unwrap();
        prop_assume!(c.abs.start.iter().zip(&c.abs.end).all(|(a, b)| grid.snap(*a) != grid.snap(*b)));
        c.flight.steps = far + steps_extra;
        let sc = c.validate().unwrap();
        let (_, _, landed) = random_flight(&sc, seed);
        prop_assert!(landed.iter().all(|&l| l));
    }
}

/// Flies random masked actions with the loops compiled for N = 8 or with the
/// generic width; returns every number of every step.
fn flight_with_width(sc: &Arc<Scenario>, fixed: bool) -> Vec<u64> {
    let mut env = Environment::new(sc);
    assert_eq!(env.s.kernels.fixed_width(), sc.subchannels == FIXED_WIDTH);
    if !fixed {
        env.s.kernels = Kernels::Generic;
    }
    let mut fading = FadingRng::for_stream(3, Stream::EvalFading, &[0]);
    let mut pick = stream_rng(3, Stream::EvalAgent, &[0]);
    let mut actions = vec![0; sc.num_abs];
    let mut bits = Vec::new();
    while !env.done() {
        for (j, a) in actions.iter_mut().enumerate() {
            let m = env.mask(j);
            if !m.is_empty() {
                *a = m.nth(below(&mut pick, m.count()) as usize);
            }
        }
        let out = env.step(&actions, &mut fading);
        bits.extend(out.rate.iter().chain(&out.reward).map(|x| x.to_bits()));
        bits.extend(env.powers().iter().map(|x| x.to_bits()));
        bits.extend(env.served_users().iter().map(|&u| u64::from(u)));
    }
    bits
}

#[test]
fn the_n8_loops_give_the_same_bits_as_the_generic_width() {
    for interference in [Interference::Previous, Interference::BestResponse] {
        let mut c = four_corners();
        c.allocation.interference = interference;
        let sc = c.validate().unwrap();
        let fixed = flight_with_width(&sc, true);
        let generic = flight_with_width(&sc, false);
        assert!(fixed.len() > 1000);
        assert_eq!(fixed, generic, "{interference:?}");
    }
}

#[test]
fn the_step_lasts_one_cell_at_the_abs_speed() {
    let mut c = Config::default();
    assert_eq!(c.validate().unwrap().step_s, 10.0);
    c.abs.speed_mps = 20.0;
    let sc = c.validate().unwrap();
    assert_eq!((sc.step_s, sc.size().step_s), (5.0, 5.0));
}

/// A mean-gain source that scales the static users' gains by `factor`.
#[derive(Debug)]
struct Scaled(f64);

impl GainSource for Scaled {
    fn fill(&self, sc: &Scenario, cells: &[usize], t: usize, out: &mut [f64]) {
        StaticUsers.fill(sc, cells, t, out);
        out.iter_mut().for_each(|g| *g *= self.0);
    }
}

#[test]
fn a_gain_source_plugs_in_without_touching_the_step() {
    let sc = Scenario::paper();
    let fly_with = |gains: Arc<dyn GainSource>| {
        let mut env = Environment::with_gains(&sc, gains);
        let mut fading = FadingRng::for_stream(1, Stream::EvalFading, &[0]);
        let direct = Direct { grid: &sc.grid, end: &sc.end };
        let mut rng = stream_rng(1, Stream::EvalAgent, &[0]);
        let mut rates = Vec::new();
        while !env.done() {
            let acts: Vec<usize> = (0..sc.num_abs)
                .map(|j| {
                    if env.landed()[j] {
                        0
                    } else {
                        direct.act(j, env.cells()[j], env.t() + 1, &env.seen(j), env.mask(j), &mut rng)
                    }
                })
                .collect();
            rates.extend(env.step(&acts, &mut fading).rate.iter().map(|r| r.to_bits()));
        }
        rates
    };
    let plain = fly_with(Arc::new(StaticUsers));
    assert_eq!(plain, fly_with(Arc::new(Scaled(1.0))), "the same gains, the same bits");
    // Every link (own, other ABS, GBS) 1000x stronger: the noise matters less,
    // so the rates go up, and nothing else had to change.
    let strong = fly_with(Arc::new(Scaled(1000.0)));
    let total = |v: &[u64]| v.iter().map(|&b| f64::from_bits(b)).sum::<f64>();
    assert!(total(&strong) > total(&plain), "{} vs {}", total(&strong), total(&plain));
}

/// The per-sub-channel SINRs a replay shows add up to the step's F1.
#[test]
fn sinrs_add_up_to_the_achieved_rate() {
    let sc = four_corners().validate().unwrap();
    let mut env = Environment::new(&sc);
    let mut fading = FadingRng::for_stream(3, Stream::EvalFading, &[0]);
    let mut pick = stream_rng(3, Stream::EvalAgent, &[0]);
    let mut actions = vec![0; sc.num_abs];
    let mut checked = 0;
    while !env.done() {
        for j in 0..sc.num_abs {
            let m = env.mask(j);
            if !m.is_empty() {
                actions[j] = m.nth(below(&mut pick, m.count()) as usize);
            }
        }
        let rates = env.step(&actions, &mut fading).rate.clone();
        for (j, &rate) in rates.iter().enumerate() {
            let f1: f64 = env.sinrs(j).iter().map(|s| (1.0 + s).log2()).sum();
            assert!((f1 - rate).abs() <= 1e-9 * rate.max(1.0), "ABS {j}: {f1} vs {rate}");
            checked += usize::from(rate > 0.0);
        }
    }
    assert!(checked > 100);
}

#[test]
fn nearest_association_follows_the_abss_on_a_hand_case() {
    use crate::config::{Association, AssociationRule};
    let mut c = Config::default();
    // ABS 0 starts at (50, 50) heading east, ABS 1 at (2950, 50) heading west.
    c.users.positions = vec![[100.0, 60.0], [2900.0, 60.0], [1600.0, 50.0]];
    c.users.association = Association::Rule(AssociationRule::Nearest);
    let sc = c.validate().unwrap();
    // At t = 0: user 2 (x = 1600) is nearer ABS 1's start (x = 2950).
    assert_eq!(sc.users_of, vec![vec![0], vec![1, 2]]);
    let mut env = Environment::new(&sc);
    let mut fading = FadingRng::for_stream(1, Stream::EvalFading, &[0]);
    let right = Action::Right as usize;
    // ABS 0 flies right 14 cells (to x = 1450); ABS 1 goes up (stays at x = 2950).
    let up = Action::ALL
        .iter()
        .position(|a| sc.grid.step(sc.start[1], *a as usize).is_some_and(|n| sc.grid.centre(n)[1] > 50.0))
        .unwrap();
    for _ in 0..14 {
        env.step(&[right, up], &mut fading);
    }
    assert_eq!(env.users_of(0), &[0, 2], "user 2 now nearest ABS 0 at x = 1450");
    assert_eq!(env.users_of(1), &[1]);
    // "nearest-start" keeps the assignment at t = 0 for the whole flight.
    c.users.association = Association::Rule(AssociationRule::NearestStart);
    let sc = c.validate().unwrap();
    let mut env = Environment::new(&sc);
    for _ in 0..14 {
        env.step(&[right, up], &mut fading);
    }
    assert_eq!(env.users_of(1), &[1, 2]);
}

#[test]
fn the_simd_steps_give_the_portable_step_s_bits() {
    // Flights of random actions, best-response coupling too, with the
    // allocation and rate kernels compiled for AVX-512, for AVX2 only, and
    // portable: four ABSs, and the paper's two (the pair kernels while both
    // fly). The paper's pair also without the GBS, and with users
    // re-assigned to the nearest ABS at every step (lists of changing
    // lengths).
    let mut no_gbs = Config::default();
    no_gbs.gbs.enabled = false;
    let mut nearest = Config::default();
    nearest.users.association = crate::config::Association::Rule(crate::config::AssociationRule::Nearest);
    // Steps with the pair kernels: AVX-512's, AVX2's.
    let mut pair_steps = [0usize; 2];
    for (interference, mut c) in [Interference::Previous, Interference::BestResponse]
        .into_iter()
        .flat_map(|i| [(i, four_corners()), (i, Config::default()), (i, no_gbs.clone()), (i, nearest.clone())])
    {
        c.allocation.interference = interference;
        let sc = c.validate().unwrap();
        let mut fly_with = |avx512: bool, avx2: bool| {
            let mut env = Environment::new(&sc);
            env.s.kernels = Kernels::allowing(sc.subchannels, avx512, avx2);
            let mut fading = FadingRng::for_stream(9, Stream::EvalFading, &[0]);
            let mut pick = stream_rng(9, Stream::EvalAgent, &[0]);
            let mut out = Vec::new();
            let mut actions = vec![0; sc.num_abs];
            while !env.done() {
                for (j, a) in actions.iter_mut().enumerate() {
                    let m = env.mask(j);
                    if !m.is_empty() {
                        *a = m.nth(below(&mut pick, m.count()) as usize);
                    }
                }
                let o = env.step(&actions, &mut fading);
                out.extend(o.rate.iter().map(|r| r.to_bits()));
                out.extend(env.powers().iter().map(|p| p.to_bits()));
                out.extend(env.served_users().iter().map(|&u| u as u64));
                #[cfg(target_arch = "x86_64")]
                if env.s.pair_valid {
                    pair_steps[usize::from(env.s.kernels != Kernels::Avx512)] += 1;
                }
            }
            out
        };
        let portable = fly_with(false, false);
        assert_eq!(fly_with(true, true), portable, "{interference:?}, AVX-512");
        assert_eq!(fly_with(false, true), portable, "{interference:?}, AVX2");
    }
    // The pair kernels ran (and their rows gave the rates) where the CPU has them.
    if crate::simd_test::present("avx512") {
        assert!(pair_steps[0] > 60, "{pair_steps:?} steps with the pair kernels");
    }
    if crate::simd_test::present("avx2") {
        assert!(pair_steps[1] > 60, "{pair_steps:?} steps with the pair kernels");
    }
}

/// Eight samples at once (N = 8, AVX-512) give the sample-by-sample bits:
/// random scenarios (1 to 6 ABSs, some landed, 1 to 40 users, with and
/// without the GBS, every association rule, round caps that bind), 19
/// samples (two blocks and a tail), and exact ties (two users at one
/// place with the same draws) that the certificate must refuse.
#[test]
fn eight_samples_at_once_give_the_sample_by_sample_bits() {
    use crate::config::AssociationRule;
    use crate::rng::unit_f64;
    let mut rng = stream_rng(21, Stream::Planner, &[]);
    let (mut batched, mut unsure) = (0, 0);
    for case in 0..60 {
        let mut c = Config::default();
        let n_abs = 1 + case % 6;
        let corner = |i: usize| {
            [[50.0, 50.0], [2950.0, 50.0], [50.0, 2950.0], [2950.0, 2950.0], [1550.0, 50.0], [50.0, 1550.0]][i]
        };
        c.abs.start = (0..n_abs).map(corner).collect();
        c.abs.end = (0..n_abs).map(|j| corner(5 - j)).collect();
        c.users.count = 1 + below(&mut rng, 40) as usize;
        c.users.seed = case as u64;
        c.gbs.enabled = case % 3 != 0;
        c.users.association = crate::config::Association::Rule(
            [AssociationRule::Mod, AssociationRule::Nearest, AssociationRule::NearestStart][case % 3],
        );
        c.allocation.best_response_max_rounds = [100, 3, 1, 6][case % 4];
        c.allocation.best_response_tolerance_w = [1e-9, 1e-4][case % 2];
        c.abs.p_max_w = [0.2, 1e-3, 5.0][case % 3];
        let ties = case % 5 == 4 && c.users.count > 1;
        if ties {
            // Users 0 and 1 at one place (their draws are made equal below).
            let mut pos: Vec<[f64; 2]> =
                (0..c.users.count).map(|_| [unit_f64(&mut rng) * 3000.0, unit_f64(&mut rng) * 3000.0]).collect();
            pos[1] = pos[0];
            c.users.positions = pos;
        }
        let sc = c.validate().unwrap();
        let mut fast = Environment::frozen(&sc);
        let mut slow = Environment::frozen(&sc);
        let len = fast.draws_per_step();
        let mut draws = vec![0.0; 19 * len];
        FadingRng::for_stream(case as u64, Stream::Planner, &[]).fill_exp1(&mut draws);
        if ties {
            let kk = sc.users.len();
            for row in draws.chunks_exact_mut(kk * 8) {
                let (u0, rest) = row.split_at_mut(8);
                rest[..8].copy_from_slice(u0);
            }
        }
        let fades = fast.fading_samples(draws.clone());
        let plain = FadingSamples::sample_by_sample(draws);
        for _ in 0..6 {
            let cells: Vec<usize> = (0..n_abs).map(|_| below(&mut rng, 900) as usize).collect();
            let mut landed: Vec<bool> = (0..n_abs).map(|_| unit_f64(&mut rng) < 0.25).collect();
            landed[0] = false;
            let (mut a, mut b) = (vec![0.0; n_abs], vec![0.0; n_abs]);
            let capped_a = fast.expected_rates(&cells, &landed, 1, &fades, &mut a);
            let capped_b = slow.expected_rates(&cells, &landed, 1, &plain, &mut b);
            assert_eq!(
                a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                b.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "case {case}: {a:?} against {b:?}"
            );
            assert_eq!(capped_a, capped_b, "case {case}");
            assert_eq!(fast.alloc_calls(), slow.alloc_calls(), "case {case}");
        }
        #[cfg(target_arch = "x86_64")]
        if let Some(bt) = &fast.s.batch {
            batched += 1;
            unsure += bt.unsure_lanes;
        }
    }
    // On a CPU with AVX-512 the blocks ran, and the ties took the portable lane.
    if crate::simd_test::present("avx512") {
        assert!(batched > 30, "{batched} scenarios batched");
        assert!(unsure > 0, "no lane left the certificate");
    }
}
