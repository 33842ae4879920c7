//! `[allocation]`: the per-step power and sub-channel allocation, eqs.
//! 15-21 (model 6).

use serde::{Deserialize, Serialize};

/// How the sub-channels and powers are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Best user per sub-channel and water-filling: the exact optimum.
    Exact,
    /// The paper's Lagrange-dual sub-gradient method (eqs. 19-21).
    Dual,
}

/// How the ABSs' allocations see each other's interference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interference {
    /// Against the other ABSs' powers of the previous step (distributed).
    Previous,
    /// Re-allocate in turns until no power moves by more than a tolerance.
    BestResponse,
}

section! {
    /// Power and sub-channel allocation, eqs. 15-21 (docs/model.md 6).
    AllocationConfig {
        /// "exact" (best user + water-filling, the optimum) or "dual" (the paper's eqs. 19-21).
        method: Method = Method::Exact,
        /// "previous" (other ABSs' powers of the last step) or "best-response" (iterate in the step).
        interference: Interference = Interference::Previous,
        /// Dual method: relative tolerance on the power budget (fill-in).
        dual_tolerance: f64 = 1e-9,
        /// Dual method: iteration cap (fill-in).
        dual_max_iterations: usize = 10_000,
        /// Best response: stop when no power moves by more than this, W (fill-in).
        best_response_tolerance_w: f64 = 1e-9,
        /// Best response: cap on rounds over all ABSs (hits are counted in summary.json).
        best_response_max_rounds: usize = 100,
    }
}
