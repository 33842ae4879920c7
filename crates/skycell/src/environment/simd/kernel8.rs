//! AVX-512 kernels of the allocation for the paper's N = 8 sub-channels
//! (one register of f64), with the bits of the portable loops.
//!
//! [`best_users8`] finds the best user of every sub-channel. The portable
//! code divides each user's own gains by its interference row and keeps
//! the largest quotient. Here the quotients are estimated with the hardware
//! reciprocal (`vrcp14pd`, relative error below 2^-14) and only the winners
//! are divided. The estimate is certified: if on every sub-channel the
//! runner-up estimate lies below (1 - 2^-11) times the best one, the best
//! estimate's user has the unique largest exact quotient (the bound is in
//! [`best_users8`]'s docs), which is the user the portable loop picks, and
//! its quotient is computed as the portable loop computes it. Otherwise (a
//! near-tie, or values outside the range where the bound holds) the caller
//! takes the portable path. The loop over users touches each gain row once,
//! with the other ABSs' powers and the GBS's power held in registers.
//!
//! [`search_pair`] runs the two ABSs' searches of a two-ABS step in one
//! loop and keeps the winners' gain rows ([`WinnerRows`]), from which
//! [`achieved_rates8_rows`] forms the achieved rates' SINRs without looking
//! the users up. ([`super::kernel8_avx2`] has the pair kernels for CPUs
//! with AVX2 only.)
//!
//! [`achieved_rate8`] forms the served sub-channels' SINRs and their
//! logarithms in one register each.
//!
//! [`take_trial8`] makes the trial powers an ABS's own and maps its local
//! assignment to global users, in registers.
//!
//! The kernels read a step through [`Signals`] with N = 8.
//!
//! No fused multiply-add (Rust never contracts): every product and sum
//! rounds as in the portable code. Tests compare the bits with it.

use std::arch::x86_64::*;

use super::pair::{Lanes, Rows, Visit, search_both};
use crate::allocation::NO_USER;
use crate::environment::signals::Signals;

/// Estimates within this factor of the best one count as a possible tie.
pub(in crate::environment) const MARGIN: f64 = 1.0 - 1.0 / 2048.0;
/// The best estimate and every interference must lie in [SAFE_LO, SAFE_HI]:
/// far from subnormals and overflow, where the reciprocal's bound holds.
pub(in crate::environment) const SAFE_LO: f64 = 1e-270;
pub(in crate::environment) const SAFE_HI: f64 = 1e270;
/// Other transmitters held in registers; with more, the portable path.
pub(in crate::environment) const MAX_OTHERS: usize = 4;

/// The best user of every sub-channel for ABS j among `mine` (indices into
/// the scenario's users), when certain: writes its exact normalised gain
/// own / interference into `best`, its index in `mine` into `who`, and
/// returns true. False when not certain (nothing useful is written).
///
/// The bound: with e = 2^-14 the reciprocal's relative error, an estimate
/// a_u = own_u * rcp(I_u) lies within a factor (1 + e)(1 + 2^-53) of
/// own_u / I_u and so within (1 + 1.0001 e) of the rounded quotient h_u.
/// If a_w is the largest estimate and every other a_v < (1 - 2^-11) a_w,
/// then h_v < a_w (1 - 2^-11) / (1 - 1.0001 e) < a_w / (1 + 1.0001 e) <= h_w:
/// w has the unique largest quotient, the one the portable loop (strict `>`
/// from 0) picks, and it is above 0 since a_w >= SAFE_LO.
///
/// # Safety
/// The CPU must support AVX-512F and AVX2; every index in `mine` is below
/// `st.users`; `st.gain` holds the rows of every transmitter and
/// `st.power` 8 powers per ABS.
#[target_feature(enable = "avx512f,avx2")]
pub(in crate::environment) unsafe fn best_users8(
    st: Signals<'_>,
    j: usize,
    mine: &[usize],
    best: &mut [f64],
    who: &mut [u32],
) -> bool {
    assert_eq!(st.n, 8);
    let n_abs = st.landed.len();
    let rows = (n_abs + usize::from(st.gbs_power_w.is_some())) * st.users;
    assert!(st.gain.len() >= rows * 8 && st.power.len() >= n_abs * 8 && best.len() >= 8 && who.len() >= 8);
    if !(SAFE_LO..=SAFE_HI).contains(&st.noise_w) {
        return false;
    }
    // The interfering transmitters: each one's power row and gain block.
    // SAFETY: the features hold (the caller's contract); `power` holds 8
    // powers per ABS (asserted).
    let Some((pw, base, n_o)) = (unsafe { others8(st, j) }) else { return false };
    let gbs = st.gbs_power_w.map(|p| (_mm512_set1_pd(p), st.gain[n_abs * st.users * 8..].as_ptr()));
    let own_base = st.gain[j * st.users * 8..].as_ptr();
    let noise = _mm512_set1_pd(st.noise_w);
    let mut b1 = _mm512_setzero_pd();
    let mut b2 = _mm512_setzero_pd();
    let mut w = _mm512_setzero_si512();
    let mut u_vec = _mm512_setzero_si512();
    let one_u = _mm512_set1_epi64(1);
    // The winners' own gains and interference ride along.
    let mut own_w = _mm512_setzero_pd();
    let mut den_w = _mm512_set1_pd(1.0);
    let mut hi = _mm512_setzero_pd();
    for &k in mine {
        let off = k * 8;
        // SAFETY: k < K (the caller's contract), so row k of every
        // transmitter's block lies inside `gain` (asserted above).
        let (i, own) = unsafe {
            // The portable order: noise, the other ABSs in index order, the GBS.
            let mut i = noise;
            for q in 0..n_o {
                i = _mm512_add_pd(i, _mm512_mul_pd(pw[q], _mm512_loadu_pd(base[q].add(off))));
            }
            if let Some((p, g)) = gbs {
                i = _mm512_add_pd(i, _mm512_mul_pd(p, _mm512_loadu_pd(g.add(off))));
            }
            (i, _mm512_loadu_pd(own_base.add(off)))
        };
        hi = _mm512_max_pd(hi, i);
        let a = _mm512_mul_pd(own, _mm512_rcp14_pd(i));
        // Runner-up: the larger of the old runner-up and min(a, best).
        b2 = _mm512_max_pd(b2, _mm512_min_pd(a, b1));
        let better = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b1);
        b1 = _mm512_mask_blend_pd(better, b1, a);
        w = _mm512_mask_blend_epi64(better, w, u_vec);
        own_w = _mm512_mask_blend_pd(better, own_w, own);
        den_w = _mm512_mask_blend_pd(better, den_w, i);
        u_vec = _mm512_add_epi64(u_vec, one_u);
    }
    // Interference is at least the noise (every term is >= 0), so only its
    // upper end needs a check.
    let certain = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(b2, _mm512_mul_pd(b1, _mm512_set1_pd(MARGIN)))
        & _mm512_cmp_pd_mask::<_CMP_GE_OQ>(b1, _mm512_set1_pd(SAFE_LO))
        & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(b1, _mm512_set1_pd(SAFE_HI))
        & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(hi, _mm512_set1_pd(SAFE_HI));
    if certain != 0xff {
        return false;
    }
    // SAFETY: 8 values in `best`, 8 u32 in `who` (asserted).
    unsafe {
        _mm512_storeu_pd(best.as_mut_ptr(), _mm512_div_pd(own_w, den_w));
        _mm256_storeu_si256(who.as_mut_ptr().cast(), _mm512_cvtepi64_epi32(w));
    }
    true
}

/// The ABSs that interfere with ABS `j` (flying, not `j`): each one's 8
/// powers in a register and the start of its gain block, and how many;
/// `None` beyond [`MAX_OTHERS`].
///
/// # Safety
/// The CPU must support AVX-512F; `st.power` holds 8 powers per ABS.
#[target_feature(enable = "avx512f")]
#[inline]
#[allow(clippy::type_complexity)]
unsafe fn others8(st: Signals<'_>, j: usize) -> Option<([__m512d; MAX_OTHERS], [*const f64; MAX_OTHERS], usize)> {
    let mut pw = [_mm512_setzero_pd(); MAX_OTHERS];
    let mut base = [std::ptr::null::<f64>(); MAX_OTHERS];
    let mut n_o = 0;
    for o in 0..st.landed.len() {
        if o != j && !st.landed[o] {
            if n_o == MAX_OTHERS {
                return None;
            }
            // SAFETY: 8 powers of ABS o inside `power` (the caller's contract).
            pw[n_o] = unsafe { _mm512_loadu_pd(st.power.as_ptr().add(o * 8)) };
            base[n_o] = st.gain[o * st.users * 8..].as_ptr();
            n_o += 1;
        }
    }
    Some((pw, base, n_o))
}

/// The chosen users' rows of one ABS, from [`search_pair`]: on every
/// sub-channel the winner's own gain, its gain from the other ABS, and
/// from the GBS (unset without one). With them [`achieved_rates8_rows`]
/// forms the SINRs without looking the users up.
#[derive(Clone, Copy, Debug, Default)]
pub(in crate::environment) struct WinnerRows {
    pub(in crate::environment) own: [f64; 8],
    pub(in crate::environment) other: [f64; 8],
    pub(in crate::environment) gbs: [f64; 8],
}

/// One ABS's best-user search of [`search_pair`], in registers: the
/// best and runner-up estimates, the largest interference, the winner (its
/// index in the ABS's users) and the winner's rows.
#[derive(Clone, Copy)]
struct Search {
    b1: __m512d,
    b2: __m512d,
    hi: __m512d,
    who: __m512i,
    own: __m512d,
    den: __m512d,
    other: __m512d,
    gbs: __m512d,
}

impl Search {
    #[inline(always)]
    fn new() -> Self {
        // SAFETY: setting registers needs no CPU feature beyond the
        // callers' (AVX-512F).
        unsafe {
            Self {
                b1: _mm512_setzero_pd(),
                b2: _mm512_setzero_pd(),
                hi: _mm512_setzero_pd(),
                who: _mm512_setzero_si512(),
                own: _mm512_setzero_pd(),
                den: _mm512_set1_pd(1.0),
                other: _mm512_setzero_pd(),
                gbs: _mm512_setzero_pd(),
            }
        }
    }

    /// [`best_users8`]'s certificate; when it holds, the winners' exact
    /// quotients into `best`, their indices into `who` and their rows into
    /// `rows`.
    ///
    /// # Safety
    /// The CPU must support AVX-512F and AVX2.
    #[inline(always)]
    unsafe fn finish(&self, best: &mut [f64; 8], who: &mut [u32; 8], rows: &mut WinnerRows) -> bool {
        // SAFETY: the caller's features; 8 values in every buffer.
        unsafe {
            let certain = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.b2, _mm512_mul_pd(self.b1, _mm512_set1_pd(MARGIN)))
                & _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.b1, _mm512_set1_pd(SAFE_LO))
                & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.b1, _mm512_set1_pd(SAFE_HI))
                & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.hi, _mm512_set1_pd(SAFE_HI));
            if certain != 0xff {
                return false;
            }
            _mm512_storeu_pd(best.as_mut_ptr(), _mm512_div_pd(self.own, self.den));
            _mm256_storeu_si256(who.as_mut_ptr().cast(), _mm512_cvtepi64_epi32(self.who));
            _mm512_storeu_pd(rows.own.as_mut_ptr(), self.own);
            _mm512_storeu_pd(rows.other.as_mut_ptr(), self.other);
            _mm512_storeu_pd(rows.gbs.as_mut_ptr(), self.gbs);
            true
        }
    }
}

impl Lanes for __m512d {
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        // SAFETY: the caller's features and pointer.
        unsafe { _mm512_loadu_pd(p) }
    }
}

impl Visit for Search {
    type R = __m512d;

    /// User `u` (local index) with its three rows: [`best_users8`]'s loop
    /// body for one interfering ABS of power `p_other`, and the GBS's
    /// power `p_gbs` when `GBS`.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[inline(always)]
    unsafe fn visit<const GBS: bool>(
        &mut self,
        u: usize,
        own: __m512d,
        other: __m512d,
        gbs: __m512d,
        noise: __m512d,
        p_other: __m512d,
        p_gbs: __m512d,
    ) {
        // SAFETY: the caller's features.
        unsafe {
            let mut i = _mm512_add_pd(noise, _mm512_mul_pd(p_other, other));
            if GBS {
                i = _mm512_add_pd(i, _mm512_mul_pd(p_gbs, gbs));
            }
            self.hi = _mm512_max_pd(self.hi, i);
            let a = _mm512_mul_pd(own, _mm512_rcp14_pd(i));
            self.b2 = _mm512_max_pd(self.b2, _mm512_min_pd(a, self.b1));
            let better = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, self.b1);
            self.b1 = _mm512_mask_blend_pd(better, self.b1, a);
            self.who = _mm512_mask_blend_epi64(better, self.who, _mm512_set1_epi64(u as i64));
            self.own = _mm512_mask_blend_pd(better, self.own, own);
            self.den = _mm512_mask_blend_pd(better, self.den, i);
            self.other = _mm512_mask_blend_pd(better, self.other, other);
            if GBS {
                self.gbs = _mm512_mask_blend_pd(better, self.gbs, gbs);
            }
        }
    }
}

/// The result of [`search_pair`]: per ABS the winners' exact normalised
/// gains, their indices in the ABS's users, and their rows.
#[derive(Clone, Copy, Debug, Default)]
pub(in crate::environment) struct PairWinners {
    pub(in crate::environment) best: [[f64; 8]; 2],
    pub(in crate::environment) who: [[u32; 8]; 2],
    pub(in crate::environment) rows: [WinnerRows; 2],
}

/// What [`search_pair`] reads of a two-ABS step besides the gains.
pub(in crate::environment) struct PairStep<'a> {
    /// K, all users.
    pub(in crate::environment) users: usize,
    /// The users of ABS 0 and of ABS 1 (indices below K).
    pub(in crate::environment) mine: [&'a [usize]; 2],
    /// The powers the search allocates against (8 per ABS).
    pub(in crate::environment) power: &'a [f64],
    pub(in crate::environment) noise_w: f64,
    pub(in crate::environment) gbs_power_w: Option<f64>,
}

/// [`best_users8`] of ABSs 0 and 1 of a two-ABS step, both flying, in one
/// loop (two independent searches the CPU overlaps), the winners' rows
/// kept for [`achieved_rates8_rows`]. The same certificate and, when it
/// holds for both, the same `best` and `who` as two [`best_users8`] calls
/// (a test checks the bits). False when either is not certain.
///
/// # Safety
/// The CPU must support AVX-512F and AVX2.
#[inline]
#[target_feature(enable = "avx512f,avx2")]
pub(in crate::environment) unsafe fn search_pair(gain: &[f64], st: &PairStep<'_>, out: &mut PairWinners) -> bool {
    // SAFETY: the caller's features.
    unsafe {
        match st.gbs_power_w {
            Some(_) => pair_pass::<true>(gain, st, out),
            None => pair_pass::<false>(gain, st, out),
        }
    }
}

/// [`search_pair`] with or without a GBS.
///
/// # Safety
/// As [`search_pair`].
#[inline(always)]
unsafe fn pair_pass<const GBS: bool>(gain: &[f64], st: &PairStep<'_>, out: &mut PairWinners) -> bool {
    let (k, mine) = (st.users, st.mine);
    assert!(gain.len() >= (2 + usize::from(GBS)) * k * 8 && st.power.len() >= 16);
    assert!(mine.iter().all(|m| m.iter().all(|&u| u < k)));
    if !(SAFE_LO..=SAFE_HI).contains(&st.noise_w) {
        return false;
    }
    // SAFETY: the caller's features; every row read is row u < K of one of
    // the 2 + GBS transmitter blocks inside `gain` (asserted).
    unsafe {
        let g = gain.as_ptr();
        let rows = Rows {
            blocks: [g, g.add(k * 8), g.add(2 * k * 8)],
            mine,
            noise: _mm512_set1_pd(st.noise_w),
            power: [_mm512_loadu_pd(st.power.as_ptr()), _mm512_loadu_pd(st.power.as_ptr().add(8))],
            p_gbs: _mm512_set1_pd(st.gbs_power_w.unwrap_or(0.0)),
            zero: _mm512_setzero_pd(),
        };
        let mut s = [Search::new(), Search::new()];
        search_both::<Search, GBS>(&rows, &mut s);
        let [s0, s1] = s;
        let PairWinners { best: [best0, best1], who: [who0, who1], rows: [rows0, rows1] } = out;
        s0.finish(best0, who0, rows0) & s1.finish(best1, who1, rows1)
    }
}

/// `power[..8] <- trial[..8]` and `user[s] <- mine[local[s]]` (NO_USER stays
/// NO_USER); returns the largest |trial - power|, as the portable loop.
///
/// # Safety
/// The CPU must support AVX-512F and AVX2; every local index other than
/// NO_USER is below `mine.len()`.
#[target_feature(enable = "avx512f,avx2")]
pub(in crate::environment) unsafe fn take_trial8(
    trial: &[f64],
    local: &[u32],
    mine: &[usize],
    power: &mut [f64],
    user: &mut [u32],
) -> f64 {
    assert!(trial.len() >= 8 && local.len() >= 8 && power.len() >= 8 && user.len() >= 8);
    // SAFETY: 8 values in each (asserted); the gathered indices are below
    // mine.len() (the caller's contract), lanes of NO_USER are not read.
    unsafe {
        let p = _mm512_loadu_pd(trial.as_ptr());
        let old = _mm512_loadu_pd(power.as_ptr());
        // |p - old| clears the sign bit; the max of non-negative values is
        // the same whatever the order.
        let d = _mm512_castsi512_pd(_mm512_and_si512(
            _mm512_castpd_si512(_mm512_sub_pd(p, old)),
            _mm512_set1_epi64(i64::MAX),
        ));
        let delta = _mm512_reduce_max_pd(d).max(0.0);
        _mm512_storeu_pd(power.as_mut_ptr(), p);
        let lu = _mm256_loadu_si256(local.as_ptr().cast());
        let served = _mm512_cmpneq_epi64_mask(_mm512_cvtepu32_epi64(lu), _mm512_set1_epi64(i64::from(NO_USER)));
        let global =
            _mm512_mask_i32gather_epi64::<8>(_mm512_set1_epi64(i64::from(NO_USER)), served, lu, mine.as_ptr().cast());
        _mm256_storeu_si256(user.as_mut_ptr().cast(), _mm512_cvtepi64_epi32(global));
        delta
    }
}

/// The achieved sum-rate (bits/s/Hz) of ABS j with `st.power` and its
/// served users `user[j * 8 + s]` (global indices, NO_USER for none): the
/// portable [`super::State::achieved_rate_w`]'s bits, the served
/// sub-channels' terms summed in sub-channel order.
///
/// # Safety
/// The CPU must support AVX-512F and AVX2; every served user is below
/// `st.users`.
#[target_feature(enable = "avx512f,avx2")]
pub(in crate::environment) unsafe fn achieved_rate8(st: Signals<'_>, j: usize, user: &[u32]) -> f64 {
    let t = rate_terms(st, j, user);
    // SAFETY: the caller's contract.
    let (c, v) = unsafe { ln_terms(&t) };
    sum_terms(&c, &v, t.m)
}

/// [`achieved_rate8`] of ABSs 0 and 1 side by side (two independent
/// chains of divisions and logarithms the CPU can overlap; the same bits).
///
/// # Safety
/// As [`achieved_rate8`]; ABSs 0 and 1 exist.
#[target_feature(enable = "avx512f,avx2")]
pub(in crate::environment) unsafe fn achieved_rates8_pair(st: Signals<'_>, user: &[u32]) -> [f64; 2] {
    let (t0, t1) = (rate_terms(st, 0, user), rate_terms(st, 1, user));
    // SAFETY: the caller's contract.
    let ((c0, v0), (c1, v1)) = unsafe { (ln_terms(&t0), ln_terms(&t1)) };
    [sum_terms(&c0, &v0, t0.m), sum_terms(&c1, &v1, t1.m)]
}

/// [`achieved_rates8_pair`] from the rows [`search_pair`] kept (the
/// served users are the winners there): the SINRs' parts in registers,
/// the served sub-channels packed to the front; the same bits.
///
/// # Safety
/// The CPU must support AVX-512F and AVX2; `st` has two ABSs, both flying;
/// `rows` are the rows of this step's gains of the users in `user`
/// wherever they are served.
#[inline]
#[target_feature(enable = "avx512f,avx2")]
pub(in crate::environment) unsafe fn achieved_rates8_rows(
    st: Signals<'_>,
    rows: &[WinnerRows; 2],
    user: &[u32],
) -> [f64; 2] {
    assert!(st.n == 8 && st.landed.len() == 2 && st.power.len() >= 16 && user.len() >= 16);
    // SAFETY: the caller's features; 8 values in every row read (asserted).
    unsafe {
        let one = _mm512_set1_pd(1.0);
        let noise = _mm512_set1_pd(st.noise_w);
        let terms = |j: usize| {
            let p = _mm512_loadu_pd(st.power.as_ptr().add(j * 8));
            let p_other = _mm512_loadu_pd(st.power.as_ptr().add((1 - j) * 8));
            let u = _mm512_cvtepu32_epi64(_mm256_loadu_si256(user.as_ptr().add(j * 8).cast()));
            // The portable loop skips k == NO_USER || p <= 0.
            let served = _mm512_cmpneq_epi64_mask(u, _mm512_set1_epi64(i64::from(NO_USER)))
                & _mm512_cmp_pd_mask::<_CMP_NLE_UQ>(p, _mm512_setzero_pd());
            let r = &rows[j];
            let num = _mm512_mul_pd(p, _mm512_loadu_pd(r.own.as_ptr()));
            let mut den = _mm512_add_pd(noise, _mm512_mul_pd(p_other, _mm512_loadu_pd(r.other.as_ptr())));
            if let Some(pw) = st.gbs_power_w {
                den = _mm512_add_pd(den, _mm512_mul_pd(_mm512_set1_pd(pw), _mm512_loadu_pd(r.gbs.as_ptr())));
            }
            (
                _mm512_maskz_compress_pd(served, num),
                _mm512_mask_compress_pd(one, served, den),
                served.count_ones() as usize,
            )
        };
        let ((n0, d0, m0), (n1, d1, m1)) = (terms(0), terms(1));
        let ((c0, v0), (c1, v1)) = (ln_parts(n0, d0), ln_parts(n1, d1));
        [sum_terms(&c0, &v0, m0), sum_terms(&c1, &v1, m1)]
    }
}

/// The served sub-channels' signal and interference of ABS j, packed.
struct RateTerms {
    num: [f64; 8],
    den: [f64; 8],
    m: usize,
}

/// The SINRs' parts as the portable loop forms them, lane by lane (the
/// users differ per sub-channel).
#[inline(always)]
fn rate_terms(st: Signals<'_>, j: usize, user: &[u32]) -> RateTerms {
    assert_eq!(st.n, 8);
    let power = &st.power[j * 8..j * 8 + 8];
    let user = &user[j * 8..j * 8 + 8];
    let mut t = RateTerms { num: [0.0; 8], den: [1.0; 8], m: 0 };
    for s in 0..8 {
        let (p, k) = (power[s], user[s]);
        if k == NO_USER || p <= 0.0 {
            continue;
        }
        let k = k as usize;
        let own = st.gain[(j * st.users + k) * 8 + s];
        t.num[t.m] = p * own;
        t.den[t.m] = st.interference(j, k, s);
        t.m += 1;
    }
    t
}

/// The correction terms and -ln(1 + x) of the SINRs x in one register each
/// (lanes past `m` divide 0 by 1).
///
/// # Safety
/// The CPU must support AVX-512F.
#[inline(always)]
unsafe fn ln_terms(t: &RateTerms) -> ([f64; 8], [f64; 8]) {
    // SAFETY: 8 values each; the caller's features.
    unsafe { ln_parts(_mm512_loadu_pd(t.num.as_ptr()), _mm512_loadu_pd(t.den.as_ptr())) }
}

/// [`ln_terms`] of the SINRs num / den.
///
/// # Safety
/// The CPU must support AVX-512F.
#[inline(always)]
unsafe fn ln_parts(num: __m512d, den: __m512d) -> ([f64; 8], [f64; 8]) {
    let mut c = [0.0f64; 8];
    let mut v = [0.0f64; 8];
    // SAFETY: 8 values each; the caller's features.
    unsafe {
        let x = _mm512_div_pd(num, den);
        let one = _mm512_set1_pd(1.0);
        let u = _mm512_add_pd(one, x);
        let corr = _mm512_div_pd(_mm512_sub_pd(x, _mm512_sub_pd(u, one)), u);
        _mm512_storeu_pd(c.as_mut_ptr(), corr);
        _mm512_storeu_pd(v.as_mut_ptr(), crate::math::simd::neg_ln_512(u));
    }
    (c, v)
}

/// crate::math::sum_ln1p's order: the corrections first, then the logs.
/// All eight lanes are summed (a fixed trip count, no branch on `m`): a
/// lane without a served sub-channel holds the terms of 0 / 1, which are
/// +0.0, and adding +0.0 to the corrections' sum (which starts at +0.0 and
/// whose terms are never -0.0, so it is never -0.0) or subtracting it from
/// the total leaves every bit as it is, wherever such lanes lie. Lanes
/// `m..` must be such lanes (here they are packed to the back; the AVX2
/// kernels leave them in place and pass m = 8).
#[inline(always)]
pub(in crate::environment) fn sum_terms(c: &[f64; 8], v: &[f64; 8], m: usize) -> f64 {
    debug_assert!(c[m..].iter().chain(&v[m..]).all(|t| t.to_bits() == 0));
    let mut corr = 0.0;
    for &t in c {
        corr += t;
    }
    v.iter().fold(corr, |acc, &l| acc - l) * std::f64::consts::LOG2_E
}

/// Test cases shared with [`super::kernel8_avx2`]'s tests.
#[cfg(test)]
pub(in crate::environment) mod tests {
    use super::*;
    use crate::rng::{Stream, stream_rng, unit_f64};

    fn has_kernels() -> bool {
        crate::simd_test::present("avx512")
    }

    /// A random step: J ABSs, K users, gains over many decades, some
    /// landed ABSs, maybe a GBS.
    pub(in crate::environment) struct Case {
        pub(in crate::environment) gain: Vec<f64>,
        pub(in crate::environment) power: Vec<f64>,
        pub(in crate::environment) landed: Vec<bool>,
        pub(in crate::environment) users: usize,
        pub(in crate::environment) gbs: Option<f64>,
    }

    pub(in crate::environment) fn case(rng: &mut crate::rng::SimRng, i: usize) -> Case {
        let n_abs = 1 + i % 6;
        let users = 1 + i % 13;
        let gbs = (!i.is_multiple_of(3)).then_some(10f64.powf(unit_f64(rng) * 4.0 - 2.0));
        let rows = (n_abs + usize::from(gbs.is_some())) * users;
        let mut gain: Vec<f64> = (0..rows * 8).map(|_| 10f64.powf(unit_f64(rng) * 10.0 - 14.0)).collect();
        if i.is_multiple_of(7) {
            // Exact ties: user 1's rows copy user 0's.
            for tx in 0..rows / users {
                for s in 0..8 {
                    if users > 1 {
                        gain[(tx * users + 1) * 8 + s] = gain[(tx * users) * 8 + s];
                    }
                }
            }
        }
        let power = (0..n_abs * 8).map(|_| if unit_f64(rng) < 0.2 { 0.0 } else { unit_f64(rng) * 0.05 }).collect();
        let landed = (0..n_abs).map(|j| j > 0 && unit_f64(rng) < 0.3).collect();
        Case { gain, power, landed, users, gbs }
    }

    impl Case {
        pub(in crate::environment) fn step(&self) -> Signals<'_> {
            Signals {
                gain: &self.gain,
                power: &self.power,
                landed: &self.landed,
                users: self.users,
                n: 8,
                noise_w: 1e-14,
                gbs_power_w: self.gbs,
            }
        }
    }

    /// The portable interference row of user k for ABS `me`.
    pub(in crate::environment) fn row(st: Signals<'_>, me: usize, k: usize) -> [f64; 8] {
        std::array::from_fn(|s| st.interference(me, k, s))
    }

    #[test]
    fn the_certified_best_users_are_the_portable_ones() {
        if !has_kernels() {
            return;
        }
        let mut rng = stream_rng(11, Stream::Planner, &[]);
        let (mut certain, mut ties_refused) = (0, 0);
        for i in 0..3000 {
            let mut c = case(&mut rng, i);
            let j = i % c.landed.len();
            c.landed[j] = false;
            let st = c.step();
            let mine: Vec<usize> = (0..c.users).filter(|k| (k + i) % 4 != 3 || c.users == 1).collect();
            // The portable choice: the first user with the largest quotient.
            let mut want_best = [0.0f64; 8];
            let mut want_who = [NO_USER; 8];
            for (u, &k) in mine.iter().enumerate() {
                let r = row(st, j, k);
                for s in 0..8 {
                    let h = st.gain[(j * c.users + k) * 8 + s] / r[s];
                    if h > want_best[s] {
                        want_best[s] = h;
                        want_who[s] = u as u32;
                    }
                }
            }
            let (mut best, mut who) = ([0.0; 8], [0u32; 8]);
            // SAFETY: the CPU has the features (checked); indices below K.
            if unsafe { best_users8(st, j, &mine, &mut best, &mut who) } {
                certain += 1;
                assert_eq!(best.map(f64::to_bits), want_best.map(f64::to_bits), "case {i}");
                assert_eq!(who, want_who, "case {i}");
            } else if i % 7 == 0 && mine.len() > 1 && mine[..2] == [0, 1] {
                ties_refused += 1;
            }
        }
        // Most cases are certain; every exact tie is refused.
        assert!(certain > 2000, "{certain} certain");
        assert!(ties_refused > 50, "{ties_refused} ties refused");
    }

    /// A two-ABS step, both flying, each ABS with its own users (some
    /// steps with lists of different lengths, an empty one, or exact ties).
    pub(in crate::environment) fn pair_case(rng: &mut crate::rng::SimRng, i: usize) -> (Case, [Vec<usize>; 2]) {
        let mut c = case(rng, i * 6 + 1);
        c.landed = vec![false, false];
        c.power.truncate(16);
        let mut mine = [Vec::new(), Vec::new()];
        for k in 0..c.users {
            // Mostly alternating; every fifth step at random.
            let j = if i % 5 == 4 { usize::from(unit_f64(rng) < 0.5) } else { k % 2 };
            mine[j].push(k);
        }
        (c, mine)
    }

    /// This step's powers of a pair case into `c.power` (some 0, a
    /// negative zero too) and its served users: the winners `who` (local
    /// indices into `mine`) where the power is above 0 and on some
    /// sub-channels without power (which the rate leaves out); none where
    /// there is no winner.
    pub(in crate::environment) fn serve_winners(
        rng: &mut crate::rng::SimRng,
        c: &mut Case,
        mine: &[Vec<usize>; 2],
        who: &[[u32; 8]; 2],
    ) -> Vec<u32> {
        let mut user = vec![NO_USER; 16];
        for j in 0..2 {
            for s in 0..8 {
                let u = unit_f64(rng);
                let p = if u < 0.15 {
                    0.0
                } else if u < 0.2 {
                    -0.0
                } else {
                    unit_f64(rng) * 0.05
                };
                c.power[j * 8 + s] = p;
                let lu = who[j][s];
                if lu != NO_USER && (p > 0.0 || unit_f64(rng) < 0.3) {
                    user[j * 8 + s] = mine[j][lu as usize] as u32;
                }
            }
        }
        user
    }

    /// The portable achieved rate of ABS j: the served sub-channels' SINRs,
    /// then crate::math::sum_ln1p.
    pub(in crate::environment) fn portable_rate(st: Signals<'_>, j: usize, user: &[u32]) -> f64 {
        let mut sinr = Vec::new();
        for s in 0..8 {
            let (p, k) = (st.power[j * 8 + s], user[j * 8 + s]);
            if k == NO_USER || p <= 0.0 {
                continue;
            }
            let k = k as usize;
            sinr.push(p * st.gain[(j * st.users + k) * 8 + s] / st.interference(j, k, s));
        }
        let mut scratch = vec![0.0; sinr.len()];
        crate::math::sum_ln1p(&mut sinr, &mut scratch) * std::f64::consts::LOG2_E
    }

    #[test]
    fn the_pair_search_is_two_searches_and_keeps_the_winners_rows() {
        if !has_kernels() {
            return;
        }
        let mut rng = stream_rng(14, Stream::Planner, &[]);
        let mut certain = 0;
        for i in 0..3000 {
            let (c, mine) = pair_case(&mut rng, i);
            let st = c.step();
            let mut want = PairWinners::default();
            let mut sure = [false; 2];
            for j in 0..2 {
                // SAFETY: the CPU has the features (checked); indices below K.
                sure[j] = unsafe { best_users8(st, j, &mine[j], &mut want.best[j], &mut want.who[j]) };
            }
            let pair = PairStep {
                users: c.users,
                mine: [&mine[0], &mine[1]],
                power: &c.power,
                noise_w: st.noise_w,
                gbs_power_w: c.gbs,
            };
            let mut got = PairWinners::default();
            // SAFETY: as above.
            let got_sure = unsafe { search_pair(&c.gain, &pair, &mut got) };
            assert_eq!(got_sure, sure[0] && sure[1], "case {i}");
            if !got_sure {
                continue;
            }
            certain += 1;
            for j in 0..2 {
                assert_eq!(got.best[j].map(f64::to_bits), want.best[j].map(f64::to_bits), "case {i}");
                assert_eq!(got.who[j], want.who[j], "case {i}");
                let r = &got.rows[j];
                for s in 0..8 {
                    let k = mine[j][got.who[j][s] as usize];
                    let g = |tx: usize| c.gain[(tx * c.users + k) * 8 + s].to_bits();
                    assert_eq!(r.own[s].to_bits(), g(j), "case {i}");
                    assert_eq!(r.other[s].to_bits(), g(1 - j), "case {i}");
                    if c.gbs.is_some() {
                        assert_eq!(r.gbs[s].to_bits(), g(2), "case {i}");
                    }
                }
            }
        }
        assert!(certain > 1500, "{certain} certain");
    }

    #[test]
    fn the_rates_from_the_winners_rows_have_the_portable_bits() {
        if !has_kernels() {
            return;
        }
        let mut rng = stream_rng(15, Stream::Planner, &[]);
        let mut checked = 0;
        for i in 0..3000 {
            let (mut c, mine) = pair_case(&mut rng, i);
            let pair = PairStep {
                users: c.users,
                mine: [&mine[0], &mine[1]],
                power: &c.power,
                noise_w: 1e-14,
                gbs_power_w: c.gbs,
            };
            let mut w = PairWinners::default();
            // SAFETY: the CPU has the features (checked); indices below K.
            if !unsafe { search_pair(&c.gain, &pair, &mut w) } {
                continue;
            }
            checked += 1;
            let user = serve_winners(&mut rng, &mut c, &mine, &w.who);
            let st = c.step();
            // SAFETY: as above; the rows are this step's gains of the users served.
            let got = unsafe { achieved_rates8_rows(st, &w.rows, &user) };
            for j in 0..2 {
                // SAFETY: as above.
                let want = unsafe { achieved_rate8(st, j, &user) };
                assert_eq!(got[j].to_bits(), want.to_bits(), "case {i}, ABS {j}");
            }
        }
        assert!(checked > 1500, "{checked} checked");
    }

    #[test]
    fn an_exact_tie_is_never_certain() {
        if !has_kernels() {
            return;
        }
        let gain = vec![1e-9; 2 * 2 * 8];
        let power = vec![0.01; 2 * 8];
        let landed = [false, false];
        let st =
            Signals { gain: &gain, power: &power, landed: &landed, users: 2, n: 8, noise_w: 1e-14, gbs_power_w: None };
        let (mut best, mut who) = ([0.0; 8], [0u32; 8]);
        // SAFETY: the CPU has the features (checked); indices below K.
        assert!(!unsafe { best_users8(st, 0, &[0, 1], &mut best, &mut who) });
    }

    #[test]
    fn the_trial_is_taken_as_the_portable_loop_takes_it() {
        if !has_kernels() {
            return;
        }
        let mut rng = stream_rng(12, Stream::Planner, &[]);
        let mine = [3usize, 7, 1, 12, 0];
        for i in 0..1000 {
            let trial: [f64; 8] =
                std::array::from_fn(|_| if unit_f64(&mut rng) < 0.3 { 0.0 } else { unit_f64(&mut rng) });
            let local: [u32; 8] =
                std::array::from_fn(
                    |_| if unit_f64(&mut rng) < 0.3 { NO_USER } else { (unit_f64(&mut rng) * 5.0) as u32 },
                );
            let old: [f64; 8] = std::array::from_fn(|_| unit_f64(&mut rng));
            let mut want_delta = 0.0f64;
            for s in 0..8 {
                want_delta = want_delta.max((trial[s] - old[s]).abs());
            }
            let want_user = local.map(|lu| if lu == NO_USER { NO_USER } else { mine[lu as usize] as u32 });
            let (mut power, mut user) = (old, [0u32; 8]);
            // SAFETY: the CPU has the features (checked); local indices below 5.
            let delta = unsafe { take_trial8(&trial, &local, &mine, &mut power, &mut user) };
            assert_eq!(delta.to_bits(), want_delta.to_bits(), "case {i}");
            assert_eq!(power.map(f64::to_bits), trial.map(f64::to_bits));
            assert_eq!(user, want_user);
        }
    }

    #[test]
    fn the_achieved_rate_has_the_portable_bits() {
        if !has_kernels() {
            return;
        }
        let mut rng = stream_rng(13, Stream::Planner, &[]);
        for i in 0..3000 {
            let mut c = case(&mut rng, i);
            let j = (i / 3) % c.landed.len();
            c.landed[j] = false;
            let st = c.step();
            let user: Vec<u32> = (0..c.landed.len() * 8)
                .map(|_| if unit_f64(&mut rng) < 0.2 { NO_USER } else { (unit_f64(&mut rng) * c.users as f64) as u32 })
                .collect();
            let want = portable_rate(st, j, &user);
            // SAFETY: the CPU has the features (checked); users below K.
            let got = unsafe { achieved_rate8(st, j, &user) };
            assert_eq!(got.to_bits(), want.to_bits(), "case {i}: {got} against {want}");
        }
    }
}
