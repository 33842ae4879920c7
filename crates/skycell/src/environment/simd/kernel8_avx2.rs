//! AVX2 kernels of the two-ABS step for the paper's N = 8 sub-channels (a
//! row of 8 f64 is two registers of 4), for CPUs without AVX-512, with the
//! bits of the portable loops.
//!
//! [`search_pair`] finds both ABSs' best users in one loop over their
//! users, as [`super::kernel8::search_pair`] does with AVX-512, but with
//! exact divisions (AVX2 has no double-precision reciprocal estimate): each
//! quotient own / interference is the portable loop's, so the choice is
//! the portable one without a certificate or a fallback. The winners' gain
//! rows ride along, and [`achieved_rates8_rows`] forms the served
//! sub-channels' SINRs and their logarithms from them in registers.
//!
//! The interference of a user sums the noise, the other ABS and the GBS in
//! the portable order; no fused multiply-add (Rust never contracts). Tests
//! compare the bits with the portable code.

use std::arch::x86_64::*;

use super::kernel8::{PairStep, PairWinners};
use super::pair::{Lanes, Rows, Visit, search_both};
use crate::allocation::NO_USER;
use crate::environment::signals::Signals;

/// One half (sub-channels 4h..4h + 4) of one ABS's best-user search.
#[derive(Clone, Copy)]
struct Half {
    best: __m256d,
    /// The winner's index in the ABS's users, as i64 lanes (in f64 registers
    /// for the blends).
    who: __m256d,
    own: __m256d,
    other: __m256d,
    gbs: __m256d,
}

impl Half {
    /// Nothing chosen: best 0, no user (the portable loop's start).
    #[inline(always)]
    fn new() -> Self {
        // SAFETY: setting registers needs no CPU feature beyond the callers' (AVX2).
        unsafe {
            let zero = _mm256_setzero_pd();
            Self {
                best: zero,
                who: _mm256_castsi256_pd(_mm256_set1_epi64x(i64::from(NO_USER))),
                own: zero,
                other: zero,
                gbs: zero,
            }
        }
    }

    /// Writes lanes `4h..4h + 4` of ABS j's results in `out`.
    ///
    /// # Safety
    /// The CPU must support AVX2; h is 0 or 1, j is 0 or 1.
    #[inline(always)]
    unsafe fn store(&self, out: &mut PairWinners, j: usize, h: usize) {
        let at = 4 * h;
        // SAFETY: the caller's features; lanes 4h..4h + 4 of arrays of 8.
        unsafe {
            _mm256_storeu_pd(out.best[j][at..].as_mut_ptr(), self.best);
            let r = &mut out.rows[j];
            _mm256_storeu_pd(r.own[at..].as_mut_ptr(), self.own);
            _mm256_storeu_pd(r.other[at..].as_mut_ptr(), self.other);
            _mm256_storeu_pd(r.gbs[at..].as_mut_ptr(), self.gbs);
            let mut who = [0i64; 4];
            _mm256_storeu_si256(who.as_mut_ptr().cast(), _mm256_castpd_si256(self.who));
            for (w, &x) in out.who[j][at..at + 4].iter_mut().zip(&who) {
                *w = x as u32;
            }
        }
    }
}

impl Lanes for __m256d {
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        // SAFETY: the caller's features and pointer.
        unsafe { _mm256_loadu_pd(p) }
    }
}

impl Visit for Half {
    type R = __m256d;

    /// User `u` (local index) with its rows' half: interference noise +
    /// p_other other (+ p_gbs gbs), the exact quotient, kept when strictly
    /// larger than the best so far.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[inline(always)]
    unsafe fn visit<const GBS: bool>(
        &mut self,
        u: usize,
        own: __m256d,
        other: __m256d,
        gbs: __m256d,
        noise: __m256d,
        p_other: __m256d,
        p_gbs: __m256d,
    ) {
        // SAFETY: the caller's features.
        unsafe {
            let mut i = _mm256_add_pd(noise, _mm256_mul_pd(p_other, other));
            if GBS {
                i = _mm256_add_pd(i, _mm256_mul_pd(p_gbs, gbs));
            }
            let q = _mm256_div_pd(own, i);
            let better = _mm256_cmp_pd::<_CMP_GT_OQ>(q, self.best);
            self.best = _mm256_blendv_pd(self.best, q, better);
            self.who = _mm256_blendv_pd(self.who, _mm256_castsi256_pd(_mm256_set1_epi64x(u as i64)), better);
            self.own = _mm256_blendv_pd(self.own, own, better);
            self.other = _mm256_blendv_pd(self.other, other, better);
            if GBS {
                self.gbs = _mm256_blendv_pd(self.gbs, gbs, better);
            }
        }
    }
}

/// The best user of every sub-channel of ABSs 0 and 1 of a two-ABS step,
/// both flying: per ABS and sub-channel the first of its users (strict `>`
/// from 0) with the largest own / interference, that quotient, and the
/// winner's rows (gains from its ABS, the other ABS and the GBS, unset
/// without one). A sub-channel where no quotient is above 0 keeps
/// NO_USER and 0, as in the portable loop.
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
pub(in crate::environment) unsafe fn search_pair(gain: &[f64], st: &PairStep<'_>, out: &mut PairWinners) {
    // SAFETY: the caller's features.
    unsafe {
        match st.gbs_power_w {
            Some(_) => pair_pass::<true>(gain, st, out),
            None => pair_pass::<false>(gain, st, out),
        }
    }
}

/// [`search_pair`] with or without a GBS: one half of the sub-channels at
/// a time (the two ABSs' searches of a half fit the 16 registers).
///
/// # Safety
/// As [`search_pair`].
#[inline(always)]
unsafe fn pair_pass<const GBS: bool>(gain: &[f64], st: &PairStep<'_>, out: &mut PairWinners) {
    let (k, mine) = (st.users, st.mine);
    assert!(gain.len() >= (2 + usize::from(GBS)) * k * 8 && st.power.len() >= 16);
    assert!(mine.iter().all(|m| m.iter().all(|&u| u < k)));
    // SAFETY: the caller's features; every row read is 4 values of row u < K
    // of one of the 2 + GBS transmitter blocks inside `gain` (asserted).
    unsafe {
        let g = gain.as_ptr();
        for h in 0..2 {
            let rows = Rows {
                blocks: [g.add(4 * h), g.add(k * 8 + 4 * h), g.add(2 * k * 8 + 4 * h)],
                mine,
                noise: _mm256_set1_pd(st.noise_w),
                power: [
                    _mm256_loadu_pd(st.power.as_ptr().add(4 * h)),
                    _mm256_loadu_pd(st.power.as_ptr().add(8 + 4 * h)),
                ],
                p_gbs: _mm256_set1_pd(st.gbs_power_w.unwrap_or(0.0)),
                zero: _mm256_setzero_pd(),
            };
            let mut s = [Half::new(), Half::new()];
            search_both::<Half, GBS>(&rows, &mut s);
            s[0].store(out, 0, h);
            s[1].store(out, 1, h);
        }
    }
}

/// The achieved sum-rates (bits/s/Hz) of ABSs 0 and 1 of a two-ABS step,
/// both flying, with `st.power` and the served users `user[j * 8 + s]`,
/// from the rows [`search_pair`] kept (the served users are the winners
/// there): the portable [`super::State::achieved_rate_w`]'s bits. A
/// sub-channel without a user or power becomes the SINR 0 / 1, whose terms
/// are +0.0 and leave the sums' bits as they are (see
/// [`super::kernel8`]'s `sum_terms`), so no lanes move.
///
/// # Safety
/// The CPU must support AVX2; `rows` are the rows of this step's gains of
/// the users in `user` wherever they are served.
#[target_feature(enable = "avx2")]
pub(in crate::environment) unsafe fn achieved_rates8_rows(st: Signals<'_>, w: &PairWinners, user: &[u32]) -> [f64; 2] {
    assert!(st.n == 8 && st.landed.len() == 2 && st.power.len() >= 16 && user.len() >= 16);
    let mut rate = [0.0; 2];
    // SAFETY: the caller's features; 4 values in every half read (asserted).
    unsafe {
        let one = _mm256_set1_pd(1.0);
        let noise = _mm256_set1_pd(st.noise_w);
        let none = _mm256_set1_epi64x(i64::from(NO_USER));
        for (j, rate) in rate.iter_mut().enumerate() {
            let r = &w.rows[j];
            let (mut c, mut v) = ([0.0f64; 8], [0.0f64; 8]);
            for h in 0..2 {
                let at = j * 8 + 4 * h;
                let p = _mm256_loadu_pd(st.power.as_ptr().add(at));
                let p_other = _mm256_loadu_pd(st.power.as_ptr().add((1 - j) * 8 + 4 * h));
                let u = _mm256_cvtepu32_epi64(_mm_loadu_si128(user.as_ptr().add(at).cast()));
                // The portable loop skips k == NO_USER || p <= 0.
                let served = _mm256_andnot_pd(
                    _mm256_castsi256_pd(_mm256_cmpeq_epi64(u, none)),
                    _mm256_cmp_pd::<_CMP_NLE_UQ>(p, _mm256_setzero_pd()),
                );
                let num = _mm256_mul_pd(p, _mm256_loadu_pd(r.own[4 * h..].as_ptr()));
                let mut den = _mm256_add_pd(noise, _mm256_mul_pd(p_other, _mm256_loadu_pd(r.other[4 * h..].as_ptr())));
                if let Some(pw) = st.gbs_power_w {
                    den =
                        _mm256_add_pd(den, _mm256_mul_pd(_mm256_set1_pd(pw), _mm256_loadu_pd(r.gbs[4 * h..].as_ptr())));
                }
                let x = _mm256_div_pd(_mm256_and_pd(served, num), _mm256_blendv_pd(one, den, served));
                let u1 = _mm256_add_pd(one, x);
                let corr = _mm256_div_pd(_mm256_sub_pd(x, _mm256_sub_pd(u1, one)), u1);
                _mm256_storeu_pd(c[4 * h..].as_mut_ptr(), corr);
                _mm256_storeu_pd(v[4 * h..].as_mut_ptr(), crate::math::simd::neg_ln_pd(u1));
            }
            *rate = super::kernel8::sum_terms(&c, &v, 8);
        }
    }
    rate
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environment::simd::kernel8::tests::{Case, pair_case, portable_rate, row, serve_winners};
    use crate::rng::{Stream, stream_rng};

    fn has_kernels() -> bool {
        crate::simd_test::present("avx2")
    }

    /// A pair case, every eleventh with sub-channel 3 of ABS 0 silent (all
    /// its users' own gains 0: no quotient above 0, no user).
    fn case(rng: &mut crate::rng::SimRng, i: usize) -> (Case, [Vec<usize>; 2]) {
        let (mut c, mine) = pair_case(rng, i);
        if i % 11 == 3 {
            for k in 0..c.users {
                c.gain[k * 8 + 3] = 0.0;
            }
        }
        (c, mine)
    }

    #[test]
    fn the_pair_search_makes_the_portable_choice_and_keeps_the_winners_rows() {
        if !has_kernels() {
            return;
        }
        let mut rng = stream_rng(16, Stream::Planner, &[]);
        let (mut ties, mut silent) = (0, 0);
        for i in 0..3000 {
            let (c, mine) = case(&mut rng, i);
            let st = c.step();
            let pair = PairStep {
                users: c.users,
                mine: [&mine[0], &mine[1]],
                power: &c.power,
                noise_w: st.noise_w,
                gbs_power_w: c.gbs,
            };
            let mut got = PairWinners::default();
            // SAFETY: the CPU has AVX2 (checked); indices below K.
            unsafe { search_pair(&c.gain, &pair, &mut got) };
            for j in 0..2 {
                // The portable choice: the first user with the largest quotient.
                let mut best = [0.0f64; 8];
                let mut who = [NO_USER; 8];
                for (u, &k) in mine[j].iter().enumerate() {
                    let r = row(st, j, k);
                    for s in 0..8 {
                        let h = c.gain[(j * c.users + k) * 8 + s] / r[s];
                        ties += usize::from(h == best[s] && h > 0.0);
                        if h > best[s] {
                            best[s] = h;
                            who[s] = u as u32;
                        }
                    }
                }
                assert_eq!(got.best[j].map(f64::to_bits), best.map(f64::to_bits), "case {i}, ABS {j}");
                assert_eq!(got.who[j], who, "case {i}, ABS {j}");
                for s in 0..8 {
                    if who[s] == NO_USER {
                        silent += 1;
                        continue;
                    }
                    let k = mine[j][who[s] as usize];
                    let g = |tx: usize| c.gain[(tx * c.users + k) * 8 + s].to_bits();
                    let r = &got.rows[j];
                    assert_eq!(r.own[s].to_bits(), g(j), "case {i}");
                    assert_eq!(r.other[s].to_bits(), g(1 - j), "case {i}");
                    if c.gbs.is_some() {
                        assert_eq!(r.gbs[s].to_bits(), g(2), "case {i}");
                    }
                }
            }
        }
        // Exact ties (the first user kept) and silent sub-channels were met.
        assert!(ties > 50 && silent > 100, "{ties} ties, {silent} silent sub-channels");
    }

    #[test]
    fn the_rates_from_the_winners_rows_have_the_portable_bits() {
        if !has_kernels() {
            return;
        }
        let mut rng = stream_rng(17, Stream::Planner, &[]);
        for i in 0..3000 {
            let (mut c, mine) = case(&mut rng, i);
            let pair = PairStep {
                users: c.users,
                mine: [&mine[0], &mine[1]],
                power: &c.power,
                noise_w: 1e-14,
                gbs_power_w: c.gbs,
            };
            let mut w = PairWinners::default();
            // SAFETY: the CPU has AVX2 (checked); indices below K.
            unsafe { search_pair(&c.gain, &pair, &mut w) };
            let user = serve_winners(&mut rng, &mut c, &mine, &w.who);
            let st = c.step();
            // SAFETY: as above; the rows are this step's gains of the users served.
            let got = unsafe { achieved_rates8_rows(st, &w, &user) };
            for j in 0..2 {
                let want = portable_rate(st, j, &user);
                assert_eq!(got[j].to_bits(), want.to_bits(), "case {i}, ABS {j}: {} against {want}", got[j]);
            }
        }
    }
}
