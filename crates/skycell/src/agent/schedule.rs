//! `[learning] epsilon_schedule` and `alpha_schedule`: how a
//! hyper-parameter moves over the episodes. The 1/visits rate is its own
//! module ([`super::visits`]); here it only names itself.

use serde::{Deserialize, Serialize};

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
