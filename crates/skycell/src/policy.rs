//! Trajectory policies: anything that picks a move for an ABS from A(s, t).
//! The trained Q-tables and the planners of `skycell compare` implement
//! [`Policy`], so one evaluator judges them all.

use crate::agent::{QTable, Seen, StateSpace};
use crate::geometry::{Action, ActionMask, Grid};
use crate::rng::SimRng;

/// A stationary or time-dependent trajectory policy for every ABS.
pub trait Policy: Sync {
    /// The action index ABS `j` takes from `cell` at step `t` (1..=T), from
    /// the non-empty allowed set `mask`, having observed `seen` (where it and
    /// the users are now, and which it serves: what an ABS knows online;
    /// [`Seen::NOTHING`] where a caller has no users to show). `rng` is the
    /// ABS's own stream (for tie-breaking or randomised policies).
    fn act(&self, j: usize, cell: usize, t: usize, seen: &Seen, mask: ActionMask, rng: &mut SimRng) -> usize;

    /// The policy to fly in evaluation flight `f` instead of this one, for
    /// a policy made of one plan per flight (the clairvoyant planner with
    /// users whose paths change every flight); `None`: this one.
    fn for_flight(&self, f: u64) -> Option<&dyn Policy> {
        let _ = f;
        None
    }
}

/// The greedy policy of trained Q-tables (epsilon = 0, random ties).
#[derive(Debug, Clone, Copy)]
pub struct Greedy<'a> {
    /// One table per ABS.
    pub tables: &'a [QTable],
    /// What the tables' rows stand for.
    pub states: StateSpace,
}

impl Policy for Greedy<'_> {
    #[inline]
    fn act(&self, j: usize, cell: usize, t: usize, seen: &Seen, mask: ActionMask, rng: &mut SimRng) -> usize {
        self.tables[j].greedy(self.states.index(cell, t - 1, seen), mask, rng)
    }
}

/// Flying straight to the final cell: a shortest staircase path along the
/// diagonal (the axis with more moves left first, x on ties), then up or
/// down to the final level, landing on arrival.
#[derive(Debug, Clone)]
pub struct Direct<'a> {
    /// The grid.
    pub grid: &'a Grid,
    /// The final cell of each ABS.
    pub end: &'a [usize],
}

impl Policy for Direct<'_> {
    fn act(&self, j: usize, cell: usize, _t: usize, _seen: &Seen, mask: ActionMask, _rng: &mut SimRng) -> usize {
        let (x, y) = self.grid.coords(cell);
        let (tx, ty) = self.grid.coords(self.end[j]);
        let dx = tx as i64 - x as i64;
        let dy = ty as i64 - y as i64;
        let along_x = if dx > 0 { Action::Right } else { Action::Left };
        let along_y = if dy > 0 { Action::Forward } else { Action::Backward };
        let prefer = if dx.abs() >= dy.abs() && dx != 0 { [along_x, along_y] } else { [along_y, along_x] };
        for a in prefer {
            let moves = match a {
                Action::Right | Action::Left => dx != 0,
                _ => dy != 0,
            };
            if moves && mask.contains(a as usize) {
                return a as usize;
            }
        }
        // Over the final cell: climb or descend to the final level.
        let dl = self.grid.level(self.end[j]) as i64 - self.grid.level(cell) as i64;
        let vertical = if dl > 0 { Action::Up } else { Action::Down };
        if dl != 0 && mask.contains(vertical as usize) {
            return vertical as usize;
        }
        mask.nth(0)
    }
}
