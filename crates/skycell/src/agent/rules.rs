//! The update rules, **one line each** in [`RULES`]; a rule written outside
//! the library is added by one call of [`register`] before its config is
//! read. Each line is [`Register`] of a type implementing
//! [`UpdateRule`]: the `[learning] update` value, the rule's own keys, their
//! checks, the memory estimate and the saved state all come from that type.

use std::marker::PhantomData;
use std::sync::RwLock;

use super::QTable;
use super::double_q::DoubleQ;
use super::learner::{DynRule, LearnerSpec, RuleParams, UpdateRule};
use super::model::ModelBased;
use super::nstep::NStep;
use super::one_step::OneStep;
use crate::config::{KeyDocs, Section};
use crate::error::ConfigError;

/// Every built-in update rule, in the order of the docs.
pub static RULES: &[&dyn RuleEntry] =
    &[&Register::<OneStep>::NEW, &Register::<DoubleQ>::NEW, &Register::<NStep>::NEW, &Register::<ModelBased>::NEW];

/// The names earlier checkpoints saved the built-in rules' states under.
const SAVED_AS: &[(&str, &str)] = &[("Q", "q"), ("DoubleQ", "double-q"), ("NStep", "n-step"), ("Model", "model")];

/// The rules registered from outside the library ([`register`]).
static ADDED: RwLock<Vec<&'static dyn RuleEntry>> = RwLock::new(Vec::new());

/// A registered update rule, as the config, the trainer and checkpoints
/// see it ([`Register`] implements it for every [`UpdateRule`]).
pub trait RuleEntry: Sync + Send {
    /// The `[learning] update` value.
    fn name(&self) -> &'static str;
    /// What it does, in a few words.
    fn about(&self) -> &'static str;
    /// Its own `[learning]` keys with their documentation.
    fn keys(&self) -> KeyDocs;
    /// Its keys' values in `given` (the defaults for those not given), in
    /// the order of [`RuleEntry::keys`].
    fn values(&self, given: &toml::Table) -> Result<Vec<(&'static str, toml::Value)>, ConfigError>;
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

/// The registration of the update rule `R`.
pub struct Register<R>(PhantomData<fn() -> R>);

impl<R> Register<R> {
    /// The registration (a constant, for [`RULES`]).
    pub const NEW: Self = Register(PhantomData);
}

/// The parameters `P` from the `[learning]` keys `given` (defaults for the
/// keys not given; keys that are not `P`'s are ignored). An error names the
/// key and its value.
pub fn params<P: RuleParams>(given: &toml::Table) -> Result<P, ConfigError> {
    let own = |keep: &dyn Fn(&str) -> bool| -> toml::Table {
        given.iter().filter(|(k, _)| keep(k)).map(|(k, v)| (k.clone(), v.clone())).collect()
    };
    let mine = own(&|k| P::KEYS.iter().any(|(key, _)| *key == k));
    match toml::Value::Table(mine.clone()).try_into::<P>() {
        Ok(p) => Ok(p),
        Err(e) => {
            // Name the key whose value alone does not parse.
            let culprit =
                mine.iter().find(|(k, _)| toml::Value::Table(own(&|x| x == k.as_str())).try_into::<P>().is_err());
            let (key, value) = culprit.map_or(("?".to_string(), String::new()), |(k, v)| (k.clone(), v.to_string()));
            Err(ConfigError::invalid(format!("[learning] {key}"), value, e.message().trim().to_string()))
        }
    }
}

impl<R: UpdateRule> RuleEntry for Register<R> {
    fn name(&self) -> &'static str {
        R::NAME
    }
    fn about(&self) -> &'static str {
        R::ABOUT
    }
    fn keys(&self) -> KeyDocs {
        <R::Params as Section>::KEYS
    }
    fn values(&self, given: &toml::Table) -> Result<Vec<(&'static str, toml::Value)>, ConfigError> {
        let table = toml::Table::try_from(params::<R::Params>(given)?).expect("a rule's keys serialise");
        Ok(self.keys().iter().filter_map(|(k, _)| table.get(*k).map(|v| (*k, v.clone()))).collect())
    }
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

/// Why [`register`] refused a rule.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RegisterError {
    /// Another rule answers to the name.
    #[error("an update rule `{0}` is already registered")]
    Name(&'static str),
    /// Another rule, or a common `[learning]` key, reads the key.
    #[error("the `[learning]` key `{key}` of rule `{rule}` is already a key of {owner}")]
    Key {
        /// The rule being registered.
        rule: &'static str,
        /// The key.
        key: &'static str,
        /// Who has it: the common keys or another rule.
        owner: String,
    },
}

/// Registers the update rule `R` written outside the library: from then on
/// `[learning] update = R::NAME` trains with it and its keys are `[learning]`
/// keys. Registering the same rule again is a no-op.
pub fn register<R: UpdateRule>() -> Result<(), RegisterError> {
    let mut added = ADDED.write().unwrap_or_else(|e| e.into_inner());
    let existing = RULES.iter().chain(added.iter()).find(|r| r.name() == R::NAME);
    if let Some(e) = existing {
        return if e.keys() == <R::Params as Section>::KEYS && e.about() == R::ABOUT {
            Ok(())
        } else {
            Err(RegisterError::Name(R::NAME))
        };
    }
    for (key, _) in <R::Params as Section>::KEYS {
        let common = crate::config::LearningConfig::KEYS.iter().any(|(k, _)| k == key);
        let other = RULES.iter().chain(added.iter()).find(|r| r.keys().iter().any(|(k, _)| k == key));
        let owner = match (common, other) {
            (true, _) => "[learning] itself".to_string(),
            (false, Some(r)) => format!("rule `{}`", r.name()),
            (false, None) => continue,
        };
        return Err(RegisterError::Key { rule: R::NAME, key, owner });
    }
    added.push(Box::leak(Box::new(Register::<R>::NEW)));
    Ok(())
}

/// Every registered rule: the built-in ones, then those added.
pub fn all() -> Vec<&'static dyn RuleEntry> {
    let added = ADDED.read().unwrap_or_else(|e| e.into_inner());
    RULES.iter().copied().chain(added.iter().copied()).collect()
}

/// The names of every registered rule.
pub fn names() -> Vec<&'static str> {
    all().iter().map(|r| r.name()).collect()
}

/// The registered rule called `name`.
pub fn find(name: &str) -> Option<&'static dyn RuleEntry> {
    all().into_iter().find(|r| r.name() == name)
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
    all().iter().flat_map(|r| r.keys().iter().copied()).collect()
}
