//! `skycell._core`: the Python side of skycell, a thin layer over the Rust
//! library. The PettingZoo / Gymnasium classes are written in Python
//! (`python/skycell/`) on top of two classes here:
//!
//! - [`Core`]: one simulator (scenario + environment + fading stream), one
//!   call per step;
//! - [`BatchCore`]: many simulators stepped in one call with NumPy arrays in
//!   and out, auto-resetting, for throughput.
//!
//! and of functions that run the Rust trainer and comparison and return
//! their records as JSON text (the same records as the CLI's files).
//!
//! Actions outside A(s, t) (the deadline mask): with `strict` they raise
//! `ValueError`; otherwise they are replaced by the legal action that brings
//! the ABS closest (Manhattan) to its final cell, the lowest action index on
//! ties, and the replacement is reported. Generic RL checkers sample
//! unmasked actions, so the environments need a rule; this one keeps every
//! deadline flight landing.

use std::sync::Arc;

use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use rayon::prelude::*;
use skycell::agent::QTable;
use skycell::allocation::NO_USER;
use skycell::channel::fading::FadingRng;
use skycell::config::{Arrival, Config};
use skycell::environment::Environment;
use skycell::geometry::{Action, ActionMask};
use skycell::policy::{Direct, Greedy, Policy};
use skycell::report::figures::{PathSet, flight_frame_rgb};
use skycell::report::policy::PolicyFile;
use skycell::report::replay::caption;
use skycell::report::{Summary, path_m};
use skycell::rng::{SimRng, Stream, derive_seed, stream_rng};
use skycell::scenario::Scenario;
use skycell::training::{self, Silent};

fn value_error<E: std::fmt::Display>(e: E) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Parses and validates a config: TOML text plus `section.key=value`
/// overrides (the CLI's `--set`).
fn scenario_of(config_text: &str, overrides: &[String]) -> PyResult<Arc<Scenario>> {
    let cfg = Config::from_toml_with_overrides(config_text, overrides).map_err(value_error)?;
    cfg.validate().map_err(value_error)
}

/// [`scenario_of`] for the step-by-step environments, whose action space
/// is the four moves: several altitude levels are refused (train and
/// compare take them).
fn flat_scenario_of(config_text: &str, overrides: &[String]) -> PyResult<Arc<Scenario>> {
    let sc = scenario_of(config_text, overrides)?;
    if sc.grid.levels() > 1 {
        return Err(value_error(format!(
            "`[abs] altitudes_m` = {:?}: the Python environments fly one level (four moves); train and compare take several",
            sc.grid.heights_m
        )));
    }
    Ok(sc)
}

/// The legal action that brings ABS `j` closest to its final cell (lowest
/// index on ties).
fn closest_legal(env: &Environment, j: usize, mask: ActionMask) -> usize {
    let sc = env.scenario();
    let cell = env.cells()[j];
    mask.iter()
        .min_by_key(|&a| {
            let next = sc.grid.step(cell, Action::from_index(a)).unwrap_or(cell);
            (sc.grid.manhattan(next, sc.end[j]), a)
        })
        .unwrap_or(0)
}

/// Checks and, unless `strict`, repairs the actions of the flying ABSs.
/// `raw(j)` is the action given for ABS j (ignored once landed).
fn sanitize(
    env: &Environment,
    raw: impl Fn(usize) -> i64,
    strict: bool,
    out: &mut [usize],
    replaced: &mut [bool],
) -> Result<(), String> {
    for j in 0..out.len() {
        replaced[j] = false;
        if env.landed()[j] {
            out[j] = 0;
            continue;
        }
        let a = raw(j);
        if !(0..4).contains(&a) {
            return Err(format!(
                "action of abs_{j} is {a}; must be 0..=3 (0 right/+x, 1 left/-x, 2 forward/+y, 3 backward/-y)"
            ));
        }
        let mask = env.mask(j);
        if mask.contains(a as usize) {
            out[j] = a as usize;
        } else if strict {
            return Err(format!(
                "action {a} of abs_{j} is not allowed at step {} (allowed: {:?}); pass only actions of the observation's action_mask",
                env.t() + 1,
                mask.iter().collect::<Vec<_>>()
            ));
        } else {
            out[j] = closest_legal(env, j, mask);
            replaced[j] = true;
        }
    }
    Ok(())
}

/// The four mask bits of ABS j as 0/1 bytes.
fn mask_bytes(env: &Environment, j: usize) -> [i8; 4] {
    let m = env.mask(j);
    [0, 1, 2, 3].map(|a| i8::from(m.contains(a)))
}

/// The action of `policy` for every ABS of `env` (0 for landed ones).
fn policy_actions(env: &Environment, policy: &dyn Policy, tie: &mut [SimRng]) -> Vec<usize> {
    (0..env.cells().len())
        .map(|j| if env.landed()[j] { 0 } else { policy.act(j, env.cells()[j], env.t() + 1, env.mask(j), &mut tie[j]) })
        .collect()
}

/// What one step of [`Core::step`] returns (a tuple on the Python side).
type StepTuple = (Vec<f64>, Vec<f64>, Vec<bool>, Vec<bool>, Vec<usize>, bool, Vec<bool>, Vec<f64>, Vec<u32>, Vec<u32>);

/// One simulator: the scenario of a config, its environment and the fading
/// stream of the current flight.
#[pyclass(module = "skycell._core")]
struct Core {
    env: Environment,
    fading: FadingRng,
    /// Tie-breaking streams of the follower policy, one per ABS.
    tie: Vec<SimRng>,
    actions: Vec<usize>,
    replaced: Vec<bool>,
    paths: Vec<Vec<usize>>,
    tables: Option<Vec<QTable>>,
    strict: bool,
    /// The last step's sum over ABSs of F1 (0 at the start).
    last_sum_rate: f64,
}

impl Core {
    fn sc(&self) -> &Scenario {
        self.env.scenario()
    }

    fn restart(&mut self, fading: FadingRng, tie: Vec<SimRng>, which: skycell::mobility::FlightOf) {
        self.fading = fading;
        self.tie = tie;
        // Users who move: this flight's paths (redraw = "episode": new ones).
        self.env.begin_flight(which);
        self.last_sum_rate = 0.0;
        let starts = self.sc().start.clone();
        self.paths = starts.into_iter().map(|c| vec![c]).collect();
    }
}

#[pymethods]
impl Core {
    /// A simulator of `config_text` (TOML; empty = the paper's defaults)
    /// with `overrides` (`section.key=value`, TOML values). `strict`: raise
    /// on actions outside the mask instead of replacing them.
    #[new]
    #[pyo3(signature = (config_text, overrides, strict = false))]
    fn new(config_text: &str, overrides: Vec<String>, strict: bool) -> PyResult<Self> {
        let sc = flat_scenario_of(config_text, &overrides)?;
        let j = sc.num_abs;
        let seed = sc.config.seed;
        let starts: Vec<Vec<usize>> = sc.start.iter().map(|&c| vec![c]).collect();
        let tie = (0..j).map(|a| stream_rng(seed, Stream::EvalAgent, &[0, a as u64])).collect();
        Ok(Core {
            env: Environment::new(&sc),
            fading: FadingRng::for_stream(seed, Stream::EvalFading, &[0]),
            tie,
            actions: vec![0; j],
            replaced: vec![false; j],
            paths: starts,
            tables: None,
            strict,
            last_sum_rate: 0.0,
        })
    }

    /// The validated config as commented TOML.
    fn config_toml(&self) -> String {
        self.sc().config.to_annotated_toml()
    }

    /// J.
    #[getter]
    fn num_abs(&self) -> usize {
        self.sc().num_abs
    }

    /// M (cells per side).
    #[getter]
    fn grid_m(&self) -> usize {
        self.sc().grid.m
    }

    /// T (steps per episode).
    #[getter]
    fn steps(&self) -> usize {
        self.sc().steps
    }

    /// N.
    #[getter]
    fn subchannels(&self) -> usize {
        self.sc().subchannels
    }

    /// K.
    #[getter]
    fn num_users(&self) -> usize {
        self.sc().users.len()
    }

    /// Whether `[flight] arrival = "deadline"` (else "free").
    #[getter]
    fn deadline(&self) -> bool {
        matches!(self.sc().arrival, Arrival::Deadline)
    }

    /// `(x_min, y_min, x_max, y_max)`, metres.
    #[getter]
    fn area(&self) -> (f64, f64, f64, f64) {
        let g = &self.sc().grid;
        (g.x_min, g.y_min, g.x_min + g.m as f64 * g.dx, g.y_min + g.m as f64 * g.dy)
    }

    /// Start cell of each ABS.
    #[getter]
    fn start_cells(&self) -> Vec<usize> {
        self.sc().start.clone()
    }

    /// Final cell of each ABS.
    #[getter]
    fn end_cells(&self) -> Vec<usize> {
        self.sc().end.clone()
    }

    /// The config's top-level seed.
    #[getter]
    fn config_seed(&self) -> u64 {
        self.sc().config.seed
    }

    /// User positions, metres.
    #[getter]
    fn users(&self) -> Vec<[f64; 2]> {
        self.sc().users.clone()
    }

    /// Centre of a cell, metres.
    fn centre(&self, cell: usize) -> PyResult<[f64; 2]> {
        if cell >= self.sc().grid.cells() {
            return Err(value_error(format!("cell {cell} is outside the {0} x {0} grid", self.sc().grid.m)));
        }
        Ok(self.sc().grid.centre(cell))
    }

    /// Starts a flight whose fading is the stream of `fading_seed`
    /// (`FadingRng::new`; follower ties from the same seed).
    fn reset(&mut self, fading_seed: u64) {
        let j = self.sc().num_abs;
        let tie = (0..j).map(|a| stream_rng(fading_seed, Stream::EvalAgent, &[a as u64])).collect();
        self.restart(FadingRng::new(fading_seed), tie, skycell::mobility::FlightOf::Train(fading_seed));
    }

    /// Starts evaluation flight `f` of the config's seed: the same fading
    /// and tie-breaking streams as flight `f` of `skycell eval` / `train`.
    fn reset_eval_flight(&mut self, f: u64) {
        let seed = self.sc().config.seed;
        let j = self.sc().num_abs;
        let tie = (0..j).map(|a| stream_rng(seed, Stream::EvalAgent, &[f, a as u64])).collect();
        self.restart(FadingRng::for_stream(seed, Stream::EvalFading, &[f]), tie, skycell::mobility::FlightOf::Eval(f));
    }

    /// Steps done in this flight.
    fn t(&self) -> usize {
        self.env.t()
    }

    /// Current cell of each ABS.
    fn cells(&self) -> Vec<usize> {
        self.env.cells().to_vec()
    }

    /// Whether each ABS has landed.
    fn landed(&self) -> Vec<bool> {
        self.env.landed().to_vec()
    }

    /// Whether the flight is over.
    fn done(&self) -> bool {
        self.env.done()
    }

    /// A(s, t) of each ABS as four 0/1 values (all 0 once landed).
    fn masks(&self) -> Vec<[i8; 4]> {
        (0..self.sc().num_abs).map(|j| mask_bytes(&self.env, j)).collect()
    }

    /// Cells visited by each ABS in this flight, from its start.
    fn paths(&self) -> Vec<Vec<usize>> {
        self.paths.clone()
    }

    /// One step with `actions[j]` for ABS j (ignored for landed ABSs).
    /// Returns (rate, reward, collided, landed, cell, done, replaced,
    /// power_w, users_served, subchannels_used), per ABS but `done`.
    fn step(&mut self, actions: Vec<i64>) -> PyResult<StepTuple> {
        let j_abs = self.sc().num_abs;
        if actions.len() != j_abs {
            return Err(value_error(format!("got {} actions; need one per ABS ({j_abs})", actions.len())));
        }
        if self.env.done() {
            return Err(PyRuntimeError::new_err("the flight is over; call reset() first"));
        }
        let strict = self.strict;
        let Core { env, fading, actions: acts, replaced, paths, last_sum_rate, .. } = self;
        let n = env.scenario().subchannels;
        (|| -> PyResult<StepTuple> {
            sanitize(env, |j| actions[j], strict, acts, replaced).map_err(value_error)?;
            let out = env.step(acts, fading).clone();
            *last_sum_rate = out.rate.iter().sum();
            for j in 0..j_abs {
                if out.acted[j] {
                    paths[j].push(out.cell[j]);
                }
            }
            let powers = env.powers();
            let users = env.served_users();
            let power_w = (0..j_abs).map(|j| powers[j * n..(j + 1) * n].iter().sum()).collect();
            let mut served = Vec::with_capacity(j_abs);
            let mut used = Vec::with_capacity(j_abs);
            for j in 0..j_abs {
                let mut row: Vec<u32> = users[j * n..(j + 1) * n].iter().copied().filter(|&u| u != NO_USER).collect();
                used.push(row.len() as u32);
                row.sort_unstable();
                row.dedup();
                served.push(row.len() as u32);
            }
            Ok((
                out.rate,
                out.reward,
                out.collided,
                out.landed,
                out.cell,
                out.done,
                replaced.to_vec(),
                power_w,
                served,
                used,
            ))
        })()
    }

    /// Loads a `policy.json` of `skycell train` (checked against this
    /// scenario) for [`Core::greedy_actions`]; `npy`: the bytes of the
    /// `policy.npy` it names when its values are not inline.
    #[pyo3(signature = (json_text, npy=None))]
    fn load_policy(&mut self, json_text: &str, npy: Option<Vec<u8>>) -> PyResult<()> {
        let file = PolicyFile::from_json_with(json_text.as_bytes(), |name| {
            npy.ok_or_else(|| format!("its Q values are in `{name}`: pass that file's bytes"))
        })
        .map_err(value_error)?;
        self.tables = Some(file.tables_for(self.sc()).map_err(value_error)?);
        Ok(())
    }

    /// The loaded policy's greedy action of every ABS (0 for landed ones),
    /// random ties from the flight's tie-breaking streams.
    fn greedy_actions(&mut self) -> PyResult<Vec<usize>> {
        let Core { env, tie, tables, .. } = self;
        let tables =
            tables.as_deref().ok_or_else(|| PyRuntimeError::new_err("no policy loaded; call load_policy first"))?;
        let states = env.scenario().states();
        Ok(policy_actions(env, &Greedy { tables, states }, tie))
    }

    /// The direct-flight action of every ABS (0 for landed ones).
    fn direct_actions(&mut self) -> Vec<usize> {
        let Core { env, tie, .. } = self;
        let sc = env.scenario();
        policy_actions(env, &Direct { grid: &sc.grid, end: &sc.end }, tie)
    }

    /// This flight so far as RGB bytes, `side` x `side` pixels, row-major:
    /// the frame `skycell replay` puts in flight.gif (trails, each ABS, the
    /// step and its sum-rate).
    fn render_rgb<'py>(&self, py: Python<'py>, side: u32) -> PyResult<Bound<'py, PyBytes>> {
        let sc = self.sc();
        let panel = PathSet {
            title: caption("flight", self.env.t(), self.last_sum_rate),
            paths: self.paths.iter().map(|p| path_m(sc, p)).collect(),
        };
        let now: Vec<[f64; 2]> = self.env.cells().iter().map(|&c| sc.grid.centre(c)).collect();
        let rgb = flight_frame_rgb(sc, &panel, &now, side.clamp(64, 4096)).map_err(PyRuntimeError::new_err)?;
        Ok(PyBytes::new(py, &rgb))
    }
}

/// Batches at least this large are stepped on rayon's threads.
const PARALLEL_MIN_ENVS: usize = 64;

/// One environment of a [`BatchCore`] with its stream and scratch.
struct Slot {
    env: Environment,
    fading: FadingRng,
    flight: u64,
    actions: Vec<usize>,
    replaced: Vec<bool>,
}

/// What one step of one slot writes: per ABS reward, rate, terminated,
/// truncated, replaced; and whether its flight ended.
struct SlotOut<'o> {
    reward: &'o mut [f64],
    rate: &'o mut [f64],
    term: &'o mut [bool],
    trunc: &'o mut [bool],
    repl: &'o mut [bool],
    done: &'o mut bool,
}

impl Slot {
    fn restart(&mut self, seed: u64, i: usize, flight: u64) {
        self.flight = flight;
        self.fading = BatchCore::fading_of(seed, i, flight);
        // Users who move: the paths of this slot's flight.
        let id = skycell::rng::derive_seed(seed, Stream::Mobility, &[i as u64, flight]);
        self.env.begin_flight(skycell::mobility::FlightOf::Train(id));
    }

    /// Checks (and, unless `strict`, repairs) this slot's J actions `raw`.
    fn prepare(&mut self, i: usize, raw: &[i64], strict: bool) -> Result<(), String> {
        let Slot { env, actions, replaced, .. } = self;
        sanitize(env, |j| raw[j], strict, actions, replaced).map_err(|e| format!("env {i}: {e}"))
    }

    /// One step with the prepared actions; resets when the flight ends.
    fn advance(&mut self, i: usize, seed: u64, o: SlotOut<'_>) {
        let Slot { env, fading, actions, replaced, .. } = self;
        let finished = {
            for j in 0..actions.len() {
                // Flying before the step: its flags are about this step.
                o.term[j] = !env.landed()[j];
            }
            let out = env.step(actions, fading);
            for j in 0..actions.len() {
                let was_flying = o.term[j];
                o.reward[j] = out.reward[j];
                o.rate[j] = out.rate[j];
                o.term[j] = was_flying && out.landed[j];
                o.trunc[j] = out.done && was_flying && !out.landed[j];
            }
            o.repl.copy_from_slice(replaced);
            out.done
        };
        *o.done = finished;
        if finished {
            let next = self.flight + 1;
            self.restart(seed, i, next);
        }
    }
}

/// Many simulators of one config, stepped together: actions in as an
/// `(n_envs, J)` integer array, observations and rewards out as arrays. The
/// step runs without the GIL, the environments spread over rayon's threads
/// (`RAYON_NUM_THREADS`); each has its own streams, so the numbers do not
/// depend on the thread count. An environment whose flight ends is reset at
/// once (its next flight's observation is returned, with the flags of the
/// one that ended); flight e of environment i has the fading stream of
/// (seed, i, e).
#[pyclass(module = "skycell._core")]
struct BatchCore {
    slots: Vec<Slot>,
    seed: u64,
    j: usize,
    strict: bool,
}

/// Observation arrays of a batch: cells (n, J), steps done (n), masks (n, J, 4).
type BatchObs<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i8>>);

impl BatchCore {
    fn fading_of(seed: u64, i: usize, f: u64) -> FadingRng {
        FadingRng::new(derive_seed(seed, Stream::TrainFading, &[i as u64, f]))
    }

    fn observe<'py>(&self, py: Python<'py>) -> BatchObs<'py> {
        let j = self.j;
        let mut cells = Vec::with_capacity(self.slots.len() * j);
        let mut t = Vec::with_capacity(self.slots.len());
        let mut masks = Vec::with_capacity(self.slots.len() * j * 4);
        for s in &self.slots {
            let env = &s.env;
            cells.extend(env.cells().iter().map(|&c| c as i64));
            t.push(env.t() as i64);
            for a in 0..j {
                masks.extend_from_slice(&mask_bytes(env, a));
            }
        }
        (PyArray1::from_vec(py, cells), PyArray1::from_vec(py, t), PyArray1::from_vec(py, masks))
    }
}

#[pymethods]
impl BatchCore {
    #[new]
    #[pyo3(signature = (config_text, overrides, n_envs, seed, strict = false))]
    fn new(config_text: &str, overrides: Vec<String>, n_envs: usize, seed: u64, strict: bool) -> PyResult<Self> {
        if n_envs == 0 || n_envs > 65_536 {
            return Err(value_error(format!("num_envs is {n_envs}; must be in 1..=65536")));
        }
        let sc = flat_scenario_of(config_text, &overrides)?;
        let j = sc.num_abs;
        let slots = (0..n_envs)
            .map(|i| Slot {
                env: Environment::new(&sc),
                fading: Self::fading_of(seed, i, 0),
                flight: 0,
                actions: vec![0; j],
                replaced: vec![false; j],
            })
            .collect();
        Ok(BatchCore { slots, seed, j, strict })
    }

    /// Restarts every environment (flight counters back to 0, with the
    /// streams of `seed` if given); returns the observation arrays.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> BatchObs<'py> {
        if let Some(s) = seed {
            self.seed = s;
        }
        let seed = self.seed;
        for (i, s) in self.slots.iter_mut().enumerate() {
            s.restart(seed, i, 0);
        }
        self.observe(py)
    }

    /// One step of every environment. Returns (cells, t, masks, reward (n, J),
    /// rate (n, J), terminated (n, J), truncated (n, J), done (n), replaced
    /// (n, J)), flat arrays the Python side reshapes.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, i64>,
    ) -> PyResult<(
        BatchObs<'py>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let n_envs = self.slots.len();
        let j = self.j;
        let view = actions.as_array();
        if view.shape() != [n_envs, j] {
            return Err(value_error(format!("actions have shape {:?}; need ({n_envs}, {j})", view.shape())));
        }
        let raw: Vec<i64> = view.iter().copied().collect();
        let mut reward = vec![0.0; n_envs * j];
        let mut rate = vec![0.0; n_envs * j];
        let mut term = vec![false; n_envs * j];
        let mut trunc = vec![false; n_envs * j];
        let mut repl = vec![false; n_envs * j];
        let mut done = vec![false; n_envs];
        let (seed, strict) = (self.seed, self.strict);
        let slots = &mut self.slots;
        // Every action is checked before any environment moves.
        for (i, (slot, raw)) in slots.iter_mut().zip(raw.chunks(j)).enumerate() {
            slot.prepare(i, raw, strict).map_err(value_error)?;
        }
        let step_all = || {
            let outs = reward
                .chunks_mut(j)
                .zip(rate.chunks_mut(j))
                .zip(term.chunks_mut(j))
                .zip(trunc.chunks_mut(j))
                .zip(repl.chunks_mut(j))
                .zip(done.iter_mut())
                .map(|(((((reward, rate), term), trunc), repl), done)| SlotOut {
                    reward,
                    rate,
                    term,
                    trunc,
                    repl,
                    done,
                });
            // Waking rayon's workers costs tens of microseconds: small batches
            // (or one thread) run on the calling thread.
            if n_envs < PARALLEL_MIN_ENVS || rayon::current_num_threads() == 1 {
                slots.iter_mut().zip(outs).enumerate().for_each(|(i, (slot, o))| slot.advance(i, seed, o));
            } else {
                let outs: Vec<SlotOut<'_>> = outs.collect();
                slots.par_iter_mut().zip(outs).enumerate().for_each(|(i, (slot, o))| slot.advance(i, seed, o));
            }
        };
        py.detach(step_all);
        Ok((
            self.observe(py),
            PyArray1::from_vec(py, reward),
            PyArray1::from_vec(py, rate),
            PyArray1::from_vec(py, term),
            PyArray1::from_vec(py, trunc),
            PyArray1::from_vec(py, done),
            PyArray1::from_vec(py, repl),
        ))
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// J.
    #[getter]
    fn num_abs(&self) -> usize {
        self.j
    }
}

/// The complete default config as commented TOML.
#[pyfunction]
fn default_config_toml() -> String {
    Config::default().to_annotated_toml()
}

/// Trains with the Rust trainer; returns JSON text `{"summary": ...,
/// "records": [...], "policy": ...}`: summary.json, the rows of
/// metrics.csv and policy.json of `skycell train`.
#[pyfunction]
#[pyo3(signature = (config_text, overrides, name = "python".to_string()))]
fn train(py: Python<'_>, config_text: &str, overrides: Vec<String>, name: String) -> PyResult<String> {
    let sc = scenario_of(config_text, &overrides)?;
    py.detach(move || {
        let run = training::train(&sc, &mut Silent);
        let summary = Summary::of_training(&sc, &name, &run);
        let policy: serde_json::Value =
            serde_json::from_slice(&PolicyFile::new(&sc, &run.agents, run.records.len()).to_json())
                .map_err(value_error)?;
        let out = serde_json::json!({ "summary": summary, "records": run.records, "policy": policy });
        serde_json::to_string(&out).map_err(value_error)
    })
}

/// The methods of `skycell compare`, `(name, about)` in table order, from
/// the library's planner registry.
#[pyfunction]
fn methods() -> Vec<(&'static str, &'static str)> {
    skycell::planning::PLANNERS.iter().map(|p| (p.name(), p.about())).collect()
}

/// Runs `skycell compare` (methods in order; "qlearning" trains with the
/// config's budget); returns compare.json as text.
#[pyfunction]
#[pyo3(signature = (config_text, overrides, methods, samples = 64))]
fn compare(
    py: Python<'_>,
    config_text: &str,
    overrides: Vec<String>,
    methods: Vec<String>,
    samples: usize,
) -> PyResult<String> {
    let sc = scenario_of(config_text, &overrides)?;
    let methods: Vec<String> = if methods.is_empty() {
        skycell::planning::default_names(&sc.config).into_iter().map(String::from).collect()
    } else {
        methods
    };
    let planners = methods
        .iter()
        .map(|m| {
            skycell::planning::find(m).ok_or_else(|| {
                let known: Vec<&str> = skycell::planning::names().collect();
                value_error(format!("unknown method {m:?}; choose from {}", known.join(",")))
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    if samples == 0 || samples > 100_000 {
        return Err(value_error(format!("samples is {samples}; must be in 1..=100000")));
    }
    py.detach(move || {
        // "qlearning" trains with the config's budget itself.
        let cmp = skycell::experiments::compare::compare(&sc, &planners, sc.config.eval.flights, samples, None);
        serde_json::to_string(&cmp).map_err(value_error)
    })
}

/// The pure-Rust environment driven by a fixed action sequence, for tests:
/// `FadingRng::new(fading_seed)`, `actions[t][j]` (must be legal); returns
/// per step (cells, rewards, rates, masks after the step, landed).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn rollout(
    config_text: &str,
    overrides: Vec<String>,
    fading_seed: u64,
    actions: Vec<Vec<usize>>,
) -> PyResult<Vec<(Vec<usize>, Vec<f64>, Vec<f64>, Vec<u8>, Vec<bool>)>> {
    let sc = scenario_of(config_text, &overrides)?;
    let mut env = Environment::new(&sc);
    let mut fading = FadingRng::new(fading_seed);
    let mut out = Vec::new();
    for (t, a) in actions.iter().enumerate() {
        if env.done() {
            break;
        }
        for j in 0..sc.num_abs {
            if !env.landed()[j] && !env.mask(j).contains(a[j]) {
                return Err(value_error(format!("step {t}: action {} of ABS {j} is illegal", a[j])));
            }
        }
        let o = env.step(a, &mut fading).clone();
        let masks = (0..sc.num_abs).map(|j| env.mask(j).0).collect();
        out.push((o.cell, o.reward, o.rate, masks, o.landed));
    }
    Ok(out)
}

/// skycell's Python extension.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Core>()?;
    m.add_class::<BatchCore>()?;
    m.add_function(wrap_pyfunction!(default_config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(train, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add_function(wrap_pyfunction!(rollout, m)?)?;
    m.add("VERSION", skycell::VERSION)?;
    Ok(())
}
