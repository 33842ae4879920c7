//! The learner of one ABS: its acting Q-table (in [`crate::training::Trainer`]'s
//! `agents`) plus what `[learning] update` and `alpha_schedule = "visits"`
//! need. Each idea is its own module ([`super::double_q`],
//! [`super::nstep`], [`super::visits`]); this one only dispatches.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::double_q::DoubleQ;
use super::nstep::NStep;
use super::visits::Visits;
use super::{QTable, Transition};
use crate::config::{LearningConfig, Schedule, Update};

/// The update rule's own state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Rule {
    /// One-step Q-learning (the paper): no state.
    Q,
    /// Double Q-learning: the two tables.
    DoubleQ(DoubleQ),
    /// n-step Q-learning: the pending moves.
    NStep(NStep),
}

/// Everything an ABS learns with beyond its acting table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Learner {
    /// The update rule.
    pub rule: Rule,
    /// Visit counts, with `alpha_schedule = "visits"`.
    pub visits: Option<Visits>,
}

impl Learner {
    /// The learner of `[learning]` for an ABS whose acting table starts as
    /// `start`.
    pub fn new(l: &LearningConfig, start: &QTable) -> Self {
        let rule = match l.update {
            Update::Q => Rule::Q,
            Update::DoubleQ => Rule::DoubleQ(DoubleQ::new(start)),
            Update::NStep => Rule::NStep(NStep::new(l.n_step)),
        };
        let visits = (l.alpha_schedule == Schedule::Visits).then(|| Visits::new(start.cells));
        Self { rule, visits }
    }

    /// Learns from one move. `alpha` is the episode's rate (or, with visits,
    /// the numerator of alpha / n); `episode_over`: the last step of the
    /// episode (n-step flushes its pending moves).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn learn<R: Rng + ?Sized>(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        alpha: f64,
        alpha_final: f64,
        gamma: f64,
        episode_over: bool,
        rng: &mut R,
    ) {
        let a = match &mut self.visits {
            Some(v) => v.rate(tr.cell, tr.action, alpha, alpha_final),
            None => alpha,
        };
        match &mut self.rule {
            Rule::Q => {
                q.update(&tr, a, gamma);
            }
            Rule::DoubleQ(d) => {
                d.update(q, &tr, a, gamma, rng);
            }
            Rule::NStep(b) => b.push(q, tr, a, gamma, episode_over),
        }
    }
}
