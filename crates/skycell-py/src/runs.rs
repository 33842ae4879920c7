//! The Rust trainer and comparison as functions that return their records
//! as JSON text (the same records as the CLI's files), and a fixed-action
//! rollout for tests.

use pyo3::prelude::*;
use skycell::channel::fading::FadingRng;
use skycell::config::Config;
use skycell::environment::Environment;
use skycell::report::Summary;
use skycell::report::policy::PolicyFile;
use skycell::training::{self, Silent};

use crate::{scenario_of, value_error};

/// The complete default config as commented TOML.
#[pyfunction]
pub(crate) fn default_config_toml() -> String {
    Config::default().to_annotated_toml()
}

/// A config file with the files it `extends` as one TOML document (the
/// files it names resolved against the file that names them).
#[pyfunction]
pub(crate) fn config_file_toml(path: std::path::PathBuf) -> PyResult<String> {
    let cfg =
        Python::attach(|py| Config::from_file_with_overrides(&path, &[]).map_err(|e| crate::config_error(py, &e)))?;
    Ok(cfg.to_toml_string())
}

/// Trains with the Rust trainer; returns JSON text `{"summary": ...,
/// "records": [...], "policy": ...}`: summary.json, the rows of
/// metrics.csv and policy.json of `skycell train`.
#[pyfunction]
#[pyo3(signature = (config_text, overrides, name = "python".to_string()))]
pub(crate) fn train(py: Python<'_>, config_text: &str, overrides: Vec<String>, name: String) -> PyResult<String> {
    let sc = scenario_of(config_text, &overrides)?;
    py.detach(move || {
        let run = training::train(&sc, &mut Silent);
        let summary = Summary::of_training(&sc, &name, &run);
        let policy: serde_json::Value =
            serde_json::from_slice(&PolicyFile::new(&sc, &run.agents, run.records.len()).to_json())
                .map_err(value_error)?;
        let out = serde_json::json!({ "summary": summary, "records": run.records, "policy": policy });
        serde_json::to_string(&out).map_err(value_error)
    })
}

/// `skycell score`: the moves of `actions_csv` (`flight,step,abs,action`,
/// every evaluation flight; or positions `flight,step,abs,x_m,y_m,h_m`,
/// flights off the grid) flown by compare's evaluator, beside the
/// reference (with `reference`); returns compare.json as text, the scored
/// row first.
#[pyfunction]
#[pyo3(signature = (config_text, overrides, actions_csv, name, samples = 64, reference = true))]
pub(crate) fn score(
    py: Python<'_>,
    config_text: &str,
    overrides: Vec<String>,
    actions_csv: &str,
    name: String,
    samples: usize,
    reference: bool,
) -> PyResult<String> {
    use skycell::experiments::{compare, score};
    let sc = scenario_of(config_text, &overrides)?;
    if samples == 0 || samples > 100_000 {
        return Err(value_error(format!("samples is {samples}; must be in 1..=100000")));
    }
    let flights = sc.config().eval.flights;
    // Positions (flights off the grid) or moves, by the header.
    let off_grid = if skycell::trajectory::is_positions_csv(actions_csv.as_bytes()) {
        let mut methods = skycell::trajectory::read_csv(actions_csv.as_bytes(), &sc, flights).map_err(value_error)?;
        if methods.len() != 1 {
            return Err(value_error(format!("positions of {} methods: give one", methods.len())));
        }
        Some(methods.remove(0).1)
    } else {
        None
    };
    let paths = match off_grid {
        Some(_) => Vec::new(),
        None => score::read_csv(actions_csv.as_bytes(), &sc, flights, None).map_err(value_error)?,
    };
    py.detach(move || {
        let row = match off_grid {
            Some(trs) => compare::row_along(&sc, &name, trs, 0.0),
            None => score::score(&sc, &name, paths).map_err(value_error)?,
        };
        let planners = if reference { skycell::planning::reference_planners(&sc) } else { Vec::new() };
        let mut cmp = compare::compare(&sc, &planners, flights, samples, None);
        cmp.methods.insert(0, row);
        compare::set_gaps(&mut cmp);
        serde_json::to_string(&cmp).map_err(value_error)
    })
}

/// The methods of `skycell compare`, `(name, about)` in table order, from
/// the library's planner registry.
#[pyfunction]
pub(crate) fn methods() -> Vec<(&'static str, &'static str)> {
    skycell::planning::PLANNERS.all().into_iter().map(|p| (p.name(), p.about())).collect()
}

/// Runs `skycell compare` (methods in order; "qlearning" trains with the
/// config's budget); returns compare.json as text.
#[pyfunction]
#[pyo3(signature = (config_text, overrides, methods, samples = 64))]
pub(crate) fn compare(
    py: Python<'_>,
    config_text: &str,
    overrides: Vec<String>,
    methods: Vec<String>,
    samples: usize,
) -> PyResult<String> {
    let sc = scenario_of(config_text, &overrides)?;
    let methods: Vec<String> = if methods.is_empty() {
        skycell::planning::default_names(sc.config()).into_iter().map(String::from).collect()
    } else {
        methods
    };
    let planners = methods
        .iter()
        .map(|m| {
            skycell::planning::find(m).ok_or_else(|| {
                let known: Vec<&str> = skycell::planning::names().collect();
                value_error(format!("unknown method {m:?}; choose from {}", known.join(",")))
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    for p in &planners {
        p.applies(&sc).map_err(|why| value_error(format!("method {:?}: {why}", p.name())))?;
    }
    if samples == 0 || samples > 100_000 {
        return Err(value_error(format!("samples is {samples}; must be in 1..=100000")));
    }
    py.detach(move || {
        // "qlearning" trains with the config's budget itself.
        let cmp = skycell::experiments::compare::compare(&sc, &planners, sc.config().eval.flights, samples, None);
        serde_json::to_string(&cmp).map_err(value_error)
    })
}

/// The pure-Rust environment driven by a fixed action sequence, for tests:
/// `FadingRng::new(fading_seed)`, `actions[t][j]` (must be legal); returns
/// per step (cells, rewards, rates, masks after the step, landed).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub(crate) fn rollout(
    config_text: &str,
    overrides: Vec<String>,
    fading_seed: u64,
    actions: Vec<Vec<usize>>,
) -> PyResult<Vec<(Vec<usize>, Vec<f64>, Vec<f64>, Vec<u16>, Vec<bool>)>> {
    let sc = scenario_of(config_text, &overrides)?;
    let mut env = Environment::new(&sc);
    let mut fading = FadingRng::new(fading_seed);
    let mut out = Vec::new();
    for (t, a) in actions.iter().enumerate() {
        if env.done() {
            break;
        }
        for j in 0..sc.num_abs() {
            if !env.landed()[j] && !env.mask(j).contains(a[j]) {
                return Err(value_error(format!("step {t}: action {} of ABS {j} is illegal", a[j])));
            }
        }
        let o = env.step(a, &mut fading).clone();
        let masks = (0..sc.num_abs()).map(|j| env.mask(j).0).collect();
        out.push((o.cell, o.reward, o.rate, masks, o.landed));
    }
    Ok(out)
}
