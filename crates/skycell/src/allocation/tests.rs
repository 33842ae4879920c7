//! Closed-form cases, oracles and property tests of the allocation.

use super::*;
use proptest::prelude::*;

/// Brute force: every assignment of the N sub-channels to one of the K users,
/// each water-filled; the best sum-rate.
fn brute_force(h: &[f64], k: usize, n: usize, p_max: f64) -> f64 {
    let mut best = 0.0f64;
    let mut assign = vec![0usize; n];
    let mut gains = vec![0.0; n];
    let mut power = vec![0.0; n];
    let mut order = Vec::new();
    let total = k.pow(n as u32);
    for code in 0..total {
        let mut c = code;
        for a in assign.iter_mut() {
            *a = c % k;
            c /= k;
        }
        for s in 0..n {
            gains[s] = h[assign[s] * n + s];
        }
        best = best.max(water_fill(&gains, p_max, &mut power, &mut order));
    }
    best
}

fn stop(tolerance: f64) -> DualStop {
    DualStop { tolerance, max_iterations: 10_000 }
}

fn solve_exact(h: &[f64], k: usize, n: usize, p_max: f64) -> (Vec<f64>, Vec<u32>, f64) {
    let mut p = vec![0.0; n];
    let mut u = vec![NO_USER; n];
    let r = exact(Problem { h, k, n, p_max }, &mut p, &mut u, &mut Scratch::new(n));
    (p, u, r)
}

#[test]
fn water_filling_two_channels_by_hand() {
    // a = 1/h = [0.5, 1.0], P = 1: mu = (1 + 0.5 + 1) / 2 = 1.25 -> P = [0.75, 0.25].
    let mut p = [0.0; 2];
    let r = water_fill(&[2.0, 1.0], 1.0, &mut p, &mut Vec::new());
    assert!((p[0] - 0.75).abs() < 1e-15 && (p[1] - 0.25).abs() < 1e-15, "{p:?}");
    assert!((r - (2.5f64.log2() + 1.25f64.log2())).abs() < 1e-12);
    // P = 0.25 is below the gap 1/h1 - 1/h0 = 0.5: only the best channel.
    let r = water_fill(&[2.0, 1.0], 0.25, &mut p, &mut Vec::new());
    assert_eq!(p, [0.25, 0.0]);
    assert!((r - 1.5f64.log2()).abs() < 1e-15);
}

#[test]
fn water_filling_meets_the_budget_when_noise_dominates() {
    // 1/h ~ 1e14 >> P_max = 0.2: a level measured from zero would miss the
    // budget by ~1e-2; measured from the best channel it is exact to rounding.
    let g = [1.0e-14, 1.1e-14, 0.9e-14, 1.05e-14];
    let mut p = [0.0; 4];
    water_fill(&g, 0.2, &mut p, &mut Vec::new());
    let total: f64 = p.iter().sum();
    assert!((total - 0.2).abs() <= 1e-15, "total {total}");
    assert!(p.iter().all(|&x| x >= 0.0));
}

#[test]
fn zero_gains_get_no_power_and_no_user() {
    let h = [0.0, 3.0, 0.0, 0.0];
    let (p, u, r) = solve_exact(&h, 2, 2, 1.0);
    assert_eq!(u, vec![NO_USER, 0]);
    assert_eq!(p, vec![0.0, 1.0]);
    assert!((r - 2.0).abs() < 1e-15);
    let (p, u, r) = solve_exact(&[0.0; 4], 2, 2, 1.0);
    assert_eq!((p, u, r), (vec![0.0; 2], vec![NO_USER; 2], 0.0));
}

#[test]
fn ties_go_to_the_lowest_user() {
    let h = [2.0, 2.0, 2.0, 2.0];
    let (_, u, _) = solve_exact(&h, 2, 2, 1.0);
    assert_eq!(u, vec![0, 0]);
}

#[test]
fn dual_matches_exact_on_a_hand_case() {
    let h = [1.0, 1.0, 4.0, 2.0];
    let mut p = [0.0; 2];
    let mut u = [NO_USER; 2];
    let out = dual(Problem { h: &h, k: 2, n: 2, p_max: 1.0 }, stop(1e-12), &mut p, &mut u);
    assert!(out.converged);
    assert_eq!(u, [1, 1]);
    assert!((p[0] - 0.625).abs() < 1e-9 && (p[1] - 0.375).abs() < 1e-9, "{p:?}");
    assert!(out.iterations < 200, "{} iterations", out.iterations);
}

/// A random instance: K users, N sub-channels, gains over several decades
/// (as a real SINR spread has), sometimes exactly zero.
fn instance(max_k: usize, max_n: usize) -> impl Strategy<Value = (usize, usize, Vec<f64>, f64)> {
    (1..=max_k, 1..=max_n).prop_flat_map(|(k, n)| {
        let gain = prop_oneof![
            1 => Just(0.0),
            8 => (-3.0f64..6.0).prop_map(|e| 10f64.powf(e)),
        ];
        (Just(k), Just(n), prop::collection::vec(gain, k * n), (-3.0f64..1.0).prop_map(|e| 10f64.powf(e)))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn exact_equals_brute_force((k, n, h, p_max) in instance(3, 5)) {
        let (_, _, r) = solve_exact(&h, k, n, p_max);
        let b = brute_force(&h, k, n, p_max);
        prop_assert!((r - b).abs() <= 1e-9 * b.max(1.0), "exact {r} brute {b}");
    }

    #[test]
    fn exact_is_feasible_and_consistent((k, n, h, p_max) in instance(12, 16)) {
        let (p, u, r) = solve_exact(&h, k, n, p_max);
        let total: f64 = p.iter().sum();
        prop_assert!(total <= p_max * (1.0 + 1e-12));
        prop_assert!(p.iter().all(|&x| x >= 0.0 && x.is_finite()));
        let any_gain = h.iter().any(|&g| g > 0.0);
        if any_gain {
            prop_assert!((total - p_max).abs() <= 1e-12 * p_max, "budget used {total} of {p_max}");
        }
        for s in 0..n {
            prop_assert_eq!(p[s] > 0.0, u[s] != NO_USER);
        }
        prop_assert!((sum_rate(&h, n, &p, &u) - r).abs() <= 1e-12 * r.max(1.0));
    }

    #[test]
    fn exact_is_never_beaten_by_a_feasible_allocation(
        (k, n, h, p_max) in instance(6, 8),
        seed in any::<u64>(),
    ) {
        let (_, _, r) = solve_exact(&h, k, n, p_max);
        let mut rng = crate::rng::stream_rng(seed, crate::rng::Stream::Planner, &[]);
        for _ in 0..20 {
            let mut p: Vec<f64> = (0..n).map(|_| crate::rng::unit_f64(&mut rng)).collect();
            let scale = p_max * crate::rng::unit_f64(&mut rng) / p.iter().sum::<f64>().max(1e-300);
            p.iter_mut().for_each(|x| *x *= scale);
            let u: Vec<u32> = (0..n).map(|_| crate::rng::below(&mut rng, k as u32)).collect();
            let other = sum_rate(&h, n, &p, &u);
            prop_assert!(other <= r * (1.0 + 1e-12) + 1e-15, "random {other} beats exact {r}");
        }
    }

    #[test]
    fn dual_matches_exact((k, n, h, p_max) in instance(10, 8)) {
        let (_, _, r) = solve_exact(&h, k, n, p_max);
        let mut p = vec![0.0; n];
        let mut u = vec![NO_USER; n];
        let out = dual(Problem { h: &h, k, n, p_max }, stop(1e-9), &mut p, &mut u);
        prop_assert!(out.converged, "no convergence in {} iterations", out.iterations);
        prop_assert!(p.iter().sum::<f64>() <= p_max * (1.0 + 1e-12));
        // Budget met to 1e-9 relative: the rate is within ~1e-9 * rate.
        prop_assert!((out.sum_rate - r).abs() <= 1e-7 * r.max(1.0), "dual {} exact {r}", out.sum_rate);
        prop_assert!(out.sum_rate <= r * (1.0 + 1e-12) + 1e-15);
    }
}
