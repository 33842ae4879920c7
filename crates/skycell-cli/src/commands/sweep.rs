//! `skycell sweep`: many trainings spread over machines (and
//! `skycell aggregate`, in its own module, their merge).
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
use skycell::training::Trainer;

use crate::cli::{ConfigArgs, SweepArgs};
use crate::output::{json_bytes, write_atomic};
use crate::run::{MetricsStart, RunOptions, run_single};
use crate::setup::{load, memory_gate, set_threads};
use crate::{Failure, input};
use skycell::report::tally::TrainTally;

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
pub(super) struct RunInfo {
    /// The run's name (its folder).
    pub name: String,
    /// Its position in the manifest (orders the aggregate).
    pub index: usize,
    /// Its overrides as `key=value` strings.
    pub set: Vec<String>,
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
    let jobs = shard_jobs(&manifest, &base, &a)?;
    // The largest job, as many at once as there are threads.
    let largest = jobs.iter().map(|j| skycell::memory::training(&j.cfg)).max_by_key(|e| e.total()).unwrap_or_default();
    let at_once = jobs.len().min(a.threads.unwrap_or_else(rayon::current_num_threads));
    if memory_gate(largest.times(at_once), &a.memory)? {
        return Ok(());
    }
    set_threads(a.threads)?;
    for (r, spec) in manifest.runs.iter().enumerate() {
        if jobs.iter().any(|j| j.run == r) {
            let info = RunInfo { name: spec.name.clone(), index: r, set: overrides(spec) };
            write_atomic(&a.out.join(&spec.name).join("run.json"), &json_bytes(&info))?;
        }
    }
    let done = jobs.par_iter().map(|job| run_job(job, &a.out)).collect::<Result<Vec<bool>, Failure>>()?;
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

/// This shard's jobs (runs x seeds, runs outer), every job's config of the
/// whole manifest checked before anything runs.
fn shard_jobs<'m>(manifest: &'m Manifest, base: &ConfigArgs, a: &SweepArgs) -> Result<Vec<Job<'m>>, Failure> {
    let mut jobs = Vec::new();
    for (r, spec) in manifest.runs.iter().enumerate() {
        for (s, &seed) in manifest.seeds.iter().enumerate() {
            let index = r * manifest.seeds.len() + s;
            let mut sets = overrides(spec);
            sets.push(format!("seed={seed}"));
            let (cfg, _) = load(base, &sets).map_err(|e| match e {
                Failure::Input(e) => input(anyhow!("run {:?}: {e:#}", spec.name)),
                other => other,
            })?;
            cfg.validate().map_err(|e| input(anyhow!("run {:?}: {e}", spec.name)))?;
            if index % a.shard_count == a.shard_index {
                jobs.push(Job { index, run: r, seed, cfg, spec });
            }
        }
    }
    Ok(jobs)
}

/// Trains one job into OUT/<run>/seed-<s>/, unless a finished run of the
/// same config is there already (then `false`).
fn run_job(job: &Job<'_>, out: &Path) -> Result<bool, Failure> {
    let dir = out.join(&job.spec.name).join(format!("seed-{}", job.seed));
    let same_config = std::fs::read_to_string(dir.join("config.toml")).ok().as_deref()
        == Some(crate::setup::written_config(&job.cfg, &dir).as_str());
    if same_config && dir.join("summary.json").is_file() {
        return Ok(false);
    }
    let sc = job.cfg.validate().map_err(input)?;
    let opts = RunOptions {
        name: &job.spec.name,
        out: &dir,
        quiet: true,
        checkpoint_every: usize::MAX,
        stop: None,
        replay: false,
        npy: crate::run::wants_npy(crate::cli::PolicyFormat::Auto, &sc),
        keep_rates: false,
        style: skycell::report::figures::Style::Screen,
    };
    run_single(&sc, Trainer::new(&sc), TrainTally::new(sc.config().learning.episodes), MetricsStart::Fresh, &opts)?;
    Ok(true)
}
