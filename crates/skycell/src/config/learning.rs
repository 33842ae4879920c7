//! `[learning]`: distributed tabular Q-learning, Algorithm 1 (model 8), and
//! skycell's learner options.

use serde::{Deserialize, Serialize};

/// `[learning] update`: how a move is learned from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Update {
    /// One-step Q-learning (the paper).
    Q,
    /// Double Q-learning (two tables, act on their mean).
    DoubleQ,
    /// n-step Q-learning (`n_step` rewards, then bootstrap).
    NStep,
}

/// The state of an ABS's learner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StateKind {
    /// Its cell only (the paper): M^2 states.
    Cell,
    /// Its cell and the steps done (so it knows the steps left, natural
    /// under the deadline): M^2 (T + 1) states. Needs only the ABS's own
    /// clock.
    CellTime,
}

/// A per-episode schedule of a hyper-parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Schedule {
    /// The initial value throughout (the paper).
    Constant,
    /// Linear from the initial to the final value over the episodes.
    Linear,
    /// Geometric from the initial to the final value over the episodes.
    Exponential,
    /// alpha only: alpha / (visits of the state-action pair), floored at
    /// `alpha_final`.
    Visits,
}

impl Schedule {
    /// The value at episode `e` of `episodes`, from `start` to `end`.
    pub fn at(self, start: f64, end: f64, e: usize, episodes: usize) -> f64 {
        let x = if episodes <= 1 { 0.0 } else { e.min(episodes - 1) as f64 / (episodes - 1) as f64 };
        match self {
            Schedule::Constant | Schedule::Visits => start,
            Schedule::Linear => start + (end - start) * x,
            Schedule::Exponential => {
                if start > 0.0 && end > 0.0 {
                    start * (end / start).powf(x)
                } else {
                    start + (end - start) * x
                }
            }
        }
    }
}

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
        /// memory) or "n-step" (n_step rewards then bootstrap; needs the ABS's last n moves).
        update: Update = Update::Q,
        /// n of update = "n-step" (1 = the paper's one-step update).
        n_step: usize = 3,
    }
}
