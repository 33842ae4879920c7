//! The logarithm of [`super::ln_positive`] on 4 (AVX2) and 8 (AVX-512F)
//! lanes, chosen at run time. Each path makes the same operations in the
//! same order as the scalar code (no fused multiply-add), so every path
//! gives the same bits; a test checks it. The fading sampler
//! ([`crate::channel::fading::FadingRng`]) and the achieved rates
//! ([`super::sum_ln1p`]) run on it.

use super::ln_positive;

/// -ln(x) of 8 lanes with AVX-512F: [`super::ln_lanes`] on 512-bit
/// registers (the scalar code's operations and order: its bits), as 0 - ln(x).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn neg_ln_512(x: std::arch::x86_64::__m512d) -> std::arch::x86_64::__m512d {
    use std::arch::x86_64::*;
    let split = |x: __m512d| {
        let bits = _mm512_castpd_si512(x);
        let e_bits = _mm512_or_si512(_mm512_srli_epi64::<52>(bits), _mm512_set1_epi64(0x4330_0000_0000_0000));
        let e = _mm512_sub_pd(_mm512_castsi512_pd(e_bits), _mm512_set1_pd(4_503_599_627_370_496.0 + 1023.0));
        let m_bits = _mm512_or_si512(
            _mm512_and_si512(bits, _mm512_set1_epi64(0x000f_ffff_ffff_ffff)),
            _mm512_set1_epi64(0x3ff0_0000_0000_0000),
        );
        (e, _mm512_castsi512_pd(m_bits))
    };
    let fold = |m: __m512d, e: __m512d| {
        let big = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(m, _mm512_set1_pd(std::f64::consts::SQRT_2));
        (_mm512_mask_mul_pd(m, big, m, _mm512_set1_pd(0.5)), _mm512_mask_add_pd(e, big, e, _mm512_set1_pd(1.0)))
    };
    let ln = super::ln_lanes!(
        x,
        split = split,
        fold = fold,
        splat = _mm512_set1_pd,
        add = _mm512_add_pd,
        sub = _mm512_sub_pd,
        mul = _mm512_mul_pd,
        div = _mm512_div_pd
    );
    _mm512_sub_pd(_mm512_setzero_pd(), ln)
}

/// x <- -ln(x), 8 lanes at a time with AVX-512F (same operations and order
/// as [`ln_positive`]: same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn neg_ln_avx512(xs: &mut [f64]) {
    use std::arch::x86_64::*;
    let mut chunks = xs.chunks_exact_mut(8);
    for ch in &mut chunks {
        // SAFETY: `ch` holds exactly 8 f64; unaligned loads and stores.
        unsafe { _mm512_storeu_pd(ch.as_mut_ptr(), neg_ln_512(_mm512_loadu_pd(ch.as_ptr()))) };
    }
    neg_ln_portable(chunks.into_remainder());
}

/// x <- -ln(x) * scale of its row, rows of `n` values (n a multiple of 8, so
/// a chunk of 8 lies in one row): the same bits as [`neg_ln_avx512`]
/// followed by the multiplication.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn neg_ln_scaled_avx512(xs: &mut [f64], n: usize, scales: &[f64]) {
    use std::arch::x86_64::*;
    debug_assert!(n.is_multiple_of(8) && xs.len().is_multiple_of(n));
    if n == 8 {
        // One chunk a row (the paper's N): one flat loop.
        for (ch, &m) in xs.chunks_exact_mut(8).zip(scales) {
            // SAFETY: `ch` holds exactly 8 f64; unaligned loads and stores.
            unsafe {
                _mm512_storeu_pd(
                    ch.as_mut_ptr(),
                    _mm512_mul_pd(neg_ln_512(_mm512_loadu_pd(ch.as_ptr())), _mm512_set1_pd(m)),
                )
            };
        }
        return;
    }
    for (row, &m) in xs.chunks_exact_mut(n).zip(scales) {
        let m = _mm512_set1_pd(m);
        for ch in row.chunks_exact_mut(8) {
            // SAFETY: `ch` holds exactly 8 f64; unaligned loads and stores.
            unsafe { _mm512_storeu_pd(ch.as_mut_ptr(), _mm512_mul_pd(neg_ln_512(_mm512_loadu_pd(ch.as_ptr())), m)) };
        }
    }
}

/// x <- -ln(x) * scale of its row, rows of `n` values (n a multiple of 4, so
/// a chunk of 4 lies in one row), with AVX2: the same bits as
/// [`neg_ln_in_place`] followed by the multiplication.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn neg_ln_scaled_avx2(xs: &mut [f64], n: usize, scales: &[f64]) {
    use std::arch::x86_64::*;
    debug_assert!(n.is_multiple_of(4) && xs.len().is_multiple_of(n));
    for (row, &m) in xs.chunks_exact_mut(n).zip(scales) {
        let m = _mm256_set1_pd(m);
        for ch in row.chunks_exact_mut(4) {
            // SAFETY: `ch` holds exactly 4 f64; unaligned loads and stores.
            unsafe { _mm256_storeu_pd(ch.as_mut_ptr(), _mm256_mul_pd(neg_ln_pd(_mm256_loadu_pd(ch.as_ptr())), m)) };
        }
    }
}

/// x <- -ln(x) over a slice of normal positive values. On x86-64 with AVX2
/// (detected at run time) it runs 4-wide; no fused multiply-add is used on
/// either path, so both give the same bits.
pub fn neg_ln_in_place(xs: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::has_avx2() {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { neg_ln_avx2(xs) };
            return;
        }
    }
    neg_ln_portable(xs);
}

#[inline(always)]
fn neg_ln_portable(xs: &mut [f64]) {
    for v in xs.iter_mut() {
        *v = -ln_positive(*v);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn neg_ln_avx2(xs: &mut [f64]) {
    use std::arch::x86_64::*;
    let mut chunks = xs.chunks_exact_mut(4);
    for c in &mut chunks {
        // SAFETY: `c` holds exactly 4 f64; unaligned loads and stores.
        unsafe { _mm256_storeu_pd(c.as_mut_ptr(), neg_ln_pd(_mm256_loadu_pd(c.as_ptr()))) };
    }
    neg_ln_portable(chunks.into_remainder());
}

/// -[`ln_positive`] on four lanes with AVX2: [`super::ln_lanes`] on 256-bit
/// registers (the scalar code's operations and order: its bits), as 0 - ln(x).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) unsafe fn neg_ln_pd(x: std::arch::x86_64::__m256d) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let split = |x: __m256d| {
        let bits = _mm256_castpd_si256(x);
        let e_bits = _mm256_or_si256(_mm256_srli_epi64::<52>(bits), _mm256_set1_epi64x(0x4330_0000_0000_0000));
        let e = _mm256_sub_pd(_mm256_castsi256_pd(e_bits), _mm256_set1_pd(4_503_599_627_370_496.0 + 1023.0));
        let m_bits = _mm256_or_si256(
            _mm256_and_si256(bits, _mm256_set1_epi64x(0x000f_ffff_ffff_ffff)),
            _mm256_set1_epi64x(0x3ff0_0000_0000_0000),
        );
        (e, _mm256_castsi256_pd(m_bits))
    };
    let fold = |m: __m256d, e: __m256d| {
        let big = _mm256_cmp_pd::<_CMP_GT_OQ>(m, _mm256_set1_pd(std::f64::consts::SQRT_2));
        let m = _mm256_blendv_pd(m, _mm256_mul_pd(m, _mm256_set1_pd(0.5)), big);
        (m, _mm256_add_pd(e, _mm256_and_pd(big, _mm256_set1_pd(1.0))))
    };
    let ln = super::ln_lanes!(
        x,
        split = split,
        fold = fold,
        splat = _mm256_set1_pd,
        add = _mm256_add_pd,
        sub = _mm256_sub_pd,
        mul = _mm256_mul_pd,
        div = _mm256_div_pd
    );
    _mm256_sub_pd(_mm256_setzero_pd(), ln)
}

/// `den[i] = num[i] / den[i]` for the first 8 values, one AVX-512 division
/// (IEEE: the same quotients as eight scalar divisions).
///
/// # Safety
/// The CPU must support AVX-512F; both slices must hold at least 8 values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn div8_avx512(num: &[f64], den: &mut [f64]) {
    assert!(num.len() >= 8 && den.len() >= 8);
    use std::arch::x86_64::{_mm512_div_pd, _mm512_loadu_pd, _mm512_storeu_pd};
    // SAFETY: 8 values in each (asserted); unaligned loads and stores.
    unsafe {
        let q = _mm512_div_pd(_mm512_loadu_pd(num.as_ptr()), _mm512_loadu_pd(den.as_ptr()));
        _mm512_storeu_pd(den.as_mut_ptr(), q);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Stream, stream_rng, unit_f64};

    #[test]
    fn ln_matches_std_to_an_ulp_or_two() {
        let mut rng = stream_rng(7, Stream::Planner, &[0]);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let x = if i < 100 { (i + 1) as f64 * 1e-16 } else { unit_f64(&mut rng) + 1e-300 };
            let a = ln_positive(x);
            let b = x.ln();
            let err = (a - b).abs() / b.abs().max(1e-300);
            worst = worst.max(err);
        }
        assert!(worst < 1e-14, "worst relative error {worst}");
        assert_eq!(ln_positive(1.0), 0.0);
        assert!((ln_positive(2.0) - super::super::LN2).abs() < 1e-16);
    }

    #[test]
    fn simd_and_portable_paths_give_the_same_bits() {
        let mut rng = stream_rng(8, Stream::Planner, &[0]);
        let xs: Vec<f64> = (0..10_003).map(|_| unit_f64(&mut rng) + 1e-300).collect();
        let mut a = xs.clone();
        neg_ln_in_place(&mut a);
        let b: Vec<f64> = xs.iter().map(|&x| -ln_positive(x)).collect();
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}
