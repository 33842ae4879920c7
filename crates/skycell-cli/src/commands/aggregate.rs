//! `skycell aggregate`: sweep folders (from any shards) merged into one
//! table and figure (the format is in [`super::sweep`]'s docs).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use serde::Serialize;
use skycell::report::{self, Summary, figures};
use skycell::stats::MeanCi;

use super::sweep::RunInfo;
use crate::cli::AggregateArgs;
use crate::output::{json_bytes, write_atomic, write_figure};
use crate::{Failure, input};

/// One row of `aggregate.csv`.
#[derive(Debug, Serialize)]
struct AggRow {
    run: String,
    n_seeds: usize,
    mean_avg_sum_rate: f64,
    ci95_avg_sum_rate: f64,
}

/// One row of `aggregate-curves.csv`.
#[derive(Debug, Serialize)]
struct CurveRow<'a> {
    run: &'a str,
    episode: usize,
    mean_avg_sum_rate: f64,
    ci95_avg_sum_rate: f64,
    n_seeds: usize,
}

/// One configuration of `aggregate.json`.
#[derive(Debug, Serialize)]
struct AggRun {
    run: String,
    index: usize,
    set: Vec<String>,
    seeds: Vec<u64>,
    /// Greedy policy, evaluated average sum-rate, over seeds.
    avg_sum_rate: MeanCi,
    /// Direct flight on the same draws, over seeds.
    direct_avg_sum_rate: MeanCi,
    /// Mean training return over the last 10% of episodes, over seeds.
    final_train_avg_sum_rate: MeanCi,
    /// Fraction of evaluation flights that landed, mean over seeds.
    arrival_rate: f64,
}

/// What aggregate collects of one seed folder.
struct SeedResult {
    summary: Summary,
    curve: Vec<f64>,
}

/// Finds the run folders (holding `run.json`) in `dir` or `dir` itself.
fn run_folders(dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    if dir.join("run.json").is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let entries = std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display())).map_err(input)?;
    let mut out: Vec<PathBuf> =
        entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.join("run.json").is_file()).collect();
    out.sort();
    if out.is_empty() {
        return Err(input(anyhow!("{}: no sweep runs in it (no <run>/run.json)", dir.display())));
    }
    Ok(out)
}

fn read_seed(dir: &Path) -> Result<SeedResult, Failure> {
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .with_context(|| format!("cannot read {}/summary.json", dir.display()))?;
    let summary: Summary = serde_json::from_str(&text).with_context(|| format!("{}/summary.json", dir.display()))?;
    let bytes =
        std::fs::read(dir.join("metrics.csv")).with_context(|| format!("cannot read {}/metrics.csv", dir.display()))?;
    let records = report::parse_metrics_csv(summary.scenario.j, &bytes)
        .map_err(|e| anyhow!("{}/metrics.csv: {e}", dir.display()))?;
    Ok(SeedResult { summary, curve: records.iter().map(|r| r.avg_sum_rate).collect() })
}

/// The seeds of each run, by run name.
type Runs = BTreeMap<String, (RunInfo, BTreeMap<u64, SeedResult>)>;

/// Adds the finished seeds of one run folder to `runs`; a seed seen twice
/// must have the same results.
fn add_folder(runs: &mut Runs, folder: &Path) -> Result<(), Failure> {
    let text = std::fs::read_to_string(folder.join("run.json"))
        .with_context(|| format!("cannot read {}/run.json", folder.display()))?;
    let info: RunInfo =
        serde_json::from_str(&text).with_context(|| format!("{}/run.json", folder.display())).map_err(input)?;
    let entry = runs.entry(info.name.clone()).or_insert_with(|| (info.clone(), BTreeMap::new()));
    if entry.0 != info {
        return Err(input(anyhow!(
            "{}: run {:?} was seen with other overrides ({:?} vs {:?})",
            folder.display(),
            info.name,
            entry.0.set,
            info.set
        )));
    }
    let mut seeds: Vec<PathBuf> = std::fs::read_dir(folder)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("seed-"))
                && p.join("summary.json").is_file()
        })
        .collect();
    seeds.sort();
    for s in seeds {
        let r = read_seed(&s)?;
        let seed = r.summary.seed;
        if let Some(prev) = entry.1.get(&seed) {
            if prev.curve != r.curve || prev.summary.eval.avg_sum_rate != r.summary.eval.avg_sum_rate {
                return Err(input(anyhow!(
                    "run {:?} seed {seed} appears twice with different results ({})",
                    info.name,
                    s.display()
                )));
            }
            continue;
        }
        entry.1.insert(seed, r);
    }
    Ok(())
}

/// aggregate.csv, aggregate-curves.csv and aggregate.json of the runs, in
/// manifest order; returns the JSON rows.
fn write_tables(ordered: &[(RunInfo, BTreeMap<u64, SeedResult>)], out: &Path) -> Result<Vec<AggRun>, Failure> {
    let mut table = csv::Writer::from_writer(Vec::new());
    let mut curves = csv::Writer::from_writer(Vec::new());
    let mut json = Vec::new();
    for (info, seeds) in ordered {
        let of = |f: &dyn Fn(&Summary) -> f64| MeanCi::of(&seeds.values().map(|r| f(&r.summary)).collect::<Vec<_>>());
        let m = of(&|s| s.eval.avg_sum_rate.mean);
        table.serialize(AggRow {
            run: info.name.clone(),
            n_seeds: seeds.len(),
            mean_avg_sum_rate: m.mean,
            ci95_avg_sum_rate: m.ci95,
        })?;
        let episodes = seeds.values().map(|r| r.curve.len()).min().unwrap_or(0);
        for e in 0..episodes {
            let c = MeanCi::of(&seeds.values().map(|r| r.curve[e]).collect::<Vec<_>>());
            curves.serialize(CurveRow {
                run: &info.name,
                episode: e,
                mean_avg_sum_rate: c.mean,
                ci95_avg_sum_rate: c.ci95,
                n_seeds: seeds.len(),
            })?;
        }
        json.push(AggRun {
            run: info.name.clone(),
            index: info.index,
            set: info.set.clone(),
            seeds: seeds.keys().copied().collect(),
            avg_sum_rate: m,
            direct_avg_sum_rate: of(&|s| s.baselines.direct.avg_sum_rate.mean),
            final_train_avg_sum_rate: of(&|s| s.train.final_avg_sum_rate.mean),
            arrival_rate: of(&|s| s.eval.arrival_rate).mean,
        });
    }
    let flush = |w: csv::Writer<Vec<u8>>| w.into_inner().map_err(|e| anyhow!("{e}"));
    write_atomic(&out.join("aggregate.csv"), &flush(table)?)?;
    write_atomic(&out.join("aggregate-curves.csv"), &flush(curves)?)?;
    write_atomic(&out.join("aggregate.json"), &json_bytes(&json))?;
    Ok(json)
}

/// `skycell aggregate`.
pub fn aggregate(a: AggregateArgs) -> Result<(), Failure> {
    let mut runs = Runs::new();
    for dir in &a.dirs {
        for folder in run_folders(dir)? {
            add_folder(&mut runs, &folder)?;
        }
    }
    let mut ordered: Vec<_> = runs.into_values().filter(|(_, seeds)| !seeds.is_empty()).collect();
    if ordered.is_empty() {
        return Err(input(anyhow!("no finished seeds (seed-<s>/summary.json) in {:?}", a.dirs)));
    }
    ordered.sort_by(|x, y| (x.0.index, &x.0.name).cmp(&(y.0.index, &y.0.name)));
    let json = write_tables(&ordered, &a.out)?;
    let labels: Vec<String> = json.iter().map(|r| format!("{} (n={})", r.run, r.seeds.len())).collect();
    let mean: Vec<f64> = json.iter().map(|r| r.avg_sum_rate.mean).collect();
    let half: Vec<f64> = json.iter().map(|r| r.avg_sum_rate.ci95).collect();
    let fig = figures::bars(
        &labels,
        &mean,
        &half,
        "Greedy policy per configuration (mean and 95% CI over seeds)",
        "average sum-rate (bit/s/Hz)",
    )
    .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(&a.out, "aggregate", &fig)?;
    if !a.quiet {
        for r in &json {
            println!(
                "{:<24} n={:<3} avg sum-rate {:.3} ± {:.3} bit/s/Hz",
                r.run,
                r.seeds.len(),
                r.avg_sum_rate.mean,
                r.avg_sum_rate.ci95
            );
        }
        println!("wrote {}", a.out.display());
    }
    Ok(())
}
