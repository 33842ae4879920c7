//! `[eval]`: the evaluation of a trained policy (model 9).

use serde::{Deserialize, Serialize};

/// What the optimum maximises and a comparison ranks its methods by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// The users' expected sum-rate over the window (the paper).
    #[default]
    SumRate,
    /// Bits per joule (Zeng, Xu and Zhang 2019): the users' bits over the
    /// flight, per Hz of bandwidth, over the propulsion energy of all ABSs,
    /// bit/Hz per kJ.
    EnergyEfficiency,
}

impl Objective {
    /// The `[eval] objective` value.
    pub fn name(self) -> &'static str {
        match self {
            Objective::SumRate => "sum-rate",
            Objective::EnergyEfficiency => "energy-efficiency",
        }
    }
}

section! {
    /// Evaluation of the greedy policy (docs/model.md 9).
    EvalConfig {
        /// Greedy evaluation flights, each over its own fading draws.
        flights: usize = 100,
        /// What the optimum maximises and `compare` ranks by: "sum-rate" (the paper) or
        /// "energy-efficiency" (bits per joule: the users' bits per Hz over the flight / the
        /// propulsion energy of all ABSs; Dinkelbach's method over the exact DP, J <= 2, users
        /// standing still, no battery with several levels).
        objective: Objective = Objective::SumRate,
        /// The receding-horizon planners (mpc-hold, mpc-velocity, mpc-joint) compute every place
        /// within 4 moves of the ABS and one per 2 x 2 block beyond; > 0: one per 4 x 4 block
        /// beyond this many moves (fewer rate evaluations, a faster re-plan; 0: never).
        mpc_far_moves: usize = 0,
    }
}
