//! `[eval] objective = "energy-efficiency"`: bits per joule (Zeng, Xu and
//! Zhang 2019; docs/model.md 12): the users' bits per Hz over the flight
//! over the propulsion energy of all ABSs, bit/Hz per kJ.

use super::{Form, ObjectiveModel, Window};
use crate::config::Config;
use crate::error::ConfigError;
use crate::registry::NoParams;

/// The energy efficiency, registered in [`super::OBJECTIVES`].
#[derive(Debug, Clone, Copy, Default)]
pub struct EnergyEfficiency;

impl ObjectiveModel for EnergyEfficiency {
    const NAME: &'static str = "energy-efficiency";
    const ABOUT: &'static str = "bits per joule: the users' bits per Hz over the flight / the propulsion energy";
    const LABEL: &'static str = "energy efficiency";
    const UNIT: &'static str = "bit/Hz per kJ";
    type Params = NoParams;

    /// R step_s bit/Hz over E / 1000 kJ.
    fn form(_: &NoParams, _: &Config, w: Window) -> Result<Form, ConfigError> {
        Ok(Form::Ratio { rate_unit: w.step_s, energy_unit: 1000.0 })
    }
}
