//! Joint power and sub-channel allocation of one ABS (paper eqs. 15-21,
//! docs/model.md 6).
//!
//! Given the normalised gains h_kn = g_kn / (I_kn + sigma^2) of the ABS's K
//! users on N sub-channels, maximise sum_n sum_k a_kn log2(1 + P_n h_kn)
//! subject to sum_n P_n <= P_max, each sub-channel to at most one user.
//!
//! - [`exact()`]: sub-channel n goes to its best user k*(n) = argmax_k h_kn
//!   (ties to the lowest k), then water-filling over the N best gains. For any
//!   powers, giving each sub-channel to its best user maximises every term, so
//!   this is the exact optimum of the mixed-integer problem.
//! - [`dual()`]: the paper's Lagrange-dual method: powers from eq. 19 for the
//!   current multiplier, assignment by the largest Psi (eq. 20), multiplier by
//!   the sub-gradient step (eq. 21).
//!
//! Gains are laid out row-major, `h[k * n + s]` for user k and sub-channel s.
//! Outputs are written into caller-owned slices; nothing allocates.

pub mod dual;
pub mod exact;
pub mod instance;

pub use dual::{DualOutcome, DualStop, dual};
pub use exact::{exact, exact_powers, exact_powers_w, water_fill, water_fill_powers, width};
pub use instance::{Instance, Solution};

use crate::config::{AllocationConfig, Method};

/// Marks a sub-channel that carries no power (no user).
pub const NO_USER: u32 = u32::MAX;

/// One allocation problem of one ABS: the normalised gains `h[k * n + s]`
/// of its `k` users on `n` sub-channels and its power budget, watts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Problem<'a> {
    /// Normalised gains h_kn = g_kn / (I_kn + sigma^2), K x N, row-major.
    pub h: &'a [f64],
    /// Number of users K.
    pub k: usize,
    /// Number of sub-channels N.
    pub n: usize,
    /// Power budget P_max, watts.
    pub p_max: f64,
}

/// The configured solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    /// Best user and water-filling.
    Exact,
    /// The paper's dual method, with its stopping rule.
    Dual(DualStop),
}

impl From<&AllocationConfig> for Solver {
    fn from(c: &AllocationConfig) -> Self {
        match c.method {
            Method::Exact => Solver::Exact,
            Method::Dual => {
                Solver::Dual(DualStop { tolerance: c.dual_tolerance, max_iterations: c.dual_max_iterations })
            }
        }
    }
}

/// Reusable buffers of one solver (allocated once, sized for N).
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    /// Best gain per sub-channel.
    pub best: Vec<f64>,
    /// Sorted inverse gains of the water-filling.
    pub order: Vec<f64>,
}

impl Scratch {
    /// Buffers for `n` sub-channels.
    pub fn new(n: usize) -> Self {
        Self { best: vec![0.0; n], order: Vec::with_capacity(n) }
    }
}

impl Solver {
    /// Solves one problem: writes `power` (N, watts) and `user` (N, index
    /// or [`NO_USER`]); the caller computes the rate it needs. With `W > 0`
    /// the sub-channel count is fixed at compile time (see [`width`]) and the
    /// exact method's loops unroll.
    #[inline(always)]
    pub fn solve_powers_w<const W: usize>(
        &self,
        problem: Problem<'_>,
        power: &mut [f64],
        user: &mut [u32],
        scratch: &mut Scratch,
    ) {
        match *self {
            Solver::Exact => exact_powers_w::<W>(problem, power, user, scratch),
            Solver::Dual(stop) => {
                dual(problem, stop, power, user);
            }
        }
    }
}

/// The sum-rate of an allocation, bits/s/Hz: sum_n log2(1 + P_n h_{user(n), n}).
pub fn sum_rate(h: &[f64], n: usize, power: &[f64], user: &[u32]) -> f64 {
    let mut total = 0.0;
    for s in 0..n {
        if user[s] != NO_USER && power[s] > 0.0 {
            total += crate::math::log2_1p_mul(power[s], h[user[s] as usize * n + s]);
        }
    }
    total
}

#[cfg(test)]
mod tests;
