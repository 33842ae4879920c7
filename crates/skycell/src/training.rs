//! The episode loop (Algorithm 1), the evaluation of policies, and the
//! [`Observer`] through which progress and records leave the library.
//!
//! Randomness: training episode e draws its fading from the stream
//! (seed, TrainFading, e) and ABS j explores with (seed, TrainAgent, e, j);
//! evaluation flight f uses (seed, EvalFading, f) and (seed, EvalAgent, f, j).
//! So a run is a pure function of the config and its seed, an interrupted
//! run resumes bit for bit from its Q-tables, its learner state (double-Q
//! tables, visit counts) and its episode counter, and evaluation flights may
//! run on any number of threads with the same result.

use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::agent::learner::{Learner, LearnerSpec, Rates, World};
use crate::agent::{QTable, Transition};
use crate::channel::fading::FadingRng;
use crate::environment::{Environment, StepOutcome, mask};
use crate::geometry::ActionMask;
use crate::policy::{Greedy, Policy};
use crate::rng::{SimRng, Stream, stream_rng};
use crate::scenario::Scenario;
use crate::stats::MeanCi;

/// Per-ABS figures of one episode or flight.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AbsRecord {
    /// Average achieved sum-rate of the ABS's users over the window T,
    /// bits/s/Hz (0 for the steps after landing).
    pub rate: f64,
    /// Sum of the ABS's rewards.
    pub ret: f64,
    /// Whether the ABS landed at its final cell by step T.
    pub arrived: bool,
    /// Steps in which the ABS collided.
    pub collisions: u32,
    /// Propulsion energy of the flight, J (docs/model.md 12).
    #[serde(default)]
    pub energy_j: f64,
}

/// One training episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Episode index, from 0.
    pub episode: usize,
    /// Steps taken (<= T).
    pub steps: usize,
    /// (1/T) sum_t sum_j F1_j(t), bits/s/Hz.
    pub avg_sum_rate: f64,
    /// Per ABS.
    pub abs: Vec<AbsRecord>,
    /// Steps in which best-response coupling hit its round cap.
    pub best_response_capped: u32,
}

/// Receives the training's progress; the library never prints.
pub trait Observer {
    /// Called after every episode with its record and the trainer's state
    /// (Q-tables, learner state, episode counter: enough to checkpoint);
    /// `Break` stops the training after it.
    fn on_episode(&mut self, record: &EpisodeRecord, trainer: &Trainer) -> ControlFlow<()> {
        let _ = (record, trainer);
        ControlFlow::Continue(())
    }
}

/// An observer that does nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;
impl Observer for Silent {}

/// Drives the training of one run. Its Q-tables, learner state and episode
/// counter are all a resume needs: the random streams derive from (seed,
/// episode).
#[derive(Debug, Clone)]
pub struct Trainer {
    sc: Arc<Scenario>,
    /// One Q-table per ABS (the acting table and the policy).
    pub agents: Vec<QTable>,
    /// What each ABS learns with beyond its table (`[learning] update`,
    /// 1/visits rates).
    pub learners: Vec<Learner>,
    /// Episodes done.
    pub episode: usize,
    /// The environment (its counters tell the work done).
    pub env: Environment,
    actions: Vec<usize>,
    from: Vec<usize>,
    /// A(s, t) of each ABS for its next move (computed once, for the
    /// update's bootstrap and the next choice).
    masks: Vec<ActionMask>,
    rngs: Vec<SimRng>,
}

impl Trainer {
    /// A fresh trainer (Q = q_init).
    pub fn new(sc: &Arc<Scenario>) -> Self {
        let agents = (0..sc.num_abs)
            .map(|_| QTable::with_actions(sc.states().count(), sc.grid.actions(), sc.config.learning.q_init))
            .collect();
        Self::resume(sc, agents, 0)
    }

    /// A trainer that continues from saved Q-tables after `episode`
    /// episodes, with fresh learner state (exact for `update = "q"` without
    /// visit counts; see [`Trainer::resume_with`]).
    pub fn resume(sc: &Arc<Scenario>, agents: Vec<QTable>, episode: usize) -> Self {
        let spec = LearnerSpec::of(&sc.config);
        let learners = agents.iter().map(|q| Learner::new(&spec, q)).collect();
        Self::resume_with(sc, agents, learners, episode)
    }

    /// A trainer that continues from saved Q-tables and learner state.
    pub fn resume_with(sc: &Arc<Scenario>, agents: Vec<QTable>, learners: Vec<Learner>, episode: usize) -> Self {
        let j = sc.num_abs;
        Self {
            sc: Arc::clone(sc),
            agents,
            learners,
            episode,
            env: Environment::new(sc),
            actions: vec![0; j],
            from: vec![0; j],
            masks: vec![ActionMask::NONE; j],
            rngs: (0..j).map(|_| stream_rng(0, Stream::TrainAgent, &[])).collect(),
        }
    }

    /// The episode's schedules (epsilon, the learning rates) and its fading
    /// stream; the agents' streams reseeded from (seed, episode, j).
    fn begin_episode(&mut self) -> (f64, Rates, FadingRng) {
        let sc = &*self.sc;
        let l = &sc.config.learning;
        let eps = l.epsilon_schedule.at(l.epsilon, l.epsilon_final, self.episode, l.episodes);
        let alpha = l.alpha_schedule.at(l.alpha, l.alpha_final, self.episode, l.episodes);
        let rates = Rates { alpha, alpha_final: l.alpha_final, gamma: l.gamma };
        let e = self.episode as u64;
        let seed = sc.config.seed;
        for (j, r) in self.rngs.iter_mut().enumerate() {
            *r = stream_rng(seed, Stream::TrainAgent, &[e, j as u64]);
        }
        (eps, rates, FadingRng::for_stream(seed, Stream::TrainFading, &[e]))
    }

    /// Runs one training episode and returns its record.
    pub fn run_episode(&mut self) -> EpisodeRecord {
        let (eps, rates, mut fading) = self.begin_episode();
        let sc = &*self.sc;
        let states = sc.states();
        let e = self.episode as u64;
        let j_abs = sc.num_abs;
        let mut abs = vec![AbsRecord::default(); j_abs];
        let mut total_rate = 0.0;
        let mut capped = 0;
        self.env.begin_flight(crate::mobility::FlightOf::Train(e));
        for j in 0..j_abs {
            self.masks[j] = self.env.mask(j);
        }
        loop {
            let t = self.env.t() + 1;
            for j in 0..j_abs {
                if !self.env.landed()[j] {
                    let state = states.index(self.env.cells()[j], t - 1, &self.env.seen(j));
                    self.from[j] = state;
                    self.actions[j] = self.agents[j].select(state, self.masks[j], eps, &mut self.rngs[j]);
                }
            }
            self.env.step(&self.actions, &mut fading);
            let out = self.env.last_outcome();
            capped += u32::from(out.best_response_capped);
            let done = out.done;
            for j in 0..j_abs {
                if !out.acted[j] {
                    continue;
                }
                let terminated = out.landed[j];
                let next_cell = out.cell[j];
                let next_mask = if terminated {
                    ActionMask::NONE
                } else {
                    mask::allowed(sc, j, next_cell, t + 1, sc.arrival, out.spent_j[j])
                };
                self.masks[j] = next_mask;
                let reward = out.reward[j];
                let next_state = states.index(next_cell, t, &self.env.seen(j));
                let tr = Transition {
                    state: self.from[j],
                    action: self.actions[j],
                    reward,
                    next_state,
                    next_mask,
                    terminated,
                };
                self.learners[j].learn(&mut self.agents[j], tr, rates, done, &mut self.rngs[j]);
                abs[j].rate += out.rate[j];
                abs[j].ret += reward;
                abs[j].collisions += u32::from(out.collided[j]);
                abs[j].energy_j += out.energy_j[j];
                total_rate += out.rate[j];
            }
            if done {
                break;
            }
        }
        self.end_episode(abs, total_rate, capped)
    }

    /// The learners' end of the episode, and its record.
    fn end_episode(&mut self, mut abs: Vec<AbsRecord>, total_rate: f64, capped: u32) -> EpisodeRecord {
        let sc = &*self.sc;
        let last = self.episode + 1 >= sc.config.learning.episodes;
        for (j, (learner, q)) in self.learners.iter_mut().zip(&mut self.agents).enumerate() {
            learner.end_episode(q, &OwnWorld { sc, j }, last);
        }
        let j_abs = sc.num_abs;
        let inv_t = 1.0 / sc.steps as f64;
        for j in 0..j_abs {
            abs[j].rate *= inv_t;
            abs[j].arrived = self.env.landed()[j];
        }
        let record = EpisodeRecord {
            episode: self.episode,
            steps: self.env.t(),
            avg_sum_rate: total_rate * inv_t,
            abs,
            best_response_capped: capped,
        };
        self.episode += 1;
        record
    }
}

/// What ABS j's learner may know of the world: its moves, its final cell
/// and its allowed moves under the configured `[flight] arrival`.
struct OwnWorld<'a> {
    sc: &'a Scenario,
    j: usize,
}

impl World for OwnWorld<'_> {
    fn start(&self) -> usize {
        self.sc.start[self.j]
    }

    fn end(&self) -> usize {
        self.sc.end[self.j]
    }

    fn next(&self, cell: usize, action: usize) -> usize {
        self.sc.grid.step(cell, action).unwrap_or(cell)
    }

    fn allowed(&self, cell: usize, t: usize) -> ActionMask {
        // The battery's energy test needs the energy spent, which a model
        // of (place, step) does not hold: with several levels and a battery
        // the model plans without it (the environment still masks).
        mask::allowed(self.sc, self.j, cell, t, self.sc.arrival, 0.0)
    }
}

/// The outcome of a training run.
#[derive(Debug, Clone)]
pub struct TrainOutcome {
    /// The learned Q-tables.
    pub agents: Vec<QTable>,
    /// One record per episode run.
    pub records: Vec<EpisodeRecord>,
    /// Training wall time, seconds.
    pub wall_s: f64,
    /// Environment steps taken (one step = all ABSs moving once).
    pub env_steps: u64,
    /// Whether the observer stopped the run early.
    pub interrupted: bool,
}

/// A training run that kept no records (see [`run`]).
#[derive(Debug, Clone)]
pub struct Trained {
    /// The learned Q-tables.
    pub agents: Vec<QTable>,
    /// Training wall time, seconds.
    pub wall_s: f64,
    /// Environment steps taken by this call.
    pub env_steps: u64,
    /// Whether the observer stopped the run early.
    pub interrupted: bool,
}

/// Trains from `trainer`'s state until `[learning] episodes` episodes are
/// done or the observer says stop, handing each episode's record to the
/// observer and keeping none: memory does not grow with the episodes.
pub fn run(mut trainer: Trainer, observer: &mut dyn Observer) -> Trained {
    let total = trainer.sc.config.learning.episodes;
    let start = Instant::now();
    let mut env_steps = 0u64;
    let mut interrupted = false;
    while trainer.episode < total {
        let rec = trainer.run_episode();
        env_steps += rec.steps as u64;
        if observer.on_episode(&rec, &trainer).is_break() {
            interrupted = trainer.episode < total;
            break;
        }
    }
    Trained { agents: trainer.agents, wall_s: start.elapsed().as_secs_f64(), env_steps, interrupted }
}

/// Keeps every record, then hands it on.
struct Collect<'o> {
    records: Vec<EpisodeRecord>,
    inner: &'o mut dyn Observer,
}

impl Observer for Collect<'_> {
    fn on_episode(&mut self, record: &EpisodeRecord, trainer: &Trainer) -> ControlFlow<()> {
        self.records.push(record.clone());
        self.inner.on_episode(record, trainer)
    }
}

/// [`run`], keeping the records: from `trainer`'s state (after the
/// episodes of `records`). The outcome's records are the earlier ones
/// followed by the new ones; `env_steps` and `wall_s` count this call only.
pub fn train_from(trainer: Trainer, mut records: Vec<EpisodeRecord>, observer: &mut dyn Observer) -> TrainOutcome {
    records.reserve(trainer.sc.config.learning.episodes.saturating_sub(trainer.episode));
    let mut collect = Collect { records, inner: observer };
    let t = run(trainer, &mut collect);
    TrainOutcome {
        agents: t.agents,
        records: collect.records,
        wall_s: t.wall_s,
        env_steps: t.env_steps,
        interrupted: t.interrupted,
    }
}

/// Trains the scenario from scratch.
pub fn train(sc: &Arc<Scenario>, observer: &mut dyn Observer) -> TrainOutcome {
    train_from(Trainer::new(sc), Vec::new(), observer)
}

/// One evaluation flight.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// (1/T) sum_t sum_j F1_j(t), bits/s/Hz.
    pub avg_sum_rate: f64,
    /// Per ABS.
    pub abs: Vec<AbsRecord>,
    /// The cells visited by each ABS, from its start to its landing (or T).
    pub path: Vec<Vec<usize>>,
    /// Steps taken.
    pub steps: usize,
}

/// Flies `policy` once with evaluation flight `f`'s random streams, calling
/// `watch` with the environment before the first step and after every step
/// (with that step's outcome); returns the environment at the end.
pub fn fly_watched(
    sc: &Arc<Scenario>,
    policy: &dyn Policy,
    f: u64,
    mut watch: impl FnMut(&Environment, Option<&StepOutcome>),
) -> Environment {
    let policy = policy.for_flight(f).unwrap_or(policy);
    let seed = sc.config.seed;
    let mut fading = FadingRng::for_stream(seed, Stream::EvalFading, &[f]);
    let mut rngs: Vec<SimRng> = (0..sc.num_abs).map(|j| stream_rng(seed, Stream::EvalAgent, &[f, j as u64])).collect();
    let mut env = Environment::for_flight(sc, crate::mobility::FlightOf::Eval(f));
    let mut actions = vec![0; sc.num_abs];
    watch(&env, None);
    loop {
        let t = env.t() + 1;
        for j in 0..sc.num_abs {
            if !env.landed()[j] {
                actions[j] = policy.act(j, env.cells()[j], t, &env.seen(j), env.mask(j), &mut rngs[j]);
            }
        }
        env.step(&actions, &mut fading);
        let out = env.last_outcome();
        watch(&env, Some(out));
        if out.done {
            break;
        }
    }
    env
}

/// Flies `policy` once with evaluation flight `f`'s random streams.
pub fn fly(sc: &Arc<Scenario>, policy: &dyn Policy, f: u64) -> Flight {
    record(sc, |watch| fly_watched(sc, policy, f, watch))
}

/// Flies the trajectory `tr` (off the grid, checked:
/// [`crate::trajectory::Trajectory::check`]) once with evaluation flight
/// `f`'s random streams: the same fading draws and users as [`fly`]'s, so
/// that a grid flight given as its places' centres gives its values.
/// `Flight::path` holds the places nearest the positions.
pub fn fly_along(sc: &Arc<Scenario>, tr: &crate::trajectory::Trajectory, f: u64) -> Flight {
    record(sc, |watch| fly_along_watched(sc, tr, f, watch))
}

/// [`fly_along`], calling `watch` with the environment before the first
/// step and after every step (with that step's outcome); returns the
/// environment at the end.
pub fn fly_along_watched(
    sc: &Arc<Scenario>,
    tr: &crate::trajectory::Trajectory,
    f: u64,
    mut watch: impl FnMut(&Environment, Option<&StepOutcome>),
) -> Environment {
    let mut fading = FadingRng::for_stream(sc.config.seed, Stream::EvalFading, &[f]);
    let mut env = Environment::for_flight(sc, crate::mobility::FlightOf::Eval(f));
    let mut at: Vec<[f64; 3]> = tr.abs.iter().map(|p| p[0]).collect();
    watch(&env, None);
    loop {
        let t = env.t() + 1;
        for (j, a) in at.iter_mut().enumerate() {
            if !env.landed()[j] {
                *a = tr.abs[j][t];
            }
        }
        env.step_to(&at, &mut fading);
        let out = env.last_outcome();
        watch(&env, Some(out));
        if out.done {
            return env;
        }
    }
}

/// The values of one flight that `run` flies, calling its watcher before
/// the first step and after every step.
fn record(
    sc: &Arc<Scenario>,
    run: impl FnOnce(&mut dyn FnMut(&Environment, Option<&StepOutcome>)) -> Environment,
) -> Flight {
    let j_abs = sc.num_abs;
    let mut abs = vec![AbsRecord::default(); j_abs];
    let mut path: Vec<Vec<usize>> = sc.start.iter().map(|&c| vec![c]).collect();
    let mut total = 0.0;
    let env = run(&mut |_, out| {
        let Some(out) = out else { return };
        for j in 0..j_abs {
            if out.acted[j] {
                abs[j].rate += out.rate[j];
                abs[j].ret += out.reward[j];
                abs[j].collisions += u32::from(out.collided[j]);
                abs[j].energy_j += out.energy_j[j];
                total += out.rate[j];
                path[j].push(out.cell[j]);
            }
        }
    });
    let inv_t = 1.0 / sc.steps as f64;
    for j in 0..j_abs {
        abs[j].rate *= inv_t;
        abs[j].arrived = env.landed()[j];
    }
    Flight { avg_sum_rate: total * inv_t, abs, path, steps: env.t() }
}

/// Evaluation of a policy over many flights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Average sum-rate per flight, bits/s/Hz: mean and 95% CI.
    pub avg_sum_rate: MeanCi,
    /// Total reward per flight (sum over ABSs and steps): mean and 95% CI.
    pub reward: MeanCi,
    /// Fraction of (flight, ABS) pairs that landed by T, 0..1.
    pub arrival_rate: f64,
    /// Collision events (ABS-steps with F3 = 1) over all flights.
    pub collisions: u64,
    /// Number of flights.
    pub flights: usize,
    /// Average rate of each ABS's users, bits/s/Hz: mean and 95% CI.
    pub abs_rate: Vec<MeanCi>,
    /// Propulsion energy of all ABSs per flight, kJ: mean and 95% CI.
    #[serde(default)]
    pub energy_kj: MeanCi,
    /// Propulsion energy of each ABS per flight, kJ: mean and 95% CI.
    #[serde(default)]
    pub abs_energy_kj: Vec<MeanCi>,
}

/// Flies the trajectories `trs` (one per evaluation flight, checked) in
/// parallel; returns the statistics and every flight.
pub fn evaluate_along(sc: &Arc<Scenario>, trs: &[crate::trajectory::Trajectory]) -> (Evaluation, Vec<Flight>) {
    let all: Vec<Flight> = trs.par_iter().enumerate().map(|(f, tr)| fly_along(sc, tr, f as u64)).collect();
    (summarise(sc, &all), all)
}

/// Flies `policy` over `flights` evaluation flights (in parallel, same result
/// on any thread count); returns the statistics and every flight.
pub fn evaluate(sc: &Arc<Scenario>, policy: &dyn Policy, flights: usize) -> (Evaluation, Vec<Flight>) {
    let all: Vec<Flight> = (0..flights as u64).into_par_iter().map(|f| fly(sc, policy, f)).collect();
    (summarise(sc, &all), all)
}

/// The statistics of a set of flights.
pub fn summarise(sc: &Scenario, all: &[Flight]) -> Evaluation {
    let rates: Vec<f64> = all.iter().map(|f| f.avg_sum_rate).collect();
    let rewards: Vec<f64> = all.iter().map(|f| f.abs.iter().map(|a| a.ret).sum()).collect();
    let arrived = all.iter().flat_map(|f| f.abs.iter()).filter(|a| a.arrived).count();
    let collisions = all.iter().flat_map(|f| f.abs.iter()).map(|a| a.collisions as u64).sum();
    let abs_rate =
        (0..sc.num_abs).map(|j| MeanCi::of(&all.iter().map(|f| f.abs[j].rate).collect::<Vec<_>>())).collect();
    let energy: Vec<f64> = all.iter().map(|f| f.abs.iter().map(|a| a.energy_j).sum::<f64>() * 1e-3).collect();
    let abs_energy_kj = (0..sc.num_abs)
        .map(|j| MeanCi::of(&all.iter().map(|f| f.abs[j].energy_j * 1e-3).collect::<Vec<_>>()))
        .collect();
    Evaluation {
        avg_sum_rate: MeanCi::of(&rates),
        reward: MeanCi::of(&rewards),
        arrival_rate: arrived as f64 / (all.len() * sc.num_abs).max(1) as f64,
        collisions,
        flights: all.len(),
        abs_rate,
        energy_kj: MeanCi::of(&energy),
        abs_energy_kj,
    }
}

/// Evaluates trained Q-tables greedily.
pub fn evaluate_greedy(sc: &Arc<Scenario>, agents: &[QTable], flights: usize) -> (Evaluation, Vec<Flight>) {
    evaluate(sc, &Greedy { tables: agents, states: sc.states() }, flights)
}
