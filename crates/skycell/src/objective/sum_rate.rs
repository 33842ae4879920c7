//! `[eval] objective = "sum-rate"`: the users' expected sum-rate averaged
//! over the window (the paper's objective; docs/model.md 9).

use super::{Form, ObjectiveModel, Window};
use crate::config::Config;
use crate::error::ConfigError;
use crate::registry::NoParams;

/// The paper's objective, registered in [`super::OBJECTIVES`].
#[derive(Debug, Clone, Copy, Default)]
pub struct SumRate;

impl ObjectiveModel for SumRate {
    const NAME: &'static str = "sum-rate";
    const ABOUT: &'static str = "the users' expected sum-rate over the window (the paper)";
    const LABEL: &'static str = "avg sum-rate";
    const UNIT: &'static str = "bit/s/Hz";
    type Params = NoParams;

    fn form(_: &NoParams, _: &Config, _: Window) -> Result<Form, ConfigError> {
        Ok(Form::SumRate)
    }
}
