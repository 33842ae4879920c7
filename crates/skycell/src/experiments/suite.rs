//! `skycell study --suite`: learners over a suite of layouts, each judged as
//! a percentage of its layout's exact optimum and against its layout's best
//! baseline (direct, hover, greedy, random), per layout and over the suite,
//! the held-out part apart from the tuning part.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{Config, LearningConfig, RewardConfig};
use crate::error::ConfigError;
use crate::report::csv::{records, shortest};
use crate::stats::MeanCi;
use crate::training::{self, Silent};

/// Which part of the suite a layout belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Split {
    /// Looked at while choosing learners and defaults.
    Tune,
    /// Never tuned on: the honest check.
    HeldOut,
}

impl Split {
    /// Its name in the suite file and the tables.
    pub fn name(self) -> &'static str {
        match self {
            Split::Tune => "tune",
            Split::HeldOut => "held-out",
        }
    }
}

/// One layout of a suite file: `[[layouts]]` with `name`, `set` and an
/// optional `split`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayoutEntry {
    /// Its name in the tables (and the figure).
    pub name: String,
    /// Overrides of the base config, `"section.key" = value`.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// "tune" (default) or "held-out".
    #[serde(default = "tune")]
    pub split: Split,
}

fn tune() -> Split {
    Split::Tune
}

fn optimum_name() -> String {
    reference_of(false).to_string()
}

/// The reference of a layout: the optimum with static users, the
/// clairvoyant planner (best found with the users' paths known, not a proven
/// optimum) with users who move.
pub fn reference_of(moving_users: bool) -> &'static str {
    use crate::planning::Planner;
    if moving_users {
        crate::planning::clairvoyant::ClairvoyantPlanner.name()
    } else {
        crate::planning::optimum::OptimumPlanner.name()
    }
}

/// One learner of a suite file: `[[learners]]` with `name` and a `config`
/// file (relative to the suite file) whose `[learning]` and `[reward]` it
/// takes, and optional `set` overrides of those.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerEntry {
    /// Its name in the tables.
    pub name: String,
    /// A config file; without one, the defaults (the paper's learner).
    #[serde(default)]
    pub config: Option<std::path::PathBuf>,
    /// Overrides after the file's, `"learning.key" = value`.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
}

/// A suite file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// The learners (default: the paper's alone).
    #[serde(default)]
    pub learners: Vec<LearnerEntry>,
    /// The layouts.
    pub layouts: Vec<LayoutEntry>,
    /// Whether each layout's selfish equilibrium is computed (static users;
    /// default true). Past five ABSs it takes longer than the optimum.
    #[serde(default = "yes")]
    pub selfish: bool,
}

fn yes() -> bool {
    true
}

impl SuiteFile {
    /// A suite file from its text: the schema, at least one layout, and
    /// unique layout and learner names (the tables, the figure and the
    /// optimum of each layout are found by name). The error names the entry.
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let f: SuiteFile = toml::from_str(text).map_err(|e| ConfigError::Parse(format!("not a suite file: {e}")))?;
        if f.layouts.is_empty() {
            return Err(ConfigError::invalid("[[layouts]]", "[]", "a suite needs at least one layout"));
        }
        let names = |what: &str, list: Vec<&str>| {
            for (i, n) in list.iter().enumerate() {
                if let Some(first) = list[..i].iter().position(|m| m == n) {
                    return Err(ConfigError::invalid(
                        format!("[[{what}]] {i} name"),
                        format!("{n:?}"),
                        format!("is the name of entry {first} too; names must be unique"),
                    ));
                }
            }
            Ok(())
        };
        names("layouts", f.layouts.iter().map(|l| l.name.as_str()).collect())?;
        names("learners", f.learners.iter().map(|l| l.name.as_str()).collect())?;
        Ok(f)
    }
}

/// `key = value` overrides as `--set` strings.
pub fn set_strings(set: &BTreeMap<String, toml::Value>) -> Vec<String> {
    set.iter().map(|(k, v)| format!("{k}={v}")).collect()
}

/// A learner: what it takes from its config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuiteLearner {
    /// Its name.
    pub name: String,
    /// Its `[learning]` (episodes: its own budget).
    pub learning: LearningConfig,
    /// Its `[reward]` (what it learns from; the judge is the sum-rate).
    pub reward: RewardConfig,
}

/// A layout with its references (computed once, on the base seed).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SuiteLayout {
    /// Its name.
    pub name: String,
    /// Its part.
    pub split: Split,
    /// The layout's config (base + its overrides).
    #[serde(skip)]
    pub config: Option<Config>,
    /// The reference's evaluated average sum-rate, bits/s/Hz: the exact
    /// optimum's with static users, the clairvoyant planner's with users
    /// who move (see `reference`).
    pub optimum: f64,
    /// The method of the reference row: `optimum` or `clairvoyant`
    /// ([`reference_of`]).
    #[serde(default = "optimum_name")]
    pub reference: String,
    /// The baselines' evaluated average sum-rates, by method name.
    pub baselines: BTreeMap<String, f64>,
    /// The selfish equilibrium's evaluated average sum-rate (planner
    /// `selfish`): where learners of their own reward can settle.
    #[serde(default)]
    pub selfish: Option<f64>,
    /// Whether the `optimum` row is proven (the exact DP), or a best found
    /// (best response, J > 2 past the exact DP's reach); `None` with users
    /// who move (the reference is the clairvoyant planner).
    #[serde(default)]
    pub proven: Option<bool>,
}

impl SuiteLayout {
    /// The best baseline: its name and rate.
    pub fn best_baseline(&self) -> (&str, f64) {
        self.baselines.iter().fold(("none", f64::NEG_INFINITY), |b, (n, &v)| if v > b.1 { (n.as_str(), v) } else { b })
    }
}

/// One (layout, learner, budget) cell, over the seeds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LayoutRow {
    /// The layout.
    pub layout: String,
    /// Its part.
    pub split: Split,
    /// The learner.
    pub learner: String,
    /// Training episodes.
    pub episodes: usize,
    /// Seeds run.
    pub n_seeds: usize,
    /// Evaluated average sum-rate: mean and 95% CI over seeds.
    pub avg_sum_rate: MeanCi,
    /// % of the layout's optimum: mean and 95% CI over seeds.
    pub pct_of_optimum: MeanCi,
    /// The worst seed's % of the optimum.
    pub min_pct_of_optimum: f64,
    /// % of the optimum of the layout's best baseline.
    pub best_baseline_pct: f64,
    /// % of the optimum of the layout's selfish equilibrium.
    #[serde(default)]
    pub selfish_pct: Option<f64>,
    /// The mean beats the best baseline.
    pub beats_best_baseline: bool,
    /// Mean training wall time, s.
    pub train_wall_s: f64,
}

/// A learner and budget over a part of the suite (or all of it).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SummaryRow {
    /// "tune", "held-out" or "all".
    pub part: String,
    /// The learner.
    pub learner: String,
    /// Training episodes.
    pub episodes: usize,
    /// Layouts in the part.
    pub layouts: usize,
    /// Mean over layouts of the per-layout mean % of optimum.
    pub mean_pct: f64,
    /// The worst layout's mean %.
    pub min_pct: f64,
    /// 5th percentile over layouts of the mean % (linear interpolation).
    pub p5_pct: f64,
    /// The worst single run's % (any layout, any seed).
    pub worst_run_pct: f64,
    /// Layouts on which the learner beats the best baseline.
    pub beats_best_baseline: usize,
    /// Mean training wall time, s.
    pub train_wall_s: f64,
}

/// How fast a learner learns: median over the suite's layouts of the
/// smallest budget reaching a share of the optimum (None: not reached on
/// half of the layouts within the budgets run).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SpeedRow {
    /// The learner.
    pub learner: String,
    /// Median episodes to 95%.
    pub episodes_to_95: Option<usize>,
    /// Median training seconds to 95%.
    pub seconds_to_95: Option<f64>,
    /// Median episodes to 98%.
    pub episodes_to_98: Option<usize>,
    /// Median training seconds to 98%.
    pub seconds_to_98: Option<f64>,
}

/// The whole study.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SuiteStudy {
    /// skycell version (empty in a suite written before it was recorded).
    #[serde(default)]
    pub version: String,
    /// The processor the runs were timed on (its model name; empty where
    /// not recorded): the machine of the `train s` columns.
    #[serde(default)]
    pub cpu: String,
    /// Runs trained at once (threads; 0 where not recorded).
    #[serde(default)]
    pub threads: usize,
    /// Seeds per cell.
    pub seeds: Vec<u64>,
    /// The layouts and their references.
    pub layouts: Vec<SuiteLayout>,
    /// The learners.
    pub learners: Vec<SuiteLearner>,
    /// Per layout.
    pub rows: Vec<LayoutRow>,
    /// Per part of the suite.
    pub summary: Vec<SummaryRow>,
    /// Episodes and seconds to 95% and 98%.
    pub speed: Vec<SpeedRow>,
}

/// The `p`-quantile (0..1) of `xs` by linear interpolation.
pub fn quantile(xs: &[f64], p: f64) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let h = p * (v.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    if i + 1 < v.len() { v[i] + f * (v[i + 1] - v[i]) } else { v[i] }
}

/// The budgets a learner runs: `budgets`, else its own episodes.
fn budgets_of(l: &SuiteLearner, budgets: &[usize]) -> Vec<usize> {
    if budgets.is_empty() { vec![l.learning.episodes] } else { budgets.to_vec() }
}

/// Trains every learner on every layout for every budget and seed (in
/// parallel; each run's numbers do not depend on the thread count), flies it
/// greedily on `[eval] flights`, and tabulates.
pub fn run(
    layouts: Vec<SuiteLayout>,
    learners: Vec<SuiteLearner>,
    budgets: &[usize],
    seeds: &[u64],
) -> Result<SuiteStudy, ConfigError> {
    let mut jobs = Vec::new();
    for (li, lay) in layouts.iter().enumerate() {
        let base = lay.config.as_ref().expect("a layout to run has its config");
        for (ki, learner) in learners.iter().enumerate() {
            for b in budgets_of(learner, budgets) {
                for &s in seeds {
                    let mut c = base.clone();
                    c.learning = learner.learning.clone();
                    c.reward = learner.reward.clone();
                    c.learning.episodes = b;
                    c.seed = s;
                    jobs.push((li, ki, b, c.validate()?));
                }
            }
        }
    }
    let results: Vec<(usize, usize, usize, f64, f64)> = jobs
        .par_iter()
        .map(|(li, ki, b, sc)| {
            let run = training::train(sc, &mut Silent);
            let (e, _) = training::evaluate_greedy(sc, &run.agents, sc.config.eval.flights);
            (*li, *ki, *b, e.avg_sum_rate.mean, run.wall_s)
        })
        .collect();
    let mut rows = Vec::new();
    for (li, lay) in layouts.iter().enumerate() {
        let best = lay.best_baseline().1;
        for (ki, learner) in learners.iter().enumerate() {
            for b in budgets_of(learner, budgets) {
                let cell: Vec<_> = results.iter().filter(|r| r.0 == li && r.1 == ki && r.2 == b).collect();
                let rates: Vec<f64> = cell.iter().map(|r| r.3).collect();
                let pct: Vec<f64> = rates.iter().map(|x| 100.0 * x / lay.optimum).collect();
                let mean_rate = MeanCi::of(&rates);
                rows.push(LayoutRow {
                    layout: lay.name.clone(),
                    split: lay.split,
                    learner: learner.name.clone(),
                    episodes: b,
                    n_seeds: rates.len(),
                    beats_best_baseline: mean_rate.mean > best,
                    avg_sum_rate: mean_rate,
                    min_pct_of_optimum: pct.iter().copied().fold(f64::INFINITY, f64::min),
                    pct_of_optimum: MeanCi::of(&pct),
                    best_baseline_pct: 100.0 * best / lay.optimum,
                    selfish_pct: lay.selfish.map(|v| 100.0 * v / lay.optimum),
                    train_wall_s: cell.iter().map(|r| r.4).sum::<f64>() / cell.len().max(1) as f64,
                });
            }
        }
    }
    let summary = summarise(&learners, budgets, &rows);
    let speed = learners.iter().map(|l| speed_of(&l.name, &layouts, &rows)).collect();
    Ok(SuiteStudy {
        version: crate::VERSION.into(),
        cpu: crate::memory::cpu_model(),
        threads: rayon::current_num_threads(),
        seeds: seeds.to_vec(),
        layouts,
        learners,
        rows,
        summary,
        speed,
    })
}

/// Summary rows: per learner and budget, over the tuning part, the held-out
/// part and the whole suite.
fn summarise(learners: &[SuiteLearner], budgets: &[usize], rows: &[LayoutRow]) -> Vec<SummaryRow> {
    let mut out = Vec::new();
    for part in ["tune", "held-out", "all"] {
        for l in learners {
            for b in budgets_of(l, budgets) {
                let cell: Vec<&LayoutRow> = rows
                    .iter()
                    .filter(|r| r.learner == l.name && r.episodes == b && (part == "all" || r.split.name() == part))
                    .collect();
                if cell.is_empty() {
                    continue;
                }
                let means: Vec<f64> = cell.iter().map(|r| r.pct_of_optimum.mean).collect();
                out.push(SummaryRow {
                    part: part.into(),
                    learner: l.name.clone(),
                    episodes: b,
                    layouts: cell.len(),
                    mean_pct: means.iter().sum::<f64>() / means.len() as f64,
                    min_pct: means.iter().copied().fold(f64::INFINITY, f64::min),
                    p5_pct: quantile(&means, 0.05),
                    worst_run_pct: cell.iter().map(|r| r.min_pct_of_optimum).fold(f64::INFINITY, f64::min),
                    beats_best_baseline: cell.iter().filter(|r| r.beats_best_baseline).count(),
                    train_wall_s: cell.iter().map(|r| r.train_wall_s).sum::<f64>() / cell.len() as f64,
                });
            }
        }
    }
    out
}

/// The median over layouts of the first budget reaching `pct` (a layout
/// that never does counts as beyond every budget).
fn median_first(learner: &str, layouts: &[SuiteLayout], rows: &[LayoutRow], pct: f64) -> Option<(usize, f64)> {
    let mut firsts: Vec<Option<(usize, f64)>> = layouts
        .iter()
        .map(|lay| {
            let mut cells: Vec<&LayoutRow> =
                rows.iter().filter(|r| r.learner == learner && r.layout == lay.name).collect();
            cells.sort_by_key(|r| r.episodes);
            cells.iter().find(|r| r.pct_of_optimum.mean >= pct).map(|r| (r.episodes, r.train_wall_s))
        })
        .collect();
    firsts.sort_by(|a, b| match (a, b) {
        (Some(x), Some(y)) => x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => std::cmp::Ordering::Equal,
    });
    firsts.get(firsts.len().saturating_sub(1) / 2).copied().flatten()
}

fn speed_of(learner: &str, layouts: &[SuiteLayout], rows: &[LayoutRow]) -> SpeedRow {
    let a = median_first(learner, layouts, rows, 95.0);
    let b = median_first(learner, layouts, rows, 98.0);
    SpeedRow {
        learner: learner.into(),
        episodes_to_95: a.map(|x| x.0),
        seconds_to_95: a.map(|x| x.1),
        episodes_to_98: b.map(|x| x.0),
        seconds_to_98: b.map(|x| x.1),
    }
}

/// `suite.csv`: one row per (layout, learner, budget).
pub fn layouts_csv(s: &SuiteStudy) -> Vec<u8> {
    #[derive(Serialize)]
    struct Row<'a> {
        layout: &'a str,
        split: &'a str,
        learner: &'a str,
        episodes: usize,
        n_seeds: usize,
        #[serde(serialize_with = "shortest")]
        mean_avg_sum_rate: f64,
        #[serde(serialize_with = "shortest")]
        mean_pct_of_optimum: f64,
        #[serde(serialize_with = "shortest")]
        ci95_pct_of_optimum: f64,
        #[serde(serialize_with = "shortest")]
        min_pct_of_optimum: f64,
        #[serde(serialize_with = "shortest")]
        best_baseline_pct: f64,
        beats_best_baseline: bool,
        selfish_pct: Option<f64>,
        #[serde(serialize_with = "shortest")]
        train_wall_s: f64,
    }
    records(s.rows.iter().map(|r| Row {
        layout: &r.layout,
        split: r.split.name(),
        learner: &r.learner,
        episodes: r.episodes,
        n_seeds: r.n_seeds,
        mean_avg_sum_rate: r.avg_sum_rate.mean,
        mean_pct_of_optimum: r.pct_of_optimum.mean,
        ci95_pct_of_optimum: r.pct_of_optimum.ci95,
        min_pct_of_optimum: r.min_pct_of_optimum,
        best_baseline_pct: r.best_baseline_pct,
        beats_best_baseline: r.beats_best_baseline,
        selfish_pct: r.selfish_pct,
        train_wall_s: r.train_wall_s,
    }))
}

/// `suite-summary.csv`: one row per (part, learner, budget).
pub fn summary_csv(s: &SuiteStudy) -> Vec<u8> {
    #[derive(Serialize)]
    struct Row<'a> {
        part: &'a str,
        learner: &'a str,
        episodes: usize,
        layouts: usize,
        #[serde(serialize_with = "shortest")]
        mean_pct: f64,
        #[serde(serialize_with = "shortest")]
        min_pct: f64,
        #[serde(serialize_with = "shortest")]
        p5_pct: f64,
        #[serde(serialize_with = "shortest")]
        worst_run_pct: f64,
        beats_best_baseline: usize,
        #[serde(serialize_with = "shortest")]
        train_wall_s: f64,
    }
    records(s.summary.iter().map(|r| Row {
        part: &r.part,
        learner: &r.learner,
        episodes: r.episodes,
        layouts: r.layouts,
        mean_pct: r.mean_pct,
        min_pct: r.min_pct,
        p5_pct: r.p5_pct,
        worst_run_pct: r.worst_run_pct,
        beats_best_baseline: r.beats_best_baseline,
        train_wall_s: r.train_wall_s,
    }))
}

/// The summary table of `suite.md`: one row per (part, learner, budget).
pub fn summary_markdown(s: &SuiteStudy) -> String {
    let mut m = String::from(
        "| part | learner | episodes | layouts | mean % | min % | 5th pct % | worst run % | beats best baseline | train s |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in &s.summary {
        m.push_str(&format!(
            "| {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {}/{} | {:.2} |\n",
            r.part,
            r.learner,
            r.episodes,
            r.layouts,
            r.mean_pct,
            r.min_pct,
            r.p5_pct,
            r.worst_run_pct,
            r.beats_best_baseline,
            r.layouts,
            r.train_wall_s
        ));
    }
    m
}

/// `suite.md`: the summary, the speed table, then every layout.
pub fn markdown(s: &SuiteStudy) -> String {
    let reference = match s.layouts.first().map(|l| l.reference.as_str()) {
        Some(r) if s.layouts.iter().all(|l| l.reference == r) => r,
        _ => "reference",
    };
    let found = s.layouts.iter().filter(|l| l.proven == Some(false)).count();
    let best_found = format!(
        "the exact DP's plan where it is proven and the best-response DP's best found on {found} of the {} layouts \
         (best-response coupling, the planner's samples) flown by the evaluator on its draws; a best found is not \
         proven, so a learner can come out above 100% where it finds a better flight (docs/optimum.md)",
        s.layouts.len()
    );
    let what = if reference == reference_of(false) && found > 0 {
        best_found.as_str()
    } else if reference == reference_of(false) {
        "the exact DP's plan (best-response coupling, the planner's samples) flown by the evaluator on its draws, so a learner can come out above 100% by the row's sampling error (docs/optimum.md)"
    } else if reference == reference_of(true) {
        "the best-response DP that knows each evaluation flight's user paths (one plan per flight, the planner's samples) flown by the evaluator on its draws: the best flight found with the future known, not a proven optimum, so a method can come out above 100% (docs/moving-users.md)"
    } else {
        "the optimum with static users, the clairvoyant planner with users who move"
    };
    let mut m = format!(
        "{} layouts ({} tuning, {} held out), {} seeds each; % of each layout's `{reference}` row: {what}.\n\n",
        s.layouts.len(),
        s.layouts.iter().filter(|l| l.split == Split::Tune).count(),
        s.layouts.iter().filter(|l| l.split == Split::HeldOut).count(),
        s.seeds.len()
    );
    m.push_str(&summary_markdown(s));
    let opt = |x: Option<usize>| x.map_or("not reached".to_string(), |v| v.to_string());
    let opt_s = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2}"));
    m.push_str(&format!("\nMedian over layouts of the first budget reaching a share of the {reference} row:\n\n"));
    m.push_str("| learner | episodes to 95% | s to 95% | episodes to 98% | s to 98% |\n|---|---:|---:|---:|---:|\n");
    for r in &s.speed {
        m.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            r.learner,
            opt(r.episodes_to_95),
            opt_s(r.seconds_to_95),
            opt(r.episodes_to_98),
            opt_s(r.seconds_to_98)
        ));
    }
    m.push_str(&format!("\n| layout | part | {reference} row (bit/s/Hz) | selfish eq. % | best baseline | learner | episodes | % of the {reference} row | worst seed % |\n|---|---|---:|---:|---|---:|---:|---:|---:|\n"));
    for lay in &s.layouts {
        let (bn, bv) = lay.best_baseline();
        let selfish = lay.selfish.map_or("-".to_string(), |v| format!("{:.2}", 100.0 * v / lay.optimum));
        for r in s.rows.iter().filter(|r| r.layout == lay.name) {
            m.push_str(&format!(
                "| {} | {} | {:.3} | {selfish} | {} {:.2}% | {} | {} | {:.2} ± {:.2} | {:.2} |\n",
                lay.name,
                lay.split.name(),
                lay.optimum,
                bn,
                100.0 * bv / lay.optimum,
                r.learner,
                r.episodes,
                r.pct_of_optimum.mean,
                r.pct_of_optimum.ci95,
                r.min_pct_of_optimum
            ));
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_suite_has_20_layouts_a_held_out_part_and_valid_configs() {
        let f: SuiteFile = toml::from_str(include_str!("../../../../configs/suite-20.toml")).unwrap();
        assert!(f.layouts.len() >= 20);
        let held = f.layouts.iter().filter(|l| l.split == Split::HeldOut).count();
        assert!(held >= 6 && held < f.layouts.len() / 2, "{held} held out");
        let mut names: Vec<&str> = f.layouts.iter().map(|l| l.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), f.layouts.len(), "layout names are unique");
        for l in &f.layouts {
            let c = Config::from_toml_with_overrides("", &set_strings(&l.set)).unwrap();
            assert_eq!(c.abs.start.len(), 2, "{}: J = 2 keeps the optimum exact", l.name);
            c.validate().unwrap_or_else(|e| panic!("{}: {e}", l.name));
        }
        let speed: SuiteFile = toml::from_str(include_str!("../../../../configs/suite-20-speed.toml")).unwrap();
        assert_eq!(speed.layouts.len(), f.layouts.len());
        // The team-reward comparison takes its layouts from the tuning part.
        let team: SuiteFile = toml::from_str(include_str!("../../../../configs/suite-team.toml")).unwrap();
        for l in &team.layouts {
            let same = f.layouts.iter().find(|m| m.name == l.name).unwrap_or_else(|| panic!("{}", l.name));
            assert_eq!((same.split, &same.set), (Split::Tune, &l.set), "{}", l.name);
        }
        // The mixed-reward experiment runs the very same layouts and splits.
        let mixed: SuiteFile = toml::from_str(include_str!("../../../../configs/suite-mixed.toml")).unwrap();
        let key =
            |f: &SuiteFile| f.layouts.iter().map(|l| (l.name.clone(), l.split, l.set.clone())).collect::<Vec<_>>();
        assert_eq!(key(&mixed), key(&f));
        // So does the comparison of the fast learner's variants.
        let fast: SuiteFile = toml::from_str(include_str!("../../../../configs/suite-fast-variants.toml")).unwrap();
        assert_eq!(key(&fast), key(&f));
        assert_eq!(fast.learners.len(), 4);
    }

    #[test]
    fn the_mobility_suite_moves_every_layout_redraws_every_day_and_holds_some_out() {
        let f: SuiteFile = toml::from_str(include_str!("../../../../configs/suite-mobility.toml")).unwrap();
        let held = f.layouts.iter().filter(|l| l.split == Split::HeldOut).count();
        assert!(held >= 3 && held < f.layouts.len(), "{held} held out");
        for l in &f.layouts {
            let mut set = l.set.clone();
            // The trace is named from the repository's root; tests run in the crate.
            if let Some(toml::Value::String(t)) = set.get_mut("users.trace") {
                *t = format!("{}/../../{t}", env!("CARGO_MANIFEST_DIR"));
            }
            let sc = Config::from_toml_with_overrides("", &set_strings(&set))
                .and_then(|c| c.validate())
                .unwrap_or_else(|e| panic!("{}: {e}", l.name));
            assert!(sc.motion.moves(), "{}", l.name);
            assert_eq!(sc.config.users.redraw, crate::config::Redraw::Episode, "{}", l.name);
            assert!(sc.config.eval.flights >= 20, "{}", l.name);
        }
        assert!(f.learners.iter().any(|l| l.name == "skycell-sight"));
    }

    #[test]
    fn quantiles_by_hand() {
        let xs = [5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(quantile(&xs, 0.0), 1.0);
        assert_eq!(quantile(&xs, 1.0), 5.0);
        assert_eq!(quantile(&xs, 0.5), 3.0);
        assert!((quantile(&xs, 0.05) - 1.2).abs() < 1e-12);
    }

    #[test]
    fn a_suite_file_parses_with_its_defaults() {
        let f: SuiteFile = toml::from_str(
            r#"
            [[layouts]]
            name = "u3"
            set = { "users.layout" = "uniform", "users.seed" = 3 }
            [[layouts]]
            name = "c8"
            split = "held-out"
            set = { "users.count" = 40 }
            "#,
        )
        .unwrap();
        assert_eq!(f.layouts[0].split, Split::Tune);
        assert_eq!(f.layouts[1].split, Split::HeldOut);
        assert_eq!(set_strings(&f.layouts[0].set), vec!["users.layout=\"uniform\"", "users.seed=3"]);
        assert!(f.learners.is_empty());
        assert!(toml::from_str::<SuiteFile>("[[layouts]]\nname = \"x\"\nsplit = \"test\"\n").is_err());
    }

    #[test]
    fn a_suite_file_with_two_entries_of_one_name_or_no_layout_is_refused() {
        let err = SuiteFile::parse("[[layouts]]\nname = \"a\"\n[[layouts]]\nname = \"b\"\n[[layouts]]\nname = \"a\"\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("[[layouts]] 2 name") && err.contains("\"a\"") && err.contains("entry 0"), "{err}");
        let err =
            SuiteFile::parse("[[learners]]\nname = \"l\"\n[[learners]]\nname = \"l\"\n[[layouts]]\nname = \"a\"\n")
                .unwrap_err()
                .to_string();
        assert!(err.contains("[[learners]] 1 name"), "{err}");
        assert!(SuiteFile::parse("layouts = []\n").unwrap_err().to_string().contains("at least one layout"));
        assert!(SuiteFile::parse("[[layouts]]\nname = \"a\"\n").is_ok());
    }

    #[test]
    fn the_median_first_budget_counts_layouts_that_never_reach_it() {
        let lay = |n: &str| SuiteLayout {
            name: n.into(),
            split: Split::Tune,
            config: None,
            optimum: 1.0,
            reference: "optimum".into(),
            baselines: BTreeMap::new(),
            selfish: None,
            proven: Some(true),
        };
        let row = |layout: &str, episodes: usize, pct: f64| LayoutRow {
            layout: layout.into(),
            split: Split::Tune,
            learner: "x".into(),
            episodes,
            n_seeds: 1,
            avg_sum_rate: MeanCi::of(&[pct]),
            pct_of_optimum: MeanCi::of(&[pct]),
            min_pct_of_optimum: pct,
            best_baseline_pct: 0.0,
            selfish_pct: None,
            beats_best_baseline: true,
            train_wall_s: episodes as f64 / 100.0,
        };
        let layouts = [lay("a"), lay("b"), lay("c")];
        let rows = vec![
            row("a", 100, 96.0),
            row("a", 500, 99.0),
            row("b", 100, 90.0),
            row("b", 500, 96.0),
            row("c", 100, 80.0),
            row("c", 500, 90.0),
        ];
        // To 95%: a at 100, b at 500, c never: the median is 500.
        assert_eq!(median_first("x", &layouts, &rows, 95.0), Some((500, 5.0)));
        // To 98%: a at 500, b and c never: not reached on half.
        assert_eq!(median_first("x", &layouts, &rows, 98.0), None);
    }
}
