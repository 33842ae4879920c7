//! The hot loop's logarithms, our own: the fading draws (-ln U) and the
//! achieved rates (log2(1 + SINR)) run on them. Two reasons to keep them
//! rather than std's `ln`: speed (a loop over a slice vectorises, 4 or 8
//! lanes in [`simd`]) and value stability (the same bits on every path and
//! CPU, where glibc's `log` picks FMA or non-FMA code by CPU and can change
//! the last bits). The channel's mean path loss, computed once per scenario,
//! uses std's `exp`, `powf` and `atan2`, so its last bits follow the
//! platform's libm.

pub mod simd;

/// ln 2.
pub const LN2: f64 = std::f64::consts::LN_2;

/// The logarithm's algorithm, written once over a lane type's operations
/// so that the scalar code ([`ln_positive`]) and the 4- and 8-lane paths
/// ([`simd`]) are the same operations in the same order by construction
/// (no fused multiply-add), hence the same bits. `$split(x)` gives the
/// exponent as an f64 and the mantissa m in [1, 2) from the bits; `$fold(m,
/// e)` halves m and adds 1 to e where m > sqrt 2, so x = 2^e m with m in
/// [sqrt(1/2), sqrt(2)); then ln x = e ln 2 + 2 s atanh_series(s^2), s =
/// (m - 1)/(m + 1), the series 1 + z/3 + z^2/5 + ... + z^9/19 by Estrin's
/// scheme (short dependency chains; for z <= 0.0295 its truncation is below
/// 3e-17 relative). `$splat`, `$add`, `$sub`, `$mul`, `$div`: a constant in
/// every lane and the four operations, lane by lane.
macro_rules! ln_lanes {
    ($x:expr, split = $split:expr, fold = $fold:expr, splat = $c:path,
     add = $add:path, sub = $sub:path, mul = $mul:path, div = $div:path) => {{
        let (e, m) = $split($x);
        let (m, e) = $fold(m, e);
        let one = $c(1.0);
        let s = $div($sub(m, one), $add(m, one));
        let z = $mul(s, s);
        let z2 = $mul(z, z);
        let z4 = $mul(z2, z2);
        let z8 = $mul(z4, z4);
        let q0 = $add(one, $mul($c(1.0 / 3.0), z));
        let q1 = $add($c(1.0 / 5.0), $mul($c(1.0 / 7.0), z));
        let q2 = $add($c(1.0 / 9.0), $mul($c(1.0 / 11.0), z));
        let q3 = $add($c(1.0 / 13.0), $mul($c(1.0 / 15.0), z));
        let q4 = $add($c(1.0 / 17.0), $mul($c(1.0 / 19.0), z));
        let r0 = $add(q0, $mul(q1, z2));
        let r1 = $add(q2, $mul(q3, z2));
        let p = $add($add(r0, $mul(r1, z4)), $mul(q4, z8));
        $add($mul(e, $c(crate::math::LN2)), $mul($mul($c(2.0), s), p))
    }};
}
pub(crate) use ln_lanes;

/// The scalar lanes of [`ln_lanes`]: one f64.
mod scalar {
    #[inline(always)]
    pub(super) fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    pub(super) fn add(a: f64, b: f64) -> f64 {
        a + b
    }
    #[inline(always)]
    pub(super) fn sub(a: f64, b: f64) -> f64 {
        a - b
    }
    #[inline(always)]
    pub(super) fn mul(a: f64, b: f64) -> f64 {
        a * b
    }
    #[inline(always)]
    pub(super) fn div(a: f64, b: f64) -> f64 {
        a / b
    }
    /// (the exponent as an f64, exactly and without an integer conversion;
    /// the mantissa in [1, 2)).
    #[inline(always)]
    pub(super) fn split(x: f64) -> (f64, f64) {
        let bits = x.to_bits();
        let e = f64::from_bits((bits >> 52) | 0x4330_0000_0000_0000) - (4_503_599_627_370_496.0 + 1023.0);
        let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
        (e, m)
    }
    #[inline(always)]
    pub(super) fn fold(m: f64, e: f64) -> (f64, f64) {
        let big = m > std::f64::consts::SQRT_2;
        (if big { m * 0.5 } else { m }, e + if big { 1.0 } else { 0.0 })
    }
}

/// Natural logarithm of a normal, positive, finite `x`, to about 1 ulp,
/// written so that a loop over a slice vectorises (no branches, no calls):
/// the `ln_lanes!` algorithm on one lane.
#[inline(always)]
pub fn ln_positive(x: f64) -> f64 {
    ln_lanes!(
        x,
        split = scalar::split,
        fold = scalar::fold,
        splat = scalar::splat,
        add = scalar::add,
        sub = scalar::sub,
        mul = scalar::mul,
        div = scalar::div
    )
}

/// ln(1 + x) for x >= 0, to a few ulps: ln(u) with u = 1 + x rounded, plus
/// the first-order correction of the rounding (x - (u - 1)) / u.
#[inline(always)]
pub fn ln1p(x: f64) -> f64 {
    let u = 1.0 + x;
    if u == 1.0 {
        return x;
    }
    ln_positive(u) + (x - (u - 1.0)) / u
}

/// sum_i ln(1 + x_i) for x_i >= 0 (`scratch` as long as `xs`; `xs` is
/// overwritten): the logarithms of 1 + x run vectorised
/// ([`simd::neg_ln_in_place`]), each with the rounding correction of
/// [`ln1p`]; for x below half an ulp of 1 the correction alone gives x.
#[inline]
pub fn sum_ln1p(xs: &mut [f64], scratch: &mut [f64]) -> f64 {
    let mut corr = 0.0;
    for (x, u) in xs.iter().zip(scratch.iter_mut()) {
        *u = 1.0 + *x;
        corr += (*x - (*u - 1.0)) / *u;
    }
    simd::neg_ln_in_place(scratch);
    scratch.iter().fold(corr, |acc, v| acc - v)
}

/// log2(1 + p g) for p, g >= 0 finite, also when the product overflows
/// (then log2(1 + p g) = log2 p + log2 g to rounding).
#[inline]
pub fn log2_1p_mul(p: f64, g: f64) -> f64 {
    let x = p * g;
    if x.is_finite() { log2_1p(x) } else { (ln_positive(p) + ln_positive(g)) * std::f64::consts::LOG2_E }
}

/// log2(1 + x) for x >= 0.
#[inline(always)]
pub fn log2_1p(x: f64) -> f64 {
    ln1p(x) * std::f64::consts::LOG2_E
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln1p_matches_std() {
        let mut worst = 0.0f64;
        for i in 0..100_000 {
            let x = 10f64.powf(-20.0 + 40.0 * i as f64 / 100_000.0);
            let a = ln1p(x);
            let b = x.ln_1p();
            worst = worst.max((a - b).abs() / b);
        }
        assert!(worst < 1e-14, "worst relative error {worst}");
        assert_eq!(ln1p(0.0), 0.0);
        let mut xs = vec![1e-20, 0.5, 3.0, 1e6, 0.0];
        let want: f64 = xs.iter().map(|x: &f64| x.ln_1p()).sum();
        let mut buf = vec![0.0; 5];
        let got = sum_ln1p(&mut xs, &mut buf);
        assert!((got - want).abs() < 1e-13 * want, "{got} vs {want}");
    }
}
