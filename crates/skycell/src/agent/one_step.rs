//! One-step Q-learning, the paper's update (Algorithm 1):
//! Q(s,a) += alpha (r + gamma max_{a' in A(s', t+1)} Q(s',a') - Q(s,a)), the
//! target r alone when s' is terminal ([`QTable::update`]). The ABS needs
//! nothing beyond its Q-table.

use serde::{Deserialize, Serialize};

use super::learner::{LearnerSpec, NoParams, StepSize, UpdateRule};
use super::{QTable, Transition};
use crate::rng::SimRng;

/// The paper's update: no state of its own.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OneStep;

impl UpdateRule for OneStep {
    const NAME: &'static str = "q";
    const ABOUT: &'static str = "one-step Q-learning, the paper's";
    type Params = NoParams;

    fn new(_: &NoParams, _spec: &LearnerSpec, _start: &QTable) -> Self {
        OneStep
    }

    #[inline]
    fn learn(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut StepSize<'_>,
        gamma: f64,
        _episode_over: bool,
        _rng: &mut SimRng,
    ) {
        q.update(&tr, rate.of(tr.state, tr.action), gamma);
    }
}
