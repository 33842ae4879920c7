//! `Core`: one simulator (scenario + environment + fading stream), one call
//! per step.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use skycell::agent::QTable;
use skycell::allocation::NO_USER;
use skycell::channel::fading::FadingRng;
use skycell::config::Arrival;
use skycell::environment::Environment;
use skycell::error::PolicyError;
use skycell::policy::{Direct, Greedy};
use skycell::report::path_m;
use skycell::report::policy::PolicyFile;
use skycell::report::raster::flight_map_rgb;
use skycell::rng::{SimRng, Stream, stream_rng};
use skycell::scenario::Scenario;

use crate::{policy_actions, push_mask, sanitize, scenario_of, value_error};

/// What one step of [`Core::step`] gives: per ABS but `done`.
#[pyclass(module = "skycell._core", name = "StepOutcome", frozen, get_all)]
#[derive(Debug, Clone)]
pub(crate) struct StepOutcome {
    /// Each ABS's users' achieved sum-rate in the step, bit/s/Hz.
    rate: Vec<f64>,
    /// The RL reward (docs/model.md 7).
    reward: Vec<f64>,
    /// Another flying ABS closer than `[abs] d_min_m` after the move.
    collided: Vec<bool>,
    /// Landed (terminal).
    landed: Vec<bool>,
    /// The place after the step (`level * M^2 + iy * M + ix`).
    cells: Vec<usize>,
    /// Every ABS landed, or T reached.
    done: bool,
    /// The action was outside the mask and was replaced.
    replaced: Vec<bool>,
    /// Transmit power, W.
    power_w: Vec<f64>,
    /// Users served.
    users_served: Vec<u32>,
    /// Sub-channels used.
    subchannels_used: Vec<u32>,
    /// Propulsion energy of the step's move, J (0 once landed).
    energy_j: Vec<f64>,
    /// Propulsion energy spent in the flight so far, J.
    spent_j: Vec<f64>,
}

#[pymethods]
impl StepOutcome {
    fn __repr__(&self) -> String {
        format!(
            "StepOutcome(rate={:?}, reward={:?}, collided={:?}, landed={:?}, cells={:?}, done={}, replaced={:?}, power_w={:?}, users_served={:?}, subchannels_used={:?}, energy_j={:?}, spent_j={:?})",
            self.rate,
            self.reward,
            self.collided,
            self.landed,
            self.cells,
            if self.done { "True" } else { "False" },
            self.replaced,
            self.power_w,
            self.users_served,
            self.subchannels_used,
            self.energy_j,
            self.spent_j
        )
    }
}

/// One simulator: the scenario of a config, its environment and the fading
/// stream of the current flight.
#[pyclass(module = "skycell._core")]
pub(crate) struct Core {
    env: Environment,
    fading: FadingRng,
    /// Tie-breaking streams of the follower policy, one per ABS.
    tie: Vec<SimRng>,
    actions: Vec<usize>,
    replaced: Vec<bool>,
    paths: Vec<Vec<usize>>,
    tables: Option<Vec<QTable>>,
    strict: bool,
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
        let starts = self.sc().start().to_vec();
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
        let sc = scenario_of(config_text, &overrides)?;
        let j = sc.num_abs();
        let seed = sc.config().seed;
        let starts: Vec<Vec<usize>> = sc.start().iter().map(|&c| vec![c]).collect();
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
        })
    }

    /// The validated config as commented TOML.
    fn config_toml(&self) -> String {
        self.sc().config().to_annotated_toml()
    }

    /// J.
    #[getter]
    fn num_abs(&self) -> usize {
        self.sc().num_abs()
    }

    /// M (cells per side).
    #[getter]
    fn grid_m(&self) -> usize {
        self.sc().grid().m
    }

    /// Actions per ABS: the four moves, or six (up, down) with several
    /// altitude levels; four more per further speed and hover with
    /// `[abs] speeds_mps`.
    #[getter]
    fn num_actions(&self) -> usize {
        self.sc().grid().actions()
    }

    /// The actions' names in index order (`right`, ..., `right x2`, `up`,
    /// `down`, `hover`).
    #[getter]
    fn action_names(&self) -> Vec<String> {
        let g = self.sc().grid();
        (0..g.actions()).map(|a| g.action_name(a)).collect()
    }

    /// The altitude levels' heights, metres (one in the paper's model). A
    /// place is `level * M^2 + cell`.
    #[getter]
    fn heights_m(&self) -> Vec<f64> {
        self.sc().grid().heights_m.clone()
    }

    /// `[abs] battery_j`, J (None: no battery).
    #[getter]
    fn battery_j(&self) -> Option<f64> {
        self.sc().energy().battery_j
    }

    /// Propulsion energy each ABS has spent in this flight, J.
    fn spent_j(&self) -> Vec<f64> {
        self.env.spent_j().to_vec()
    }

    /// T (steps per episode).
    #[getter]
    fn steps(&self) -> usize {
        self.sc().steps()
    }

    /// N.
    #[getter]
    fn subchannels(&self) -> usize {
        self.sc().subchannels()
    }

    /// K.
    #[getter]
    fn num_users(&self) -> usize {
        self.sc().users().len()
    }

    /// Whether `[flight] arrival = "deadline"` (else "free").
    #[getter]
    fn deadline(&self) -> bool {
        matches!(self.sc().arrival(), Arrival::Deadline)
    }

    /// `(x_min, y_min, x_max, y_max)`, metres.
    #[getter]
    fn area(&self) -> (f64, f64, f64, f64) {
        let g = &self.sc().grid();
        (g.x_min, g.y_min, g.x_min + g.m as f64 * g.dx, g.y_min + g.m as f64 * g.dy)
    }

    /// Start cell of each ABS.
    #[getter]
    fn start_cells(&self) -> Vec<usize> {
        self.sc().start().to_vec()
    }

    /// Final cell of each ABS.
    #[getter]
    fn end_cells(&self) -> Vec<usize> {
        self.sc().end().to_vec()
    }

    /// The config's top-level seed.
    #[getter]
    fn config_seed(&self) -> u64 {
        self.sc().config().seed
    }

    /// User positions, metres.
    #[getter]
    fn users(&self) -> Vec<[f64; 2]> {
        self.sc().users().to_vec()
    }

    /// Centre of a cell, metres.
    fn centre(&self, cell: usize) -> PyResult<[f64; 2]> {
        if cell >= self.sc().grid().cells() {
            return Err(value_error(format!("cell {cell} is outside the {0} x {0} grid", self.sc().grid().m)));
        }
        Ok(self.sc().grid().centre(cell))
    }

    /// Starts a flight whose fading is the stream of `fading_seed`
    /// (`FadingRng::new`; follower ties from the same seed).
    fn reset(&mut self, fading_seed: u64) {
        let j = self.sc().num_abs();
        let tie = (0..j).map(|a| stream_rng(fading_seed, Stream::EvalAgent, &[a as u64])).collect();
        self.restart(FadingRng::new(fading_seed), tie, skycell::mobility::FlightOf::Train(fading_seed));
    }

    /// Starts evaluation flight `f` of the config's seed: the same fading
    /// and tie-breaking streams as flight `f` of `skycell eval` / `train`.
    fn reset_eval_flight(&mut self, f: u64) {
        let seed = self.sc().config().seed;
        let j = self.sc().num_abs();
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

    /// A(s, t) of each ABS as one 0/1 value per action (all 0 once landed).
    fn masks(&self) -> Vec<Vec<i8>> {
        (0..self.sc().num_abs())
            .map(|j| {
                let mut m = Vec::with_capacity(self.sc().grid().actions());
                push_mask(&self.env, j, &mut m);
                m
            })
            .collect()
    }

    /// Cells visited by each ABS in this flight, from its start.
    fn paths(&self) -> Vec<Vec<usize>> {
        self.paths.clone()
    }

    /// One step with `actions[j]` for ABS j (ignored for landed ABSs):
    /// its [`StepOutcome`].
    fn step(&mut self, actions: Vec<i64>) -> PyResult<StepOutcome> {
        let j_abs = self.sc().num_abs();
        if actions.len() != j_abs {
            return Err(value_error(format!("got {} actions; need one per ABS ({j_abs})", actions.len())));
        }
        if self.env.done() {
            return Err(PyRuntimeError::new_err("the flight is over; call reset() first"));
        }
        let strict = self.strict;
        let Core { env, fading, actions: acts, replaced, paths, .. } = self;
        let n = env.scenario().subchannels();
        (|| -> PyResult<StepOutcome> {
            sanitize(env, |j| actions[j], strict, acts, replaced).map_err(value_error)?;
            let out = env.step(acts, fading).clone();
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
            Ok(StepOutcome {
                rate: out.rate,
                reward: out.reward,
                collided: out.collided,
                landed: out.landed,
                cells: out.cell,
                done: out.done,
                replaced: replaced.to_vec(),
                power_w,
                users_served: served,
                subchannels_used: used,
                energy_j: out.energy_j,
                spent_j: out.spent_j,
            })
        })()
    }

    /// Loads a `policy.json` of `skycell train` (checked against this
    /// scenario) for [`Core::greedy_actions`]; `npy`: the bytes of the
    /// `policy.npy` it names when its values are not inline.
    #[pyo3(signature = (json_text, npy=None))]
    fn load_policy(&mut self, json_text: &str, npy: Option<Vec<u8>>) -> PyResult<()> {
        let file = PolicyFile::from_json_with(json_text.as_bytes(), |name| {
            npy.ok_or_else(|| PolicyError::Format(format!("its Q values are in `{name}`: pass that file's bytes")))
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
        policy_actions(env, &Direct { grid: sc.grid(), end: sc.end() }, tie)
    }

    /// This flight so far as RGB bytes, `side` x `side` pixels, row-major:
    /// its map (`skycell::report::raster`: the cells, the users where they
    /// are now, the GBS, each ABS's trail, end place and place now).
    fn render_rgb<'py>(&self, py: Python<'py>, side: u32) -> Bound<'py, PyBytes> {
        let sc = self.sc();
        let trails: Vec<Vec<[f64; 2]>> = self.paths.iter().map(|p| path_m(sc, p)).collect();
        let now: Vec<[f64; 2]> = self.env.cells().iter().map(|&c| sc.grid().centre(c)).collect();
        let users = self.env.user_positions(self.env.t());
        let rgb = flight_map_rgb(sc, &trails, &now, users, side.clamp(64, 4096));
        PyBytes::new(py, &rgb)
    }
}
