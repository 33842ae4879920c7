//! The energy models, **one line each** in [`MODELS`]: the `[energy]
//! model` values. Each is an [`EnergyEntry`] that owns its name, a line
//! about it, its own `[energy]` keys, their checks and how the model is
//! built. A model written outside the library is a type implementing
//! [`EnergyModelType`] with its keys as [`Params`](crate::registry::Params), added by one call of
//! [`register`] before its config is read; its keys are then `[energy]`
//! keys.
//!
//! The built-in model's keys are declared fields of `[energy]`
//! ([`crate::config::EnergyConfig`], where a file has always read them); a
//! key that only another model reads must keep its default.

crate::registry::model_kind! {
    kind: "an energy model",
    section: "energy",
    section_type: crate::config::EnergyConfig,
    field: energy,
    model: super::EnergyModel,
    entry: EnergyEntry,
    typed: EnergyModelType,
    builtin: [&super::rotary_wing::MODEL],
}
