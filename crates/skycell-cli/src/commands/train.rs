//! `skycell train`: one run, a resumed run, or many seeds in parallel.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, anyhow};
use rayon::prelude::*;
use serde::Serialize;
use skycell::config::Config;
use skycell::report::figures;
use skycell::report::policy::Checkpoint;
use skycell::report::{self, Summary};
use skycell::stats::MeanCi;
use skycell::training::Trainer;

use crate::cli::TrainArgs;
use crate::output::{json_bytes, write_atomic, write_figure};
use crate::run::{MetricsStart, RunOptions, run_single, stop_flag};
use crate::setup::{load_scenario, memory_gate, set_threads};
use crate::{Failure, input};
use skycell::report::tally::{TrainTally, smoothing_window};

pub fn train(a: TrainArgs) -> Result<(), Failure> {
    if a.checkpoint_every == 0 {
        return Err(input(anyhow!("`--checkpoint-every` is 0; must be >= 1")));
    }
    if let Some(dir) = &a.resume {
        return resume(dir, &a);
    }
    let mut extra = Vec::new();
    if let Some(e) = a.episodes {
        extra.push(format!("learning.episodes={e}"));
    }
    if let Some(s) = a.seed {
        extra.push(format!("seed={s}"));
    }
    let (cfg, sc, name) = load_scenario(&a.config, &extra)?;
    let parallel = a.seeds.as_ref().map_or(1, |s| s.0.len().min(a.threads.unwrap_or_else(rayon::current_num_threads)));
    if memory_gate(skycell::memory::training(&cfg).times(parallel), &a.memory)? {
        return Ok(());
    }
    set_threads(a.threads)?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&name));
    match &a.seeds {
        None => {
            let opts = RunOptions {
                name: &name,
                out: &out,
                quiet: a.quiet,
                checkpoint_every: a.checkpoint_every,
                stop: Some(stop_flag()),
                replay: !a.no_replay,
                npy: crate::run::wants_npy(a.policy_format, &sc),
                keep_rates: false,
                style: a.style.into(),
            };
            let fresh = TrainTally::new(sc.config().learning.episodes);
            let (summary, _) = run_single(&sc, Trainer::new(&sc), fresh, MetricsStart::Fresh, &opts)?;
            if !a.quiet {
                print_summary(&summary, &out);
            }
        }
        Some(seeds) => run_seeds(&cfg, &name, &seeds.0, &out, a.quiet, a.policy_format)?,
    }
    Ok(())
}

/// `train --resume DIR`: the run's own config, Q-tables and metrics.
fn resume(dir: &Path, a: &TrainArgs) -> Result<(), Failure> {
    if a.config.config.is_some() || !a.config.set.is_empty() {
        return Err(input(anyhow!("`--resume` continues a run with its own config: drop `--config` and `--set`")));
    }
    let path = dir.join("checkpoint.json");
    let bytes = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display())).map_err(input)?;
    let ck = Checkpoint::from_json_with(&bytes, crate::run::read_beside(dir))
        .map_err(|e| input(anyhow!("{}: {e}", path.display())))?;
    let sc = ck.policy.config.validate().map_err(input)?;
    let agents = ck.policy.tables_for(&sc).map_err(input)?;
    let metrics = dir.join("metrics.csv");
    let file =
        std::fs::File::open(&metrics).with_context(|| format!("cannot read {}", metrics.display())).map_err(input)?;
    let (tally, len) =
        ck.tally_from(std::io::BufReader::new(file)).map_err(|e| input(anyhow!("{}: {e}", metrics.display())))?;
    set_threads(a.threads)?;
    let out = a.out.clone().unwrap_or_else(|| dir.to_path_buf());
    let trainer = if ck.learners.len() == agents.len() {
        Trainer::resume_with(&sc, agents, ck.learners, ck.policy.episodes_trained)
    } else {
        Trainer::resume(&sc, agents, ck.policy.episodes_trained)
    };
    let opts = RunOptions {
        name: &ck.config_name,
        out: &out,
        quiet: a.quiet,
        checkpoint_every: a.checkpoint_every,
        stop: Some(stop_flag()),
        replay: !a.no_replay,
        npy: crate::run::wants_npy(a.policy_format, &sc),
        keep_rates: false,
        style: a.style.into(),
    };
    let start = match len {
        Some(len) => MetricsStart::Prefix { from: &metrics, len },
        None => MetricsStart::Records(&ck.records),
    };
    let (summary, _) = run_single(&sc, trainer, tally, start, &opts)?;
    if !a.quiet {
        print_summary(&summary, &out);
    }
    Ok(())
}

fn print_summary(s: &Summary, out: &Path) {
    let e = &s.eval;
    let d = &s.baselines.direct;
    println!(
        "trained {} episodes in {:.2} s ({:.0} env-steps/s)",
        s.train.episodes, s.train.wall_s, s.train.env_steps_per_s
    );
    println!(
        "greedy policy: avg sum-rate {:.3} ± {:.3} bit/s/Hz over {} flights, arrival {:.0}%, {} collisions",
        e.avg_sum_rate.mean,
        e.avg_sum_rate.ci95,
        e.flights,
        e.arrival_rate * 100.0,
        e.collisions
    );
    println!("direct flight: avg sum-rate {:.3} ± {:.3} bit/s/Hz", d.avg_sum_rate.mean, d.avg_sum_rate.ci95);
    println!("wrote {}", out.display());
}

/// One row of the aggregate `metrics.csv` of `--seeds`.
#[derive(Serialize)]
struct SeedRow {
    episode: usize,
    mean_avg_sum_rate: f64,
    ci95_avg_sum_rate: f64,
    n_seeds: usize,
}

/// `train --seeds`: independent runs in parallel, each in DIR/seed-<s>/, then
/// the aggregate over seeds.
fn run_seeds(
    cfg: &Config,
    name: &str,
    seeds: &[u64],
    out: &Path,
    quiet: bool,
    policy_format: crate::cli::PolicyFormat,
) -> Result<(), Failure> {
    let scenarios = seeds
        .iter()
        .map(|&s| {
            let mut c = cfg.clone();
            c.seed = s;
            c.validate().map_err(input)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let start = Instant::now();
    let runs = scenarios
        .par_iter()
        .zip(seeds.par_iter())
        .map(|(sc, s)| {
            let dir = out.join(format!("seed-{s}"));
            let opts = RunOptions {
                name,
                out: &dir,
                quiet: true,
                checkpoint_every: usize::MAX,
                stop: None,
                replay: false,
                npy: crate::run::wants_npy(policy_format, sc),
                keep_rates: true,
                style: skycell::report::figures::Style::Screen,
            };
            let fresh = TrainTally::new(sc.config().learning.episodes);
            run_single(sc, Trainer::new(sc), fresh, MetricsStart::Fresh, &opts)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let wall = start.elapsed().as_secs_f64();
    let episodes = write_mean_curve(out, &runs)?;
    let aggregate = SeedsSummary::of(name, seeds, &runs);
    write_atomic(&out.join("seeds.json"), &json_bytes(&aggregate))?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &aggregate.per_seed {
        w.serialize(r)?;
    }
    write_atomic(&out.join("seeds.csv"), &w.into_inner().map_err(|e| anyhow!("{e}"))?)?;
    if !quiet {
        let m = aggregate.greedy_over_seeds;
        println!(
            "trained {} seeds x {} episodes in {wall:.2} s on {} threads; greedy avg sum-rate {:.3} ± {:.3} bit/s/Hz (95% CI over the seeds' means; each seed's own ± over its flights is in seeds.csv)",
            seeds.len(),
            episodes,
            rayon::current_num_threads(),
            m.mean,
            m.ci95
        );
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The aggregate of `--seeds`' training curves: `metrics.csv` (mean and CI
/// over seeds per episode) and the convergence figure; the episodes shared.
fn write_mean_curve(out: &Path, runs: &[(Summary, Vec<f64>)]) -> Result<usize, Failure> {
    let curves: Vec<&Vec<f64>> = runs.iter().map(|(_, rates)| rates).collect();
    let episodes = curves.iter().map(|c| c.len()).min().unwrap_or(0);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut mean = Vec::with_capacity(episodes);
    let mut half = Vec::with_capacity(episodes);
    for e in 0..episodes {
        let xs: Vec<f64> = curves.iter().map(|c| c[e]).collect();
        let m = MeanCi::of(&xs);
        w.serialize(SeedRow { episode: e, mean_avg_sum_rate: m.mean, ci95_avg_sum_rate: m.ci95, n_seeds: xs.len() })?;
        mean.push(m.mean);
        half.push(m.ci95);
    }
    write_atomic(&out.join("metrics.csv"), &w.into_inner().map_err(|e| anyhow!("{e}"))?)?;
    let window = smoothing_window(episodes);
    let sm = report::moving_average(&mean, window);
    let sh = report::moving_average(&half, window);
    let fig = figures::band(
        &sm,
        &sh,
        &format!("Average sum-rate over {} seeds (moving average over {window} episodes)", runs.len()),
        "episode",
        "average sum-rate (bit/s/Hz)",
    )
    .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "convergence", &fig)?;
    Ok(episodes)
}

/// One seed of `seeds.csv`: its greedy policy and direct flight over its
/// own evaluation flights.
#[derive(Serialize)]
struct SeedEval {
    /// The training seed (its evaluation flights draw from it too).
    seed: u64,
    /// The greedy policy's average sum-rate, bits/s/Hz: mean over the flights.
    greedy_mean: f64,
    /// Its 95% CI over the flights (the fading draws only).
    greedy_ci95: f64,
    /// Fraction of (flight, ABS) pairs landed by T.
    arrival_rate: f64,
    /// Collision events over the flights.
    collisions: u64,
    /// The direct flight on the same draws, bits/s/Hz.
    direct_mean: f64,
}

/// `seeds.json` of `train --seeds`: the spread over training seeds beside
/// each seed's spread over its flights.
#[derive(Serialize)]
struct SeedsSummary {
    /// skycell version.
    version: &'static str,
    /// The config's name.
    config_name: String,
    /// Evaluation flights per seed.
    flights: usize,
    /// The greedy policy's average sum-rate over seeds, bits/s/Hz: the mean
    /// of the seeds' means and its 95% CI over seeds (Student's t).
    greedy_over_seeds: MeanCi,
    /// The direct flight over seeds, likewise.
    direct_over_seeds: MeanCi,
    /// Per seed.
    per_seed: Vec<SeedEval>,
}

impl SeedsSummary {
    fn of(name: &str, seeds: &[u64], runs: &[(Summary, Vec<f64>)]) -> Self {
        let per_seed: Vec<SeedEval> = seeds
            .iter()
            .zip(runs)
            .map(|(&seed, (s, _))| SeedEval {
                seed,
                greedy_mean: s.eval.avg_sum_rate.mean,
                greedy_ci95: s.eval.avg_sum_rate.ci95,
                arrival_rate: s.eval.arrival_rate,
                collisions: s.eval.collisions,
                direct_mean: s.baselines.direct.avg_sum_rate.mean,
            })
            .collect();
        let over = |f: fn(&SeedEval) -> f64| MeanCi::of(&per_seed.iter().map(f).collect::<Vec<_>>());
        SeedsSummary {
            version: skycell::VERSION,
            config_name: name.to_string(),
            flights: runs.first().map_or(0, |(s, _)| s.eval.flights),
            greedy_over_seeds: over(|r| r.greedy_mean),
            direct_over_seeds: over(|r| r.direct_mean),
            per_seed,
        }
    }
}
