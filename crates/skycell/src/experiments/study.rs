//! `skycell study`: learner variants over seeds and episode budgets, each
//! judged by the one evaluator of `compare` as a percentage of the optimum.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::error::ConfigError;
use crate::report::csv::{records, shortest};
use crate::stats::MeanCi;
use crate::training::{self, Silent};

/// A learner variant: a name and `--set`-style overrides of `[learning]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    /// Name in tables and figures.
    pub name: String,
    /// Overrides, `section.key=value`.
    pub set: Vec<String>,
}

/// The built-in variants: the paper's learner, the same with optimistic
/// initial values, the cell-time state with decaying epsilon and alpha, that
/// with optimistic initial values (configs/skycell-q.toml), and that with
/// each other update: double Q-learning, 3-step returns, and a 1/visits
/// learning rate; then the model-based learners as first shipped in
/// configs/skycell-learner-fast.toml (a map per cell) and
/// configs/skycell-learner.toml (per cell and 5-step window), both learning
/// from the sum-rate alone (both files have moved on since: windows, a
/// prior, the fast one's bonus; the names are kept so that earlier studies
/// stay comparable).
pub fn default_variants() -> Vec<Variant> {
    let v = |name: &str, set: &[&str]| Variant { name: name.into(), set: set.iter().map(|s| s.to_string()).collect() };
    let decaying = [
        "learning.state=\"cell-time\"",
        "learning.epsilon=0.3",
        "learning.epsilon_schedule=\"linear\"",
        "learning.epsilon_final=0.0",
        "learning.alpha=0.3",
        "learning.alpha_schedule=\"linear\"",
        "learning.alpha_final=0.01",
    ];
    let mut optimistic = decaying.to_vec();
    optimistic.push("learning.q_init=5000");
    let model = [
        "learning.update=\"model\"",
        "learning.state=\"cell-time\"",
        "learning.epsilon=0.0",
        "learning.bonus=1.0",
        "reward.beta_distance=0.0",
    ];
    let mut windowed = model.to_vec();
    windowed.extend(["learning.model_map=\"cell-window\"", "learning.model_window=5"]);
    let with = |extra: &[&'static str]| {
        let mut s = optimistic.clone();
        s.extend_from_slice(extra);
        s
    };
    vec![
        v("paper (cell, constant)", &[]),
        v("paper + q_init 5000", &["learning.q_init=5000"]),
        v("cell-time, decaying", &decaying),
        v("cell-time, decaying, q_init 5000", &optimistic),
        v("... + double-q", &with(&["learning.update=\"double-q\""])),
        v("... + n-step 3", &with(&["learning.update=\"n-step\"", "learning.n_step=3"])),
        v("... + alpha 0.3/visits", &with(&["learning.alpha_schedule=\"visits\""])),
        v("model, cell map (skycell-learner-fast)", &model),
        v("model, cell-window 5 (skycell-learner)", &windowed),
    ]
}

/// One (variant, budget) cell of the study.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyRow {
    /// Variant name.
    pub variant: String,
    /// Training episodes.
    pub episodes: usize,
    /// Seeds trained.
    pub n_seeds: usize,
    /// Evaluated average sum-rate, bits/s/Hz: mean and 95% CI over seeds.
    pub avg_sum_rate: MeanCi,
    /// The same as a percentage of the optimum's evaluated mean.
    pub pct_of_optimum: MeanCi,
}

/// Trains every variant for every budget and seed (in parallel; the numbers
/// of each run do not depend on the thread count) and evaluates it greedily
/// on `[eval] flights`. `optimum` is the optimum's evaluated average sum-rate.
pub fn run(
    base: &Config,
    variants: &[Variant],
    budgets: &[usize],
    seeds: &[u64],
    optimum: f64,
) -> Result<Vec<StudyRow>, ConfigError> {
    let base_text = base.to_toml_string();
    let mut jobs = Vec::new();
    for (vi, v) in variants.iter().enumerate() {
        for (bi, &b) in budgets.iter().enumerate() {
            for &s in seeds {
                let mut set = v.set.clone();
                set.push(format!("learning.episodes={b}"));
                set.push(format!("seed={s}"));
                let sc = Config::from_toml_with_overrides(&base_text, &set)?.validate()?;
                jobs.push((vi, bi, sc));
            }
        }
    }
    let rates: Vec<(usize, usize, f64)> = jobs
        .par_iter()
        .map(|(vi, bi, sc)| {
            let run = training::train(sc, &mut Silent);
            let (e, _) = training::evaluate_greedy(sc, &run.agents, sc.config.eval.flights);
            (*vi, *bi, e.avg_sum_rate.mean)
        })
        .collect();
    let mut rows = Vec::new();
    for (vi, v) in variants.iter().enumerate() {
        for (bi, &b) in budgets.iter().enumerate() {
            let xs: Vec<f64> = rates.iter().filter(|r| r.0 == vi && r.1 == bi).map(|r| r.2).collect();
            let pct: Vec<f64> = xs.iter().map(|x| 100.0 * x / optimum).collect();
            rows.push(StudyRow {
                variant: v.name.clone(),
                episodes: b,
                n_seeds: xs.len(),
                avg_sum_rate: MeanCi::of(&xs),
                pct_of_optimum: MeanCi::of(&pct),
            });
        }
    }
    Ok(rows)
}

/// `study.csv`: one row per (variant, budget).
pub fn csv(rows: &[StudyRow]) -> Vec<u8> {
    #[derive(Serialize)]
    struct Row<'a> {
        variant: &'a str,
        episodes: usize,
        n_seeds: usize,
        #[serde(serialize_with = "shortest")]
        mean_avg_sum_rate: f64,
        #[serde(serialize_with = "shortest")]
        ci95_avg_sum_rate: f64,
        #[serde(serialize_with = "shortest")]
        mean_pct_of_optimum: f64,
        #[serde(serialize_with = "shortest")]
        ci95_pct_of_optimum: f64,
    }
    records(rows.iter().map(|r| Row {
        variant: &r.variant,
        episodes: r.episodes,
        n_seeds: r.n_seeds,
        mean_avg_sum_rate: r.avg_sum_rate.mean,
        ci95_avg_sum_rate: r.avg_sum_rate.ci95,
        mean_pct_of_optimum: r.pct_of_optimum.mean,
        ci95_pct_of_optimum: r.pct_of_optimum.ci95,
    }))
}

/// `study.md`.
pub fn markdown(rows: &[StudyRow], optimum: f64, greedy: f64) -> String {
    let mut s = format!(
        "Optimum {optimum:.3} bit/s/Hz; one-step greedy planner {greedy:.3} ({:.2}% of the optimum).\n\n| learner | episodes | seeds | avg sum-rate (bit/s/Hz) | % of optimum |\n|---|---:|---:|---:|---:|\n",
        100.0 * greedy / optimum
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} ± {:.3} | {:.2}% ± {:.2} |\n",
            r.variant,
            r.episodes,
            r.n_seeds,
            r.avg_sum_rate.mean,
            r.avg_sum_rate.ci95,
            r.pct_of_optimum.mean,
            r.pct_of_optimum.ci95
        ));
    }
    s
}
