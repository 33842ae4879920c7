//! Small-scale fading (docs/model.md 4): |rho|^2 ~ Exp(1), i.i.d. over
//! transmitter, user, sub-channel and step (Rayleigh), drawn as -ln(U) with
//! U uniform on (0, 1] from 52 random bits.
//!
//! [`FadingRng`] is the hot loop's sampler: four interleaved Xoshiro256++
//! lanes, the uniforms made 4-wide with AVX2 and the logarithms 4- or 8-wide
//! (AVX2, AVX-512F) where the CPU has them, detected at run time; every path
//! gives the same bits. It is our own rather than `rand_distr::Exp1` for
//! speed (criterion on an Intel Xeon with AVX-512: 480 draws in 0.9-1.1
//! µs, against 1.7-1.9 µs with `rand_distr::Exp1`) and value stability:
//! the draws are defined by this code, whatever the platform's libm or a
//! crate's next release.

use rand::Rng;

use crate::math::ln_positive;
use crate::math::simd::neg_ln_in_place;
#[cfg(target_arch = "x86_64")]
use crate::math::simd::{neg_ln_avx2, neg_ln_avx512, neg_ln_scaled_avx2, neg_ln_scaled_avx512};
use crate::rng::{Stream, derive_seed, mix64};

/// The generator of the fading draws: four interleaved Xoshiro256++
/// streams (lanes), so that four draws can be made at once in SIMD
/// registers. Lane i is a standard Xoshiro256++ seeded like
/// `Xoshiro256PlusPlus::seed_from_u64(mix64(seed + i))` (a test checks it
/// against rand's implementation); chunk c of a buffer takes the c-th output
/// of every lane, lanes in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FadingRng {
    /// `s[word][lane]`.
    s: [[u64; 4]; 4],
}

/// rand's `seed_from_u64` for Xoshiro256PlusPlus (SplitMix64 expansion).
fn xoshiro_state(mut state: u64) -> [u64; 4] {
    const PHI: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut s = [0u64; 4];
    for w in s.iter_mut() {
        state = state.wrapping_add(PHI);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        *w = z ^ (z >> 31);
    }
    s
}

impl FadingRng {
    /// Four lanes from one seed.
    pub fn new(seed: u64) -> Self {
        let mut s = [[0u64; 4]; 4];
        for lane in 0..4 {
            let st = xoshiro_state(mix64(seed.wrapping_add(lane as u64)));
            for w in 0..4 {
                s[w][lane] = st[w];
            }
        }
        Self { s }
    }

    /// The fading stream `stream` for the unit of work `units`.
    pub fn for_stream(seed: u64, stream: Stream, units: &[u64]) -> Self {
        Self::new(derive_seed(seed, stream, units))
    }

    /// The next output of one lane (Xoshiro256++).
    #[inline(always)]
    fn next_lane(&mut self, lane: usize) -> u64 {
        let s = &mut self.s;
        let result = s[0][lane].wrapping_add(s[3][lane]).rotate_left(23).wrapping_add(s[0][lane]);
        let t = s[1][lane] << 17;
        s[2][lane] ^= s[0][lane];
        s[3][lane] ^= s[1][lane];
        s[1][lane] ^= s[2][lane];
        s[0][lane] ^= s[3][lane];
        s[2][lane] ^= t;
        s[3][lane] = s[3][lane].rotate_left(45);
        result
    }

    /// Fills `out` with i.i.d. Exp(1) draws (the power gain |rho|^2 of a
    /// Rayleigh channel) as -ln(U), U = k 2^-52 uniform on (0, 1] from 52
    /// random bits (so a draw is at most 36.04). Four lanes at a time; where
    /// the CPU has them (detected at run time) the uniforms are made with
    /// AVX2 and the logarithms 4-wide (AVX2) or 8-wide (AVX-512F). Every path
    /// gives the same bits (a test checks them).
    pub fn fill_exp1(&mut self, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            if crate::cpu::has_avx512() {
                // SAFETY: the CPU supports AVX-512F and AVX2 (checked just above).
                unsafe { self.fill_exp1_avx512(out) };
                return;
            }
            if crate::cpu::has_avx2() {
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { self.fill_exp1_avx2(out) };
                return;
            }
        }
        self.fill_exp1_portable(out);
    }

    /// [`FadingRng::fill_exp1`], then row r of `n` values times
    /// `scales[r]` (the mean gains): the same bits, in one pass where the
    /// CPU has AVX-512 and `n` is a multiple of 8, in a function compiled
    /// for AVX2 where it has AVX2.
    pub fn fill_exp1_scaled(&mut self, out: &mut [f64], n: usize, scales: &[f64]) {
        debug_assert!(n > 0 && out.len() == n * scales.len());
        #[cfg(target_arch = "x86_64")]
        {
            if n.is_multiple_of(8) && crate::cpu::has_avx512() {
                // SAFETY: the CPU supports AVX-512F and AVX2 (checked just above).
                unsafe { self.fill_exp1_scaled_avx512(out, n, scales) };
                return;
            }
            if crate::cpu::has_avx2() {
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { self.fill_exp1_scaled_avx2(out, n, scales) };
                return;
            }
        }
        self.fill_exp1(out);
        for (row, &m) in out.chunks_exact_mut(n).zip(scales) {
            row.iter_mut().for_each(|g| *g *= m);
        }
    }

    /// The uniforms with AVX2, then the scaled logarithms with AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f")]
    unsafe fn fill_exp1_scaled_avx512(&mut self, out: &mut [f64], n: usize, scales: &[f64]) {
        // SAFETY: AVX2 and AVX-512F are enabled for this function; the
        // length is a multiple of 8, so every value is in a whole chunk.
        let done = unsafe { self.lanes_avx2(out) };
        debug_assert_eq!(done, out.len());
        unsafe { neg_ln_scaled_avx512(out, n, scales) };
    }

    /// The uniforms with AVX2, then their logarithms times the rows' scales
    /// 4-wide in one pass ([`neg_ln_scaled_avx2`]) when `n` is a multiple
    /// of 4; else the draws, then the multiplications in the same function
    /// (compiled for AVX2, so they vectorise). The same bits as
    /// [`FadingRng::fill_exp1`] followed by the multiplication.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_exp1_scaled_avx2(&mut self, out: &mut [f64], n: usize, scales: &[f64]) {
        if n.is_multiple_of(4) {
            // SAFETY: AVX2 is enabled for this function; the length is a
            // multiple of 4, so every value is in a whole chunk.
            let done = unsafe { self.lanes_avx2(out) };
            debug_assert_eq!(done, out.len());
            unsafe { neg_ln_scaled_avx2(out, n, scales) };
            return;
        }
        // SAFETY: AVX2 is enabled for this function.
        unsafe { self.fill_exp1_avx2(out) };
        for (row, &m) in out.chunks_exact_mut(n).zip(scales) {
            for g in row {
                *g *= m;
            }
        }
    }

    #[inline(always)]
    fn fill_exp1_portable(&mut self, out: &mut [f64]) {
        let mut chunks = out.chunks_exact_mut(4);
        for c in &mut chunks {
            for (lane, v) in c.iter_mut().enumerate() {
                *v = -ln_positive(uniform52(self.next_lane(lane)));
            }
        }
        self.fill_remainder(chunks.into_remainder());
    }

    #[inline(always)]
    fn fill_remainder(&mut self, rest: &mut [f64]) {
        for (lane, v) in rest.iter_mut().enumerate() {
            *v = -ln_positive(uniform52(self.next_lane(lane)));
        }
    }

    /// The four lanes 4-wide in AVX2 registers over the whole chunks of
    /// `out`: each chunk gets U = 2 - [1, 2) from the top 52 bits of the
    /// lanes' next outputs (the logarithms follow in a second pass: in one,
    /// the long chain of a logarithm keeps fewer chunks in flight; here
    /// the draws ran ~10% slower so). Returns the number of values written.
    /// Inlined into the `target_feature` callers below.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn lanes_avx2(&mut self, out: &mut [f64]) -> usize {
        use std::arch::x86_64::*;
        let mut chunks = out.chunks_exact_mut(4);
        // SAFETY: the caller guarantees AVX2; loads and stores are unaligned
        // and within `self.s` and `out`'s chunks of 4.
        unsafe {
            let mut s0 = _mm256_loadu_si256(self.s[0].as_ptr() as *const __m256i);
            let mut s1 = _mm256_loadu_si256(self.s[1].as_ptr() as *const __m256i);
            let mut s2 = _mm256_loadu_si256(self.s[2].as_ptr() as *const __m256i);
            let mut s3 = _mm256_loadu_si256(self.s[3].as_ptr() as *const __m256i);
            for c in &mut chunks {
                let sum = _mm256_add_epi64(s0, s3);
                let rot = _mm256_or_si256(_mm256_slli_epi64::<23>(sum), _mm256_srli_epi64::<41>(sum));
                let x = _mm256_add_epi64(rot, s0);
                let t = _mm256_slli_epi64::<17>(s1);
                s2 = _mm256_xor_si256(s2, s0);
                s3 = _mm256_xor_si256(s3, s1);
                s1 = _mm256_xor_si256(s1, s2);
                s0 = _mm256_xor_si256(s0, s3);
                s2 = _mm256_xor_si256(s2, t);
                s3 = _mm256_or_si256(_mm256_slli_epi64::<45>(s3), _mm256_srli_epi64::<19>(s3));
                let f = _mm256_castsi256_pd(_mm256_or_si256(
                    _mm256_srli_epi64::<12>(x),
                    _mm256_set1_epi64x(0x3ff0_0000_0000_0000),
                ));
                _mm256_storeu_pd(c.as_mut_ptr(), _mm256_sub_pd(_mm256_set1_pd(2.0), f));
            }
            _mm256_storeu_si256(self.s[0].as_mut_ptr() as *mut __m256i, s0);
            _mm256_storeu_si256(self.s[1].as_mut_ptr() as *mut __m256i, s1);
            _mm256_storeu_si256(self.s[2].as_mut_ptr() as *mut __m256i, s2);
            _mm256_storeu_si256(self.s[3].as_mut_ptr() as *mut __m256i, s3);
        }
        out.len() / 4 * 4
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_exp1_avx2(&mut self, out: &mut [f64]) {
        // SAFETY: AVX2 is enabled for this function.
        let done = unsafe { self.lanes_avx2(out) };
        let (body, rest) = out.split_at_mut(done);
        self.fill_remainder(rest);
        // SAFETY: as above.
        unsafe { neg_ln_avx2(body) };
    }

    /// The uniforms with AVX2, then the logarithms 8-wide with AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f")]
    unsafe fn fill_exp1_avx512(&mut self, out: &mut [f64]) {
        // SAFETY: AVX2 and AVX-512F are enabled for this function.
        let done = unsafe { self.lanes_avx2(out) };
        let (body, rest) = out.split_at_mut(done);
        self.fill_remainder(rest);
        // SAFETY: as above.
        unsafe { neg_ln_avx512(body) };
    }
}

/// U = 2 - f with f in [1, 2) from the top 52 bits of `x`: a uniform on
/// (0, 1], exactly k 2^-52.
#[inline(always)]
fn uniform52(x: u64) -> f64 {
    2.0 - f64::from_bits((x >> 12) | 0x3ff0_0000_0000_0000)
}

/// Fills `out` with i.i.d. Exp(1) draws from any generator (one `u64` per
/// draw), as -ln(U) with U uniform on (0, 1] from 52 random bits. The
/// environment uses the faster [`FadingRng::fill_exp1`].
pub fn fill_exp1<R: Rng + ?Sized>(rng: &mut R, out: &mut [f64]) {
    for v in out.iter_mut() {
        *v = uniform52(rng.next_u64());
    }
    neg_ln_in_place(out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn fading_lanes_are_standard_xoshiro256plusplus() {
        use rand::rngs::Xoshiro256PlusPlus;
        let mut f = FadingRng::new(42);
        let mut lanes: Vec<Xoshiro256PlusPlus> =
            (0..4).map(|i| Xoshiro256PlusPlus::seed_from_u64(mix64(42 + i))).collect();
        for _ in 0..100 {
            for (i, lane) in lanes.iter_mut().enumerate() {
                assert_eq!(f.next_lane(i), lane.next_u64());
            }
        }
    }

    #[test]
    fn fading_simd_and_portable_paths_agree() {
        for len in [0, 1, 3, 4, 7, 480, 1001] {
            let mut a = FadingRng::new(5);
            let mut b = a.clone();
            let mut x = vec![0.0; len];
            let mut y = vec![0.0; len];
            a.fill_exp1(&mut x);
            b.fill_exp1_portable(&mut y);
            #[cfg(target_arch = "x86_64")]
            if crate::simd_test::present("avx2") {
                let mut c = FadingRng::new(5);
                let mut w = vec![0.0; len];
                // SAFETY: AVX2 checked just above.
                unsafe { c.fill_exp1_avx2(&mut w) };
                assert!(w.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()), "avx2, len {len}");
            }
            assert!(x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()), "len {len}");
            assert_eq!(a, b);
        }
    }

    #[test]
    fn scaled_fading_equals_draws_then_multiplication() {
        for (n, rows) in [(8, 60), (16, 7), (5, 9), (1, 3), (24, 1)] {
            let scales: Vec<f64> =
                (0..rows).map(|r| 1e-9 * (1.0 + r as f64 * 0.37) + if r % 3 == 0 { 1e-300 } else { 0.0 }).collect();
            let mut a = FadingRng::new(11);
            let mut b = a.clone();
            let mut x = vec![0.0; n * rows];
            let mut y = vec![0.0; n * rows];
            a.fill_exp1_scaled(&mut x, n, &scales);
            b.fill_exp1_portable(&mut y);
            for (row, &m) in y.chunks_exact_mut(n).zip(&scales) {
                row.iter_mut().for_each(|g| *g *= m);
            }
            assert!(x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()), "n {n}");
            assert_eq!(a, b, "n {n}: the streams advance alike");
            // The AVX2 path too, where the CPU has it (whichever path the
            // dispatch above chose).
            #[cfg(target_arch = "x86_64")]
            if crate::simd_test::present("avx2") {
                let mut c = FadingRng::new(11);
                let mut z = vec![0.0; n * rows];
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { c.fill_exp1_scaled_avx2(&mut z, n, &scales) };
                assert!(z.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()), "AVX2, n {n}");
                assert_eq!(c, b);
            }
        }
    }

    /// A statistical test of the fading draws: moments and a
    /// Kolmogorov-Smirnov test against Exp(1) on 100,000 draws.
    #[test]
    fn exp1_draws_follow_exp1() {
        let mut rng = FadingRng::for_stream(11, Stream::TrainFading, &[0]);
        let mut v = vec![0.0; 100_000];
        rng.fill_exp1(&mut v);
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        // Standard errors: 1/sqrt(n) = 0.0032 for the mean, ~0.009 for the variance.
        assert!((mean - 1.0).abs() < 0.015, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
        assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0));
        v.sort_by(f64::total_cmp);
        let mut d = 0.0f64;
        for (i, x) in v.iter().enumerate() {
            let cdf = 1.0 - (-x).exp();
            d = d.max((cdf - i as f64 / n).abs()).max(((i + 1) as f64 / n - cdf).abs());
        }
        // KS critical value at the 0.1% level: 1.95 / sqrt(n) = 0.0062.
        assert!(d < 0.0062, "KS distance {d}");
    }
}
