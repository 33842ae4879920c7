//! One function per subcommand; each reads top to bottom as a pipeline:
//! config -> scenario -> library -> writers.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, anyhow};
use rayon::prelude::*;
use serde::Serialize;
use skycell::config::Config;
use skycell::policy::Direct;
use skycell::report::figures::{self, PathSet, Reference};
use skycell::report::policy::{Checkpoint, PolicyFile};
use skycell::report::{self, Baselines, Summary};
use skycell::scenario::Scenario;
use skycell::stats::MeanCi;
use skycell::training::Observer;
use skycell::training::{self, EpisodeRecord, Evaluation, Trainer};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::cli::{BenchArgs, ChannelArgs, Cli, Command, CompareArgs, ConfigArgs, EvalArgs, StudyArgs, TrainArgs};
use crate::output::{json_bytes, write_atomic, write_figure};
use crate::progress::Progress;
use crate::{Failure, input};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Train(a) => train(a),
        Command::Config => {
            print!("{}", Config::default().to_annotated_toml());
            Ok(())
        }
        Command::Channel(a) => channel(a),
        Command::Alloc => alloc(),
        Command::Bench(a) => bench(a),
        Command::Eval(a) => eval(a),
        Command::Compare(a) => compare(a),
        Command::Study(a) => study(a),
        Command::Sweep(a) => crate::sweep::sweep(a),
        Command::Aggregate(a) => crate::sweep::aggregate(a),
    }
}

/// Loads the config file (or the defaults), applies `--set` and the extra
/// overrides; returns it with its name (file stem, or "paper").
pub(crate) fn load(args: &ConfigArgs, extra: &[String]) -> Result<(Config, String), Failure> {
    let (text, name) = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read config {}", path.display()))
                .map_err(input)?;
            let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("config").to_string();
            (text, name)
        }
        None => (String::new(), "paper".to_string()),
    };
    let mut sets = args.set.clone();
    sets.extend_from_slice(extra);
    let cfg = Config::from_toml_with_overrides(&text, &sets).map_err(|e| match &args.config {
        Some(p) => input(anyhow!("{}: {e}", p.display())),
        None => input(e),
    })?;
    Ok((cfg, name))
}

pub(crate) fn set_threads(threads: Option<usize>) -> Result<(), Failure> {
    if let Some(t) = threads {
        if t == 0 {
            return Err(input(anyhow!("`--threads` is 0; must be >= 1")));
        }
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global().ok();
    }
    Ok(())
}

/// Parses `A..B` (inclusive) or `A,B,C`.
fn parse_seeds(s: &str) -> Result<Vec<u64>, Failure> {
    let bad = || input(anyhow!("`--seeds {s}`: expected a range `A..B` (inclusive) or a list `A,B,C` of integers"));
    let seeds: Vec<u64> = if let Some((a, b)) = s.split_once("..") {
        let a: u64 = a.trim().parse().map_err(|_| bad())?;
        let b: u64 = b.trim().trim_start_matches('=').parse().map_err(|_| bad())?;
        if b < a || b - a >= 100_000 {
            return Err(input(anyhow!("`--seeds {s}`: the range must be ascending and hold at most 100000 seeds")));
        }
        (a..=b).collect()
    } else {
        s.split(',').map(|x| x.trim().parse::<u64>().map_err(|_| bad())).collect::<Result<_, _>>()?
    };
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() != seeds.len() || seeds.is_empty() {
        return Err(input(anyhow!("`--seeds {s}`: seeds must be distinct and at least one")));
    }
    Ok(seeds)
}

fn train(a: TrainArgs) -> Result<(), Failure> {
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
    let (cfg, name) = load(&a.config, &extra)?;
    let sc = cfg.validate().map_err(input)?;
    let seeds = a.seeds.as_deref().map(parse_seeds).transpose()?;
    set_threads(a.threads)?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&name));
    match seeds {
        None => {
            let stop = stop_flag();
            let (summary, _) =
                run_single(&sc, &name, &out, Trainer::new(&sc), Vec::new(), a.quiet, a.checkpoint_every, Some(stop))?;
            if !a.quiet {
                print_summary(&summary, &out);
            }
        }
        Some(seeds) => run_seeds(&cfg, &name, &seeds, &out, a.quiet)?,
    }
    Ok(())
}

/// A flag set by Ctrl-C (SIGINT) or SIGTERM.
fn stop_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // Only one handler per process; a second call (tests) keeps the first.
    let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
    flag
}

/// `train --resume DIR`: the run's own config, Q-tables and metrics.
fn resume(dir: &Path, a: &TrainArgs) -> Result<(), Failure> {
    if a.config.config.is_some() || !a.config.set.is_empty() {
        return Err(input(anyhow!("`--resume` continues a run with its own config: drop `--config` and `--set`")));
    }
    let path = dir.join("checkpoint.json");
    let bytes = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display())).map_err(input)?;
    let ck = Checkpoint::from_json(&bytes).map_err(|e| input(anyhow!("{}: {e}", path.display())))?;
    let sc = ck.policy.config.validate().map_err(input)?;
    let agents = ck.policy.tables_for(&sc).map_err(input)?;
    set_threads(a.threads)?;
    let out = a.out.clone().unwrap_or_else(|| dir.to_path_buf());
    let trainer = if ck.learners.len() == agents.len() {
        Trainer::resume_with(&sc, agents, ck.learners, ck.policy.episodes_trained)
    } else {
        Trainer::resume(&sc, agents, ck.policy.episodes_trained)
    };
    let (summary, _) =
        run_single(&sc, &ck.config_name, &out, trainer, ck.records, a.quiet, a.checkpoint_every, Some(stop_flag()))?;
    if !a.quiet {
        print_summary(&summary, &out);
    }
    Ok(())
}

fn write_checkpoint(
    sc: &Arc<Scenario>,
    name: &str,
    out: &Path,
    t: &Trainer,
    records: &[EpisodeRecord],
) -> Result<(), Failure> {
    let ck = Checkpoint {
        policy: PolicyFile::new(sc, &t.agents, t.episode),
        config_name: name.into(),
        records: records.to_vec(),
        learners: t.learners.clone(),
    };
    write_atomic(&out.join("checkpoint.json"), &ck.to_json())?;
    Ok(())
}

/// The training's observer in the binary: the progress bar, a checkpoint
/// every `every` episodes, and a stop on SIGINT/SIGTERM after writing one.
struct RunObserver<'x> {
    progress: Progress,
    sc: &'x Arc<Scenario>,
    name: &'x str,
    out: &'x Path,
    every: usize,
    stop: Option<Arc<AtomicBool>>,
    stopped: bool,
    error: Option<Failure>,
}

impl Observer for RunObserver<'_> {
    fn on_episode(&mut self, records: &[EpisodeRecord], trainer: &Trainer) -> std::ops::ControlFlow<()> {
        let _ = self.progress.on_episode(records, trainer);
        self.stopped = self.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst));
        if (trainer.episode.is_multiple_of(self.every) || self.stopped)
            && let Err(e) = write_checkpoint(self.sc, self.name, self.out, trainer, records)
        {
            self.error = Some(e);
            return std::ops::ControlFlow::Break(());
        }
        if self.stopped { std::ops::ControlFlow::Break(()) } else { std::ops::ControlFlow::Continue(()) }
    }
}

/// Trains (from `trainer`'s state, after `records`), checkpointing every
/// `every` episodes, then evaluates and writes the run's folder. Returns the
/// summary and every episode's record.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_single(
    sc: &Arc<Scenario>,
    name: &str,
    out: &Path,
    trainer: Trainer,
    records: Vec<EpisodeRecord>,
    quiet: bool,
    every: usize,
    stop: Option<Arc<AtomicBool>>,
) -> Result<(Summary, Vec<EpisodeRecord>), Failure> {
    let total = sc.config.learning.episodes;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("config.toml"), sc.config.to_annotated_toml().as_bytes())?;
    let progress = Progress::new(total, trainer.episode, quiet);
    let mut obs = RunObserver { progress, sc, name, out, every, stop, stopped: false, error: None };
    let run = training::train_from(trainer, records, &mut obs);
    obs.progress.finish();
    if let Some(e) = obs.error {
        return Err(e);
    }
    if obs.stopped && run.interrupted {
        return Err(Failure::Interrupted(anyhow!(
            "interrupted after episode {} of {total}; checkpoint written: resume with `skycell train --resume {}`",
            run.records.len(),
            out.display()
        )));
    }
    let summary = Summary::of_training(sc, name, &run);
    write_run(sc, out, &run.records, &summary, &run.agents)?;
    // The run is complete: its results supersede the checkpoint.
    let _ = std::fs::remove_file(out.join("checkpoint.json"));
    Ok((summary, run.records))
}

fn smoothing_window(episodes: usize) -> usize {
    (episodes / 50).clamp(1, 100)
}

/// Writes config.toml, metrics.csv, summary.json, policy.json and the two
/// figures of one run.
fn write_run(
    sc: &Arc<Scenario>,
    out: &Path,
    records: &[EpisodeRecord],
    s: &Summary,
    agents: &[skycell::agent::QTable],
) -> Result<(), Failure> {
    write_atomic(&out.join("metrics.csv"), &report::metrics_csv(sc.num_abs, records))?;
    write_atomic(&out.join("summary.json"), &json_bytes(s))?;
    write_atomic(&out.join("policy.json"), &PolicyFile::new(sc, agents, records.len()).to_json())?;
    let title = format!(
        "Greedy trajectories after {} episodes (avg sum-rate {:.2} bit/s/Hz)",
        s.train.episodes, s.eval.avg_sum_rate.mean
    );
    let map = figures::trajectory_map(sc, &[PathSet { title, paths: s.trajectories.clone() }])
        .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "trajectory", &map)?;
    let rates: Vec<f64> = records.iter().map(|r| r.avg_sum_rate).collect();
    let refs = [
        Reference { label: "greedy policy, evaluation".into(), value: s.eval.avg_sum_rate.mean },
        Reference { label: "direct flight, evaluation".into(), value: s.baselines.direct.avg_sum_rate.mean },
    ];
    let conv = figures::convergence(
        &rates,
        smoothing_window(rates.len()),
        &refs,
        "Average sum-rate over the training episodes",
    )
    .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "convergence", &conv)?;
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
fn run_seeds(cfg: &Config, name: &str, seeds: &[u64], out: &Path, quiet: bool) -> Result<(), Failure> {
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
            run_single(sc, name, &out.join(format!("seed-{s}")), Trainer::new(sc), Vec::new(), true, usize::MAX, None)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let wall = start.elapsed().as_secs_f64();
    let curves: Vec<Vec<f64>> = runs.iter().map(|(_, recs)| recs.iter().map(|r| r.avg_sum_rate).collect()).collect();
    let episodes = curves.iter().map(Vec::len).min().unwrap_or(0);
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
        &format!("Average sum-rate over {} seeds (moving average over {window} episodes)", seeds.len()),
        "episode",
        "average sum-rate (bit/s/Hz)",
    )
    .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "convergence", &fig)?;
    if !quiet {
        let evals: Vec<f64> = runs.iter().map(|(s, _)| s.eval.avg_sum_rate.mean).collect();
        let m = MeanCi::of(&evals);
        println!(
            "trained {} seeds x {} episodes in {wall:.2} s on {} threads; greedy avg sum-rate {:.3} ± {:.3} bit/s/Hz over seeds",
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

fn channel(a: ChannelArgs) -> Result<(), Failure> {
    let (cfg, _) = load(&a.config, &[])?;
    let sc = cfg.validate().map_err(input)?;
    let h = a.altitude_m.unwrap_or(sc.altitude_m);
    if !(h.is_finite() && h > 0.0) {
        return Err(input(anyhow!("`--altitude-m` is {h}; must be finite and > 0")));
    }
    if !(a.max_distance_m.is_finite() && a.max_distance_m >= 0.0 && a.max_distance_m <= 1e7) {
        return Err(input(anyhow!("`--max-distance-m` is {}; must be in 0..=1e7", a.max_distance_m)));
    }
    if !(a.step_m.is_finite() && a.step_m > 0.0) || a.max_distance_m / a.step_m > 1e7 {
        return Err(input(anyhow!("`--step-m` is {}; must be > 0 and give at most 1e7 rows", a.step_m)));
    }
    let mut w = csv::Writer::from_writer(std::io::stdout().lock());
    let rows = (a.max_distance_m / a.step_m + 1e-9).floor() as usize;
    for i in 0..=rows {
        w.serialize(sc.channel.budget(h, i as f64 * a.step_m))?;
    }
    w.flush()?;
    Ok(())
}

fn alloc() -> Result<(), Failure> {
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text).context("cannot read stdin")?;
    let inst: skycell::allocation::Instance =
        serde_json::from_str(&text).map_err(|e| input(anyhow!("alloc input is not a valid instance: {e}")))?;
    let sol = inst.solve().map_err(input)?;
    println!("{}", serde_json::to_string(&sol)?);
    Ok(())
}

/// `skycell bench` output.
#[derive(Serialize)]
struct Bench {
    env_steps_per_s: f64,
    abs_steps_per_s: f64,
    alloc_calls_per_s: f64,
    threads: usize,
    scenario: skycell::scenario::Size,
    env_steps: u64,
    wall_s: f64,
    version: &'static str,
}

fn bench(a: BenchArgs) -> Result<(), Failure> {
    let (cfg, _) = load(&a.config, &[])?;
    let sc = cfg.validate().map_err(input)?;
    if a.threads == 0 || a.steps == 0 {
        return Err(input(anyhow!("`--threads` and `--steps` must be >= 1")));
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.threads).build().map_err(|e| anyhow!("{e}"))?;
    let start = Instant::now();
    let counts: Vec<(u64, u64, u64)> = pool.install(|| {
        (0..a.threads)
            .into_par_iter()
            .map(|i| {
                let mut c = sc.config.clone();
                c.seed = c.seed.wrapping_add(i as u64);
                let sc = c.validate().expect("validated above with another seed");
                let mut t = Trainer::new(&sc);
                let mut steps = 0;
                while steps < a.steps {
                    steps += t.run_episode().steps as u64;
                }
                (steps, t.env.abs_steps(), t.env.alloc_calls())
            })
            .collect()
    });
    let wall = start.elapsed().as_secs_f64();
    let total = |f: fn(&(u64, u64, u64)) -> u64| counts.iter().map(f).sum::<u64>() as f64 / wall;
    let out = Bench {
        env_steps_per_s: total(|c| c.0),
        abs_steps_per_s: total(|c| c.1),
        alloc_calls_per_s: total(|c| c.2),
        threads: a.threads,
        scenario: sc.size(),
        env_steps: counts.iter().map(|c| c.0).sum(),
        wall_s: wall,
        version: skycell::VERSION,
    };
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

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

fn eval(a: EvalArgs) -> Result<(), Failure> {
    let bytes = std::fs::read(&a.policy)
        .with_context(|| format!("cannot read policy {}", a.policy.display()))
        .map_err(input)?;
    let policy = PolicyFile::from_json(&bytes).map_err(|e| input(anyhow!("{}: {e}", a.policy.display())))?;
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
    let (ev, flights) = training::evaluate_greedy(&sc, &agents, sc.config.eval.flights);
    let (direct, _) = training::evaluate(&sc, &Direct { grid: &sc.grid, end: &sc.end }, sc.config.eval.flights);
    let s = EvalSummary {
        version: skycell::VERSION,
        policy: a.policy.display().to_string(),
        seed: sc.config.seed,
        scenario: sc.size(),
        trajectories: flights[0].path.iter().map(|p| report::path_m(&sc, p)).collect(),
        eval: ev,
        baselines: Baselines { direct },
    };
    write_atomic(&out.join("summary.json"), &json_bytes(&s))?;
    write_atomic(&out.join("config.toml"), sc.config.to_annotated_toml().as_bytes())?;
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

/// Peak resident memory of this process, MiB (Linux; 0 elsewhere).
fn peak_memory_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

fn compare(a: CompareArgs) -> Result<(), Failure> {
    let mut extra = Vec::new();
    if let Some(f) = a.flights {
        extra.push(format!("eval.flights={f}"));
    }
    let (cfg, name) = load(&a.config, &extra)?;
    let sc = cfg.validate().map_err(input)?;
    let methods: Vec<String> = a.methods.split(',').map(|m| m.trim().to_string()).filter(|m| !m.is_empty()).collect();
    if methods.is_empty() {
        return Err(input(anyhow!("`--methods` is empty; choose from {}", skycell::compare::METHODS.join(","))));
    }
    for m in &methods {
        if !skycell::compare::METHODS.contains(&m.as_str()) {
            return Err(input(anyhow!(
                "`--methods`: unknown method `{m}`; choose from {}",
                skycell::compare::METHODS.join(",")
            )));
        }
    }
    if a.samples == 0 || a.samples > 100_000 {
        return Err(input(anyhow!("`--samples` is {}; must be in 1..=100000", a.samples)));
    }
    let policy = match &a.policy {
        Some(p) => {
            let bytes =
                std::fs::read(p).with_context(|| format!("cannot read policy {}", p.display())).map_err(input)?;
            let file = PolicyFile::from_json(&bytes).map_err(|e| input(anyhow!("{}: {e}", p.display())))?;
            Some(file.tables_for(&sc).map_err(input)?)
        }
        None => None,
    };
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&name).join("compare"));
    // Q-learning: the saved policy, or a training with the config's budget.
    let (tables, train_wall) = if methods.iter().any(|m| m == "qlearning") {
        match policy {
            Some(t) => (Some(t), 0.0),
            None => {
                let mut progress = Progress::new(sc.config.learning.episodes, 0, a.quiet);
                let run = training::train(&sc, &mut progress);
                progress.finish();
                (Some(run.agents), run.wall_s)
            }
        }
    } else {
        (None, 0.0)
    };
    let mut cmp = skycell::compare::compare(
        &sc,
        &methods,
        sc.config.eval.flights,
        a.samples,
        tables.as_deref().map(|t| (t, train_wall)),
    );
    if let Some(o) = &mut cmp.optimum {
        o.peak_memory_mb = peak_memory_mb();
    }
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("compare.json"), &json_bytes(&cmp))?;
    write_atomic(&out.join("compare.csv"), &skycell::compare::csv(&cmp))?;
    let md = skycell::compare::markdown(&cmp);
    write_atomic(&out.join("compare.md"), md.as_bytes())?;
    write_atomic(&out.join("config.toml"), sc.config.to_annotated_toml().as_bytes())?;
    let panels: Vec<PathSet> = cmp
        .methods
        .iter()
        .map(|r| PathSet {
            title: format!("{} ({:.1} bit/s/Hz)", r.name, r.avg_sum_rate.mean),
            paths: r.trajectories.clone(),
        })
        .collect();
    let map = figures::trajectory_map(&sc, &panels).map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(&out, "trajectories", &map)?;
    let labels: Vec<String> = cmp.methods.iter().map(|r| r.name.clone()).collect();
    let means: Vec<f64> = cmp.methods.iter().map(|r| r.avg_sum_rate.mean).collect();
    let halves: Vec<f64> = cmp.methods.iter().map(|r| r.avg_sum_rate.ci95).collect();
    let bars = figures::bars(
        &labels,
        &means,
        &halves,
        &format!("Average sum-rate over {} flights (95% CI)", cmp.flights),
        "average sum-rate (bit/s/Hz)",
    )
    .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(&out, "compare", &bars)?;
    if !a.quiet {
        print!("{md}");
        if let Some(o) = &cmp.optimum {
            println!(
                "optimum: {} ({:.1} s, peak memory {:.0} MiB, {} samples per expected rate)",
                if o.proven { "proven" } else { "best-response fixed point, not proven" },
                o.wall_s,
                o.peak_memory_mb,
                o.samples
            );
        }
        println!("wrote {}", out.display());
    }
    Ok(())
}

fn study(a: StudyArgs) -> Result<(), Failure> {
    let (cfg, name) = load(&a.config, &[])?;
    let sc = cfg.validate().map_err(input)?;
    let seeds = parse_seeds(&a.seeds)?;
    let budgets: Vec<usize> = a
        .budgets
        .split(',')
        .map(|b| b.trim().parse::<usize>().ok().filter(|&b| b > 0))
        .collect::<Option<_>>()
        .ok_or_else(|| input(anyhow!("`--budgets {}`: expected positive integers, comma-separated", a.budgets)))?;
    if a.samples == 0 || a.samples > 100_000 {
        return Err(input(anyhow!("`--samples` is {}; must be in 1..=100000", a.samples)));
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&name).join("study"));
    let (optimum, greedy) = match &a.optimum {
        Some(p) => {
            let bytes = std::fs::read(p).with_context(|| format!("cannot read {}", p.display())).map_err(input)?;
            let c: skycell::compare::Comparison = serde_json::from_slice(&bytes)
                .map_err(|e| input(anyhow!("{}: not a compare.json: {e}", p.display())))?;
            let get = |m: &str| c.methods.iter().find(|r| r.name == m).map(|r| r.avg_sum_rate.mean);
            match (get("optimum"), get("greedy")) {
                (Some(o), Some(g)) => (o, g),
                _ => return Err(input(anyhow!("{}: needs the methods `optimum` and `greedy`", p.display()))),
            }
        }
        None => {
            let methods = vec!["greedy".to_string(), "optimum".to_string()];
            let c = skycell::compare::compare(&sc, &methods, sc.config.eval.flights, a.samples, None);
            (c.methods[1].avg_sum_rate.mean, c.methods[0].avg_sum_rate.mean)
        }
    };
    let variants = skycell::study::default_variants();
    let rows = skycell::study::run(&cfg, &variants, &budgets, &seeds, optimum).map_err(input)?;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "variant",
        "episodes",
        "n_seeds",
        "mean_avg_sum_rate",
        "ci95_avg_sum_rate",
        "mean_pct_of_optimum",
        "ci95_pct_of_optimum",
    ])?;
    for r in &rows {
        w.write_record([
            r.variant.clone(),
            r.episodes.to_string(),
            r.n_seeds.to_string(),
            r.avg_sum_rate.mean.to_string(),
            r.avg_sum_rate.ci95.to_string(),
            r.pct_of_optimum.mean.to_string(),
            r.pct_of_optimum.ci95.to_string(),
        ])?;
    }
    write_atomic(&out.join("study.csv"), &w.into_inner().map_err(|e| anyhow!("{e}"))?)?;
    let md = skycell::study::markdown(&rows, optimum, greedy);
    write_atomic(&out.join("study.md"), md.as_bytes())?;
    write_atomic(&out.join("study.json"), &json_bytes(&rows))?;
    let series: Vec<figures::Series> = variants
        .iter()
        .map(|v| figures::Series {
            label: v.name.clone(),
            points: rows
                .iter()
                .filter(|r| r.variant == v.name)
                .map(|r| (r.episodes as f64, r.pct_of_optimum.mean, r.pct_of_optimum.ci95))
                .collect(),
        })
        .collect();
    let refs = [Reference { label: "one-step greedy planner".into(), value: 100.0 * greedy / optimum }];
    let fig = figures::lines(
        &series,
        &refs,
        &format!("Learners over {} seeds: % of the optimum (95% CI)", seeds.len()),
        "training episodes",
        "% of the optimum's avg sum-rate",
        true,
    )
    .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(&out, "study", &fig)?;
    if !a.quiet {
        print!("{md}");
        println!("wrote {}", out.display());
    }
    Ok(())
}
