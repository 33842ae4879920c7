//! The channel models, **one line each** in [`MODELS`]: the `[channel]
//! model` values. Each is a [`ChannelEntry`] that owns its name, a line
//! about it, its own `[channel]` keys, their checks and how the model is
//! built. A model written outside the library is a type implementing
//! [`ChannelModel`] with its keys as [`Params`], added by one call of
//! [`register`] before its config is read; its keys are then `[channel]`
//! keys.
//!
//! The built-in models' keys are declared fields of `[channel]`
//! ([`crate::config::ChannelConfig`], where a file has always read them);
//! each entry names the ones it reads, and a key that only another model
//! reads must keep its default.

use std::sync::Arc;

use super::Channel;
use crate::config::{ChannelConfig, Config, Section};
use crate::error::ConfigError;
use crate::registry::{self, Component, Params, RegisterError, Registry};

/// Every channel model: the built-in ones in the order of the docs, then
/// those [`register`]ed.
pub static MODELS: Registry<dyn ChannelEntry> = Registry::new(
    "a channel model",
    "channel",
    &[&super::al_hourani::MODEL, &super::tr36777::UMA, &super::tr36777::UMI, &super::tr36777::RMA, &super::map::MODEL],
);

/// A registered channel model, as the config and the scenario see it.
pub trait ChannelEntry: Component {
    /// Checks its keys (and what it needs of other sections) and builds
    /// the model of `c`.
    fn build(&self, c: &Config) -> Result<Arc<dyn Channel>, ConfigError>;
}

impl std::fmt::Debug for dyn ChannelEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ChannelEntry({})", self.name())
    }
}

/// A channel model written as a type: its `[channel] model` value, its own
/// keys and how it is built from them.
pub trait ChannelModel: Channel + Sized + 'static {
    /// The `[channel] model` value.
    const NAME: &'static str;
    /// What it is, in a few words.
    const ABOUT: &'static str;
    /// Its own `[channel]` keys ([`crate::registry::NoParams`] for none).
    type Params: Params;

    /// The model from its keys (already checked by [`Params::check`]); `c`
    /// for what it needs of other sections (the carrier, the heights). An
    /// error names the key and the value.
    fn new(params: &Self::Params, c: &Config) -> Result<Self, ConfigError>;
}

crate::register_type!(ChannelModel, "channel");

impl<M: ChannelModel> ChannelEntry for Register<M> {
    fn build(&self, c: &Config) -> Result<Arc<dyn Channel>, ConfigError> {
        let p = registry::params::<M::Params>("channel", &c.channel.models.0)?;
        p.check()?;
        Ok(Arc::new(M::new(&p, c)?))
    }
}

/// Registers the channel model `M` written outside the library: from then
/// on `[channel] model = M::NAME` builds it and its keys are `[channel]`
/// keys. Registering the same model again is a no-op.
pub fn register<M: ChannelModel>() -> Result<(), RegisterError> {
    MODELS.register(|| Box::new(Register::<M>::NEW), ChannelConfig::KEYS)
}

/// What builds a built-in model.
pub type Build = fn(&Config) -> Result<Arc<dyn Channel>, ConfigError>;

/// A built-in model: its name, its line, the `[channel]` fields it reads
/// and the function that checks them and builds it.
pub type BuiltinModel = registry::Builtin<Build>;

/// The built-in model `name` reading the `[channel]` fields `own`.
pub(super) const fn builtin(
    name: &'static str,
    about: &'static str,
    own: &'static [&'static str],
    build: Build,
) -> BuiltinModel {
    registry::Builtin::new(name, about, ChannelConfig::KEYS, own, build)
}

impl ChannelEntry for BuiltinModel {
    fn build(&self, c: &Config) -> Result<Arc<dyn Channel>, ConfigError> {
        (self.build)(c)
    }
}

/// The models as components, for their keys in `[channel]`.
pub enum Models {}

impl registry::Kind for Models {
    fn components() -> Vec<&'static dyn Component> {
        MODELS.all().into_iter().map(|m| m as &dyn Component).collect()
    }
}
