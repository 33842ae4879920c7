//! n-step Q-learning: the target of a move is the discounted sum of the
//! next n rewards plus gamma^n max_{a in A(s_{t+n})} Q(s_{t+n}, a),
//! truncated at landing (no bootstrap) and at the end of the episode
//! (bootstrapping from the last state reached unless it is terminal). Rewards
//! reach the early moves of a 100-step flight n times faster than with
//! one-step updates. n = 1 is the paper's update. The ABS needs only its own
//! last n moves and rewards. (Uncorrected off-policy returns, as in n-step
//! DQN; with decaying epsilon the bias vanishes.)

use serde::{Deserialize, Serialize};

use super::learner::{LearnerSpec, RuleParams, StepSize, UpdateRule};
use super::{QTable, Transition};
use crate::error::ConfigError;
use crate::rng::SimRng;

crate::config::section! {
    /// The n-step rule's `[learning]` key.
    NStepParams {
        /// update = "n-step": n, the rewards summed before the bootstrap (1 = the paper's
        /// one-step update).
        n_step: usize = 3,
    }
}

impl RuleParams for NStepParams {
    fn check(&self) -> Result<(), ConfigError> {
        if !(1..=64).contains(&self.n_step) {
            return Err(ConfigError::invalid("[learning] n_step", self.n_step, "must be in 1..=64"));
        }
        Ok(())
    }
}

/// The last moves of one ABS not yet learned from (a ring of n). Saved
/// (checkpoints, between episodes, when nothing is pending) as n alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "Saved", into = "Saved")]
pub struct NStep {
    /// n.
    pub n: usize,
    /// The pending transitions, oldest at `head`.
    buf: Vec<Transition>,
    head: usize,
    len: usize,
}

/// What a checkpoint keeps of an [`NStep`].
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Saved {
    n: usize,
}

impl From<Saved> for NStep {
    fn from(s: Saved) -> Self {
        NStep::new(s.n)
    }
}

impl From<NStep> for Saved {
    fn from(b: NStep) -> Self {
        Saved { n: b.n }
    }
}

impl NStep {
    /// An empty buffer for n-step returns.
    pub fn new(n: usize) -> Self {
        let blank = Transition {
            state: 0,
            action: 0,
            reward: 0.0,
            next_state: 0,
            next_mask: crate::geometry::ActionMask::NONE,
            terminated: true,
        };
        Self { n: n.max(1), buf: vec![blank; n.max(1)], head: 0, len: 0 }
    }

    /// Learns the oldest pending move from the pending rewards and the
    /// newest move's next state, at the rate `rate(state, action)` gives
    /// for that oldest move.
    fn learn_oldest(&mut self, q: &mut QTable, rate: &mut impl FnMut(usize, usize) -> f64, gamma: f64) {
        let newest = &self.buf[(self.head + self.len - 1) % self.n];
        let mut g = if newest.terminated { 0.0 } else { q.max_value(newest.next_state, newest.next_mask) };
        for i in (0..self.len).rev() {
            g = self.buf[(self.head + i) % self.n].reward + gamma * g;
        }
        let oldest = self.buf[self.head];
        let alpha = rate(oldest.state, oldest.action);
        let v = &mut q.q[oldest.state * q.actions + oldest.action];
        *v += alpha * (g - *v);
        self.head = (self.head + 1) % self.n;
        self.len -= 1;
    }

    /// Adds a move; learns the move n steps back once n are pending, and
    /// every pending move when this one landed or `episode_over`. `rate`
    /// gives the learning rate of the (state, action) being updated.
    pub fn push(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut impl FnMut(usize, usize) -> f64,
        gamma: f64,
        episode_over: bool,
    ) {
        let slot = (self.head + self.len) % self.n;
        self.buf[slot] = tr;
        self.len += 1;
        if self.len == self.n {
            self.learn_oldest(q, rate, gamma);
        }
        if tr.terminated || episode_over {
            self.flush(q, rate, gamma);
        }
    }

    /// Learns every pending move (end of the episode).
    pub fn flush(&mut self, q: &mut QTable, rate: &mut impl FnMut(usize, usize) -> f64, gamma: f64) {
        while self.len > 0 {
            self.learn_oldest(q, rate, gamma);
        }
        self.head = 0;
    }

    /// Moves pending.
    pub fn pending(&self) -> usize {
        self.len
    }
}

impl UpdateRule for NStep {
    const NAME: &'static str = "n-step";
    const ABOUT: &'static str = "n_step rewards then bootstrap; needs the ABS's last n moves";
    type Params = NStepParams;

    fn new(p: &NStepParams, _spec: &LearnerSpec, _start: &QTable) -> Self {
        NStep::new(p.n_step)
    }

    #[inline]
    fn learn(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut StepSize<'_>,
        gamma: f64,
        episode_over: bool,
        _rng: &mut SimRng,
    ) {
        self.push(q, tr, &mut |s, a| rate.of(s, a), gamma, episode_over);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ActionMask;

    fn tr(cell: usize, action: usize, reward: f64, next: usize, mask: u16, terminated: bool) -> Transition {
        Transition { state: cell, action, reward, next_state: next, next_mask: ActionMask(mask), terminated }
    }

    #[test]
    fn two_step_returns_by_hand_with_mask_and_terminal() {
        let mut q = QTable::new(4, 0.0);
        q.q[2 * 4] = 8.0; // Q(2, 0), allowed below
        q.q[2 * 4 + 3] = 80.0; // Q(2, 3), masked: never bootstrapped from
        let mut b = NStep::new(2);
        b.push(&mut q, tr(0, 1, 1.0, 1, 0b1111, false), &mut |_, _| 1.0, 0.5, false);
        assert_eq!((b.pending(), q.q[1]), (1, 0.0));
        // Second move: Q(0, 1) = 1 + 0.5 * 2 + 0.25 * max_{a in {0}} Q(2, a) = 4.
        b.push(&mut q, tr(1, 2, 2.0, 2, 0b0001, false), &mut |_, _| 1.0, 0.5, false);
        assert_eq!(q.q[1], 4.0);
        // Landing: Q(1, 2) = 2 + 0.5 * 3 (no bootstrap), then Q(2, 0) = 3.
        b.push(&mut q, tr(2, 0, 3.0, 3, 0, true), &mut |_, _| 1.0, 0.5, false);
        assert_eq!(q.q[4 + 2], 3.5);
        assert_eq!(q.q[2 * 4], 3.0);
        assert_eq!(b.pending(), 0);
    }

    #[test]
    fn one_step_is_the_q_learning_update() {
        let mut q1 = QTable::new(3, 0.0);
        let mut q2 = q1.clone();
        q1.q[9] = 5.0;
        q2.q[9] = 5.0;
        let mut b = NStep::new(1);
        let t = tr(0, 0, 1.5, 2, 0b0010, false);
        b.push(&mut q1, t, &mut |_, _| 0.3, 0.9, false);
        q2.update(&t, 0.3, 0.9);
        assert_eq!(q1, q2);
    }

    #[test]
    fn episode_end_bootstraps_from_the_last_state() {
        let mut q = QTable::new(3, 0.0);
        q.q[2 * 4 + 1] = 10.0;
        let mut b = NStep::new(5);
        b.push(&mut q, tr(0, 0, 1.0, 1, 0b1111, false), &mut |_, _| 1.0, 0.5, false);
        b.push(&mut q, tr(1, 0, 1.0, 2, 0b0010, false), &mut |_, _| 1.0, 0.5, true);
        // Q(0, 0) = 1 + 0.5 (1 + 0.5 * 10) = 4; Q(1, 0) = 1 + 0.5 * 10 = 6.
        assert_eq!((q.q[0], q.q[4]), (4.0, 6.0));
    }
}
