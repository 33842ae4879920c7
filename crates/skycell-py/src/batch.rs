//! `BatchCore`: many simulators stepped in one call with NumPy arrays in
//! and out, auto-resetting, for throughput.

use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use rayon::prelude::*;
use skycell::channel::fading::FadingRng;
use skycell::environment::Environment;
use skycell::rng::{Stream, derive_seed};

use crate::{push_mask, sanitize, scenario_of, value_error};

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
/// truncated, replaced; whether its flight ended, and if so the flight's
/// last observation (places, steps done, masks) before the reset.
struct SlotOut<'o> {
    reward: &'o mut [f64],
    rate: &'o mut [f64],
    term: &'o mut [bool],
    trunc: &'o mut [bool],
    repl: &'o mut [bool],
    done: &'o mut bool,
    last: Last<'o>,
}

/// A finished flight's last observation, for the autoreset's `final_obs`.
struct Last<'o> {
    cells: &'o mut [i64],
    t: &'o mut i64,
    masks: &'o mut [i8],
}

impl Last<'_> {
    /// The observation of `env` as it is.
    fn take(&mut self, env: &Environment) {
        let a = env.scenario().grid().actions();
        for (o, &c) in self.cells.iter_mut().zip(env.cells()) {
            *o = c as i64;
        }
        *self.t = env.t() as i64;
        for (j, row) in self.masks.chunks_mut(a).enumerate() {
            let m = env.mask(j);
            for (i, o) in row.iter_mut().enumerate() {
                *o = i8::from(m.contains(i));
            }
        }
    }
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
            let mut last = o.last;
            last.take(&self.env);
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
/// one that ended and that flight's last observation); flight e of
/// environment i has the fading stream of (seed, i, e).
#[pyclass(module = "skycell._core")]
pub(crate) struct BatchCore {
    slots: Vec<Slot>,
    seed: u64,
    j: usize,
    /// Actions per ABS (4, or 6 with several levels).
    actions: usize,
    strict: bool,
}

/// Observation arrays of a batch: places (n, J), steps done (n), masks (n, J, A).
type BatchObs<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i8>>);

impl BatchCore {
    fn fading_of(seed: u64, i: usize, f: u64) -> FadingRng {
        FadingRng::new(derive_seed(seed, Stream::TrainFading, &[i as u64, f]))
    }

    fn observe<'py>(&self, py: Python<'py>) -> BatchObs<'py> {
        let j = self.j;
        let mut cells = Vec::with_capacity(self.slots.len() * j);
        let mut t = Vec::with_capacity(self.slots.len());
        let mut masks = Vec::with_capacity(self.slots.len() * j * self.actions);
        for s in &self.slots {
            let env = &s.env;
            cells.extend(env.cells().iter().map(|&c| c as i64));
            t.push(env.t() as i64);
            for a in 0..j {
                push_mask(env, a, &mut masks);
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
        let sc = scenario_of(config_text, &overrides)?;
        let j = sc.num_abs();
        let slots = (0..n_envs)
            .map(|i| Slot {
                env: Environment::new(&sc),
                fading: Self::fading_of(seed, i, 0),
                flight: 0,
                actions: vec![0; j],
                replaced: vec![false; j],
            })
            .collect();
        Ok(BatchCore { slots, seed, j, actions: sc.grid().actions(), strict })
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
    /// (n, J), and the last observation of the flights that ended: cells,
    /// t, masks, zero where none ended), flat arrays the Python side
    /// reshapes.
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
        BatchObs<'py>,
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
        let a = self.actions;
        let (mut last_cells, mut last_t, mut last_masks) =
            (vec![0i64; n_envs * j], vec![0i64; n_envs], vec![0i8; n_envs * j * a]);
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
                .zip(last_cells.chunks_mut(j).zip(last_t.iter_mut()).zip(last_masks.chunks_mut(j * a)))
                .map(|((((((reward, rate), term), trunc), repl), done), ((cells, t), masks))| SlotOut {
                    reward,
                    rate,
                    term,
                    trunc,
                    repl,
                    done,
                    last: Last { cells, t, masks },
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
            (PyArray1::from_vec(py, last_cells), PyArray1::from_vec(py, last_t), PyArray1::from_vec(py, last_masks)),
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

    /// Actions per ABS (4, or 6 with several levels; more with `[abs]
    /// speeds_mps`).
    #[getter]
    fn num_actions(&self) -> usize {
        self.actions
    }

    /// The actions' names in index order.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        let g = self.slots[0].env.scenario().grid();
        (0..g.actions()).map(|a| g.action_name(a)).collect()
    }

    /// Places an ABS can be at (cells x levels).
    #[getter]
    fn places(&self) -> usize {
        self.slots[0].env.scenario().grid().places()
    }

    /// The flight window T, in steps.
    #[getter]
    fn steps(&self) -> usize {
        self.slots[0].env.scenario().steps()
    }
}
