//! `skycell eval`: a saved policy's greedy flights.

use std::path::Path;

use serde::Serialize;
use skycell::config::Config;
use skycell::policy::Direct;
use skycell::report::{self, Baselines};
use skycell::training::{self, Evaluation};

use crate::cli::EvalArgs;
use crate::output::{json_bytes, write_atomic};
use crate::setup::load;
use crate::{Failure, input};

/// `skycell eval` output.
#[derive(Serialize)]
struct EvalSummary {
    version: &'static str,
    policy: String,
    seed: u64,
    scenario: skycell::scenario::Size,
    eval: Evaluation,
    baselines: Baselines,
    trajectories: Vec<Vec<[f64; 2]>>,
}

pub fn eval(a: EvalArgs) -> Result<(), Failure> {
    let policy = crate::run::load_policy(&a.policy)?;
    let mut extra = Vec::new();
    if let Some(f) = a.flights {
        extra.push(format!("eval.flights={f}"));
    }
    if let Some(s) = a.seed {
        extra.push(format!("seed={s}"));
    }
    // Without --config, the policy's own config is the base.
    let (cfg, _) = match &a.config.config {
        Some(_) => load(&a.config, &extra)?,
        None => {
            let base = policy.config.to_toml_string();
            let mut sets = a.config.set.clone();
            sets.extend(extra);
            (Config::from_toml_with_overrides(&base, &sets).map_err(input)?, String::new())
        }
    };
    let sc = cfg.validate().map_err(input)?;
    let agents = policy.tables_for(&sc).map_err(input)?;
    let out = a.out.clone().unwrap_or_else(|| a.policy.parent().unwrap_or(Path::new(".")).join("eval"));
    let (ev, flights) = training::evaluate_greedy(&sc, &agents, sc.config().eval.flights);
    let (direct, _) = training::evaluate(&sc, &Direct { grid: sc.grid(), end: sc.end() }, sc.config().eval.flights);
    let s = EvalSummary {
        version: skycell::VERSION,
        policy: a.policy.display().to_string(),
        seed: sc.config().seed,
        scenario: sc.size(),
        trajectories: flights[0].path.iter().map(|p| report::path_m(&sc, p)).collect(),
        eval: ev,
        baselines: Baselines { direct },
    };
    write_atomic(&out.join("summary.json"), &json_bytes(&s))?;
    write_atomic(&out.join("config.toml"), crate::setup::written_config(sc.config(), &out).as_bytes())?;
    println!(
        "greedy policy: avg sum-rate {:.3} ± {:.3} bit/s/Hz over {} flights, arrival {:.0}%; wrote {}",
        s.eval.avg_sum_rate.mean,
        s.eval.avg_sum_rate.ci95,
        s.eval.flights,
        s.eval.arrival_rate * 100.0,
        out.display()
    );
    Ok(())
}
