//! Objectives, **one line each** in [`OBJECTIVES`]: the `[eval] objective`
//! values, what the optimum maximises and `compare` ranks its methods by.
//!
//! An objective is a function of a flight's two totals: R, the users'
//! expected sum-rates summed over the window (bit/s/Hz), and E, the
//! propulsion energy of all ABSs (J). It takes one of the [`Form`]s the
//! exact DP maximises: the rates (the paper's), the rates less a price on
//! the energy (the DP with the energy priced, exact in one solve), or their
//! ratio (Dinkelbach's method over the priced DP). Each objective owns its
//! name, a line about it, its own `[eval]` keys with their checks, what its
//! values are called in compare's table, and its form.
//!
//! An objective written outside the library is a type implementing
//! [`ObjectiveModel`], added by one call of [`register`] before its config
//! is read; its keys are then `[eval]` keys.

mod energy_efficiency;
mod sum_rate;

pub use energy_efficiency::EnergyEfficiency;
pub use sum_rate::SumRate;

use serde::{Deserialize, Serialize};

use crate::config::{Config, EvalConfig, Section};
use crate::error::ConfigError;
use crate::registry::{self, Component, Params, RegisterError, Registry};

/// Every objective: the built-in ones in the order of the docs, then those
/// [`register`]ed.
pub static OBJECTIVES: Registry<dyn ObjectiveEntry> =
    Registry::new("an objective", "eval", &[&Register::<SumRate>::NEW, &Register::<EnergyEfficiency>::NEW]);

/// The `[eval] objective` value of the paper's objective.
pub const SUM_RATE: &str = SumRate::NAME;

/// How an objective's value follows from a flight's totals R (the expected
/// sum-rates summed over the window, bit/s/Hz) and E (the propulsion energy
/// of all ABSs, J): a form the exact DP maximises.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Form {
    /// R / T: the average sum-rate (the paper's objective).
    SumRate,
    /// scale (R - per_joule E): the DP with every move's energy priced at
    /// `per_joule` maximises it exactly.
    Net {
        /// The price of a joule, in bit/s/Hz of R (>= 0).
        per_joule: f64,
        /// The unit's factor (> 0).
        scale: f64,
    },
    /// (R rate_unit) / (E / energy_unit): Dinkelbach's method over the
    /// priced DP.
    Ratio {
        /// What R is multiplied by (> 0).
        rate_unit: f64,
        /// What E is divided by (> 0).
        energy_unit: f64,
    },
}

/// What a flight is worth under an objective, and what the value is called.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measure {
    /// The `[eval] objective` value.
    pub name: String,
    /// What its values are called in compare's table ("energy efficiency").
    pub label: String,
    /// Their unit ("bit/Hz per kJ").
    pub unit: String,
    /// Its form, with the scenario's window in its factors.
    pub form: Form,
    /// The window T, steps.
    pub steps: usize,
}

impl Measure {
    /// The paper's objective over a window of `steps`.
    pub fn sum_rate(steps: usize) -> Self {
        Measure {
            name: SUM_RATE.into(),
            label: "avg sum-rate".into(),
            unit: "bit/s/Hz".into(),
            form: Form::SumRate,
            steps,
        }
    }

    /// Whether it is the paper's objective (the average sum-rate).
    pub fn is_sum_rate(&self) -> bool {
        self.form == Form::SumRate
    }

    /// The value of a flight whose expected sum-rates total `rates` over
    /// the window and whose ABSs spend `joules`.
    pub fn value(&self, rates: f64, joules: f64) -> f64 {
        match self.form {
            Form::SumRate => rates / self.steps as f64,
            Form::Net { per_joule, scale } => scale * (rates - per_joule * joules),
            Form::Ratio { rate_unit, energy_unit } => rates * rate_unit / (joules / energy_unit),
        }
    }

    /// The value of `x`, a value of what the DP maximises for this form:
    /// R (the sum-rate), R - per_joule E (net) or R / E (ratio).
    pub fn of_dp(&self, x: f64) -> f64 {
        match self.form {
            Form::SumRate => x / self.steps as f64,
            Form::Net { scale, .. } => scale * x,
            Form::Ratio { rate_unit, energy_unit } => x * rate_unit * energy_unit,
        }
    }
}

/// What an objective's form may depend on beyond its own keys: the
/// scenario's window and step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// T, steps.
    pub steps: usize,
    /// The length of a step, s.
    pub step_s: f64,
}

/// A registered objective, as the config and the scenario see it.
pub trait ObjectiveEntry: Component {
    /// Checks its keys (and what it needs of other sections) and gives its
    /// measure over `window`.
    fn build(&self, c: &Config, window: Window) -> Result<Measure, ConfigError>;
}

impl std::fmt::Debug for dyn ObjectiveEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ObjectiveEntry({})", self.name())
    }
}

/// An objective written as a type: its `[eval] objective` value, its own
/// keys, what its values are called and its form.
pub trait ObjectiveModel: 'static {
    /// The `[eval] objective` value.
    const NAME: &'static str;
    /// What it is, in a few words.
    const ABOUT: &'static str;
    /// What its values are called in compare's table.
    const LABEL: &'static str;
    /// Their unit.
    const UNIT: &'static str;
    /// Its own `[eval]` keys ([`crate::registry::NoParams`] for none).
    type Params: Params;

    /// Its form from its keys (already checked by [`Params::check`]) over
    /// `window`; `c` for what it needs of other sections. An error names
    /// the key and the value.
    fn form(params: &Self::Params, c: &Config, window: Window) -> Result<Form, ConfigError>;
}

crate::register_type!(ObjectiveModel, "eval");

impl<O: ObjectiveModel> ObjectiveEntry for Register<O> {
    fn build(&self, c: &Config, window: Window) -> Result<Measure, ConfigError> {
        let p = registry::params::<O::Params>("eval", &c.eval.objectives.0)?;
        p.check()?;
        let form = O::form(&p, c, window)?;
        if form != Form::SumRate {
            priced_reach(c, O::NAME)?;
        }
        Ok(Measure { name: O::NAME.into(), label: O::LABEL.into(), unit: O::UNIT.into(), form, steps: window.steps })
    }
}

/// What the priced DP covers, which an objective that prices the energy
/// needs: at most 2 ABSs, users who stand still, no battery with several
/// levels.
fn priced_reach(c: &Config, name: &str) -> Result<(), ConfigError> {
    let refuse = |rule: &str| Err(ConfigError::invalid("[eval] objective", format!("\"{name}\""), rule));
    if c.abs.start.len() > 2 {
        return refuse("needs at most 2 ABSs (its optimum is the exact DP's)");
    }
    if !c.users.stand_still() {
        return refuse("needs users who stand still (the optimum's rates are those of fixed positions)");
    }
    if c.abs.altitudes_m.len() > 1 && c.abs.battery_j > 0.0 {
        return refuse("does not take a battery with several levels (the battery is not in the DP's state)");
    }
    Ok(())
}

/// Registers the objective `O` written outside the library: from then on
/// `[eval] objective = O::NAME` chooses it and its keys are `[eval]` keys.
/// Registering the same objective again is a no-op.
pub fn register<O: ObjectiveModel>() -> Result<(), RegisterError> {
    OBJECTIVES.register(|| Box::new(Register::<O>::NEW), EvalConfig::KEYS)
}

/// The measure of `[eval] objective` over `window` (the objective's keys
/// checked); an unknown name is refused with the registered ones.
pub fn measure(c: &Config, window: Window) -> Result<Measure, ConfigError> {
    OBJECTIVES.chosen("objective", &c.eval.objective)?.build(c, window)
}

/// The objectives as components, for their keys in `[eval]`.
pub enum Objectives {}

impl registry::Kind for Objectives {
    fn components() -> Vec<&'static dyn Component> {
        OBJECTIVES.all().into_iter().map(|m| m as &dyn Component).collect()
    }
}
