//! The exact allocation: best user per sub-channel, then water-filling.
//!
//! Water-filling: P_n = [mu - 1/h_n]^+ with sum_n P_n = P_max. The N
//! channels are sorted by decreasing gain (no iterations); with a_i = 1/h_i in
//! increasing order, the first m channels are active when the level
//! mu_m = a_0 + (P_max + sum_{i<m} (a_i - a_0)) / m lies at or below a_m. The
//! level is kept relative to the best channel (a_0), so the budget is met to
//! rounding even when 1/h >> P_max (docs/model.md 6).

use super::{NO_USER, Problem, Scratch};
use crate::math::log2_1p_mul;

/// Exact allocation of K users on N sub-channels (see the module docs of
/// [`crate::allocation`]). Returns the sum-rate, bits/s/Hz.
///
/// ```
/// use skycell::allocation::{exact, Problem, Scratch, NO_USER};
/// // Two users, two sub-channels; user 1 is best on both.
/// let h = [1.0, 1.0, 4.0, 2.0];
/// let (mut p, mut u) = ([0.0; 2], [NO_USER; 2]);
/// let problem = Problem { h: &h, k: 2, n: 2, p_max: 1.0 };
/// let rate = exact(problem, &mut p, &mut u, &mut Scratch::new(2));
/// assert_eq!(u, [1, 1]);
/// // mu = (1 + 1/4 + 1/2) / 2 = 0.875: P = [0.625, 0.375].
/// assert!((p[0] - 0.625).abs() < 1e-15 && (p[1] - 0.375).abs() < 1e-15);
/// assert!((rate - (3.5f64.log2() + 1.75f64.log2())).abs() < 1e-12);
/// ```
#[inline]
pub fn exact(problem: Problem<'_>, power: &mut [f64], user: &mut [u32], scratch: &mut Scratch) -> f64 {
    exact_powers(problem, power, user, scratch);
    super::sum_rate(problem.h, problem.n, power, user)
}

/// [`exact`] without the sum-rate: the powers and the assignment only (the
/// environment computes the achieved rate itself).
#[inline]
pub fn exact_powers(problem: Problem<'_>, power: &mut [f64], user: &mut [u32], scratch: &mut Scratch) {
    exact_powers_w::<0>(problem, power, user, scratch);
}

/// `n` as a compile-time constant when `W > 0` (then `W == n`), so the
/// loops over sub-channels unroll; `W = 0` is any `n`. One body, two
/// instantiations: the paper's N = 8 and the rest.
#[inline(always)]
pub fn width<const W: usize>(n: usize) -> usize {
    if W == 0 {
        n
    } else {
        debug_assert_eq!(W, n);
        W
    }
}

/// [`exact_powers`] with the sub-channel count fixed at compile time when
/// `W > 0` ([`width`]); the same operations in the same order.
#[inline]
pub fn exact_powers_w<const W: usize>(
    problem: Problem<'_>,
    power: &mut [f64],
    user: &mut [u32],
    scratch: &mut Scratch,
) {
    let Problem { h, k, n, p_max } = problem;
    let n = width::<W>(n);
    debug_assert!(h.len() >= k * n && power.len() >= n && user.len() >= n);
    scratch.best.resize(n, 0.0);
    let best = &mut scratch.best[..n];
    let user = &mut user[..n];
    best.fill(0.0);
    user.fill(NO_USER);
    // Users outer, sub-channels inner: contiguous rows, vectorisable.
    // Branch-free (the best user is random: branches would mispredict).
    for (u, row) in h.chunks_exact(n).take(k).enumerate() {
        for s in 0..n {
            let better = row[s] > best[s];
            best[s] = if better { row[s] } else { best[s] };
            user[s] = if better { u as u32 } else { user[s] };
        }
    }
    water_fill_powers_w::<W>(best, p_max, power, &mut scratch.order);
    for s in 0..n {
        if power[s] <= 0.0 {
            user[s] = NO_USER;
        }
    }
}

/// Water-filling of `p_max` over channels with gains `gain` (non-positive
/// gains get nothing). Writes `power`, returns sum_n log2(1 + P_n g_n).
/// `order` is a reusable buffer.
#[inline]
pub fn water_fill(gain: &[f64], p_max: f64, power: &mut [f64], order: &mut Vec<f64>) -> f64 {
    water_fill_powers(gain, p_max, power, order);
    gain.iter().zip(power.iter()).filter(|(_, p)| **p > 0.0).map(|(g, p)| log2_1p_mul(*p, *g)).sum()
}

/// The powers of [`water_fill`] only. `sorted` is a reusable buffer (sized
/// to N here): its first entries receive the finite 1/g of the usable
/// channels, sorted ascending.
#[inline]
pub fn water_fill_powers(gain: &[f64], p_max: f64, power: &mut [f64], sorted: &mut Vec<f64>) {
    water_fill_powers_w::<0>(gain, p_max, power, sorted);
}

/// [`water_fill_powers`] with N fixed at compile time when `W > 0` (see
/// [`width`]; then `gain` holds exactly `W` values).
#[inline]
pub fn water_fill_powers_w<const W: usize>(gain: &[f64], p_max: f64, power: &mut [f64], sorted: &mut Vec<f64>) {
    let gain = &gain[..width::<W>(gain.len())];
    let power = &mut power[..gain.len()];
    // Each channel's 1/g, kept in `power` until the level is known (an
    // unusable channel keeps +inf, which gives it no power below).
    sorted.resize(gain.len(), 0.0);
    let mut usable = 0;
    for (p, &g) in power.iter_mut().zip(gain) {
        let inv = 1.0 / g;
        let ok = g > 0.0 && inv.is_finite();
        *p = if ok { inv } else { f64::INFINITY };
        if ok {
            sorted[usable] = inv;
            usable += 1;
        }
    }
    if usable == 0 || p_max <= 0.0 {
        power.fill(0.0);
        return;
    }
    // Sort the inverse gains themselves (N is small; no indices needed: the
    // powers follow from the level alone). Positive finite values: their bit
    // patterns sort as the values do (integer comparisons, the same order as
    // `f64::total_cmp`).
    let sorted = &mut sorted[..usable];
    sorted.sort_unstable_by_key(|x| x.to_bits());
    let a0 = sorted[0];
    // The number of active channels m and the level w above a0: channel m
    // joins only if the level with the first m channels lies above its floor
    // a_m - a0.
    let mut excess_sum = 0.0; // sum_{i<m} (a_i - a0)
    let mut m = 1;
    let mut w = p_max;
    while m < sorted.len() {
        let am = sorted[m] - a0;
        if w <= am {
            break;
        }
        excess_sum += am;
        m += 1;
        w = (p_max + excess_sum) / m as f64;
    }
    for p in power.iter_mut() {
        *p = (w - (*p - a0)).max(0.0);
    }
}
