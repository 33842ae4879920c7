//! `[flight]`: the flight window and how it ends (model 2).

use serde::{Deserialize, Serialize};

/// How a flight must end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Arrival {
    /// The action set drops every move after which the final cell can no
    /// longer be reached by step T (fill-in): every ABS lands by T.
    Deadline,
    /// No mask (the paper read literally); a flight not landed by T is
    /// truncated, which is not a terminal state.
    Free,
}

section! {
    /// The flight window and how it ends (docs/model.md 2).
    FlightConfig {
        /// Flight window T in steps.
        steps: usize = 100,
        /// "deadline": mask moves that could no longer land by T; "free": no mask, truncate at T.
        arrival: Arrival = Arrival::Deadline,
    }
}
