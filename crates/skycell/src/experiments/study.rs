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
/// learning rate; then the two recommended learners, read from the config
/// files they are named after ([`from_config_file`]: one source).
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
        from_config_file("skycell-learner-fast", include_str!("../../../../configs/skycell-learner-fast.toml")),
        from_config_file("skycell-learner", include_str!("../../../../configs/skycell-learner.toml")),
    ]
}

/// A variant of the learner of a config file: every key of its
/// `[learning]` and `[reward]` that differs from the defaults, as `--set`
/// overrides, under the file's name. `text` must be a valid config (the
/// shipped ones are, by test).
pub fn from_config_file(name: &str, text: &str) -> Variant {
    let file: toml::Table =
        toml::from_str(&Config::from_toml_str(text).expect("a shipped config parses").to_toml_string())
            .expect("a config serialises to TOML");
    let defaults: toml::Table = toml::from_str(&Config::default().to_toml_string()).expect("the defaults serialise");
    let mut set = Vec::new();
    for section in ["learning", "reward"] {
        let (ours, base) =
            (file[section].as_table().expect("a section"), defaults[section].as_table().expect("a section"));
        for (key, value) in ours {
            if base.get(key) != Some(value) {
                set.push(format!("{section}.{key}={value}"));
            }
        }
    }
    Variant { name: name.into(), set }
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

/// `study.md`. `proven`: whether the reference is the proven optimum's plan
/// (J <= 2) or the best flight found (J > 2).
pub fn markdown(rows: &[StudyRow], optimum: f64, greedy: f64, proven: bool) -> String {
    let what = if proven {
        "the exact DP's plan flown by the evaluator"
    } else {
        "the best-response DP's plan flown by the evaluator: the best flight found, not a proven optimum"
    };
    let mut s = format!(
        "Reference: the `optimum` row, {optimum:.3} bit/s/Hz ({what}); one-step greedy planner {greedy:.3} ({:.2}% of the reference).\n\n| learner | episodes | seeds | avg sum-rate (bit/s/Hz) | % of the optimum row |\n|---|---:|---:|---:|---:|\n",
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_recommended_variants_fly_their_config_files() {
        for (name, text) in [
            ("skycell-learner", include_str!("../../../../configs/skycell-learner.toml")),
            ("skycell-learner-fast", include_str!("../../../../configs/skycell-learner-fast.toml")),
        ] {
            let v = default_variants().into_iter().find(|v| v.name == name).unwrap();
            let flown = Config::from_toml_with_overrides("", &v.set).unwrap();
            let file = Config::from_toml_str(text).unwrap();
            assert_eq!((&flown.learning, &flown.reward), (&file.learning, &file.reward), "{name}");
        }
        // Names are unique.
        let names: Vec<String> = default_variants().into_iter().map(|v| v.name).collect();
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
    }
}
