//! The mobility models, **one line each** in [`MODELS`]: the `[users]
//! mobility` values. Each is a [`MobilityEntry`] that owns its name, a line
//! about it, its own `[users]` keys, their checks and how it is built. A
//! model written outside the library is a type implementing
//! [`MobilityModel`] with its keys as [`Params`], added by one call of
//! [`register`] before its config is read; its keys are then `[users]`
//! keys.
//!
//! The built-in models' keys are declared fields of `[users]`
//! ([`crate::config::UsersConfig`]); each entry names the ones it reads.
//! Every model's keys are checked whatever model is selected: a value the
//! docs refuse is refused even where it is not read.

use std::sync::Arc;

use super::UserMotion;
use super::trace::Trace;
use crate::config::{Config, Section, UsersConfig};
use crate::error::ConfigError;
use crate::registry::{self, Component, Params, RegisterError, Registry};

/// The `[users] mobility` value of users who stand still.
pub const STATIC: &str = "static";

/// Every mobility model: the built-in ones in the order of the docs, then
/// those [`register`]ed.
pub static MODELS: Registry<dyn MobilityEntry> = Registry::new(
    "a mobility model",
    "users",
    &[
        &STILL,
        &super::random_waypoint::MODEL,
        &super::random_walk::MODEL,
        &super::gauss_markov::MODEL,
        &super::trace::MODEL,
    ],
);

/// What a mobility model makes of the users.
#[derive(Debug, Clone)]
pub enum Moving {
    /// They stand still.
    Still,
    /// They move by a generated model, new paths drawn from the flight's
    /// stream.
    Model(Arc<dyn UserMotion>),
    /// They follow recorded flights (which bring their own users).
    Trace(Arc<Trace>),
}

/// A registered mobility model, as the config and the scenario see it.
pub trait MobilityEntry: Component {
    /// Checks its keys (called for every model, whichever is chosen).
    fn check(&self, c: &Config) -> Result<(), ConfigError>;
    /// Builds the model of `c` (its keys already checked).
    fn build(&self, c: &Config) -> Result<Moving, ConfigError>;
}

impl std::fmt::Debug for dyn MobilityEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MobilityEntry({})", self.name())
    }
}

/// A mobility model written as a type: its `[users] mobility` value, its
/// own keys and how it is built from them.
pub trait MobilityModel: UserMotion + Sized + 'static {
    /// The `[users] mobility` value.
    const NAME: &'static str;
    /// What it is, in a few words.
    const ABOUT: &'static str;
    /// Its own `[users]` keys ([`crate::registry::NoParams`] for none).
    type Params: Params;

    /// The model from its keys (already checked by [`Params::check`]).
    fn new(params: &Self::Params, c: &Config) -> Result<Self, ConfigError>;
}

crate::register_type!(MobilityModel, "users");

impl<M: MobilityModel> MobilityEntry for Register<M> {
    fn check(&self, c: &Config) -> Result<(), ConfigError> {
        registry::params::<M::Params>("users", &c.users.models.0)?.check()
    }
    fn build(&self, c: &Config) -> Result<Moving, ConfigError> {
        let p = registry::params::<M::Params>("users", &c.users.models.0)?;
        Ok(Moving::Model(Arc::new(M::new(&p, c)?)))
    }
}

/// Registers the mobility model `M` written outside the library: from
/// then on `[users] mobility = M::NAME` moves the users by it and its keys
/// are `[users]` keys. Registering the same model again is a no-op.
pub fn register<M: MobilityModel>() -> Result<(), RegisterError> {
    MODELS.register(|| Box::new(Register::<M>::NEW), UsersConfig::KEYS)
}

/// What checks and builds a built-in model.
#[derive(Debug, Clone, Copy)]
pub struct Build {
    /// Checks its keys.
    pub check: fn(&UsersConfig) -> Result<(), ConfigError>,
    /// Builds it.
    pub build: fn(&Config) -> Result<Moving, ConfigError>,
}

/// A built-in model: its name, its line, the `[users]` fields it reads and
/// what checks and builds it.
pub type BuiltinModel = registry::Builtin<Build>;

/// The built-in model `name` reading the `[users]` fields `own`.
pub(super) const fn builtin(
    name: &'static str,
    about: &'static str,
    own: &'static [&'static str],
    build: Build,
) -> BuiltinModel {
    registry::Builtin::new(name, about, UsersConfig::KEYS, own, build)
}

impl MobilityEntry for BuiltinModel {
    fn check(&self, c: &Config) -> Result<(), ConfigError> {
        (self.build.check)(&c.users)
    }
    fn build(&self, c: &Config) -> Result<Moving, ConfigError> {
        (self.build.build)(c)
    }
}

/// `[users] mobility = "static"`: the paper's users.
static STILL: BuiltinModel =
    builtin(STATIC, "they stand still (the paper)", &[], Build { check: |_| Ok(()), build: |_| Ok(Moving::Still) });

/// The models as components, for their keys in `[users]`.
pub enum Models {}

impl registry::Kind for Models {
    fn components() -> Vec<&'static dyn Component> {
        MODELS.all().into_iter().map(|m| m as &dyn Component).collect()
    }
}
