//! The learner of one ABS: its acting Q-table (in [`crate::training::Trainer`]'s
//! `agents`) plus what `[learning] update` and `alpha_schedule = "visits"`
//! need.
//!
//! An update rule is one type implementing [`UpdateRule`], with its own
//! `[learning]` keys ([`UpdateRule::Params`]), its checks and its memory
//! estimate; it is registered by one line in [`super::rules::RULES`] (or,
//! from outside the library, one call of [`super::rules::register`]).
//! The `[learning] update` values, the keys `skycell config` documents, the
//! checkpoint's saved state ([`Rule`]) and the dispatch all follow from
//! that line.

use std::any::Any;
use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::rules::{self, RuleEntry};
use super::schedule::Schedule;
use super::visits::Visits;
use super::{QTable, StateSpace, Transition};
use crate::error::ConfigError;
use crate::geometry::ActionMask;
use crate::rng::SimRng;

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

/// The `[learning]` keys an update rule reads beyond the common ones (the
/// registry's [`crate::registry::Params`]): a struct whose fields are the
/// keys, whose `Default` is their defaults and whose `Section::KEYS`
/// documents each. Keys of every registered rule are accepted in
/// `[learning]` and checked, whichever rule runs.
pub use crate::registry::{NoParams, Params as RuleParams};

/// An update rule: how one ABS learns from its own moves. Its value is the
/// rule's state for one ABS (saved in checkpoints, so it serialises).
pub trait UpdateRule: Clone + Debug + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static {
    /// The rule's `[learning] update` value.
    const NAME: &'static str;
    /// What it does, in a few words (the `update` key's documentation).
    const ABOUT: &'static str;
    /// Its own `[learning]` keys ([`NoParams`] for none).
    type Params: RuleParams;

    /// The rule's state for an ABS whose acting table starts as `start`.
    fn new(params: &Self::Params, spec: &LearnerSpec, start: &QTable) -> Self;

    /// Checks what the rule needs of the other keys when it is the one
    /// chosen (the common `[learning]` keys are in `spec`).
    fn check(params: &Self::Params, spec: &LearnerSpec) -> Result<(), ConfigError> {
        let _ = (params, spec);
        Ok(())
    }

    /// Learns from one move. `rate.of(state, action)` is the learning rate
    /// of the entry an update changes (the 1/visits rate counts that visit);
    /// `episode_over`: the last step of the episode.
    fn learn(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut StepSize<'_>,
        gamma: f64,
        episode_over: bool,
        rng: &mut SimRng,
    );

    /// Called after every training episode (`last`: the run's final one);
    /// a model-based rule plans its next flight into `q` here.
    fn end_episode(&mut self, q: &mut QTable, world: &dyn World, last: bool) {
        let _ = (q, world, last);
    }

    /// The memory the rule keeps per ABS beyond its acting table of
    /// `table_bytes` (what it is, bytes), for `skycell`'s estimate before
    /// a run; `None`: nothing more.
    fn memory(params: &Self::Params, spec: &LearnerSpec, table_bytes: u64) -> Option<(String, u64)> {
        let _ = (params, spec, table_bytes);
        None
    }
}

/// What a learner is built from (`[learning]` keys).
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerSpec {
    /// The update rule's `[learning] update` value.
    pub update: String,
    /// The update rules' own keys as given (see [`RuleParams`]).
    pub keys: toml::Table,
    /// The learning-rate schedule (`visits` needs a counter per entry).
    pub alpha_schedule: Schedule,
    /// The acting table's states.
    pub states: StateSpace,
}

impl LearnerSpec {
    /// The registered rule it names (`None`: no such rule).
    pub fn rule(&self) -> Option<&'static dyn RuleEntry> {
        rules::find(&self.update)
    }
}

/// A rule's state behind the registry: what [`Learner`] holds and a
/// checkpoint saves. Implemented for every [`UpdateRule`].
pub trait DynRule: Debug + Send + Sync {
    /// [`UpdateRule::learn`].
    fn learn(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut StepSize<'_>,
        gamma: f64,
        episode_over: bool,
        rng: &mut SimRng,
    );
    /// [`UpdateRule::end_episode`].
    fn end_episode(&mut self, q: &mut QTable, world: &dyn World, last: bool);
    /// The state to serialise (what a checkpoint holds), borrowed: a
    /// checkpoint streams it with no copy of the rule's tables.
    fn state(&self) -> &dyn erased_serde::Serialize;
    /// A copy.
    fn clone_box(&self) -> Box<dyn DynRule>;
    /// Whether `other` is the same rule in the same state.
    fn same(&self, other: &dyn DynRule) -> bool;
    /// The state as [`Any`], to read a rule's own fields.
    fn as_any(&self) -> &dyn Any;
}

impl<R: UpdateRule> DynRule for R {
    #[inline]
    fn learn(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut StepSize<'_>,
        gamma: f64,
        episode_over: bool,
        rng: &mut SimRng,
    ) {
        UpdateRule::learn(self, q, tr, rate, gamma, episode_over, rng);
    }
    fn end_episode(&mut self, q: &mut QTable, world: &dyn World, last: bool) {
        UpdateRule::end_episode(self, q, world, last);
    }
    fn state(&self) -> &dyn erased_serde::Serialize {
        self
    }
    fn clone_box(&self) -> Box<dyn DynRule> {
        Box::new(self.clone())
    }
    fn same(&self, other: &dyn DynRule) -> bool {
        other.as_any().downcast_ref::<R>() == Some(self)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The update rule's own state, with the rule it belongs to (saved in
/// checkpoints as `{"NAME": state}`).
#[derive(Debug)]
pub struct Rule {
    entry: &'static dyn RuleEntry,
    state: Box<dyn DynRule>,
}

impl Rule {
    /// The rule's `[learning] update` value.
    pub fn name(&self) -> &'static str {
        self.entry.name()
    }

    /// The state, if the rule is `R`.
    pub fn get<R: UpdateRule>(&self) -> Option<&R> {
        self.state.as_any().downcast_ref()
    }
}

impl Clone for Rule {
    fn clone(&self) -> Self {
        Rule { entry: self.entry, state: self.state.clone_box() }
    }
}

impl PartialEq for Rule {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name() && self.state.same(other.state.as_ref())
    }
}

impl Serialize for Rule {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(1))?;
        m.serialize_entry(self.name(), self.state.state())?;
        m.end()
    }
}

impl<'de> Deserialize<'de> for Rule {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(RuleVisitor)
    }
}

/// Reads `{"name": state}`, the state straight into its rule's type (no
/// copy of its tables).
struct RuleVisitor;

impl<'de> serde::de::Visitor<'de> for RuleVisitor {
    type Value = Rule;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a rule's state as one `{\"name\": state}` entry")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Rule, A::Error> {
        use serde::de::Error;
        let Some(name) = map.next_key::<String>()? else {
            return Err(A::Error::custom("a rule's state is one `{\"name\": state}` entry"));
        };
        let entry = rules::find_saved(&name).ok_or_else(|| {
            A::Error::custom(format!("unknown update rule `{name}` (registered: {})", rules::names().join(", ")))
        })?;
        let state = map.next_value_seed(Restore(entry))?;
        if map.next_key::<serde::de::IgnoredAny>()?.is_some() {
            return Err(A::Error::custom("a rule's state is one `{\"name\": state}` entry"));
        }
        Ok(Rule { entry, state })
    }
}

/// The state of `entry`'s rule.
struct Restore(&'static dyn RuleEntry);

impl<'de> serde::de::DeserializeSeed<'de> for Restore {
    type Value = Box<dyn DynRule>;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        use serde::de::Error;
        let mut erased = <dyn erased_serde::Deserializer>::erase(d);
        self.0.restore(&mut erased).map_err(|e| D::Error::custom(format!("the state of rule `{}`: {e}", self.0.name())))
    }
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
    ///
    /// # Panics
    /// If `spec` names no registered rule (a validated config always does).
    pub fn new(spec: &LearnerSpec, start: &QTable) -> Self {
        let entry = spec.rule().unwrap_or_else(|| panic!("no update rule `{}` is registered", spec.update));
        let visits = (spec.alpha_schedule == Schedule::Visits).then(|| Visits::new(start.states, start.actions));
        Self { rule: Rule { entry, state: entry.build(spec, start) }, visits }
    }

    /// Learns from one move. `rates.alpha` is the episode's rate (or, with
    /// visits, the numerator of alpha / n); `episode_over`: the last step of
    /// the episode (n-step flushes its pending moves). With visit counts, the
    /// rate is that of the (state, action) the update changes: for n-step,
    /// the oldest pending move, not the newest.
    #[inline]
    pub fn learn(&mut self, q: &mut QTable, tr: Transition, rates: Rates, episode_over: bool, rng: &mut SimRng) {
        let mut rate = StepSize { alpha: rates.alpha, alpha_final: rates.alpha_final, visits: self.visits.as_mut() };
        self.rule.state.learn(q, tr, &mut rate, rates.gamma, episode_over, rng);
    }

    /// After every training episode (`last`: the run's final one).
    pub fn end_episode(&mut self, q: &mut QTable, world: &dyn World, last: bool) {
        self.rule.state.end_episode(q, world, last);
    }
}

/// The learning rate of the entries an update changes: the episode's
/// alpha, or with `alpha_schedule = "visits"` alpha / visits of the entry
/// (floored at alpha_final; each call counts a visit).
#[derive(Debug)]
pub struct StepSize<'a> {
    alpha: f64,
    alpha_final: f64,
    visits: Option<&'a mut Visits>,
}

impl StepSize<'_> {
    /// The rate `alpha` for every entry.
    pub fn constant(alpha: f64) -> StepSize<'static> {
        StepSize { alpha, alpha_final: alpha, visits: None }
    }

    /// The rate of the update of (`state`, `action`).
    #[inline]
    pub fn of(&mut self, state: usize, action: usize) -> f64 {
        match &mut self.visits {
            Some(v) => v.rate(state, action, self.alpha, self.alpha_final),
            None => self.alpha,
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
    use crate::geometry::ActionMask;
    use crate::rng::{Stream, stream_rng};

    fn tr(cell: usize, action: usize, reward: f64, next: usize, terminated: bool) -> Transition {
        Transition { state: cell, action, reward, next_state: next, next_mask: ActionMask(0b1111), terminated }
    }

    #[test]
    fn n_step_with_visits_rates_the_move_it_updates() {
        let spec = LearnerSpec {
            update: "n-step".into(),
            keys: toml::toml! { n_step = 2 },
            alpha_schedule: Schedule::Visits,
            states: crate::agent::StateSpace {
                kind: crate::agent::StateKind::Cell,
                cells: 3,
                steps: 10,
                sight_radius_m: 500.0,
            },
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

    #[test]
    fn a_rule_state_saved_under_its_earlier_name_reads_back() {
        let mut spec = LearnerSpec {
            update: "q".into(),
            keys: toml::Table::new(),
            alpha_schedule: Schedule::Constant,
            states: crate::agent::StateSpace {
                kind: crate::agent::StateKind::CellTime,
                cells: 3,
                steps: 10,
                sight_radius_m: 500.0,
            },
        };
        let q = QTable::new(33, 0.0);
        for (name, old) in [("q", "Q"), ("double-q", "DoubleQ"), ("n-step", "NStep"), ("model", "Model")] {
            spec.update = name.into();
            let learner = Learner::new(&spec, &q);
            let json = serde_json::to_string(&learner).unwrap();
            assert!(json.starts_with(&format!("{{\"rule\":{{\"{name}\":")), "{json}");
            let earlier = json.replacen(&format!("\"{name}\""), &format!("\"{old}\""), 1);
            let back: Learner = serde_json::from_str(&earlier).unwrap();
            assert_eq!((back.rule.name(), &back), (name, &learner));
        }
        let e = serde_json::from_str::<Learner>(r#"{"rule":{"sarsa":null},"visits":null}"#).unwrap_err().to_string();
        assert!(e.contains("unknown update rule `sarsa`"), "{e}");
    }
}
