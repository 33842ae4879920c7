//! `[learning] state`: what a row of an ABS's Q-table stands for. Each kind
//! needs only what the ABS itself knows (its cell; its own clock).

use serde::{Deserialize, Serialize};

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

/// What a Q-table row stands for: `[learning] state`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateSpace {
    /// Cell only, or cell and steps done.
    pub kind: StateKind,
    /// Number of cells, M^2.
    pub cells: usize,
    /// The flight window T.
    pub steps: usize,
}

impl StateSpace {
    /// Number of states (saturating: a config that overflows is refused by
    /// validation).
    pub fn count(&self) -> usize {
        match self.kind {
            StateKind::Cell => self.cells,
            StateKind::CellTime => self.cells.saturating_mul(self.steps.saturating_add(1)),
        }
    }

    /// The state of an ABS at `cell` after `done` steps (0..=T).
    #[inline]
    pub fn index(&self, cell: usize, done: usize) -> usize {
        match self.kind {
            StateKind::Cell => cell,
            StateKind::CellTime => done.min(self.steps) * self.cells + cell,
        }
    }
}
