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
        let visits = (l.alpha_schedule == Schedule::Visits).then(|| Visits::new(start.states));
        Self { rule, visits }
    }

    /// Learns from one move. `rates.alpha` is the episode's rate (or, with
    /// visits, the numerator of alpha / n); `episode_over`: the last step of
    /// the episode (n-step flushes its pending moves). With visit counts, the
    /// rate is that of the (state, action) the update changes: for n-step,
    /// the oldest pending move, not the newest.
    #[inline]
    pub fn learn<R: Rng + ?Sized>(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rates: Rates,
        episode_over: bool,
        rng: &mut R,
    ) {
        let visits = &mut self.visits;
        let mut rate = |state: usize, action: usize| match visits {
            Some(v) => v.rate(state, action, rates.alpha, rates.alpha_final),
            None => rates.alpha,
        };
        match &mut self.rule {
            Rule::Q => {
                q.update(&tr, rate(tr.state, tr.action), rates.gamma);
            }
            Rule::DoubleQ(d) => {
                d.update(q, &tr, rate(tr.state, tr.action), rates.gamma, rng);
            }
            Rule::NStep(b) => b.push(q, tr, &mut rate, rates.gamma, episode_over),
        }
    }
}

/// The step sizes of one episode's updates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rates {
    /// The episode's learning rate (the numerator of alpha / visits).
    pub alpha: f64,
    /// The floor of alpha / visits.
    pub alpha_final: f64,
    /// The discount factor.
    pub gamma: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LearningConfig;
    use crate::geometry::ActionMask;
    use crate::rng::{Stream, stream_rng};

    fn tr(cell: usize, action: usize, reward: f64, next: usize, terminated: bool) -> Transition {
        Transition { state: cell, action, reward, next_state: next, next_mask: ActionMask(0b1111), terminated }
    }

    #[test]
    fn n_step_with_visits_rates_the_move_it_updates() {
        let l = LearningConfig {
            update: Update::NStep,
            n_step: 2,
            alpha_schedule: Schedule::Visits,
            ..LearningConfig::default()
        };
        let mut q = QTable::new(3, 0.0);
        let mut learner = Learner::new(&l, &q);
        let rates = Rates { alpha: 1.0, alpha_final: 0.0, gamma: 0.5 };
        let mut rng = stream_rng(1, Stream::Planner, &[]);
        // Episode 1: X = (state 0, action 0) lands at once: Q(X) = 4, visits(X) = 1.
        learner.learn(&mut q, tr(0, 0, 4.0, 2, true), rates, true, &mut rng);
        assert_eq!(q.q[0], 4.0);
        // Episode 2: Y = (1, 1), first visit, then X again, landing.
        learner.learn(&mut q, tr(1, 1, 2.0, 0, false), rates, false, &mut rng);
        learner.learn(&mut q, tr(0, 0, 6.0, 2, true), rates, true, &mut rng);
        // Y's 2-step return is 2 + 0.5 * 6 = 5, learned at Y's own rate 1/1
        // (not X's 1/2, which would give 2.5); X: 4 + (1/2)(6 - 4) = 5.
        assert_eq!(q.q[4 + 1], 5.0);
        assert_eq!(q.q[0], 5.0);
        let v = learner.visits.as_ref().unwrap();
        assert_eq!((v.count(0, 0), v.count(1, 1)), (2, 1));
    }
}
