//! Randomness: one seed -> named, independent streams, and the samplers the
//! hot loop needs.
//!
//! Every stochastic function takes its generator as a parameter. The
//! generator is `Xoshiro256PlusPlus` (a named, portable algorithm: its output
//! does not change between releases). A stream is seeded from the run's seed,
//! the stream's name and the unit of work (episode, flight, agent), never from
//! a thread, so results do not depend on the thread count.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{Rng, SeedableRng};

/// The generator used everywhere.
pub type SimRng = Xoshiro256PlusPlus;

/// The named streams of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// The random user layouts (seeded by `[users] seed`).
    Users = 1,
    /// Fading of training episode e.
    TrainFading = 2,
    /// Exploration and tie-breaking of agent j in training episode e.
    TrainAgent = 3,
    /// Fading of evaluation flight f.
    EvalFading = 4,
    /// Tie-breaking of agent j in evaluation flight f.
    EvalAgent = 5,
    /// Monte-Carlo samples of the planners (expected rates).
    Planner = 6,
}

/// SplitMix64's finaliser: a bijective 64-bit mixer.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of the stream `stream` for the unit of work `units` (for
/// example `[episode, agent]`).
pub fn derive_seed(seed: u64, stream: Stream, units: &[u64]) -> u64 {
    let mut h = mix64(seed ^ mix64(stream as u64));
    for &u in units {
        h = mix64(h ^ mix64(u.wrapping_add(0x632b_e59b_d9b4_e019)));
    }
    h
}

/// A generator for the stream `stream` and unit of work `units`.
pub fn stream_rng(seed: u64, stream: Stream, units: &[u64]) -> SimRng {
    SimRng::seed_from_u64(derive_seed(seed, stream, units))
}

/// A uniform draw in [0, 1) with 53 random bits.
#[inline]
pub fn unit_f64<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform integer in 0..n (n > 0), without modulo bias (Lemire's method).
#[inline]
pub fn below<R: Rng + ?Sized>(rng: &mut R, n: u32) -> u32 {
    debug_assert!(n > 0);
    loop {
        let x = rng.next_u64() as u32;
        let m = (x as u64) * (n as u64);
        let low = m as u32;
        if low >= n || low >= n.wrapping_neg() % n {
            return (m >> 32) as u32;
        }
    }
}

/// ln 2.
const LN2: f64 = std::f64::consts::LN_2;

/// Natural logarithm of a normal, positive, finite `x`, to about 1 ulp,
/// written so that a loop over a slice vectorises (no branches, no calls):
/// x = 2^e m with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(s), s = (m-1)/(m+1).
#[inline(always)]
pub fn ln_positive(x: f64) -> f64 {
    let bits = x.to_bits();
    // The exponent as an f64, exactly, without an integer conversion.
    let e_bits = (bits >> 52) | 0x4330_0000_0000_0000;
    let mut e = f64::from_bits(e_bits) - (4_503_599_627_370_496.0 + 1023.0);
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let big = m > std::f64::consts::SQRT_2;
    m = if big { m * 0.5 } else { m };
    e += if big { 1.0 } else { 0.0 };
    let s = (m - 1.0) / (m + 1.0);
    let z = s * s;
    // 2 atanh(s) = 2 s (1 + z/3 + z^2/5 + ...), |z| <= 0.0295: 11 terms reach
    // below 1e-17 relative.
    let p = 1.0
        + z * (1.0 / 3.0
            + z * (1.0 / 5.0
                + z * (1.0 / 7.0
                    + z * (1.0 / 9.0
                        + z * (1.0 / 11.0
                            + z * (1.0 / 13.0
                                + z * (1.0 / 15.0
                                    + z * (1.0 / 17.0 + z * (1.0 / 19.0 + z * (1.0 / 21.0))))))))));
    e * LN2 + 2.0 * s * p
}

/// Fills `out` with i.i.d. Exp(1) draws (the power gain |rho|^2 of a Rayleigh
/// channel), as -ln(U) with U uniform on (0, 1] from 53 random bits.
///
/// Two passes: the generator fills the buffer with uniforms (sequential), then
/// one branch-free pass takes the logarithms (vectorised by the compiler).
/// This is about twice as fast as a per-draw ziggurat here (see the
/// benchmarks) and, unlike it, consumes exactly one `u64` per draw, so the
/// stream position after a step is fixed.
pub fn fill_exp1<R: Rng + ?Sized>(rng: &mut R, out: &mut [f64]) {
    const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
    for v in out.iter_mut() {
        *v = ((rng.next_u64() >> 11) + 1) as f64 * SCALE;
    }
    for v in out.iter_mut() {
        *v = -ln_positive(*v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!((ln_positive(2.0) - LN2).abs() < 1e-16);
    }

    #[test]
    fn streams_differ_and_repeat() {
        assert_eq!(derive_seed(1, Stream::TrainFading, &[3]), derive_seed(1, Stream::TrainFading, &[3]));
        assert_ne!(derive_seed(1, Stream::TrainFading, &[3]), derive_seed(1, Stream::TrainFading, &[4]));
        assert_ne!(derive_seed(1, Stream::TrainFading, &[3]), derive_seed(2, Stream::TrainFading, &[3]));
        assert_ne!(derive_seed(1, Stream::TrainFading, &[3]), derive_seed(1, Stream::EvalFading, &[3]));
        assert_ne!(derive_seed(1, Stream::TrainAgent, &[3, 0]), derive_seed(1, Stream::TrainAgent, &[0, 3]));
    }

    #[test]
    fn below_is_uniform() {
        let mut rng = stream_rng(3, Stream::Planner, &[1]);
        let mut counts = [0u32; 3];
        for _ in 0..30_000 {
            counts[below(&mut rng, 3) as usize] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
    }

    /// A statistical test of the fading draws: moments and a
    /// Kolmogorov-Smirnov test against Exp(1) on 100,000 draws.
    #[test]
    fn exp1_draws_follow_exp1() {
        let mut rng = stream_rng(11, Stream::TrainFading, &[0]);
        let mut v = vec![0.0; 100_000];
        fill_exp1(&mut rng, &mut v);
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
