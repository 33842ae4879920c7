//! The paper's Lagrange-dual allocation (eqs. 19-21).
//!
//! For a multiplier lambda > 0 of the power budget:
//! - eq. 19: P_kn = [1 / (lambda ln 2) - 1 / h_kn]^+;
//! - eq. 20: sub-channel n goes to the user with the largest
//!   Psi_kn = log2(1 + P_kn h_kn) - lambda P_kn (ties to the lowest k);
//! - eq. 21: lambda <- [lambda - s_l (P_max - sum_n P_n)]^+.
//!
//! Step rule (our choice; the paper gives none that converges): the signs of
//! the sub-gradient bracket lambda* (a positive sub-gradient means lambda is
//! too large); the step starts at lambda_0 / P_max, is halved at every sign
//! change (a diminishing step), and a step that would leave the middle 90% of
//! the bracket is clipped into it, so the bracket shrinks by at least 5% a
//! step and the method always converges. It stops when the budget is met to
//! `tolerance` (relative) or the bracket is narrower than `tolerance` times
//! lambda. A plain a0/l step does not reach 1e-9 in 20,000 steps on typical
//! instances (docs/model.md 6); this rule takes a few tens.
//!
//! Feasibility: if the final powers exceed P_max by rounding, they are scaled
//! down onto the budget, so the result is always feasible.

use super::{NO_USER, Problem};

/// What the dual method reports besides the allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualOutcome {
    /// Sum-rate of the returned allocation, bits/s/Hz.
    pub sum_rate: f64,
    /// Sub-gradient iterations taken.
    pub iterations: usize,
    /// Whether the tolerance was met before the iteration cap.
    pub converged: bool,
    /// The final multiplier, bits/s/Hz per watt (in log2 units: the water level
    /// is 1 / (lambda ln 2)).
    pub lambda: f64,
}

/// Powers and assignment for a given lambda (eqs. 19-20); returns sum_n P_n.
#[inline]
fn primal(h: &[f64], k: usize, n: usize, lambda: f64, power: &mut [f64], user: &mut [u32]) -> f64 {
    let level = 1.0 / (lambda * std::f64::consts::LN_2);
    let mut total = 0.0;
    for s in 0..n {
        let mut best_psi = 0.0;
        let mut best_p = 0.0;
        let mut who = NO_USER;
        for u in 0..k {
            let g = h[u * n + s];
            if g <= 0.0 {
                continue;
            }
            let p = (level - 1.0 / g).max(0.0);
            if p <= 0.0 {
                continue;
            }
            let psi = crate::math::log2_1p_mul(p, g) - lambda * p;
            if who == NO_USER || psi > best_psi {
                best_psi = psi;
                best_p = p;
                who = u as u32;
            }
        }
        power[s] = best_p;
        user[s] = who;
        total += best_p;
    }
    total
}

/// When the dual method stops: the relative budget tolerance and the
/// iteration cap (`[allocation] dual_tolerance`, `dual_max_iterations`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualStop {
    /// Relative tolerance on the power budget.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
}

/// The dual method on K users and N sub-channels, `h[k * n + s]`.
pub fn dual(problem: Problem<'_>, stop: DualStop, power: &mut [f64], user: &mut [u32]) -> DualOutcome {
    let Problem { h, k, n, p_max } = problem;
    let DualStop { tolerance, max_iterations } = stop;
    let best = (0..k * n).map(|i| h[i]).fold(0.0f64, f64::max);
    if best <= 0.0 || p_max <= 0.0 || k == 0 {
        for s in 0..n {
            power[s] = 0.0;
            user[s] = NO_USER;
        }
        return DualOutcome { sum_rate: 0.0, iterations: 0, converged: true, lambda: 0.0 };
    }
    // At lambda >= best / ln 2 no power is used: lambda* lies below.
    let mut hi = best / std::f64::consts::LN_2;
    let mut lo = 0.0;
    // Start from the level of an equal split on the best channel.
    let mut lambda = 1.0 / ((p_max / n as f64 + 1.0 / best) * std::f64::consts::LN_2);
    let mut step = lambda / p_max;
    let mut last_sign = 0i8;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < max_iterations {
        iterations += 1;
        let used = primal(h, k, n, lambda, power, user);
        let g = p_max - used; // sub-gradient of the dual function
        if g.abs() <= tolerance * p_max {
            converged = true;
            break;
        }
        let sign = if g > 0.0 { 1 } else { -1 };
        if sign > 0 {
            hi = lambda;
        } else {
            lo = lambda;
        }
        if hi - lo <= tolerance * hi {
            converged = true;
            break;
        }
        if last_sign != 0 && sign != last_sign {
            step *= 0.5;
        }
        last_sign = sign;
        let width = hi - lo;
        lambda = (lambda - step * g).clamp(lo + 0.05 * width, hi - 0.05 * width);
    }
    let used = primal(h, k, n, lambda, power, user);
    if used > p_max {
        // Share first, then scale: p_max / used can be subnormal (and lose
        // precision) when the level's rounding dwarfs a tiny budget.
        for p in power.iter_mut().take(n) {
            *p = (*p / used) * p_max;
        }
    }
    let sum_rate = super::sum_rate(h, n, power, user);
    DualOutcome { sum_rate, iterations, converged, lambda }
}
