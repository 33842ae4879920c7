//! Double Q-learning (van Hasselt 2010): two tables A and B; each update
//! picks one by a fair coin, chooses the best next action with it and values
//! that action with the other,
//! A(s,a) += alpha (r + gamma B(s', argmax_{a' in A(s', t+1)} A(s',a')) - A(s,a)),
//! which removes the max operator's upward bias under noisy rewards (here:
//! the fading). The ABS acts on, and its policy is, the mean (A + B) / 2,
//! kept in the learner's acting table. Needs nothing beyond the ABS's own
//! observations: twice the memory.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::learner::{LearnerSpec, NoParams, StepSize, UpdateRule};
use super::{QTable, Transition};
use crate::geometry::ActionMask;
use crate::rng::SimRng;

/// The two tables of one ABS.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoubleQ {
    /// Table A.
    pub a: QTable,
    /// Table B.
    pub b: QTable,
}

/// The first action of `mask` with the largest value in `row` (lowest index
/// on ties); None for an empty mask.
fn argmax(row: &[f64], mask: ActionMask) -> Option<usize> {
    let mut best: Option<usize> = None;
    for a in mask.iter() {
        if best.is_none_or(|b| row[a] > row[b]) {
            best = Some(a);
        }
    }
    best
}

impl DoubleQ {
    /// Both tables equal to the acting table's start.
    pub fn new(start: &QTable) -> Self {
        Self { a: start.clone(), b: start.clone() }
    }

    /// One update of table A (`update_a`) or B; writes the mean of the two
    /// into `acting`. Returns the TD error of the updated table.
    pub fn update_with(&mut self, acting: &mut QTable, tr: &Transition, alpha: f64, gamma: f64, update_a: bool) -> f64 {
        let (chooser, valuer) = if update_a { (&mut self.a, &self.b) } else { (&mut self.b, &self.a) };
        let target = if tr.terminated {
            tr.reward
        } else {
            match argmax(chooser.row(tr.next_state), tr.next_mask) {
                Some(a) => tr.reward + gamma * valuer.row(tr.next_state)[a],
                None => tr.reward,
            }
        };
        let i = tr.state * acting.actions + tr.action;
        let td = target - chooser.q[i];
        chooser.q[i] += alpha * td;
        acting.q[i] = 0.5 * (self.a.q[i] + self.b.q[i]);
        td
    }

    /// One update, the table chosen by a fair coin from `rng`.
    pub fn update<R: Rng + ?Sized>(
        &mut self,
        acting: &mut QTable,
        tr: &Transition,
        alpha: f64,
        gamma: f64,
        rng: &mut R,
    ) -> f64 {
        let coin = rng.next_u64() >> 63 == 1;
        self.update_with(acting, tr, alpha, gamma, coin)
    }
}

impl UpdateRule for DoubleQ {
    const NAME: &'static str = "double-q";
    const ABOUT: &'static str = "two tables, act on their mean: no max bias under the fading noise; twice the memory";
    type Params = NoParams;

    fn new(_: &NoParams, _spec: &LearnerSpec, start: &QTable) -> Self {
        DoubleQ::new(start)
    }

    fn memory(_: &NoParams, _spec: &LearnerSpec, table_bytes: u64) -> Option<(String, u64)> {
        Some(("double-q: two more tables".into(), 2 * table_bytes))
    }

    #[inline]
    fn learn(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut StepSize<'_>,
        gamma: f64,
        _episode_over: bool,
        rng: &mut SimRng,
    ) {
        self.update(q, &tr, rate.of(tr.state, tr.action), gamma, rng);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_q_by_hand_with_mask_and_terminal() {
        let start = QTable::new(3, 0.0);
        let mut acting = start.clone();
        let mut d = DoubleQ::new(&start);
        // In state 2, A prefers action 1 (allowed) over 3 (higher, masked).
        d.a.q[2 * 4 + 1] = 10.0;
        d.a.q[2 * 4 + 3] = 99.0;
        d.b.q[2 * 4 + 1] = 4.0;
        d.b.q[2 * 4 + 3] = 50.0;
        let mask = ActionMask(0b0011); // actions 0 and 1
        let tr = Transition { state: 0, action: 2, reward: 1.0, next_state: 2, next_mask: mask, terminated: false };
        // Update A: a* = argmax_A over {0, 1} = 1; target = 1 + 0.5 * B(2, 1) = 3.
        let td = d.update_with(&mut acting, &tr, 0.5, 0.5, true);
        assert_eq!(td, 3.0);
        assert_eq!(d.a.q[2], 1.5);
        assert_eq!(d.b.q[2], 0.0);
        assert_eq!(acting.q[2], 0.75);
        // Update B: a* = argmax_B over {0, 1} = 1; target = 1 + 0.5 * A(2, 1) = 6.
        d.update_with(&mut acting, &tr, 0.5, 0.5, false);
        assert_eq!(d.b.q[2], 3.0);
        assert_eq!(acting.q[2], 0.5 * (1.5 + 3.0));
        // Terminal: the reward alone, whatever the next state holds.
        let tr = Transition { state: 1, action: 0, reward: 7.0, next_state: 2, next_mask: mask, terminated: true };
        d.update_with(&mut acting, &tr, 1.0, 0.9, true);
        assert_eq!(d.a.q[4], 7.0);
        assert_eq!(acting.q[4], 3.5);
    }
}
