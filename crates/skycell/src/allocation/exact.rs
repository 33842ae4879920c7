//! The exact allocation: best user per sub-channel, then water-filling.
//!
//! Water-filling: P_n = [mu - 1/h_n]^+ with sum_n P_n = P_max. The N
//! channels are sorted by decreasing gain (no iterations); with a_i = 1/h_i in
//! increasing order, the first m channels are active when the level
//! mu_m = a_0 + (P_max + sum_{i<m} (a_i - a_0)) / m lies at or below a_m. The
//! level is kept relative to the best channel (a_0), so the budget is met to
//! rounding even when 1/h >> P_max (MODEL.md 6).

use super::{NO_USER, Scratch};

/// Exact allocation of K users on N sub-channels (see the module docs of
/// [`crate::allocation`]). Returns the sum-rate, bits/s/Hz.
///
/// ```
/// use skycell::allocation::{exact, Scratch, NO_USER};
/// // Two users, two sub-channels; user 1 is best on both.
/// let h = [1.0, 1.0, 4.0, 2.0];
/// let (mut p, mut u) = ([0.0; 2], [NO_USER; 2]);
/// let rate = exact(&h, 2, 2, 1.0, &mut p, &mut u, &mut Scratch::new(2));
/// assert_eq!(u, [1, 1]);
/// // mu = (1 + 1/4 + 1/2) / 2 = 0.875: P = [0.625, 0.375].
/// assert!((p[0] - 0.625).abs() < 1e-15 && (p[1] - 0.375).abs() < 1e-15);
/// assert!((rate - (3.5f64.log2() + 1.75f64.log2())).abs() < 1e-12);
/// ```
#[inline]
pub fn exact(
    h: &[f64],
    k: usize,
    n: usize,
    p_max: f64,
    power: &mut [f64],
    user: &mut [u32],
    scratch: &mut Scratch,
) -> f64 {
    debug_assert!(h.len() >= k * n && power.len() >= n && user.len() >= n);
    scratch.best.resize(n, 0.0);
    for s in 0..n {
        let mut best = 0.0;
        let mut who = NO_USER;
        for u in 0..k {
            let v = h[u * n + s];
            if v > best {
                best = v;
                who = u as u32;
            }
        }
        scratch.best[s] = best;
        user[s] = who;
    }
    let Scratch { best, order } = scratch;
    let rate = water_fill(best, p_max, power, order);
    for s in 0..n {
        if power[s] <= 0.0 {
            user[s] = NO_USER;
        }
    }
    rate
}

/// Water-filling of `p_max` over channels with gains `gain` (non-positive
/// gains get nothing). Writes `power`, returns sum_n log2(1 + P_n g_n).
/// `order` is a reusable buffer.
#[inline]
pub fn water_fill(gain: &[f64], p_max: f64, power: &mut [f64], order: &mut Vec<usize>) -> f64 {
    let n = gain.len();
    order.clear();
    for s in 0..n {
        power[s] = 0.0;
        if gain[s] > 0.0 {
            order.push(s);
        }
    }
    if order.is_empty() || p_max <= 0.0 {
        return 0.0;
    }
    // Insertion sort by decreasing gain: N is small, and this is stable.
    for i in 1..order.len() {
        let mut j = i;
        while j > 0 && gain[order[j - 1]] < gain[order[j]] {
            order.swap(j - 1, j);
            j -= 1;
        }
    }
    let a0 = 1.0 / gain[order[0]];
    // Find the number of active channels m and the level above a0.
    let mut excess_sum = 0.0; // sum_{i<m} (a_i - a0)
    let mut m = 0;
    let mut w = 0.0;
    while m < order.len() {
        let ai = 1.0 / gain[order[m]] - a0;
        // Channel m joins only if the level with the first m channels is
        // above its floor ai.
        if m > 0 && w <= ai {
            break;
        }
        excess_sum += ai;
        m += 1;
        w = (p_max + excess_sum) / m as f64;
    }
    let mut rate = 0.0;
    for &s in &order[..m] {
        let p = (w - (1.0 / gain[s] - a0)).max(0.0);
        power[s] = p;
        rate += (p * gain[s]).ln_1p();
    }
    rate * std::f64::consts::LOG2_E
}
