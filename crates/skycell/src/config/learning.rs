//! `[learning]`: distributed tabular Q-learning, Algorithm 1 (model 8), and
//! skycell's learner options. The update rules' own keys are declared with
//! each rule ([`crate::agent::learner::RuleParams`]) and live here as given
//! ([`RuleKeys`]).

use serde::{Deserialize, Serialize};

pub use crate::agent::model::ModelMap;
use crate::agent::rules;
pub use crate::agent::schedule::Schedule;
pub use crate::agent::state::StateKind;

section! {
    /// Distributed tabular Q-learning, Algorithm 1 (docs/model.md 8).
    LearningConfig {
        /// Initial value of every Q entry.
        q_init: f64 = 0.0,
        /// Exploration probability (uniform over the allowed moves).
        epsilon: f64 = 0.1,
        /// Learning rate (fill-in).
        alpha: f64 = 0.1,
        /// Discount factor.
        gamma: f64 = 0.9,
        /// Training episodes (fill-in).
        episodes: usize = 5000,
        /// Learner state: "cell" (the paper), "cell-time" (cell and steps done: knows the steps
        /// left) or "sight" (not the cell: the sector, of 8, with the most of its served users
        /// within sight_radius_m now, else the sector of their centroid; 17 states, for users who
        /// move: follows today's traffic).
        state: StateKind = StateKind::Cell,
        /// state = "sight": the radius within which an ABS counts its served users, m.
        sight_radius_m: f64 = 500.0,
        /// "constant" (the paper), "linear" or "exponential" decay from epsilon to epsilon_final.
        epsilon_schedule: Schedule = Schedule::Constant,
        /// Exploration probability of the last episode (decaying schedules).
        epsilon_final: f64 = 0.01,
        /// "constant" (the paper), "linear" or "exponential" decay from alpha to alpha_final, or
        /// "visits": alpha / visits of (s, a), floored at alpha_final (needs a counter per entry).
        alpha_schedule: Schedule = Schedule::Constant,
        /// Learning rate of the last episode (decaying schedules); floor of "visits".
        alpha_final: f64 = 0.01,
        /// The update rule, how a move is learned from (one of the registered rules).
        update: String = "q".to_string(),
    }
    rest
    /// The update rules' own keys (each rule declares its own).
    rules: RuleKeys
}

/// The update rules' own `[learning]` keys as given. Each registered rule
/// reads its own ([`crate::agent::learner::RuleParams`]), with its defaults
/// for the keys not given; a key no rule declares is refused when the
/// config is read.
pub type RuleKeys = crate::registry::OwnKeys<rules::Rules>;

impl LearningConfig {
    /// Sets the update rules' key `key` (e.g. `n_step`), as `[learning] key =
    /// value` would.
    pub fn set(&mut self, key: &str, value: impl Into<toml::Value>) {
        self.rules.0.insert(key.to_string(), value.into());
    }

    /// The parameters `P` of an update rule from these keys.
    pub fn params<P: crate::agent::learner::RuleParams>(&self) -> Result<P, crate::error::ConfigError> {
        rules::params(&self.rules.0)
    }
}

impl crate::agent::learner::LearnerSpec {
    /// The learner a config asks for.
    pub fn of(c: &super::Config) -> Self {
        let l = &c.learning;
        Self {
            update: l.update.clone(),
            keys: l.rules.0.clone(),
            alpha_schedule: l.alpha_schedule,
            states: c.state_space(),
        }
    }
}
