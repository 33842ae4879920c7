//! One training run in the binary: checkpoints on the way, the stop on
//! SIGINT/SIGTERM, and the run's folder at the end (`train`, `train
//! --seeds`, `sweep`).

use std::fs::{File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, anyhow};
use skycell::error::PolicyError;
use skycell::report::figures::{self, PathSet, Reference};
use skycell::report::policy::{CheckpointView, PolicyView};
use skycell::report::tally::TrainTally;
use skycell::report::{self, MetricsWriter, Summary};
use skycell::scenario::Scenario;
use skycell::training::{self, EpisodeRecord, Observer, Trainer};

use crate::Failure;
use crate::output::{json_bytes, write_atomic, write_atomic_with, write_figure};
use crate::progress::Progress;

/// A flag set by Ctrl-C (SIGINT) or SIGTERM.
pub fn stop_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // Only one handler per process; a second call (tests) keeps the first.
    let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
    flag
}

/// `metrics.csv` while the run trains: a row appended as each episode
/// ends, flushed and synced before each checkpoint (so the rows a
/// checkpoint counts are on disk before it is).
struct MetricsFile {
    rows: MetricsWriter<BufWriter<File>>,
    path: PathBuf,
}

/// Where a run's `metrics.csv` starts from.
pub enum MetricsStart<'x> {
    /// A new run: the header only.
    Fresh,
    /// A resumed run: the first `len` bytes (header and the checkpoint's
    /// rows) of the run's `metrics.csv` at `from`; rows written after the
    /// checkpoint are cut.
    Prefix { from: &'x Path, len: u64 },
    /// A resumed run of an earlier version, whose checkpoint holds its
    /// records: the file written anew from them.
    Records(&'x [EpisodeRecord]),
}

impl MetricsFile {
    /// `metrics.csv` in `out` as `start` says, then open for appending.
    fn start(out: &Path, num_abs: usize, start: MetricsStart<'_>) -> Result<Self, Failure> {
        let path = out.join("metrics.csv");
        match start {
            MetricsStart::Fresh => write_atomic(&path, &report::metrics_csv(num_abs, &[]))?,
            MetricsStart::Records(records) => write_atomic(&path, &report::metrics_csv(num_abs, records))?,
            MetricsStart::Prefix { from, len } if from == path => {
                // In place: cutting a file to a prefix is one call, and a
                // kill before or after it leaves the rows the checkpoint
                // counts.
                let f = OpenOptions::new()
                    .write(true)
                    .open(&path)
                    .with_context(|| format!("cannot open {}", path.display()))?;
                f.set_len(len).with_context(|| format!("cannot cut {}", path.display()))?;
                f.sync_data().with_context(|| format!("cannot sync {}", path.display()))?;
            }
            MetricsStart::Prefix { from, len } => {
                let src = File::open(from).with_context(|| format!("cannot read {}", from.display()))?;
                write_atomic_with(&path, |w| std::io::copy(&mut std::io::Read::take(src, len), w).map(|_| ()))?;
            }
        }
        let file =
            OpenOptions::new().append(true).open(&path).with_context(|| format!("cannot open {}", path.display()))?;
        Ok(Self { rows: MetricsWriter::appending(BufWriter::new(file)), path })
    }

    fn append(&mut self, record: &EpisodeRecord) -> Result<(), Failure> {
        self.rows.append(record).with_context(|| self.what())?;
        Ok(())
    }

    /// Everything appended so far is on disk.
    fn sync(&mut self) -> Result<(), Failure> {
        self.rows.flush().with_context(|| self.what())?;
        self.rows.get_ref().get_ref().sync_data().with_context(|| self.what())?;
        Ok(())
    }

    fn what(&self) -> String {
        format!("cannot write {}", self.path.display())
    }
}

/// Writes `checkpoint.json`; with `npy`, its Q values first go to
/// `checkpoint-<episode>.npy`, a name of its own, so the previous JSON keeps
/// matching its own .npy until the new JSON (which names the new file)
/// replaces it; then the older .npy files go. Each file is written
/// atomically: a kill at any point leaves a JSON and the .npy it names.
fn write_checkpoint(sc: &Arc<Scenario>, opts: &RunOptions<'_>, t: &Trainer, tally: &TrainTally) -> Result<(), Failure> {
    let out = opts.out;
    let npy = opts.npy.then(|| format!("checkpoint-{}.npy", t.episode));
    let mut view = CheckpointView::new(sc, t, tally, opts.name);
    if let Some(name) = &npy {
        write_atomic_with(&out.join(name), |w| view.write_npy(w))?;
        view = view.with_npy(name);
    }
    write_atomic_with(&out.join("checkpoint.json"), |w| view.write_json(w))?;
    remove_checkpoint_npys(out, npy.as_deref());
    Ok(())
}

/// Removes the `checkpoint-*.npy` files in `out` but `keep`.
fn remove_checkpoint_npys(out: &Path, keep: Option<&str>) {
    let Ok(dir) = std::fs::read_dir(out) else { return };
    for e in dir.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with("checkpoint-") && name.ends_with(".npy") && Some(&*name) != keep {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// How one run is written and watched.
pub struct RunOptions<'x> {
    /// The config's name (for the summary and the checkpoint).
    pub name: &'x str,
    /// The run's folder.
    pub out: &'x Path,
    /// No progress bar.
    pub quiet: bool,
    /// A checkpoint every this many episodes.
    pub checkpoint_every: usize,
    /// Set by SIGINT/SIGTERM: checkpoint and stop.
    pub stop: Option<Arc<AtomicBool>>,
    /// Write the replay of evaluation flight 0 (replay.html, replay.json,
    /// flight.gif).
    pub replay: bool,
    /// Q values in policy.npy (and each checkpoint's in a .npy file)
    /// instead of inline in the JSON.
    pub npy: bool,
    /// Keep every episode's average sum-rate and return it (`train
    /// --seeds` aggregates them); otherwise memory does not grow with the
    /// episodes.
    pub keep_rates: bool,
    /// How the figures are drawn.
    pub style: figures::Style,
}

/// Whether `format` puts these tables in a `.npy` file.
pub fn wants_npy(format: crate::cli::PolicyFormat, sc: &Scenario) -> bool {
    use crate::cli::PolicyFormat;
    let bytes = skycell::memory::q_tables(sc.config());
    match format {
        PolicyFormat::Json => false,
        PolicyFormat::Npy => true,
        PolicyFormat::Auto => bytes > 64 << 20,
    }
}

/// The training's observer in the binary: the progress bar, the tally and
/// `metrics.csv`, a checkpoint every `checkpoint_every` episodes, and a
/// stop on SIGINT/SIGTERM after writing one.
struct RunObserver<'x> {
    progress: Progress,
    sc: &'x Arc<Scenario>,
    opts: &'x RunOptions<'x>,
    metrics: MetricsFile,
    tally: TrainTally,
    rates: Vec<f64>,
    stopped: bool,
    error: Option<Failure>,
}

impl RunObserver<'_> {
    /// Appends the episode's row; at a checkpoint (or a stop), syncs the
    /// rows and writes the checkpoint.
    fn record(&mut self, record: &EpisodeRecord, trainer: &Trainer) -> Result<(), Failure> {
        self.tally.push(record);
        if self.opts.keep_rates {
            self.rates.push(record.avg_sum_rate);
        }
        self.metrics.append(record)?;
        if trainer.episode.is_multiple_of(self.opts.checkpoint_every) || self.stopped {
            self.metrics.sync()?;
            write_checkpoint(self.sc, self.opts, trainer, &self.tally)?;
        }
        Ok(())
    }
}

impl Observer for RunObserver<'_> {
    fn on_episode(&mut self, record: &EpisodeRecord, trainer: &Trainer) -> std::ops::ControlFlow<()> {
        let _ = self.progress.on_episode(record, trainer);
        self.stopped = self.opts.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst));
        if let Err(e) = self.record(record, trainer) {
            self.error = Some(e);
            return std::ops::ControlFlow::Break(());
        }
        if self.stopped { std::ops::ControlFlow::Break(()) } else { std::ops::ControlFlow::Continue(()) }
    }
}

/// Trains (from `trainer`'s state, whose episodes so far are in `tally` and
/// in the `metrics.csv` that `start` names), checkpointing on the way, then
/// evaluates and writes the run's folder. Returns the summary and, with
/// `keep_rates`, every new episode's average sum-rate.
pub fn run_single(
    sc: &Arc<Scenario>,
    trainer: Trainer,
    tally: TrainTally,
    start: MetricsStart<'_>,
    opts: &RunOptions<'_>,
) -> Result<(Summary, Vec<f64>), Failure> {
    let (name, out) = (opts.name, opts.out);
    let total = sc.config().learning.episodes;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("config.toml"), crate::setup::written_config(sc.config(), out).as_bytes())?;
    let progress = Progress::new(total, trainer.episode, opts.quiet);
    let metrics = MetricsFile::start(out, sc.num_abs(), start)?;
    let mut obs = RunObserver { progress, sc, opts, metrics, tally, rates: Vec::new(), stopped: false, error: None };
    let run = training::run(trainer, &mut obs);
    obs.progress.finish();
    if let Some(e) = obs.error {
        return Err(e);
    }
    obs.metrics.sync()?;
    if obs.stopped && run.interrupted {
        return Err(Failure::Interrupted(anyhow!(
            "interrupted after episode {} of {total}; checkpoint written: resume with `skycell train --resume {}`",
            obs.tally.episodes,
            out.display()
        )));
    }
    let tally = obs.tally;
    let mut summary = Summary::of_tally(sc, name, &run.agents, &tally, run.wall_s, run.env_steps);
    write_run(sc, out, &tally, &summary, &run.agents, opts)?;
    if opts.replay {
        let mut r = skycell::report::replay::Replay::new(sc, 0);
        let greedy = skycell::policy::Greedy { tables: &run.agents, states: sc.states() };
        r.runs.push(skycell::report::replay::record(
            sc,
            skycell::planning::name_of(skycell::planning::Role::Learner),
            &greedy,
            0,
        ));
        crate::output::write_replay(sc, &r, out, 400)?;
    }
    // Last, with the peak memory of everything above.
    summary.train.peak_memory_mb = skycell::memory::peak_rss().unwrap_or(0) as f64 / (1u64 << 20) as f64;
    write_atomic(&out.join("summary.json"), &json_bytes(&summary))?;
    // The run is complete: its results supersede the checkpoint.
    let _ = std::fs::remove_file(out.join("checkpoint.json"));
    remove_checkpoint_npys(out, None);
    Ok((summary, obs.rates))
}

/// Reads a file that a policy or checkpoint JSON in `dir` names (its
/// `.npy` values), for `from_json_with`.
pub fn read_beside(dir: &Path) -> impl FnOnce(&str) -> Result<Vec<u8>, PolicyError> + '_ {
    move |name| {
        std::fs::read(dir.join(name))
            .map_err(|e| PolicyError::Format(format!("cannot read {}: {e}", dir.join(name).display())))
    }
}

/// A policy file (`policy.json`, or the `policy.npy` beside it), with its
/// Q values wherever they are.
pub fn load_policy(path: &Path) -> Result<skycell::report::policy::PolicyFile, Failure> {
    let json =
        if path.extension().is_some_and(|e| e == "npy") { path.with_extension("json") } else { path.to_path_buf() };
    let bytes =
        std::fs::read(&json).with_context(|| format!("cannot read policy {}", json.display())).map_err(crate::input)?;
    let dir = json.parent().unwrap_or(Path::new("."));
    skycell::report::policy::PolicyFile::from_json_with(&bytes, read_beside(dir))
        .map_err(|e| crate::input(anyhow!("{}: {e}", json.display())))
}

/// Writes summary.json, policy.json and the two figures of one run (its
/// config.toml was written at the start, its metrics.csv while it trained).
fn write_run(
    sc: &Arc<Scenario>,
    out: &Path,
    tally: &TrainTally,
    s: &Summary,
    agents: &[skycell::agent::QTable],
    opts: &RunOptions<'_>,
) -> Result<(), Failure> {
    let (npy, st) = (opts.npy, opts.style);
    let mut policy = PolicyView::new(sc, agents, tally.episodes);
    if npy {
        policy = policy.with_npy("policy.npy");
        write_atomic_with(&out.join("policy.npy"), |w| policy.write_npy(w))?;
    } else {
        // A policy.npy of an earlier run in this folder is not this policy.
        let _ = std::fs::remove_file(out.join("policy.npy"));
    }
    write_atomic_with(&out.join("policy.json"), |w| policy.write_json(w))?;
    let moves = skycell::experiments::flights::actions_csv(
        sc,
        [(skycell::planning::name_of(skycell::planning::Role::Learner), s.flight_paths.as_slice())],
    );
    write_atomic(&out.join("actions.csv"), &moves)?;
    let title = format!(
        "Greedy trajectories after {} episodes (avg sum-rate {:.2} bit/s/Hz)",
        s.train.episodes, s.eval.avg_sum_rate.mean
    );
    if figures::has_profiles(sc) {
        let what = format!("The greedy flight ({:.2} bit/s/Hz)", s.eval.avg_sum_rate.mean);
        let profile = figures::Profile::of_points(sc, what, &s.trajectories, &s.heights_m);
        let fig = figures::flight_profiles(sc, &[profile], st).map_err(|e| anyhow!("figure: {e}"))?;
        write_figure(out, "profile", &fig)?;
    }
    let map = figures::trajectory_map(sc, &[PathSet { title, paths: s.trajectories.clone() }], st)
        .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "trajectory", &map)?;
    let refs = [
        Reference { label: "greedy policy, evaluation".into(), value: s.eval.avg_sum_rate.mean },
        Reference { label: "direct flight, evaluation".into(), value: s.baselines.direct.avg_sum_rate.mean },
    ];
    let conv = figures::convergence_of(&tally.trace, &refs, "Average sum-rate over the training episodes", st)
        .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "convergence", &conv)?;
    Ok(())
}
