//! The learner of one ABS: its acting Q-table (in [`crate::training::Trainer`]'s
//! `agents`) plus what `[learning] update` and `alpha_schedule = "visits"`
//! need.
//!
//! **The update rules are registered here, one line each** (the
//! `update_rules!` invocation below): the `[learning] update` value, the
//! rule's type (its own module, implementing [`UpdateRule`]) and its
//! documentation. The config's `Update` enum, the checkpoint's saved state
//! ([`Rule`]) and the dispatch all follow from that line.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::double_q::DoubleQ;
use super::model::{ModelBased, ModelMap};
use super::nstep::NStep;
use super::one_step::OneStep;
use super::schedule::Schedule;
use super::visits::Visits;
use super::{QTable, StateSpace, Transition};
use crate::geometry::ActionMask;

/// What an ABS knows of the world it flies in, beyond its own rewards: its
/// moves, its final cell and the allowed moves A(s, t). No channel, no
/// users, nothing of the other ABSs.
pub trait World {
    /// The ABS's start cell.
    fn start(&self) -> usize;
    /// The ABS's final cell (reaching it lands: terminal).
    fn end(&self) -> usize;
    /// The cell `action` leads to from `cell` (an allowed move).
    fn next(&self, cell: usize, action: usize) -> usize;
    /// A(s, t): the moves allowed at step `t` (1..=T) from `cell`.
    fn allowed(&self, cell: usize, t: usize) -> ActionMask;
}

/// An update rule: how one ABS learns from its own moves.
pub trait UpdateRule: Sized {
    /// The rule's state for an ABS whose acting table starts as `start`.
    fn new(spec: &LearnerSpec, start: &QTable) -> Self;

    /// Learns from one move. `rate(state, action)` is the learning rate of
    /// the entry an update changes (the 1/visits rate counts that visit);
    /// `episode_over`: the last step of the episode.
    fn learn<R: Rng + ?Sized>(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut impl FnMut(usize, usize) -> f64,
        gamma: f64,
        episode_over: bool,
        rng: &mut R,
    );

    /// Called after every training episode (`last`: the run's final one);
    /// a model-based rule plans its next flight into `q` here.
    fn end_episode(&mut self, q: &mut QTable, world: &dyn World, last: bool) {
        let _ = (q, world, last);
    }

    /// The memory the rule keeps per ABS beyond its acting table of
    /// `table_bytes` (what it is, bytes), for `skycell`'s estimate before
    /// a run; `None`: nothing more.
    fn memory(spec: &LearnerSpec, table_bytes: u64) -> Option<(String, u64)> {
        let _ = (spec, table_bytes);
        None
    }
}

/// Registers the update rules: each line `Variant(Type) = "name";` with its
/// doc comment gives the `[learning] update` value `"name"`, the saved state
/// `Rule::Variant(Type)` and the dispatch to `Type`'s [`UpdateRule`].
macro_rules! update_rules {
    ($( $(#[doc = $doc:literal])+ $variant:ident($ty:ty) = $name:literal; )+) => {
        /// `[learning] update`: how a move is learned from (the rules
        /// registered in [`crate::agent::learner`]).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
        pub enum Update {
            $( $(#[doc = $doc])+ #[serde(rename = $name)] $variant, )+
        }

        impl Update {
            /// Every rule, in registration order.
            pub const ALL: &'static [Update] = &[$(Update::$variant),+];

            /// The rule's `[learning] update` value.
            pub fn name(self) -> &'static str {
                match self {
                    $( Update::$variant => $name, )+
                }
            }

            /// The rule's own memory per ABS beyond the acting table
            /// ([`UpdateRule::memory`]).
            pub fn memory(self, spec: &LearnerSpec, table_bytes: u64) -> Option<(String, u64)> {
                match self {
                    $( Update::$variant => <$ty as UpdateRule>::memory(spec, table_bytes), )+
                }
            }
        }

        /// The update rule's own state (saved in checkpoints).
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub enum Rule {
            $( $(#[doc = $doc])+ $variant($ty), )+
        }

        impl Rule {
            fn new(spec: &LearnerSpec, start: &QTable) -> Self {
                match spec.update {
                    $( Update::$variant => Rule::$variant(<$ty as UpdateRule>::new(spec, start)), )+
                }
            }

            #[inline]
            fn learn<R: Rng + ?Sized>(
                &mut self,
                q: &mut QTable,
                tr: Transition,
                rate: &mut impl FnMut(usize, usize) -> f64,
                gamma: f64,
                episode_over: bool,
                rng: &mut R,
            ) {
                match self {
                    $( Rule::$variant(r) => r.learn(q, tr, rate, gamma, episode_over, rng), )+
                }
            }

            fn end_episode(&mut self, q: &mut QTable, world: &dyn World, last: bool) {
                match self {
                    $( Rule::$variant(r) => r.end_episode(q, world, last), )+
                }
            }
        }
    };
}

update_rules! {
    /// One-step Q-learning (the paper).
    Q(OneStep) = "q";
    /// Double Q-learning (two tables, act on their mean): no max bias under the fading noise.
    DoubleQ(DoubleQ) = "double-q";
    /// n-step Q-learning (`n_step` rewards, then bootstrap).
    NStep(NStep) = "n-step";
    /// Model-based with optimism: a learned reward map and a plan over (cell, step) each episode.
    Model(ModelBased) = "model";
}

/// What a learner is built from (`[learning]` keys).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnerSpec {
    /// The update rule.
    pub update: Update,
    /// n of the n-step rule.
    pub n_step: usize,
    /// The learning-rate schedule (`visits` needs a counter per entry).
    pub alpha_schedule: Schedule,
    /// The acting table's states.
    pub states: StateSpace,
    /// kappa of the model-based rule's optimism bonus.
    pub bonus: f64,
    /// The model-based rule's reward map.
    pub model_map: ModelMap,
    /// The model-based rule's weight floor of a new reward.
    pub model_forgetting: f64,
    /// The model-based rule's window, steps (`model_map = "cell-window"`).
    pub model_window: usize,
    /// The model-based rule's prior weight of a cell's mean in its windows.
    pub model_prior: f64,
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
    /// The learner of `spec` for an ABS whose acting table starts as
    /// `start`.
    pub fn new(spec: &LearnerSpec, start: &QTable) -> Self {
        let visits = (spec.alpha_schedule == Schedule::Visits).then(|| Visits::new(start.states, start.actions));
        Self { rule: Rule::new(spec, start), visits }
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
        self.rule.learn(q, tr, &mut rate, rates.gamma, episode_over, rng);
    }

    /// After every training episode (`last`: the run's final one).
    pub fn end_episode(&mut self, q: &mut QTable, world: &dyn World, last: bool) {
        self.rule.end_episode(q, world, last);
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
    use crate::geometry::ActionMask;
    use crate::rng::{Stream, stream_rng};

    fn tr(cell: usize, action: usize, reward: f64, next: usize, terminated: bool) -> Transition {
        Transition { state: cell, action, reward, next_state: next, next_mask: ActionMask(0b1111), terminated }
    }

    #[test]
    fn n_step_with_visits_rates_the_move_it_updates() {
        let spec = LearnerSpec {
            update: Update::NStep,
            n_step: 2,
            alpha_schedule: Schedule::Visits,
            states: crate::agent::StateSpace { kind: crate::agent::StateKind::Cell, cells: 3, steps: 10 },
            bonus: 1.0,
            model_map: ModelMap::Cell,
            model_forgetting: 0.0,
            model_window: 10,
            model_prior: 0.0,
        };
        let mut q = QTable::new(3, 0.0);
        let mut learner = Learner::new(&spec, &q);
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
