//! `skycell._core`: the Python side of skycell, a thin layer over the Rust
//! library. The PettingZoo / Gymnasium classes are written in Python
//! (`python/skycell/`) on top of two classes here:
//!
//! - [`Core`]: one simulator (scenario + environment + fading stream), one
//!   call per step;
//! - [`BatchCore`]: many simulators stepped in one call with NumPy arrays in
//!   and out, auto-resetting, for throughput.
//!
//! and of functions that run the Rust trainer and comparison and return
//! their records as JSON text (the same records as the CLI's files).
//!
//! Actions outside A(s, t) (the deadline mask): with `strict` they raise
//! `ValueError`; otherwise they are replaced by the legal action that brings
//! the ABS closest (Manhattan) to its final cell, the lowest action index on
//! ties, and the replacement is reported. Generic RL checkers sample
//! unmasked actions, so the environments need a rule; this one keeps every
//! deadline flight landing.

//!
//! One file per object: [`core`] (`Core`), [`batch`] (`BatchCore`), [`runs`]
//! (the trainer and comparison as functions); the helpers they share are
//! here.

mod batch;
mod core;
mod runs;

use std::sync::Arc;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use skycell::config::Config;
use skycell::environment::Environment;
use skycell::geometry::ActionMask;
use skycell::policy::Policy;
use skycell::rng::SimRng;
use skycell::scenario::Scenario;

pub(crate) fn value_error<E: std::fmt::Display>(e: E) -> PyErr {
    PyValueError::new_err(e.to_string())
}

pyo3::create_exception!(
    _core,
    ConfigError,
    PyValueError,
    "A config skycell refuses: `key` (`[section] key`, or the `--set` item or file at fault; None where the TOML does not parse), `value` (as written; None where there is none) and `rule` (what it breaks). A `ValueError`."
);

/// A config error as [`ConfigError`], its key, value and rule as attributes
/// (and, for an unknown name in an override, the nearest known one).
pub(crate) fn config_error(py: Python<'_>, e: &skycell::error::ConfigError) -> PyErr {
    use skycell::error::ConfigError as E;
    let mut suggestion = None;
    let (key, value, rule): (Option<String>, Option<String>, String) = match e {
        E::Invalid { key, value, rule } => (Some(key.clone()), Some(value.clone()), rule.clone()),
        E::File { file, rule } => (Some(file.clone()), None, rule.clone()),
        E::Override { item, rule, suggestion: near } => {
            suggestion = near.clone();
            let split = item.as_deref().and_then(|i| i.split_once('='));
            (split.map(|(k, _)| k.trim().to_string()), split.map(|(_, v)| v.trim().to_string()), rule.clone())
        }
        E::Parse(why) => (None, None, why.clone()),
    };
    let err = ConfigError::new_err(e.to_string());
    let exc = err.value(py);
    // Setting an attribute on a fresh exception cannot fail.
    let _ = exc.setattr("key", key);
    let _ = exc.setattr("value", value);
    let _ = exc.setattr("rule", rule);
    let _ = exc.setattr("suggestion", suggestion);
    err
}

/// Parses and validates a config: TOML text plus `section.key=value`
/// overrides (the CLI's `--set`); a refusal is a [`ConfigError`].
pub(crate) fn scenario_of(config_text: &str, overrides: &[String]) -> PyResult<Arc<Scenario>> {
    Python::attach(|py| {
        let cfg = Config::from_toml_with_overrides(config_text, overrides).map_err(|e| config_error(py, &e))?;
        cfg.validate().map_err(|e| config_error(py, &e))
    })
}

/// The legal action that brings ABS `j` closest to its final cell (lowest
/// index on ties).
fn closest_legal(env: &Environment, j: usize, mask: ActionMask) -> usize {
    let sc = env.scenario();
    let cell = env.cells()[j];
    mask.iter()
        .min_by_key(|&a| {
            let next = sc.grid().step(cell, a).unwrap_or(cell);
            (sc.grid().manhattan(next, sc.end()[j]), a)
        })
        .unwrap_or(0)
}

/// Checks and, unless `strict`, repairs the actions of the flying ABSs.
/// `raw(j)` is the action given for ABS j (ignored once landed).
pub(crate) fn sanitize(
    env: &Environment,
    raw: impl Fn(usize) -> i64,
    strict: bool,
    out: &mut [usize],
    replaced: &mut [bool],
) -> Result<(), String> {
    for j in 0..out.len() {
        replaced[j] = false;
        if env.landed()[j] {
            out[j] = 0;
            continue;
        }
        let a = raw(j);
        let actions = env.scenario().grid().actions();
        if !(0..actions as i64).contains(&a) {
            let moves = if actions > 4 { ", 4 up, 5 down" } else { "" };
            return Err(format!(
                "action of abs_{j} is {a}; must be 0..={} (0 right/+x, 1 left/-x, 2 forward/+y, 3 backward/-y{moves})",
                actions - 1
            ));
        }
        let mask = env.mask(j);
        if mask.contains(a as usize) {
            out[j] = a as usize;
        } else if strict {
            return Err(format!(
                "action {a} of abs_{j} is not allowed at step {} (allowed: {:?}); pass only actions of the observation's action_mask",
                env.t() + 1,
                mask.iter().collect::<Vec<_>>()
            ));
        } else {
            out[j] = closest_legal(env, j, mask);
            replaced[j] = true;
        }
    }
    Ok(())
}

/// The mask bits of ABS j as 0/1 bytes, one per action (4, or 6 with
/// several levels), appended to `out`.
pub(crate) fn push_mask(env: &Environment, j: usize, out: &mut Vec<i8>) {
    let m = env.mask(j);
    out.extend((0..env.scenario().grid().actions()).map(|a| i8::from(m.contains(a))));
}

/// The action of `policy` for every ABS of `env` (0 for landed ones).
pub(crate) fn policy_actions(env: &Environment, policy: &dyn Policy, tie: &mut [SimRng]) -> Vec<usize> {
    (0..env.cells().len())
        .map(|j| {
            if env.landed()[j] {
                0
            } else {
                policy.act(j, env.cells()[j], env.t() + 1, &env.seen(j), env.mask(j), &mut tie[j])
            }
        })
        .collect()
}

/// skycell's Python extension.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<core::Core>()?;
    m.add_class::<batch::BatchCore>()?;
    m.add_class::<core::StepOutcome>()?;
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    m.add_function(wrap_pyfunction!(runs::default_config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(runs::config_file_toml, m)?)?;
    m.add_function(wrap_pyfunction!(runs::train, m)?)?;
    m.add_function(wrap_pyfunction!(runs::compare, m)?)?;
    m.add_function(wrap_pyfunction!(runs::score, m)?)?;
    m.add_function(wrap_pyfunction!(runs::methods, m)?)?;
    m.add_function(wrap_pyfunction!(runs::rollout, m)?)?;
    m.add("VERSION", skycell::VERSION)?;
    Ok(())
}
