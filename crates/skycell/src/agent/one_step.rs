//! One-step Q-learning, the paper's update (Algorithm 1):
//! Q(s,a) += alpha (r + gamma max_{a' in A(s', t+1)} Q(s',a') - Q(s,a)), the
//! target r alone when s' is terminal ([`QTable::update`]). The ABS needs
//! nothing beyond its Q-table.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::learner::{LearnerSpec, UpdateRule};
use super::{QTable, Transition};

/// The paper's update: no state of its own.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OneStep;

impl UpdateRule for OneStep {
    fn new(_spec: &LearnerSpec, _start: &QTable) -> Self {
        OneStep
    }

    #[inline]
    fn learn<R: Rng + ?Sized>(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut impl FnMut(usize, usize) -> f64,
        gamma: f64,
        _episode_over: bool,
        _rng: &mut R,
    ) {
        q.update(&tr, rate(tr.state, tr.action), gamma);
    }
}
