//! Independent tabular Q-learners, one per ABS (Algorithm 1, docs/model.md 8).
//!
//! Choosing and learning are separate calls: [`QTable::select`] picks an
//! action from the allowed set A(s, t) (epsilon-greedy: with probability
//! epsilon uniform over A(s, t), else greedy with ties broken uniformly at
//! random), and [`QTable::update`] applies
//! Q(s,a) += alpha (r + gamma max_{a' in A(s', t+1)} Q(s',a') - Q(s,a)),
//! with the target r alone when s' is terminal. The max never runs over an
//! illegal action.

pub mod double_q;
pub mod learner;
pub mod model;
pub mod nstep;
pub mod one_step;
pub mod rules;
pub mod schedule;
pub mod state;
pub mod visits;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::geometry::ActionMask;
use crate::rng::{below, unit_f64};
pub use state::{Seen, Sight, StateKind, StateSpace};

/// Number of actions with one level (the four moves); with several levels
/// a table has [`crate::geometry::MAX_ACTIONS`] (up and down too).
pub const ACTIONS: usize = 4;

/// The serde default of a table's action count (files without one).
pub(super) fn four() -> usize {
    ACTIONS
}

/// One step of experience of one ABS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// The state the move was made from (see [`StateSpace::index`]).
    pub state: usize,
    /// The action index taken.
    pub action: usize,
    /// The reward earned.
    pub reward: f64,
    /// The state reached.
    pub next_state: usize,
    /// A(s', t+1), the actions the ABS will choose from next (ignored when
    /// terminated).
    pub next_mask: ActionMask,
    /// s' is terminal (the ABS landed): no bootstrap.
    pub terminated: bool,
}

/// A Q-table over S states x A actions, flat: `q[state * A + action]`
/// (S = M^2 L places, or places x (T + 1) with `state = "cell-time"`; see
/// [`StateSpace`]; A = 4 moves with one level, 6 with several).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QTable {
    /// Number of states S.
    #[serde(alias = "cells")]
    pub states: usize,
    /// Actions per state, A.
    #[serde(default = "four")]
    pub actions: usize,
    /// The values, `states * actions`.
    pub q: Vec<f64>,
}

impl QTable {
    /// A table of four actions with every entry `q_init`.
    pub fn new(states: usize, q_init: f64) -> Self {
        Self::with_actions(states, ACTIONS, q_init)
    }

    /// A table of `actions` actions with every entry `q_init`.
    pub fn with_actions(states: usize, actions: usize, q_init: f64) -> Self {
        Self { states, actions, q: vec![q_init; states * actions] }
    }

    /// The values of a state, one per action.
    #[inline]
    pub fn row(&self, state: usize) -> &[f64] {
        &self.q[state * self.actions..(state + 1) * self.actions]
    }

    /// max over `mask` of Q(state, .); 0 for an empty mask.
    #[inline]
    pub fn max_value(&self, state: usize, mask: ActionMask) -> f64 {
        let row = self.row(state);
        let mut best = f64::NEG_INFINITY;
        for a in mask.iter() {
            best = best.max(row[a]);
        }
        if best == f64::NEG_INFINITY { 0.0 } else { best }
    }

    /// The greedy action over `mask` (non-empty), ties broken uniformly at
    /// random with `rng`.
    #[inline]
    pub fn greedy<R: Rng + ?Sized>(&self, state: usize, mask: ActionMask, rng: &mut R) -> usize {
        debug_assert!(!mask.is_empty());
        let row = self.row(state);
        let mut best = f64::NEG_INFINITY;
        let mut ties = ActionMask::NONE;
        for a in mask.iter() {
            let v = row[a];
            if v > best {
                best = v;
                ties = ActionMask::NONE;
                ties.insert(a);
            } else if v == best {
                ties.insert(a);
            }
        }
        let n = ties.count();
        if n == 1 { ties.nth(0) } else { ties.nth(below(rng, n) as usize) }
    }

    /// Epsilon-greedy over `mask` (non-empty).
    #[inline]
    pub fn select<R: Rng + ?Sized>(&self, state: usize, mask: ActionMask, epsilon: f64, rng: &mut R) -> usize {
        if epsilon > 0.0 && unit_f64(rng) < epsilon {
            mask.nth(below(rng, mask.count()) as usize)
        } else {
            self.greedy(state, mask, rng)
        }
    }

    /// The Q-learning update; returns the TD error.
    #[inline]
    pub fn update(&mut self, tr: &Transition, alpha: f64, gamma: f64) -> f64 {
        let target =
            if tr.terminated { tr.reward } else { tr.reward + gamma * self.max_value(tr.next_state, tr.next_mask) };
        let q = &mut self.q[tr.state * self.actions + tr.action];
        let td = target - *q;
        *q += alpha * td;
        td
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Stream, stream_rng};

    #[test]
    fn update_by_hand() {
        let mut q = QTable::new(4, 0.0);
        q.q[2 * 4 + 1] = 10.0; // Q(2, left)
        q.q[2 * 4 + 3] = 50.0; // Q(2, backward), not allowed below
        let mut mask = ActionMask::NONE;
        mask.insert(0);
        mask.insert(1);
        let tr = Transition { state: 0, action: 0, reward: 5.0, next_state: 2, next_mask: mask, terminated: false };
        // target = 5 + 0.9 * 10 = 14; Q = 0 + 0.1 * 14 = 1.4 (not 0.9 * 50).
        let td = q.update(&tr, 0.1, 0.9);
        assert_eq!(td, 14.0);
        assert!((q.q[0] - 1.4).abs() < 1e-15);
    }

    #[test]
    fn cell_time_states_by_hand() {
        let s = StateSpace { kind: StateKind::CellTime, cells: 900, steps: 100, sight_radius_m: 500.0 };
        let o = &Seen::NOTHING;
        assert_eq!(s.count(), 900 * 101);
        assert_eq!(s.index(5, 0, o), 5);
        assert_eq!(s.index(5, 3, o), 3 * 900 + 5);
        let c = StateSpace { kind: StateKind::Cell, ..s };
        assert_eq!((c.count(), c.index(5, 3, o)), (900, 5));
        // An update in the cell-time space bootstraps from the next state's
        // own row (cell 7 at time 4), over its mask, not from time 3's row.
        let mut q = QTable::new(s.count(), 0.0);
        q.q[s.index(7, 4, o) * 4 + 2] = 10.0;
        q.q[s.index(7, 3, o) * 4 + 2] = 99.0;
        let tr = Transition {
            state: s.index(6, 3, o),
            action: 0,
            reward: 1.0,
            next_state: s.index(7, 4, o),
            next_mask: ActionMask(0b0100),
            terminated: false,
        };
        q.update(&tr, 0.5, 0.9);
        assert!((q.q[s.index(6, 3, o) * 4] - 0.5 * (1.0 + 9.0)).abs() < 1e-12);
    }

    #[test]
    fn optimistic_values_by_hand() {
        // q_init = 5000 everywhere: a terminal move learns r alone, a
        // non-terminal one bootstraps from the allowed actions only.
        let mut q = QTable::new(3, 5000.0);
        q.q[2 * 4 + 1] = 7000.0; // Q(2, left): not allowed below
        let tr = Transition {
            state: 0,
            action: 1,
            reward: 100.0,
            next_state: 1,
            next_mask: ActionMask::NONE,
            terminated: true,
        };
        q.update(&tr, 0.5, 0.9);
        assert_eq!(q.q[1], 5000.0 + 0.5 * (100.0 - 5000.0));
        let tr = Transition {
            state: 0,
            action: 2,
            reward: 100.0,
            next_state: 2,
            next_mask: ActionMask(0b0001),
            terminated: false,
        };
        q.update(&tr, 0.5, 0.9);
        assert_eq!(q.q[2], 5000.0 + 0.5 * (100.0 + 0.9 * 5000.0 - 5000.0));
        // The greedy choice never leaves the mask, however high a masked value.
        let mut rng = stream_rng(4, Stream::Planner, &[]);
        assert_eq!(q.greedy(2, ActionMask(0b0101), &mut rng) % 2, 0);
    }

    #[test]
    fn schedules_by_hand() {
        use crate::agent::schedule::Schedule;
        assert_eq!(Schedule::Constant.at(0.1, 0.01, 7, 10), 0.1);
        assert_eq!(Schedule::Linear.at(0.1, 0.0, 0, 11), 0.1);
        assert!((Schedule::Linear.at(0.1, 0.0, 5, 11) - 0.05).abs() < 1e-15);
        assert!((Schedule::Linear.at(0.1, 0.0, 10, 11)).abs() < 1e-15);
        assert!((Schedule::Exponential.at(0.1, 0.001, 5, 11) - 0.01).abs() < 1e-15);
    }

    #[test]
    fn terminal_does_not_bootstrap() {
        let mut q = QTable::new(2, 0.0);
        q.q[4..8].fill(100.0);
        let tr = Transition {
            state: 0,
            action: 2,
            reward: -3.0,
            next_state: 1,
            next_mask: ActionMask(0b1111),
            terminated: true,
        };
        q.update(&tr, 0.5, 0.9);
        assert_eq!(q.q[2], -1.5);
    }

    #[test]
    fn greedy_respects_mask_and_breaks_ties_at_random() {
        let mut q = QTable::new(1, 0.0);
        q.q[3] = 9.0; // best, but masked out
        let mask = ActionMask(0b0011);
        let mut rng = stream_rng(1, Stream::Planner, &[]);
        let mut seen = [0; 4];
        for _ in 0..1000 {
            seen[q.greedy(0, mask, &mut rng)] += 1;
        }
        assert_eq!(seen[2] + seen[3], 0);
        assert!(seen[0] > 400 && seen[1] > 400, "{seen:?}");
    }

    #[test]
    fn epsilon_draws_stay_in_the_mask() {
        let q = QTable::new(1, 0.0);
        let mask = ActionMask(0b1010);
        let mut rng = stream_rng(2, Stream::Planner, &[]);
        for _ in 0..1000 {
            assert!(mask.contains(q.select(0, mask, 1.0, &mut rng)));
        }
    }
}
