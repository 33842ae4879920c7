//! `[eval]`: the evaluation of a trained policy (model 9).

use serde::{Deserialize, Serialize};

section! {
    /// Evaluation of the greedy policy (docs/model.md 9).
    EvalConfig {
        /// Greedy evaluation flights, each over its own fading draws.
        flights: usize = 100,
    }
}
