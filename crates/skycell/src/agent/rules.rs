//! The update rules, **one line each** in [`RULES`]; a rule written outside
//! the library is added by one call of [`register`] before its config is
//! read. Each line is [`Register`] of a type implementing
//! [`UpdateRule`]: the `[learning] update` value, the rule's own keys, their
//! checks, the memory estimate and the saved state all come from that type.

use super::QTable;
use super::double_q::DoubleQ;
use super::learner::{DynRule, LearnerSpec, RuleParams, UpdateRule};
use super::model::ModelBased;
use super::nstep::NStep;
use super::one_step::OneStep;
use crate::config::Section;
use crate::error::ConfigError;
pub use crate::registry::RegisterError;
use crate::registry::{self, Component, Registry};

/// Every update rule: the built-in ones, one line each in the order of the
/// docs, then those [`register`]ed.
pub static RULES: Registry<dyn RuleEntry> = Registry::new(
    "an update rule",
    "learning",
    &[&Register::<OneStep>::NEW, &Register::<DoubleQ>::NEW, &Register::<NStep>::NEW, &Register::<ModelBased>::NEW],
);

/// The names earlier checkpoints saved the built-in rules' states under.
const SAVED_AS: &[(&str, &str)] = &[("Q", "q"), ("DoubleQ", "double-q"), ("NStep", "n-step"), ("Model", "model")];

/// A registered update rule, as the config, the trainer and checkpoints
/// see it ([`Register`] implements it for every [`UpdateRule`]).
pub trait RuleEntry: Component {
    /// Checks its keys in `spec` (always), and what it needs of the other
    /// keys when it is the rule `spec` chooses.
    fn check(&self, spec: &LearnerSpec) -> Result<(), ConfigError>;
    /// A fresh state for an ABS whose acting table starts as `start`.
    ///
    /// # Panics
    /// If its keys do not parse ([`RuleEntry::check`] first).
    fn build(&self, spec: &LearnerSpec, start: &QTable) -> Box<dyn DynRule>;
    /// The memory the rule keeps per ABS beyond an acting table of
    /// `table_bytes` (what it is, bytes).
    fn memory(&self, spec: &LearnerSpec, table_bytes: u64) -> Option<(String, u64)>;
    /// A state saved from [`DynRule::state`], read from `d`.
    fn restore(&self, d: &mut dyn erased_serde::Deserializer<'_>) -> Result<Box<dyn DynRule>, erased_serde::Error>;
}

impl std::fmt::Debug for dyn RuleEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RuleEntry({})", self.name())
    }
}

crate::register_type!(UpdateRule, "learning");

/// The parameters `P` from the `[learning]` keys `given` (defaults for the
/// keys not given; keys that are not `P`'s are ignored). An error names the
/// key and its value.
pub fn params<P: RuleParams>(given: &toml::Table) -> Result<P, ConfigError> {
    registry::params("learning", given)
}

impl<R: UpdateRule> RuleEntry for Register<R> {
    fn check(&self, spec: &LearnerSpec) -> Result<(), ConfigError> {
        let p = params::<R::Params>(&spec.keys)?;
        p.check()?;
        if spec.update == R::NAME { R::check(&p, spec) } else { Ok(()) }
    }
    fn build(&self, spec: &LearnerSpec, start: &QTable) -> Box<dyn DynRule> {
        let p = params::<R::Params>(&spec.keys).unwrap_or_else(|e| panic!("{e}"));
        Box::new(R::new(&p, spec, start))
    }
    fn memory(&self, spec: &LearnerSpec, table_bytes: u64) -> Option<(String, u64)> {
        R::memory(&params::<R::Params>(&spec.keys).ok()?, spec, table_bytes)
    }
    fn restore(&self, d: &mut dyn erased_serde::Deserializer<'_>) -> Result<Box<dyn DynRule>, erased_serde::Error> {
        Ok(Box::new(erased_serde::deserialize::<R>(d)?))
    }
}

/// Registers the update rule `R` written outside the library: from then on
/// `[learning] update = R::NAME` trains with it and its keys are `[learning]`
/// keys. Registering the same rule again is a no-op.
pub fn register<R: UpdateRule>() -> Result<(), RegisterError> {
    RULES.register(|| Box::new(Register::<R>::NEW), crate::config::LearningConfig::KEYS)
}

/// Every registered rule: the built-in ones, then those added.
pub fn all() -> Vec<&'static dyn RuleEntry> {
    RULES.all()
}

/// The names of every registered rule.
pub fn names() -> Vec<&'static str> {
    RULES.names()
}

/// The registered rule called `name`.
pub fn find(name: &str) -> Option<&'static dyn RuleEntry> {
    RULES.find(name)
}

/// The rule a checkpoint's state saved as `name` belongs to (its name, or
/// the name earlier checkpoints used).
pub(crate) fn find_saved(name: &str) -> Option<&'static dyn RuleEntry> {
    let name = SAVED_AS.iter().find(|(old, _)| *old == name).map_or(name, |(_, new)| new);
    find(name)
}

/// Every registered rule's own keys with their documentation, in
/// registration order.
pub fn keys() -> Vec<(&'static str, &'static str)> {
    RULES.keys()
}

/// The rules as components, for their keys in `[learning]`.
pub enum Rules {}

impl registry::Kind for Rules {
    fn components() -> Vec<&'static dyn Component> {
        RULES.all().into_iter().map(|r| r as &dyn Component).collect()
    }
}
