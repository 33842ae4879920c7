//! `skycell sweep` and `skycell aggregate`: many trainings spread over
//! machines, and their merge.
//!
//! A manifest is a TOML list of runs (a name and config overrides) and a list
//! of seeds. Its jobs are runs x seeds, runs outer, seeds inner, numbered
//! from 0; shard I of N runs the jobs whose index % N == I, each into
//! `OUT/<run name>/seed-<s>/` (the single-run outputs of `skycell train`), and
//! writes `OUT/<run name>/run.json` (the run's name, index and overrides).
//! A job is deterministic in its config and seed, so the merge of any
//! sharding equals the unsharded sweep bit for bit. A job whose folder
//! already holds a `summary.json` with the same `config.toml` is skipped, so
//! a preempted shard is simply started again.
//!
//! `aggregate` reads such folders (any number, from any shards), and writes
//! `aggregate.csv` (`run,n_seeds,mean_avg_sum_rate,ci95_avg_sum_rate`: the
//! greedy policy's evaluated average sum-rate, mean and 95% CI over seeds),
//! `aggregate.json` (the same with seeds, overrides and the direct-flight
//! baseline), `aggregate-curves.csv` (training curve per run, mean and CI
//! over seeds per episode) and a bar figure.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use skycell::config::Config;
use skycell::report::{self, Summary, figures};
use skycell::stats::MeanCi;
use skycell::training::Trainer;

use crate::cli::{AggregateArgs, SweepArgs};
use crate::commands::{load, run_single, set_threads};
use crate::output::{json_bytes, write_atomic, write_figure};
use crate::{Failure, input};

/// The manifest file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    /// Seeds of every run.
    seeds: Vec<u64>,
    /// Optional base config file, relative to the manifest.
    #[serde(default)]
    config: Option<PathBuf>,
    /// The runs.
    runs: Vec<RunSpec>,
}

/// One configuration of a manifest.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunSpec {
    name: String,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
}

/// `OUT/<run>/run.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct RunInfo {
    /// The run's name (its folder).
    name: String,
    /// Its position in the manifest (orders the aggregate).
    index: usize,
    /// Its overrides as `key=value` strings.
    set: Vec<String>,
}

/// One job: a run and a seed.
struct Job<'m> {
    index: usize,
    run: usize,
    seed: u64,
    cfg: Config,
    spec: &'m RunSpec,
}

fn valid_name(s: &str) -> bool {
    !s.is_empty() && s != "." && s != ".." && s.chars().all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
}

fn read_manifest(path: &Path) -> Result<Manifest, Failure> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read manifest {}", path.display()))
        .map_err(input)?;
    let m: Manifest = toml::from_str(&text).map_err(|e| input(anyhow!("manifest {}: {e}", path.display())))?;
    if m.seeds.is_empty() || m.runs.is_empty() {
        return Err(input(anyhow!("manifest {}: `seeds` and `runs` must not be empty", path.display())));
    }
    let mut seeds = m.seeds.clone();
    seeds.sort_unstable();
    seeds.dedup();
    if seeds.len() != m.seeds.len() {
        return Err(input(anyhow!("manifest {}: `seeds` = {:?} repeats a seed", path.display(), m.seeds)));
    }
    let mut names = std::collections::BTreeSet::new();
    for r in &m.runs {
        if !valid_name(&r.name) {
            return Err(input(anyhow!(
                "manifest {}: run name {:?} must be letters, digits, '.', '_' or '-' (it names a folder)",
                path.display(),
                r.name
            )));
        }
        if !names.insert(r.name.as_str()) {
            return Err(input(anyhow!("manifest {}: run name {:?} appears twice", path.display(), r.name)));
        }
    }
    Ok(m)
}

fn overrides(spec: &RunSpec) -> Vec<String> {
    spec.set.iter().map(|(k, v)| format!("{k}={v}")).collect()
}

/// `skycell sweep`.
pub fn sweep(a: SweepArgs) -> Result<(), Failure> {
    if a.shard_count == 0 || a.shard_index >= a.shard_count {
        return Err(input(anyhow!(
            "`--shard-index {}` `--shard-count {}`: need shard-count >= 1 and 0 <= shard-index < shard-count",
            a.shard_index,
            a.shard_count
        )));
    }
    let manifest = read_manifest(&a.manifest)?;
    let mut base = a.config.clone();
    if let Some(c) = &manifest.config {
        if base.config.is_some() {
            return Err(input(anyhow!("the manifest names a config and so does `--config`; keep one")));
        }
        let dir = a.manifest.parent().unwrap_or(Path::new("."));
        base.config = Some(dir.join(c));
    }
    // Every job's config is checked before anything runs.
    let mut jobs = Vec::new();
    for (r, spec) in manifest.runs.iter().enumerate() {
        for (s, &seed) in manifest.seeds.iter().enumerate() {
            let index = r * manifest.seeds.len() + s;
            let mut sets = overrides(spec);
            sets.push(format!("seed={seed}"));
            let (cfg, _) = load(&base, &sets).map_err(|e| match e {
                Failure::Input(e) => input(anyhow!("run {:?}: {e:#}", spec.name)),
                other => other,
            })?;
            cfg.validate().map_err(|e| input(anyhow!("run {:?}: {e}", spec.name)))?;
            if index % a.shard_count == a.shard_index {
                jobs.push(Job { index, run: r, seed, cfg, spec });
            }
        }
    }
    set_threads(a.threads)?;
    for (r, spec) in manifest.runs.iter().enumerate() {
        if jobs.iter().any(|j| j.run == r) {
            let info = RunInfo { name: spec.name.clone(), index: r, set: overrides(spec) };
            write_atomic(&a.out.join(&spec.name).join("run.json"), &json_bytes(&info))?;
        }
    }
    let done = jobs
        .par_iter()
        .map(|job| -> Result<bool, Failure> {
            let dir = a.out.join(&job.spec.name).join(format!("seed-{}", job.seed));
            let same_config = std::fs::read_to_string(dir.join("config.toml")).ok().as_deref()
                == Some(job.cfg.to_annotated_toml().as_str());
            if same_config && dir.join("summary.json").is_file() {
                return Ok(false);
            }
            let sc = job.cfg.validate().map_err(input)?;
            run_single(&sc, &job.spec.name, &dir, Trainer::new(&sc), Vec::new(), true, usize::MAX, None)?;
            Ok(true)
        })
        .collect::<Result<Vec<bool>, Failure>>()?;
    if !a.quiet {
        let ran = done.iter().filter(|&&d| d).count();
        let ids: Vec<String> = jobs.iter().map(|j| j.index.to_string()).collect();
        println!(
            "shard {}/{}: {} jobs [{}], {} trained, {} already done; wrote {}",
            a.shard_index,
            a.shard_count,
            jobs.len(),
            ids.join(","),
            ran,
            jobs.len() - ran,
            a.out.display()
        );
    }
    Ok(())
}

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

/// `skycell aggregate`.
pub fn aggregate(a: AggregateArgs) -> Result<(), Failure> {
    // name -> (info, seed -> result)
    let mut runs: BTreeMap<String, (RunInfo, BTreeMap<u64, SeedResult>)> = BTreeMap::new();
    for dir in &a.dirs {
        for folder in run_folders(dir)? {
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
            let mut seeds: Vec<PathBuf> = std::fs::read_dir(&folder)?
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
        }
    }
    let mut ordered: Vec<_> = runs.into_values().filter(|(_, seeds)| !seeds.is_empty()).collect();
    if ordered.is_empty() {
        return Err(input(anyhow!("no finished seeds (seed-<s>/summary.json) in {:?}", a.dirs)));
    }
    ordered.sort_by(|x, y| (x.0.index, &x.0.name).cmp(&(y.0.index, &y.0.name)));
    let mut table = csv::Writer::from_writer(Vec::new());
    let mut curves = csv::Writer::from_writer(Vec::new());
    let mut json = Vec::new();
    for (info, seeds) in &ordered {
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
    write_atomic(&a.out.join("aggregate.csv"), &flush(table)?)?;
    write_atomic(&a.out.join("aggregate-curves.csv"), &flush(curves)?)?;
    write_atomic(&a.out.join("aggregate.json"), &json_bytes(&json))?;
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
