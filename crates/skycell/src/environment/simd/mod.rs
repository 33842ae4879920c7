//! Every vector kernel of the step, and the one choice of which run:
//! [`Kernels`], made when the state is built from N and the CPU's features.
//!
//! - `kernel8`: N = 8 (one AVX-512 register of f64) allocation and rate
//!   kernels, with the two-ABS pair search;
//! - `kernel8_avx2`: the pair search and rates on AVX2 registers;
//! - `pair`: the pair search's loop over both ABSs' users, written once for
//!   both register widths;
//! - `batch8`: eight fading samples at once, one per AVX-512 lane (the
//!   planners' expected rates).
//!
//! Each gives the portable code's bits (the kernels' tests).

#[cfg(target_arch = "x86_64")]
pub(super) mod batch8;
#[cfg(target_arch = "x86_64")]
pub(super) mod kernel8;
#[cfg(target_arch = "x86_64")]
pub(super) mod kernel8_avx2;
#[cfg(target_arch = "x86_64")]
mod pair;

use super::FIXED_WIDTH;
use crate::scenario::Scenario;

/// The step's loops and kernels: chosen once ([`Kernels::detect`]), read
/// by every stage of the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kernels {
    /// N other than [`FIXED_WIDTH`]: the loops with the width at run time.
    Generic,
    /// N = 8 without AVX2: the portable loops compiled for that width.
    Width8,
    /// N = 8 with AVX2 but not AVX-512: the two-ABS step runs the AVX2
    /// pair kernels.
    Avx2,
    /// N = 8 with AVX-512F, AVX-512VL and AVX2: the fixed-width loops run
    /// in functions compiled for them, the pair kernels and eight-sample
    /// batches on 512-bit registers.
    Avx512,
}

impl Kernels {
    /// The fastest kernels for N = `n` on this CPU.
    pub(super) fn detect(n: usize) -> Self {
        Self::allowing(n, true, true)
    }

    /// The fastest kernels for N = `n` among those allowed (`avx512`,
    /// `avx2`) that this CPU has: the tests fly every path a CPU offers.
    pub(super) fn allowing(n: usize, avx512: bool, avx2: bool) -> Self {
        if n != FIXED_WIDTH {
            Self::Generic
        } else if avx512 && crate::cpu::has_avx512() {
            Self::Avx512
        } else if avx2 && crate::cpu::has_avx2() {
            Self::Avx2
        } else {
            Self::Width8
        }
    }

    /// Whether the loops compiled for N = [`FIXED_WIDTH`] run.
    #[inline]
    pub(super) fn fixed_width(self) -> bool {
        self != Self::Generic
    }

    /// The two-ABS step's kernels, if any: two independent allocations
    /// and two achieved rates in one instruction stream the CPU can
    /// overlap; AVX-512's where the CPU has it, else AVX2's.
    #[inline]
    pub(super) fn pair(self) -> Option<PairKernels> {
        match self {
            Self::Avx512 => Some(PairKernels::Avx512),
            Self::Avx2 => Some(PairKernels::Avx2),
            Self::Generic | Self::Width8 => None,
        }
    }

    /// Whether the planners' expected rates run eight samples at once
    /// (AVX-512 and the exact solver).
    #[inline]
    pub(super) fn batches(self, sc: &Scenario) -> bool {
        self == Self::Avx512 && matches!(sc.solver, crate::allocation::Solver::Exact)
    }
}

/// What the pair kernels' search reads of a two-ABS step: the users of
/// each ABS and the powers it allocates against.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(super) fn pair_step<'a>(sc: &Scenario, users_of: &'a [Vec<usize>], power: &'a [f64]) -> kernel8::PairStep<'a> {
    kernel8::PairStep {
        users: sc.users.len(),
        mine: [&users_of[0], &users_of[1]],
        power,
        noise_w: sc.noise_w,
        gbs_power_w: sc.gbs.as_ref().map(|g| g.power_w),
    }
}

/// The two-ABS step's kernels (see [`Kernels::pair`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum PairKernels {
    Avx512,
    Avx2,
}
