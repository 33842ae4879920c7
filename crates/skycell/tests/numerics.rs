//! No NaN or infinity reaches the Q-tables or the outputs, whatever the
//! scale of the inputs: property tests over extreme channels, powers and
//! positions.

use proptest::prelude::*;
use skycell::allocation::{DualStop, NO_USER, Problem, Scratch, dual, exact};
use skycell::channel::{AlHourani, PathLoss};
use skycell::config::{Config, Interference, Method};
use skycell::training::{self, Silent};

const STOP: DualStop = DualStop { tolerance: 1e-9, max_iterations: 10_000 };

fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(f64::MIN_POSITIVE),
        Just(1e-300),
        Just(1e300),
        Just(f64::MAX),
        (-300.0f64..300.0).prop_map(|e| 10f64.powf(e))
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn allocation_stays_finite_and_feasible(
        h in prop::collection::vec(extreme(), 1..24),
        p_max in prop_oneof![Just(1e-300), Just(1e-12), Just(1.0), Just(1e12), Just(1e300)],
    ) {
        let n = if h.len() % 2 == 0 { 2 } else { 1 };
        let k = h.len() / n;
        let h = &h[..k * n];
        let mut p = vec![0.0; n];
        let mut u = vec![NO_USER; n];
        let problem = Problem { h, k, n, p_max };
        let r = exact(problem, &mut p, &mut u, &mut Scratch::new(n));
        prop_assert!(r.is_finite() && r >= 0.0, "rate {r}");
        prop_assert!(p.iter().all(|x| x.is_finite() && *x >= 0.0));
        prop_assert!(p.iter().sum::<f64>() <= p_max * (1.0 + 1e-12));
        let d = dual(problem, STOP, &mut p, &mut u);
        prop_assert!(d.sum_rate.is_finite() && d.sum_rate >= 0.0, "dual rate {}", d.sum_rate);
        prop_assert!(p.iter().all(|x| x.is_finite() && *x >= 0.0));
        prop_assert!(p.iter().sum::<f64>() <= p_max * (1.0 + 1e-12));
    }

    #[test]
    fn channel_is_finite_and_positive(
        h in prop_oneof![Just(1e-3), Just(1.0), Just(100.0), Just(1e5)],
        l in prop_oneof![Just(0.0), Just(1e-9), Just(1.0), Just(1e4), Just(1e7)],
        a in 0.0f64..20.0,
        b in -2.0f64..2.0,
    ) {
        let m = AlHourani { los_a: a, los_b: b, carrier_hz: 2e9, eta_los: 1.0, eta_nlos: 20.0 };
        let pl = m.path_loss(h, l);
        prop_assert!(pl.is_finite() && pl > 0.0, "PL {pl}");
        let p = m.p_los(h, l);
        prop_assert!((0.0..=1.0).contains(&p));
    }
}

/// Found by the property test above: a budget of 1e-300 W against a 1e-22
/// gain made the dual method's scaling factor subnormal.
#[test]
fn dual_with_a_tiny_budget_stays_feasible() {
    let mut p = [0.0];
    let mut u = [NO_USER];
    dual(Problem { h: &[8.427522002604249e-23], k: 1, n: 1, p_max: 1e-300 }, STOP, &mut p, &mut u);
    assert!(p[0] <= 1e-300 * (1.0 + 1e-12), "{p:?}");
}

/// Trains a few episodes and checks every number that comes out.
fn check(c: Config) {
    let sc = c.validate().unwrap();
    let run = training::train(&sc, &mut Silent);
    for r in &run.records {
        assert!(r.avg_sum_rate.is_finite() && r.avg_sum_rate >= 0.0, "{r:?}");
        for a in &r.abs {
            assert!(a.rate.is_finite() && a.ret.is_finite(), "{a:?}");
        }
    }
    for t in &run.agents {
        assert!(t.q.iter().all(|v| v.is_finite()), "non-finite Q");
    }
    let (e, _) = training::evaluate_greedy(&sc, &run.agents, 3);
    assert!(e.avg_sum_rate.mean.is_finite() && e.reward.mean.is_finite());
}

fn small() -> Config {
    let mut c = Config::default();
    c.learning.episodes = 15;
    c
}

#[test]
fn extreme_scenarios_stay_finite() {
    // A GBS on top of a user, users exactly under cell centres (under an ABS).
    let mut c = small();
    c.gbs.position = c.users.positions[3];
    c.users.positions[0] = [50.0, 50.0];
    c.users.positions[1] = [150.0, 50.0];
    check(c);
    // Zero GBS power, no fading, tiny and huge power budgets and noise.
    for (p_max, noise, gbs_w) in [(1e-15, -300.0, 0.0), (1e6, 100.0, 1e6), (1e-9, -110.0, 1e6), (0.2, -300.0, 0.0)] {
        let mut c = small();
        c.abs.p_max_w = p_max;
        c.channel.noise_dbm = noise;
        c.gbs.power_w = gbs_w;
        check(c.clone());
        c.channel.fading = skycell::config::Fading::None;
        c.allocation.method = Method::Dual;
        c.allocation.interference = Interference::BestResponse;
        check(c);
    }
    // All users served by one ABS: the other has none.
    let mut c = small();
    c.users.association = skycell::config::Association::List(vec![0; 20]);
    check(c);
    // One ABS lands at once (start next to its end): its users go unserved.
    let mut c = small();
    c.abs.end[0] = [150.0, 50.0];
    check(c);
    // Huge distances: a 1000 km area.
    let mut c = small();
    c.area.x_max = 1e6;
    c.area.y_max = 1e6;
    c.abs.start = vec![[1.0, 1.0], [999_999.0, 1.0]];
    c.abs.end = vec![[999_999.0, 999_999.0], [1.0, 999_999.0]];
    c.users.positions = vec![[5e5, 5e5], [1.0, 1.0]];
    c.gbs.position = [5e5, 5e5];
    check(c);
}
