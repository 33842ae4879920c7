//! Eight fading samples at once: the expected rates of
//! [`super::Environment::expected_rates`] for the paper's N = 8 with
//! AVX-512, one sample per register lane, with the bits of the
//! sample-by-sample path.
//!
//! One sample's best response is a chain: ABS 1 allocates against ABS 0's
//! new powers, ABS 0 then against ABS 1's, and each allocation (best users,
//! water-filling) is itself a chain of dependent divisions, a sort and a
//! running sum. Run sample by sample, the CPU waits on that chain. The
//! samples of one expectation are independent, so here a register holds
//! one value of eight samples (lane l is sample 8b + l) and every
//! operation of the chain serves eight samples: the sub-channels become
//! the loop and the lanes the samples.
//!
//! Per lane the operations are those of the sample-by-sample path, in the
//! same order, so every lane has its bits:
//! - the best user of every sub-channel by the certified reciprocal
//!   estimate of [`super::kernel8`] (a lane whose estimate is not certain
//!   takes the portable division of every row, for that lane alone);
//! - the water-filling of [`crate::allocation::exact`](mod@crate::allocation::exact): the 19-comparator
//!   network on whole registers (min and max of positive values are the
//!   bit order), the excess sums in the same order, the level with m
//!   channels as (P_max + e_m) / m (halving, quartering and eighthing are
//!   exact: the numerators are at least P_max >= 1e-30 W by validation,
//!   far above the subnormals), the first level at or below its floor;
//! - best response per lane: a lane stops at its own first round whose
//!   largest power change is within the tolerance (or at the cap) and its
//!   powers freeze there, as its sample's loop would stop; when only
//!   [`HANDOFF`] lanes still iterate they leave the register and go on
//!   sample by sample from their state (the remaining rounds, the same
//!   bits), as an idle lane costs as much as a busy one;
//! - the achieved rate's terms added in sub-channel order, a served
//!   sub-channel at a time (masked adds skip the others), and the samples'
//!   rates added to the sum one by one in sample order.
//!
//! Tests compare the expected rates of both paths bit for bit.

use std::arch::x86_64::*;

use super::kernel8::{MARGIN, MAX_OTHERS, SAFE_HI, SAFE_LO};
use crate::allocation::exact::exact_powers_w;
use crate::allocation::{NO_USER, Problem, Scratch};
use crate::scenario::Scenario;

/// Lanes (samples) per block.
pub(in crate::environment) const LANES: usize = 8;
/// Sub-channels (the paper's N).
const N: usize = 8;

/// The samples' fading draws reordered for the blocks: block b, then
/// `[tx][s][k][lane]` (lane l: sample 8b + l), so that one register load
/// is one (transmitter, user, sub-channel) of eight samples.
pub(in crate::environment) fn to_lanes(draws: &[f64], rows: usize, users: usize) -> Vec<f64> {
    let len = rows * N;
    let blocks = draws.len() / len / LANES;
    let mut lanes = vec![0.0; blocks * LANES * len];
    for b in 0..blocks {
        let dst = &mut lanes[b * LANES * len..(b + 1) * LANES * len];
        for l in 0..LANES {
            let src = &draws[(b * LANES + l) * len..(b * LANES + l + 1) * len];
            for row in 0..rows {
                let (tx, k) = (row / users, row % users);
                for s in 0..N {
                    dst[((tx * N + s) * users + k) * LANES + l] = src[row * N + s];
                }
            }
        }
    }
    lanes
}

/// Buffers of the blocks (allocated once, with the environment).
#[derive(Debug, Clone, Default)]
pub(in crate::environment) struct Batch8 {
    /// The ABSs' gains of one block, `[j][s][k][lane]`.
    gain: Vec<f64>,
    /// The GBS's received power P_GBS x gain, `[s][k][lane]`.
    gbs: Vec<f64>,
    /// Powers, `[j][s][lane]`.
    power: Vec<f64>,
    /// Served users (global index, NO_USER for none), `[j][s][lane]`.
    user: Vec<i64>,
    /// One allocation's new powers and users, `[s][lane]`.
    new_power: Vec<f64>,
    new_user: Vec<i64>,
    /// One lane's normalised gains and the exact solver's buffers, for
    /// [`portable_lane`].
    h: Vec<f64>,
    scratch: Scratch,
    /// Lanes allocated by [`portable_lane`] (for the tests).
    pub(in crate::environment) unsure_lanes: u64,
}

impl Batch8 {
    pub(in crate::environment) fn new(sc: &Scenario) -> Self {
        let (j, k) = (sc.num_abs, sc.users.len());
        Self {
            gain: vec![0.0; j * N * k * LANES],
            gbs: vec![0.0; N * k * LANES],
            power: vec![0.0; j * N * LANES],
            user: vec![0; j * N * LANES],
            new_power: vec![0.0; N * LANES],
            new_user: vec![0; N * LANES],
            h: Vec::with_capacity(k * N),
            scratch: Scratch::new(N),
            unsure_lanes: 0,
        }
    }
}

/// Whether a block can run for these landings: N = 8, the exact solver, at
/// most [`MAX_OTHERS`] interferers, the noise inside the certified range,
/// at least one round. (The CPU features are the caller's check.)
pub(in crate::environment) fn applies(sc: &Scenario, landed: &[bool]) -> bool {
    let flying = landed.iter().filter(|&&l| !l).count();
    sc.subchannels == N
        && matches!(sc.solver, crate::allocation::Solver::Exact)
        && flying >= 1
        && flying - 1 <= MAX_OTHERS
        && (SAFE_LO..=SAFE_HI).contains(&sc.noise_w)
        && sc.p_max_w >= 1e-30
        && sc.br_max_rounds >= 1
}

/// What one block needs to read.
pub(in crate::environment) struct Block<'a> {
    pub sc: &'a Scenario,
    /// This block's draws, [`to_lanes`]'s layout.
    pub draws: &'a [f64],
    /// Mean gain of every (transmitter, user) row.
    pub row_scale: &'a [f64],
    pub landed: &'a [bool],
    pub users_of: &'a [Vec<usize>],
}

/// Lanes still iterating at or below this count leave the lockstep (see
/// [`converge8`]).
pub(in crate::environment) const HANDOFF: u32 = 2;

/// Where [`converge8`] left a block.
pub(in crate::environment) struct Lockstep {
    /// Lanes that had not converged when the lockstep ended.
    pub active: u8,
    /// Rounds made.
    pub rounds: usize,
    /// Allocations made (one per ABS per lane still iterating per round).
    pub allocs: u64,
}

/// The best response of the block's eight samples from an equal split, in
/// lockstep while more than [`HANDOFF`] lanes still iterate (a lane that
/// converges freezes); the rest are left to the caller, which continues
/// each from [`lane_state`] on the sample-by-sample path (the same rounds:
/// the same bits), where a lone sample costs less than a whole register of
/// them.
///
/// # Safety
/// The CPU must support AVX-512F, AVX-512VL and AVX2; [`applies`] holds;
/// the buffers are [`Batch8::new`]'s for this scenario.
#[target_feature(enable = "avx512f,avx512vl,avx2")]
pub(in crate::environment) unsafe fn converge8(b: &mut Batch8, blk: Block<'_>) -> Lockstep {
    let Block { sc, draws, row_scale, landed, users_of } = blk;
    let (n_abs, kk) = (sc.num_abs, sc.users.len());
    let plane = N * kk * LANES;
    assert!(draws.len() >= sc.transmitter_rows() * N * LANES && b.gain.len() == n_abs * plane);
    // Gains: the draws times the rows' mean gains; the GBS's times its power.
    // SAFETY (all loads and stores below): indices inside the buffers sized
    // by Batch8::new and `draws` (asserted); unaligned accesses.
    unsafe {
        for tx in 0..n_abs {
            for s in 0..N {
                for k in 0..kk {
                    let at = ((tx * N + s) * kk + k) * LANES;
                    let g =
                        _mm512_mul_pd(_mm512_loadu_pd(draws.as_ptr().add(at)), _mm512_set1_pd(row_scale[tx * kk + k]));
                    _mm512_storeu_pd(b.gain.as_mut_ptr().add(at), g);
                }
            }
        }
        if let Some(gbs) = &sc.gbs {
            for s in 0..N {
                for k in 0..kk {
                    let at = ((n_abs * N + s) * kk + k) * LANES;
                    let g = _mm512_mul_pd(
                        _mm512_loadu_pd(draws.as_ptr().add(at)),
                        _mm512_set1_pd(row_scale[n_abs * kk + k]),
                    );
                    let p = _mm512_mul_pd(_mm512_set1_pd(gbs.power_w), g);
                    _mm512_storeu_pd(b.gbs.as_mut_ptr().add((s * kk + k) * LANES), p);
                }
            }
        }
    }
    // Best response from an equal split, every lane at once.
    let split = sc.p_max_w / sc.subchannels as f64;
    for j in 0..n_abs {
        let p = if landed[j] { 0.0 } else { split };
        b.power[j * N * LANES..(j + 1) * N * LANES].fill(p);
        b.user[j * N * LANES..(j + 1) * N * LANES].fill(i64::from(NO_USER));
    }
    let mut lock = Lockstep { active: 0xff, rounds: 0, allocs: 0 };
    let tol = _mm512_set1_pd(sc.br_tolerance_w);
    while lock.rounds < sc.br_max_rounds && lock.active.count_ones() > HANDOFF {
        let mut delta = _mm512_setzero_pd();
        for j in (0..n_abs).filter(|&j| !landed[j]) {
            lock.allocs += u64::from(lock.active.count_ones());
            // SAFETY: the caller's contract.
            delta = _mm512_max_pd(delta, unsafe { allocate(b, sc, landed, &users_of[j], j, lock.active) });
        }
        lock.active &= !_mm512_cmp_pd_mask::<_CMP_LE_OQ>(delta, tol);
        lock.rounds += 1;
    }
    lock
}

/// ABS j's powers and served users (global indices, NO_USER for none) in
/// lane `l`.
pub(in crate::environment) fn lane_state(b: &Batch8, j: usize, l: usize, power: &mut [f64], user: &mut [u32]) {
    for s in 0..N {
        power[s] = b.power[(j * N + s) * LANES + l];
        user[s] = b.user[(j * N + s) * LANES + l] as u32;
    }
}

/// The flying ABSs other than `j`, in index order (at most [`MAX_OTHERS`]).
fn others(landed: &[bool], j: usize) -> ([usize; MAX_OTHERS], usize) {
    let mut o = [0; MAX_OTHERS];
    let mut n = 0;
    for (q, &l) in landed.iter().enumerate() {
        if q != j && !l {
            o[n] = q;
            n += 1;
        }
    }
    (o, n)
}

/// ABS j's allocation in every lane against the current powers of the
/// others; writes the lanes in `active` and returns each lane's largest
/// power change (lanes outside `active`: anything).
///
/// # Safety
/// As [`converge8`]; every user in `mine` is below K.
#[target_feature(enable = "avx512f,avx512vl,avx2")]
unsafe fn allocate(b: &mut Batch8, sc: &Scenario, landed: &[bool], mine: &[usize], j: usize, active: u8) -> __m512d {
    let kk = sc.users.len();
    let (oth, n_o) = others(landed, j);
    let mut best = [_mm512_setzero_pd(); N];
    let mut who = [_mm512_setzero_si512(); N];
    let rows = Rows { b, kk, oth, j, mine, noise: sc.noise_w };
    // SAFETY: the caller's contract.
    let certain = unsafe {
        match (n_o, sc.gbs.is_some()) {
            (0, false) => rows.best::<0, false>(&mut best, &mut who),
            (0, true) => rows.best::<0, true>(&mut best, &mut who),
            (1, false) => rows.best::<1, false>(&mut best, &mut who),
            (1, true) => rows.best::<1, true>(&mut best, &mut who),
            (2, false) => rows.best::<2, false>(&mut best, &mut who),
            (2, true) => rows.best::<2, true>(&mut best, &mut who),
            (3, false) => rows.best::<3, false>(&mut best, &mut who),
            (3, true) => rows.best::<3, true>(&mut best, &mut who),
            (_, false) => rows.best::<4, false>(&mut best, &mut who),
            (_, true) => rows.best::<4, true>(&mut best, &mut who),
        }
    };
    let (mut power, mut user) = water_fill8(best, who, sc.p_max_w);
    // Lanes without a certificate: the portable allocation of that sample.
    let mut unsure = active & !certain;
    if unsure != 0 {
        // SAFETY: 8 x 8 values in the new_* buffers.
        unsafe {
            for s in 0..N {
                _mm512_storeu_pd(b.new_power.as_mut_ptr().add(s * LANES), power[s]);
                _mm512_storeu_si512(b.new_user.as_mut_ptr().add(s * LANES).cast(), user[s]);
            }
        }
        while unsure != 0 {
            let l = unsure.trailing_zeros() as usize;
            unsure &= unsure - 1;
            b.unsure_lanes += 1;
            portable_lane(b, sc, &oth[..n_o], mine, j, l);
        }
        // SAFETY: as above.
        unsafe {
            for s in 0..N {
                power[s] = _mm512_loadu_pd(b.new_power.as_ptr().add(s * LANES));
                user[s] = _mm512_loadu_si512(b.new_user.as_ptr().add(s * LANES).cast());
            }
        }
    }
    // The active lanes take the new powers; the largest change per lane.
    let mut delta = _mm512_setzero_pd();
    // SAFETY: rows of ABS j inside `power` and `user` (Batch8::new).
    unsafe {
        for s in 0..N {
            let at = (j * N + s) * LANES;
            let old = _mm512_loadu_pd(b.power.as_ptr().add(at));
            let d = _mm512_castsi512_pd(_mm512_and_si512(
                _mm512_castpd_si512(_mm512_sub_pd(power[s], old)),
                _mm512_set1_epi64(i64::MAX),
            ));
            delta = _mm512_max_pd(delta, d);
            _mm512_mask_storeu_pd(b.power.as_mut_ptr().add(at), active, power[s]);
            _mm512_mask_storeu_epi64(b.user.as_mut_ptr().add(at), active, user[s]);
        }
    }
    delta
}

/// One allocation's best users: what the loop over users reads.
struct Rows<'a> {
    b: &'a Batch8,
    kk: usize,
    /// The interferers (the first `NO` count).
    oth: [usize; MAX_OTHERS],
    j: usize,
    mine: &'a [usize],
    noise: f64,
}

/// Sub-channels whose users are scanned together (independent chains
/// for the CPU to overlap).
const GROUP: usize = 4;

impl Rows<'_> {
    /// The best user of every sub-channel in every lane by the certified
    /// estimate ([`super::kernel8::best_users8`]'s bound), `NO` interfering
    /// ABSs and a GBS if `G`: writes the winners' exact gains own / I into
    /// `best` and their global indices into `who`; returns the lanes where
    /// every sub-channel is certain.
    ///
    /// # Safety
    /// As [`converge8`]; every user in `mine` is below K.
    #[target_feature(enable = "avx512f,avx512vl,avx2")]
    unsafe fn best<const NO: usize, const G: bool>(&self, best: &mut [__m512d; N], who: &mut [__m512i; N]) -> u8 {
        let Rows { b, kk, oth, j, mine, noise } = *self;
        let plane = N * kk * LANES;
        let noise = _mm512_set1_pd(noise);
        let gain = b.gain.as_ptr();
        let mut certain: u8 = 0xff;
        for s0 in (0..N).step_by(GROUP) {
            // SAFETY (loads): every offset lies inside `gain`, `gbs` and
            // `power` (sized by Batch8::new; k < K by the caller's contract).
            unsafe {
                let po: [[__m512d; GROUP]; NO] = std::array::from_fn(|q| {
                    std::array::from_fn(|g| _mm512_loadu_pd(b.power.as_ptr().add((oth[q] * N + s0 + g) * LANES)))
                });
                let mut b1 = [_mm512_setzero_pd(); GROUP];
                let mut b2 = [_mm512_setzero_pd(); GROUP];
                let mut w = [_mm512_setzero_si512(); GROUP];
                let mut own_w = [_mm512_setzero_pd(); GROUP];
                let mut den_w = [_mm512_set1_pd(1.0); GROUP];
                let mut hi = [_mm512_setzero_pd(); GROUP];
                for &k in mine {
                    let kv = _mm512_set1_epi64(k as i64);
                    for g in 0..GROUP {
                        let off = ((s0 + g) * kk + k) * LANES;
                        // The portable order: noise, the other ABSs in index order, the GBS.
                        let mut i = noise;
                        for q in 0..NO {
                            i = _mm512_add_pd(
                                i,
                                _mm512_mul_pd(po[q][g], _mm512_loadu_pd(gain.add(oth[q] * plane + off))),
                            );
                        }
                        if G {
                            i = _mm512_add_pd(i, _mm512_loadu_pd(b.gbs.as_ptr().add(off)));
                        }
                        let own = _mm512_loadu_pd(gain.add(j * plane + off));
                        hi[g] = _mm512_max_pd(hi[g], i);
                        let a = _mm512_mul_pd(own, _mm512_rcp14_pd(i));
                        b2[g] = _mm512_max_pd(b2[g], _mm512_min_pd(a, b1[g]));
                        let better = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b1[g]);
                        b1[g] = _mm512_mask_blend_pd(better, b1[g], a);
                        w[g] = _mm512_mask_blend_epi64(better, w[g], kv);
                        own_w[g] = _mm512_mask_blend_pd(better, own_w[g], own);
                        den_w[g] = _mm512_mask_blend_pd(better, den_w[g], i);
                    }
                }
                for g in 0..GROUP {
                    // kernel8::best_users8's certificate, lane by lane.
                    certain &= _mm512_cmp_pd_mask::<_CMP_LT_OQ>(b2[g], _mm512_mul_pd(b1[g], _mm512_set1_pd(MARGIN)))
                        & _mm512_cmp_pd_mask::<_CMP_GE_OQ>(b1[g], _mm512_set1_pd(SAFE_LO))
                        & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(b1[g], _mm512_set1_pd(SAFE_HI))
                        & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(hi[g], _mm512_set1_pd(SAFE_HI));
                    best[s0 + g] = _mm512_div_pd(own_w[g], den_w[g]);
                    who[s0 + g] = w[g];
                }
            }
        }
        certain
    }
}

/// The water-filling over the best users' gains of every lane (all
/// positive and finite: certified lanes; the others are overwritten), as
/// [`crate::allocation::exact`](mod@crate::allocation::exact)'s all-usable level: returns the powers and
/// the users (NO_USER where a sub-channel gets no power).
#[target_feature(enable = "avx512f,avx512vl,avx2")]
fn water_fill8(best: [__m512d; N], who: [__m512i; N], p_max: f64) -> ([__m512d; N], [__m512i; N]) {
    let one = _mm512_set1_pd(1.0);
    let inv: [__m512d; N] = std::array::from_fn(|s| _mm512_div_pd(one, best[s]));
    let mut v = inv;
    macro_rules! cx {
        ($($i:literal $j:literal),*) => {$(
            let (lo, hi) = (_mm512_min_pd(v[$i], v[$j]), _mm512_max_pd(v[$i], v[$j]));
            v[$i] = lo;
            v[$j] = hi;
        )*};
    }
    // allocation::exact's network, comparator for comparator.
    crate::allocation::exact::network8!(cx);
    let a0 = v[0];
    let x: [__m512d; N] = std::array::from_fn(|i| _mm512_sub_pd(v[i], a0));
    // e_m = sum_{i<m} (a_i - a0) in the portable loop's order, from 0.
    let mut e = [_mm512_setzero_pd(); N + 1];
    for m in 2..=N {
        e[m] = _mm512_add_pd(e[m - 1], x[m - 1]);
    }
    let pm = _mm512_set1_pd(p_max);
    let level = |m: usize| -> __m512d {
        let num = _mm512_add_pd(pm, e[m]);
        match m {
            // Exact scalings (no underflow: num >= P_max, see the module docs).
            2 => _mm512_mul_pd(num, _mm512_set1_pd(0.5)),
            4 => _mm512_mul_pd(num, _mm512_set1_pd(0.25)),
            8 => _mm512_mul_pd(num, _mm512_set1_pd(0.125)),
            _ => _mm512_div_pd(num, _mm512_set1_pd(m as f64)),
        }
    };
    // The level of the first m whose level lies at or below the floor
    // a_m - a0 of the next channel (with all 8 in, the last).
    let mut w = level(N);
    for m in (2..N).rev() {
        let lm = level(m);
        w = _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(lm, x[m]), w, lm);
    }
    w = _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(pm, x[1]), w, pm);
    let zero = _mm512_setzero_pd();
    let mut power = [zero; N];
    let mut user = who;
    for s in 0..N {
        power[s] = _mm512_max_pd(_mm512_sub_pd(w, _mm512_sub_pd(inv[s], a0)), zero);
        let off = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(power[s], zero);
        user[s] = _mm512_mask_mov_epi64(who[s], off, _mm512_set1_epi64(i64::from(NO_USER)));
    }
    (power, user)
}

/// The portable allocation of ABS j in lane `l` alone: every row divided,
/// then the exact solver itself ([`exact_powers_w`]), into the lane of
/// `new_power` and `new_user`.
fn portable_lane(b: &mut Batch8, sc: &Scenario, oth: &[usize], mine: &[usize], j: usize, l: usize) {
    let kk = sc.users.len();
    let plane = N * kk * LANES;
    b.h.resize(mine.len() * N, 0.0);
    for (u, &k) in mine.iter().enumerate() {
        for s in 0..N {
            let off = (s * kk + k) * LANES + l;
            // The portable order: noise, the other ABSs in index order, the GBS.
            let mut i = sc.noise_w;
            for &o in oth {
                i += b.power[(o * N + s) * LANES + l] * b.gain[o * plane + off];
            }
            if sc.gbs.is_some() {
                i += b.gbs[off];
            }
            b.h[u * N + s] = b.gain[j * plane + off] / i;
        }
    }
    let (mut power, mut local) = ([0.0f64; N], [NO_USER; N]);
    let problem = Problem { h: &b.h, k: mine.len(), n: N, p_max: sc.p_max_w };
    exact_powers_w::<N>(problem, &mut power, &mut local, &mut b.scratch);
    for s in 0..N {
        b.new_power[s * LANES + l] = power[s];
        let u = if local[s] == NO_USER { NO_USER } else { mine[local[s] as usize] as u32 };
        b.new_user[s * LANES + l] = i64::from(u);
    }
}

/// ABS j's achieved sum-rate (bits/s/Hz) in every lane with the current
/// powers and users: [`super::kernel8::achieved_rate8`]'s operations per
/// lane.
///
/// # Safety
/// As [`converge8`].
#[target_feature(enable = "avx512f,avx512vl,avx2")]
pub(in crate::environment) unsafe fn achieved_rate(
    b: &Batch8,
    sc: &Scenario,
    landed: &[bool],
    j: usize,
) -> [f64; LANES] {
    let kk = sc.users.len();
    let plane = N * kk * LANES;
    let (oth, n_o) = others(landed, j);
    let lane = _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7);
    let zero = _mm512_setzero_pd();
    let one = _mm512_set1_pd(1.0);
    let mut corr = zero;
    let mut neg_ln = [zero; N];
    let mut served = [0u8; N];
    // SAFETY: rows inside the buffers (Batch8::new); the gathered users are
    // below K (served lanes) or lane offsets of user 0 (the others).
    unsafe {
        for s in 0..N {
            let at = (j * N + s) * LANES;
            let p = _mm512_loadu_pd(b.power.as_ptr().add(at));
            let k = _mm512_loadu_si512(b.user.as_ptr().add(at).cast());
            let srv = _mm512_cmpneq_epi64_mask(k, _mm512_set1_epi64(i64::from(NO_USER)))
                & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(p, zero);
            served[s] = srv;
            let idx = _mm512_add_epi64(_mm512_maskz_mov_epi64(srv, _mm512_slli_epi64::<3>(k)), lane);
            let row = s * kk * LANES;
            let own = _mm512_mask_i64gather_pd::<8>(zero, srv, idx, b.gain.as_ptr().add(j * plane + row).cast());
            let num = _mm512_mul_pd(p, own);
            let mut den = _mm512_set1_pd(sc.noise_w);
            for &o in &oth[..n_o] {
                let po = _mm512_loadu_pd(b.power.as_ptr().add((o * N + s) * LANES));
                let g = _mm512_mask_i64gather_pd::<8>(zero, srv, idx, b.gain.as_ptr().add(o * plane + row).cast());
                den = _mm512_add_pd(den, _mm512_mul_pd(po, g));
            }
            if sc.gbs.is_some() {
                den = _mm512_add_pd(den, _mm512_mask_i64gather_pd::<8>(zero, srv, idx, b.gbs.as_ptr().add(row).cast()));
            }
            let x = _mm512_div_pd(num, den);
            let u = _mm512_add_pd(one, x);
            let c = _mm512_div_pd(_mm512_sub_pd(x, _mm512_sub_pd(u, one)), u);
            corr = _mm512_mask_add_pd(corr, srv, corr, c);
            neg_ln[s] = crate::math::simd::neg_ln_512(u);
        }
    }
    // crate::math::sum_ln1p's order: the corrections first, then the logs.
    let mut acc = corr;
    for s in 0..N {
        acc = _mm512_mask_sub_pd(acc, served[s], acc, neg_ln[s]);
    }
    let rate = _mm512_mul_pd(acc, _mm512_set1_pd(std::f64::consts::LOG2_E));
    let mut r = [0.0; LANES];
    // SAFETY: 8 values.
    unsafe { _mm512_storeu_pd(r.as_mut_ptr(), rate) };
    r
}
