//! `[learning]`: distributed tabular Q-learning, Algorithm 1 (model 8), and
//! skycell's learner options.

use serde::{Deserialize, Serialize};

pub use crate::agent::learner::Update;
pub use crate::agent::model::ModelMap;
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
        /// Learner state: "cell" (the paper) or "cell-time" (cell and steps done: knows the steps
        /// left).
        state: StateKind = StateKind::Cell,
        /// "constant" (the paper), "linear" or "exponential" decay from epsilon to epsilon_final.
        epsilon_schedule: Schedule = Schedule::Constant,
        /// Exploration probability of the last episode (decaying schedules).
        epsilon_final: f64 = 0.01,
        /// "constant" (the paper), "linear" or "exponential" decay from alpha to alpha_final, or
        /// "visits": alpha / visits of (s, a), floored at alpha_final (needs a counter per entry).
        alpha_schedule: Schedule = Schedule::Constant,
        /// Learning rate of the last episode (decaying schedules); floor of "visits".
        alpha_final: f64 = 0.01,
        /// "q" (the paper), "double-q" (two tables, act on their mean: no max bias; twice the
        /// memory), "n-step" (n_step rewards then bootstrap; needs the ABS's last n moves) or
        /// "model" (a map of the mean reward on arriving at each cell, planned over (cell, step)
        /// under the deadline mask every episode, optimistic where little is known; needs
        /// state = "cell-time", a mean and a counter per cell; ignores alpha and gamma).
        update: Update = Update::Q,
        /// n of update = "n-step" (1 = the paper's one-step update).
        n_step: usize = 3,
        /// update = "model": optimism kappa; a cell's value is its mean + kappa R / sqrt(visits),
        /// an unvisited one's the best mean + kappa R, R the range of the cell means (scale-free).
        bonus: f64 = 1.0,
        /// update = "model": "cell" (a mean per cell), "cell-step" (plus a mean correction per
        /// step, for what changes along the flight: the other ABSs' interference) or
        /// "cell-window" (a mean per cell and window of model_window steps).
        model_map: ModelMap = ModelMap::Cell,
        /// update = "model": a new reward's weight in its cell's mean is max(1 / visits, this): 0
        /// keeps the plain mean; > 0 forgets old rewards (the other ABSs' flights change).
        model_forgetting: f64 = 0.0,
        /// update = "model", model_map = "cell-window": steps per window.
        model_window: usize = 10,
        /// update = "model", model_map = "cell-window": a window's mean is shrunk toward its
        /// cell's mean, which counts as this many observations of the window (at most the
        /// cell's arrivals), and so is its bonus: 0 keeps the windows apart, large tends to a
        /// cell map.
        model_prior: f64 = 0.0,
    }
}

impl crate::agent::learner::LearnerSpec {
    /// The learner a config asks for.
    pub fn of(c: &super::Config) -> Self {
        let l = &c.learning;
        Self {
            update: l.update,
            n_step: l.n_step,
            alpha_schedule: l.alpha_schedule,
            states: c.state_space(),
            bonus: l.bonus,
            model_map: l.model_map,
            model_forgetting: l.model_forgetting,
            model_window: l.model_window,
            model_prior: l.model_prior,
        }
    }
}
