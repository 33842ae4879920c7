//! The channel models, **one line each** in [`MODELS`]: the `[channel]
//! model` values. Each is a [`ChannelEntry`] that owns its name, a line
//! about it, its own `[channel]` keys, their checks and how the model is
//! built. A model written outside the library is a type implementing
//! [`ChannelModel`] with its keys as [`Params`](crate::registry::Params), added by one call of
//! [`register`] before its config is read; its keys are then `[channel]`
//! keys.
//!
//! The built-in models' keys are declared fields of `[channel]`
//! ([`crate::config::ChannelConfig`], where a file has always read them);
//! each entry names the ones it reads, and a key that only another model
//! reads must keep its default.

crate::registry::model_kind! {
    kind: "a channel model",
    section: "channel",
    section_type: crate::config::ChannelConfig,
    field: channel,
    model: super::Channel,
    entry: ChannelEntry,
    typed: ChannelModel,
    builtin: [&super::al_hourani::MODEL, &super::tr36777::UMA, &super::tr36777::UMI, &super::tr36777::RMA, &super::map::MODEL],
}
