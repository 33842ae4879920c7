//! `[eval]`: the evaluation of a trained policy (model 9).

use serde::{Deserialize, Serialize};

section! {
    /// Evaluation of the greedy policy (docs/model.md 9).
    EvalConfig {
        /// Greedy evaluation flights, each over its own fading draws.
        flights: usize = 100,
        /// What the optimum maximises and `compare` ranks by: "sum-rate" (the paper) or
        /// "energy-efficiency" (bits per joule: the users' bits per Hz over the flight / the
        /// propulsion energy of all ABSs; Dinkelbach's method over the exact DP, J <= 2, users
        /// standing still, no battery with several levels).
        objective: String = crate::objective::SUM_RATE.to_string(),
        /// The receding-horizon planners (mpc-hold, mpc-velocity, mpc-joint) compute every place
        /// within 4 moves of the ABS and one per 2 x 2 block beyond; > 0: one per 4 x 4 block
        /// beyond this many moves (fewer rate evaluations, a faster re-plan; 0: never).
        mpc_far_moves: usize = 0,
        /// How the optimum of three or more ABSs is found: "auto" (the exact DP over every
        /// subset of ABSs still flying where it computes at most 1,000,000 positions' rates
        /// in at most 2 GiB, else best response), "exact" (the exact DP whatever its size;
        /// refused before it runs when its memory estimate is above the limit) or
        /// "best-response" (each ABS's best flight against the others' until none improves; not
        /// proven). J <= 2 is always the exact DP.
        optimum: String = AUTO.to_string(),
        /// The `sca` planner (flights off the grid): its most trust-region iterations per start,
        /// 1..=1000.
        sca_iterations: usize = 200,
        /// The `sca` planner: the trust region's first half-width, m (each coordinate of each
        /// position moves at most this far in an iteration; doubled after a good step, halved after
        /// a poor one), in (0, 1000].
        sca_trust_m: f64 = 25.0,
        /// The deep learners `ippo` and `mappo` (built with the `deep` feature): environment
        /// steps of their training (each moves every ABS once), 1..=10^9.
        ppo_env_steps: usize = 4_000_000,
        /// The deep learners: environments flown in lockstep, 1..=4096.
        ppo_envs: usize = 64,
        /// The deep learners: steps per environment between updates, 1..=4096.
        ppo_rollout: usize = 128,
        /// The deep learners: passes over a rollout per update, 1..=100.
        ppo_epochs: usize = 4,
        /// The deep learners: minibatches per pass, 1..=1024.
        ppo_minibatches: usize = 4,
        /// The deep learners: Adam's first learning rate (decayed linearly to 0), in (0, 1].
        ppo_lr: f64 = 3e-4,
        /// The deep learners: the discount, in [0, 1].
        ppo_gamma: f64 = 0.99,
        /// The deep learners: the lambda of generalised advantage estimation, in [0, 1].
        ppo_gae_lambda: f64 = 0.95,
        /// The deep learners: PPO's clip of the probability ratio, in (0, 1).
        ppo_clip: f64 = 0.2,
        /// The deep learners: the weight of the entropy bonus, in [0, 1].
        ppo_entropy: f64 = 0.003,
        /// The deep learners: units of each of the actor's and the critic's two hidden layers,
        /// 1..=4096.
        ppo_hidden: usize = 64,
    }
    rest
    /// The own keys of the objectives registered from outside the library.
    objectives: ObjectiveKeys
}

/// `[eval] optimum`'s default.
pub const AUTO: &str = "auto";

/// The own `[eval]` keys of the objectives registered from outside the
/// library, as given (each objective reads its own, with its defaults).
pub type ObjectiveKeys = crate::registry::OwnKeys<crate::objective::Objectives>;

impl EvalConfig {
    /// Sets a registered objective's key `key`, as `[eval] key = value`
    /// would.
    pub fn set(&mut self, key: &str, value: impl Into<toml::Value>) {
        self.objectives.0.insert(key.to_string(), value.into());
    }
}
