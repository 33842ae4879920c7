//! `[reward]`: r = beta_rate F1 - beta_distance F2 - beta_collision F3,
//! eqs. 13, 22, 23 (model 7), less beta_energy times the step's energy (model 12).

use serde::{Deserialize, Serialize};

/// The unit of the distance term F2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DistanceUnit {
    /// Grid cells: F2 = di^2 + dj^2 of the cell indices.
    Cell,
    /// Metres between cell centres.
    M,
    /// Kilometres between cell centres.
    Km,
}

/// Whose achieved sum-rate is an ABS's F1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RateOf {
    /// The ABS's own users (the paper).
    Own,
    /// Every ABS's users: the team's total, the paper's objective (each ABS
    /// then needs the others' achieved sum-rates of the step).
    All,
    /// The ABS's own users' sum-rate minus the rate its interference took
    /// from the other ABSs' users in the step (a difference reward: the
    /// team's total less what the others' users would have had with this
    /// ABS silent, which its move does not change). Each ABS then needs, per
    /// step, the rate its interference cost the others' users (what they
    /// measure of its signal).
    Difference,
}

section! {
    /// r = beta_rate F1 - beta_distance F2 - beta_collision F3, eqs. 13, 22, 23 (docs/model.md 7).
    RewardConfig {
        /// Weight of the achieved sum-rate F1 (bit/s/Hz).
        beta_rate: f64 = 10.0,
        /// Weight of the squared distance to the final position F2.
        beta_distance: f64 = 0.25,
        /// Weight of the collision indicator F3.
        beta_collision: f64 = 1000.0,
        /// Unit of the distance in F2: "cell", "m" or "km".
        distance_unit: DistanceUnit = DistanceUnit::Cell,
        /// Whose sum-rate is F1: "own" (the ABS's users, the paper), "all" (every ABS's
        /// users: the team's total, the objective; each ABS needs the others' achieved
        /// sum-rates of the step) or "difference" (its own users' rate minus the rate its
        /// interference took from the others' users in the step: the team's total less
        /// what this ABS's move cannot change; each ABS needs that loss, per step).
        rate_of: RateOf = RateOf::Own,
        /// With rate_of = "all": the weight of the other ABSs' sum-rates in F1, in [0, 1]
        /// (1: the team's total; 0.5: the ABS's own plus half the others'); with
        /// "difference": the weight of the rate taken from them.
        others_weight: f64 = 1.0,
        /// Weight of the step's propulsion energy, per kJ (docs/model.md 12): r -= beta_energy E / 1000.
        beta_energy: f64 = 0.0,
    }
}
