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
#[inline(always)]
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
    fill_best::<W>(best, p_max, power, user, &mut scratch.order);
}

/// Water-filling over the best users' gains `best`; a sub-channel left
/// without power serves no one.
#[inline(always)]
fn fill_best<const W: usize>(best: &[f64], p_max: f64, power: &mut [f64], user: &mut [u32], order: &mut Vec<f64>) {
    water_fill_powers_w::<W>(best, p_max, power, order);
    for s in 0..best.len() {
        if power[s] <= 0.0 {
            user[s] = NO_USER;
        }
    }
}

/// The optimal 19-comparator network for 8 values, layer by layer: calls
/// `$cx!(i j, ...)` with each layer's pairs (one network for the scalar sort
/// here and the register sort of `environment::batch8`).
macro_rules! network8 {
    ($cx:ident) => {
        $cx!(0 2, 1 3, 4 6, 5 7);
        $cx!(0 4, 1 5, 2 6, 3 7);
        $cx!(0 1, 2 3, 4 5, 6 7);
        $cx!(2 4, 3 5);
        $cx!(1 4, 3 6);
        $cx!(1 2, 3 4, 5 6);
    };
}
#[cfg_attr(not(target_arch = "x86_64"), allow(unused_imports))]
pub(crate) use network8;

/// Sorts 8 positive finite values by their bit patterns (as
/// `sort_unstable_by_key(to_bits)` does) with the optimal 19-comparator
/// network, branch-free: the paper's N = 8 all usable.
#[inline(always)]
fn sort8_by_bits(v: &mut [f64]) {
    let mut b = [0u64; 8];
    for (x, &y) in b.iter_mut().zip(v.iter()) {
        *x = y.to_bits();
    }
    // Unrolled so the eight values stay in registers.
    macro_rules! cx {
        ($($i:literal $j:literal),*) => {$(
            let (lo, hi) = (b[$i].min(b[$j]), b[$i].max(b[$j]));
            b[$i] = lo;
            b[$j] = hi;
        )*};
    }
    network8!(cx);
    for (y, &x) in v.iter_mut().zip(b.iter()) {
        *y = f64::from_bits(x);
    }
}

/// [`exact_powers_w`] for N = 8 with the best-user choice in AVX-512
/// registers: per sub-channel the first user with the largest gain (strict
/// `>` against the best so far, from 0 and no user), as the portable loop.
///
/// # Safety
/// The CPU must support AVX-512F and AVX-512VL; `problem.n == 8`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2")]
pub(crate) unsafe fn exact_powers8_avx512(
    problem: Problem<'_>,
    power: &mut [f64],
    user: &mut [u32],
    scratch: &mut Scratch,
) {
    use std::arch::x86_64::*;
    let Problem { h, k, n, p_max } = problem;
    assert!(n == 8 && h.len() >= k * 8 && power.len() >= 8 && user.len() >= 8);
    scratch.best.resize(8, 0.0);
    // SAFETY: every row read is 8 values inside `h` (asserted), the stores
    // 8 values into `best` and `user`.
    unsafe {
        let mut best = _mm512_setzero_pd();
        let mut who = _mm512_set1_epi64(i64::from(NO_USER));
        for u in 0..k {
            let row = _mm512_loadu_pd(h.as_ptr().add(u * 8));
            let better = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(row, best);
            best = _mm512_mask_blend_pd(better, best, row);
            who = _mm512_mask_blend_epi64(better, who, _mm512_set1_epi64(u as i64));
        }
        _mm512_storeu_pd(scratch.best.as_mut_ptr(), best);
        _mm256_storeu_si256(user.as_mut_ptr().cast(), _mm512_cvtepi64_epi32(who));
        fill_best8_avx512(&scratch.best[..8], p_max, power, user);
    }
}

/// The water-filling over the best users' gains `best` for N = 8 in
/// AVX-512 registers (a sub-channel left without power serves no one),
/// with the bits of the portable [`water_fill_powers`]: the eight inverse
/// gains in one division, and, when all eight channels are usable, the
/// water level's candidates (P_max + sum_{i<m} (a_i - a0)) / m for every m
/// in one division where the portable loop divides once per active
/// channel, one after the other; the level is the first candidate at or
/// below the next floor, as there.
///
/// # Safety
/// The CPU must support AVX-512F and AVX-512VL; `best`, `power` and `user`
/// hold 8 values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2")]
pub(crate) unsafe fn fill_best8_avx512(best: &[f64], p_max: f64, power: &mut [f64], user: &mut [u32]) {
    use std::arch::x86_64::*;
    assert!(best.len() >= 8 && power.len() >= 8 && user.len() >= 8);
    // SAFETY: 8 values in each buffer (asserted); unaligned loads and stores.
    unsafe {
        let g = _mm512_loadu_pd(best.as_ptr());
        let inv = _mm512_div_pd(_mm512_set1_pd(1.0), g);
        let inf = _mm512_set1_pd(f64::INFINITY);
        // g > 0 and 1/g finite (1/g is positive then: finite is below +inf).
        let ok = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(g, _mm512_setzero_pd()) & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(inv, inf);
        let usable = ok.count_ones() as usize;
        if usable == 0 || p_max <= 0.0 {
            _mm512_storeu_pd(power.as_mut_ptr(), _mm512_setzero_pd());
            user[..8].fill(NO_USER);
            return;
        }
        let mut sorted = [0.0f64; 8];
        _mm512_storeu_pd(sorted.as_mut_ptr(), _mm512_maskz_compress_pd(ok, inv));
        let (w, a0) = if usable == 8 {
            // Straight-line, in registers (no store of scalars reloaded as
            // a vector): the paper's case, every channel usable.
            sort8_by_bits(&mut sorted);
            let [a0, s1, s2, s3, s4, s5, s6, s7] = sorted;
            let (x1, x2, x3, x4, x5, x6, x7) = (s1 - a0, s2 - a0, s3 - a0, s4 - a0, s5 - a0, s6 - a0, s7 - a0);
            // The excess sum_{i<m} (a_i - a0) in the portable loop's order.
            let e2 = 0.0 + x1;
            let e3 = e2 + x2;
            let e4 = e3 + x3;
            let e5 = e4 + x4;
            let e6 = e5 + x5;
            let e7 = e6 + x6;
            let e8 = e7 + x7;
            let num = _mm512_setr_pd(
                p_max,
                p_max + e2,
                p_max + e3,
                p_max + e4,
                p_max + e5,
                p_max + e6,
                p_max + e7,
                p_max + e8,
            );
            // Lane i: the level with m = i + 1 active channels.
            let levels = _mm512_div_pd(num, _mm512_setr_pd(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0));
            // Channel m joins while the level with m channels lies above its
            // floor a_m - a0; with all 8 in, the level is final.
            let floors = _mm512_setr_pd(x1, x2, x3, x4, x5, x6, x7, 0.0);
            let stops = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(levels, floors) | 0x80;
            let lane = i64::from(stops.trailing_zeros());
            (_mm512_permutexvar_pd(_mm512_set1_epi64(lane), levels), a0)
        } else {
            // Some channel unusable (rare): the portable level itself.
            let (w, a0) = level(p_max, &mut sorted[..usable]);
            (_mm512_set1_pd(w), a0)
        };
        let floor = _mm512_sub_pd(_mm512_mask_blend_pd(ok, inf, inv), _mm512_set1_pd(a0));
        let p = _mm512_max_pd(_mm512_sub_pd(w, floor), _mm512_setzero_pd());
        _mm512_storeu_pd(power.as_mut_ptr(), p);
        let off = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(p, _mm512_setzero_pd());
        let users = _mm256_loadu_si256(user.as_ptr().cast());
        let users = _mm256_mask_blend_epi32(off, users, _mm256_set1_epi32(NO_USER as i32));
        _mm256_storeu_si256(user.as_mut_ptr().cast(), users);
    }
}

/// [`fill_best8_avx512`] for CPUs with AVX2 only: the same computation
/// on plain arrays of 8, compiled for AVX2 (the divisions, subtractions
/// and maxima run two registers of 4 at a time; each is IEEE, lane by
/// lane, so the bits are the portable [`water_fill_powers`]'). When all
/// eight channels are usable the water level's eight candidates come from
/// one pass of divisions, the level being the first candidate at or below
/// the next floor, as the portable loop stops; else the portable level.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn fill_best8_avx2(best: &[f64; 8], p_max: f64, power: &mut [f64; 8], user: &mut [u32; 8]) {
    let inv: [f64; 8] = std::array::from_fn(|s| 1.0 / best[s]);
    let ok: [bool; 8] = std::array::from_fn(|s| best[s] > 0.0 && inv[s].is_finite());
    let usable = ok.iter().filter(|&&o| o).count();
    if usable == 0 || p_max <= 0.0 {
        *power = [0.0; 8];
        *user = [NO_USER; 8];
        return;
    }
    let (w, a0) = if usable == 8 {
        let mut a = inv;
        sort8_by_bits(&mut a);
        let a0 = a[0];
        // floor[m - 1] = a_m - a0, the floor channel m must lie below to join
        // (none past the eighth).
        let floor: [f64; 8] = std::array::from_fn(|i| if i < 7 { a[i + 1] - a0 } else { 0.0 });
        // The excess sum_{i<m} (a_i - a0) in the portable loop's order, and
        // lane m - 1: the level with m active channels.
        let mut num = [p_max; 8];
        let mut excess = 0.0;
        for m in 1..8 {
            excess += floor[m - 1];
            num[m] = p_max + excess;
        }
        const COUNT: [f64; 8] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let levels: [f64; 8] = std::array::from_fn(|i| num[i] / COUNT[i]);
        let stop = (0..7).find(|&i| levels[i] <= floor[i]).unwrap_or(7);
        (levels[stop], a0)
    } else {
        let mut sorted = [0.0f64; 8];
        let mut m = 0;
        for s in 0..8 {
            if ok[s] {
                sorted[m] = inv[s];
                m += 1;
            }
        }
        level(p_max, &mut sorted[..m])
    };
    for s in 0..8 {
        let a = if ok[s] { inv[s] } else { f64::INFINITY };
        power[s] = (w - (a - a0)).max(0.0);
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
#[inline(always)]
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
    let (w, a0) = level(p_max, &mut sorted[..usable]);
    for p in power.iter_mut() {
        *p = (w - (*p - a0)).max(0.0);
    }
}

/// The water level of the usable inverse gains `sorted` (unsorted on
/// entry): (w, a0), the level w above the smallest inverse gain a0.
#[inline(always)]
fn level(p_max: f64, sorted: &mut [f64]) -> (f64, f64) {
    // Sort the inverse gains themselves (N is small; no indices needed: the
    // powers follow from the level alone). Positive finite values: their bit
    // patterns sort as the values do (integer comparisons, the same order as
    // `f64::total_cmp`).
    if sorted.len() == 8 {
        sort8_by_bits(sorted);
    } else {
        sorted.sort_unstable_by_key(|x| x.to_bits());
    }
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
    (w, a0)
}

#[cfg(test)]
mod kernel_tests {
    use super::*;
    use crate::rng::{Stream, stream_rng, unit_f64};

    #[test]
    fn the_sorting_network_sorts_every_input() {
        // 0-1 principle: a network that sorts all 256 binary inputs sorts all.
        for m in 0u32..256 {
            let mut v: Vec<f64> = (0..8).map(|i| if m >> i & 1 == 1 { 2.0 } else { 1.0 }).collect();
            let mut want = v.clone();
            want.sort_by(f64::total_cmp);
            sort8_by_bits(&mut v);
            assert_eq!(v, want, "{m:08b}");
        }
        let mut rng = stream_rng(5, Stream::Planner, &[]);
        for _ in 0..1000 {
            let mut v: Vec<f64> = (0..8).map(|_| 10f64.powf(unit_f64(&mut rng) * 20.0 - 10.0)).collect();
            let mut want = v.clone();
            want.sort_unstable_by_key(|x| x.to_bits());
            sort8_by_bits(&mut v);
            assert_eq!(v, want);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_water_filling_gives_the_portable_bits() {
        if !crate::simd_test::present("avx2") {
            return;
        }
        let mut rng = stream_rng(18, Stream::Planner, &[]);
        for case in 0..5000 {
            // Best gains over many decades; some 0, subnormal (1/g overflows),
            // equal or NaN-free extremes; budgets from tiny to large.
            let best: [f64; 8] = std::array::from_fn(|s| match (case * 3 + s) % 41 {
                0 => 0.0,
                1 => 1e-320,
                2 => 1.0,
                _ => 10f64.powf(unit_f64(&mut rng) * 16.0 - 8.0),
            });
            let p_max = [0.2, 1e-9, 50.0, 0.0][case % 4];
            let users: [u32; 8] = std::array::from_fn(|s| (case + s) as u32 % 5);
            let (mut p1, mut u1) = ([0.0; 8], users);
            let mut order = Vec::new();
            fill_best::<8>(&best, p_max, &mut p1, &mut u1, &mut order);
            let (mut p2, mut u2) = ([7.0; 8], users);
            // SAFETY: AVX2 detected above.
            unsafe { fill_best8_avx2(&best, p_max, &mut p2, &mut u2) };
            assert_eq!(p1.map(f64::to_bits), p2.map(f64::to_bits), "case {case}: {best:?}");
            assert_eq!(u1, u2, "case {case}");
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx512_exact_allocation_gives_the_portable_bits() {
        if !crate::simd_test::present("avx512") {
            return;
        }
        let mut rng = stream_rng(6, Stream::Planner, &[]);
        for case in 0..2000 {
            let k = 1 + case % 12;
            // Gains over many decades, some zero, some equal (ties).
            let h: Vec<f64> = (0..k * 8)
                .map(|i| match (case + i) % 17 {
                    0 => 0.0,
                    1 => 1.0,
                    _ => 10f64.powf(unit_f64(&mut rng) * 16.0 - 8.0),
                })
                .collect();
            let p_max = [0.2, 1e-9, 50.0][case % 3];
            let problem = Problem { h: &h, k, n: 8, p_max };
            let (mut p1, mut u1, mut s1) = ([0.0; 8], [0u32; 8], Scratch::new(8));
            let (mut p2, mut u2, mut s2) = ([0.0; 8], [0u32; 8], Scratch::new(8));
            exact_powers_w::<8>(problem, &mut p1, &mut u1, &mut s1);
            // SAFETY: AVX-512F and AVX2 detected above; N = 8.
            unsafe { exact_powers8_avx512(problem, &mut p2, &mut u2, &mut s2) };
            assert_eq!(p1.map(f64::to_bits), p2.map(f64::to_bits), "case {case}");
            assert_eq!(u1, u2, "case {case}");
        }
    }
}
