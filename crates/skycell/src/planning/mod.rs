//! Planners: baselines and the true optimum of a scenario (`skycell
//! compare`).
//!
//! All model-based planners see the channel through one [`Oracle`]: the
//! expected achieved rate of each ABS's users with the ABSs held at given
//! cells, by Monte Carlo over `samples` fading draws (common random numbers:
//! the same draws for every position), each allocated with the configured
//! method and best-response coupling within the step. The planners' fading
//! stream is their own (seed, Planner), so no planner sees the evaluation's
//! draws.
//!
//! - [`direct`](crate::policy::Direct): a shortest staircase path;
//! - [`hover_plan`]: fly to the cell with the best expected rate for the
//!   ABS's users, circle between it and a neighbour, leave just in time;
//! - [`greedy_plan`]: each step, every ABS takes the allowed move with the
//!   best expected immediate reward (others held at their current cells);
//! - [`RandomMoves`]: uniformly random allowed moves;
//! - [`optimum`]: dynamic programming over joint trajectories.

pub mod dp;

pub use dp::{Optimum, optimum};

use std::sync::Arc;

use crate::config::{Arrival, Fading};
use crate::environment::{Environment, RewardWeights, mask};
use crate::geometry::{Action, ActionMask};
use crate::policy::Policy;
use crate::rng::{FadingRng, SimRng, Stream, below};
use crate::scenario::Scenario;

/// Expected rates at fixed positions (see the module docs).
#[derive(Debug, Clone)]
pub struct Oracle {
    env: Environment,
    fades: Vec<f64>,
    /// Fading samples per expectation.
    pub samples: usize,
    out: Vec<f64>,
    /// Best-response rounds that hit their cap.
    pub capped: usize,
}

impl Oracle {
    /// An oracle with `samples` fading samples (one if fading is off).
    pub fn new(sc: &Arc<Scenario>, samples: usize) -> Self {
        let env = Environment::new(sc);
        let len = env.draws_per_step();
        let samples = if sc.fading == Fading::None { 1 } else { samples.max(1) };
        let mut fades = vec![1.0; len * samples];
        if sc.fading == Fading::Rayleigh {
            FadingRng::for_stream(sc.config.seed, Stream::Planner, &[]).fill_exp1(&mut fades);
        }
        Self { env, fades, samples, out: vec![0.0; sc.num_abs], capped: 0 }
    }

    /// Expected rate of each ABS's users (bits/s/Hz) at `cells`, with the
    /// `landed` ABSs silent.
    pub fn rates(&mut self, cells: &[usize], landed: &[bool]) -> &[f64] {
        self.capped += self.env.expected_rates(cells, landed, 1, &self.fades, &mut self.out);
        &self.out
    }

    /// Expected total sum-rate at `cells`.
    pub fn sum_rate(&mut self, cells: &[usize], landed: &[bool]) -> f64 {
        self.rates(cells, landed).iter().sum()
    }
}

/// A fixed joint plan: ABS j visits `paths[j][t]` after step t (from its
/// start at index 0 to its landing).
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Per ABS, the cells from start to landing.
    pub paths: Vec<Vec<usize>>,
    /// The grid side (to turn cells into moves).
    pub grid: crate::geometry::Grid,
}

impl Plan {
    /// The action index from `a` to the neighbouring cell `b`.
    fn action_between(&self, a: usize, b: usize) -> Option<usize> {
        Action::ALL.iter().find(|&&act| self.grid.step(a, act) == Some(b)).map(|&act| act as usize)
    }
}

impl Policy for Plan {
    fn act(&self, j: usize, cell: usize, t: usize, mask: ActionMask, _rng: &mut SimRng) -> usize {
        let path = &self.paths[j];
        match path.get(t).and_then(|&next| self.action_between(cell, next)) {
            Some(a) if mask.contains(a) => a,
            // Off the plan (cannot happen for a plan built on this scenario).
            _ => mask.nth(0),
        }
    }
}

/// Uniformly random allowed moves.
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomMoves;

impl Policy for RandomMoves {
    fn act(&self, _j: usize, _cell: usize, _t: usize, mask: ActionMask, rng: &mut SimRng) -> usize {
        mask.nth(below(rng, mask.count()) as usize)
    }
}

/// The moves of ABS j from `cell` at step t (1..=T) that still land by T
/// (whatever the arrival mode: every planner lands by T).
pub(crate) fn landing_mask(sc: &Scenario, j: usize, cell: usize, t: usize) -> ActionMask {
    mask::allowed(sc, j, cell, t, Arrival::Deadline)
}

/// The allowed move from `cell` that brings ABS j closest to `target`
/// (ties: the lowest action index); `None` if none gets closer.
fn towards(sc: &Scenario, cell: usize, target: usize, mask: ActionMask) -> Option<usize> {
    let now = sc.grid.manhattan(cell, target);
    mask.iter().find(|&a| sc.grid.step(cell, Action::from_index(a)).is_some_and(|n| sc.grid.manhattan(n, target) < now))
}

/// Cells a flight of ABS j can visit: reachable from its start and able to
/// land by T.
pub fn feasible_cell(sc: &Scenario, j: usize, cell: usize) -> bool {
    sc.grid.manhattan(sc.start[j], cell) + sc.grid.manhattan(cell, sc.end[j]) <= sc.steps
}

/// Fly-hover-fly: each ABS flies to the feasible cell with the best expected
/// rate for its users (alone in the sky), circles between it and a
/// neighbour, and leaves just in time to land at step T.
pub fn hover_plan(sc: &Scenario, oracle: &mut Oracle) -> (Plan, Vec<usize>) {
    let j_abs = sc.num_abs;
    let mut best_cells = Vec::with_capacity(j_abs);
    for j in 0..j_abs {
        let mut landed = vec![true; j_abs];
        landed[j] = false;
        let mut cells = sc.start.clone();
        let mut best = (f64::NEG_INFINITY, sc.start[j]);
        for c in 0..sc.grid.cells() {
            if c == sc.end[j] || !feasible_cell(sc, j, c) {
                continue;
            }
            cells[j] = c;
            let r = oracle.rates(&cells, &landed)[j];
            if r > best.0 {
                best = (r, c);
            }
        }
        best_cells.push(best.1);
    }
    let paths = (0..j_abs)
        .map(|j| {
            let target = best_cells[j];
            let mut path = vec![sc.start[j]];
            let mut cell = sc.start[j];
            for t in 1..=sc.steps {
                let mask = landing_mask(sc, j, cell, t);
                let a = if cell == target {
                    // Circle: step to the neighbour closest to the end.
                    towards(sc, cell, sc.end[j], mask).or_else(|| mask.iter().next())
                } else {
                    towards(sc, cell, target, mask)
                        .or_else(|| towards(sc, cell, sc.end[j], mask))
                        .or_else(|| mask.iter().next())
                };
                let Some(a) = a else { break };
                cell = sc.grid.step(cell, Action::from_index(a)).unwrap_or(cell);
                path.push(cell);
                if cell == sc.end[j] {
                    break;
                }
            }
            path
        })
        .collect();
    (Plan { paths, grid: sc.grid.clone() }, best_cells)
}

/// One-step greedy: at every step each flying ABS takes the allowed move
/// with the best expected immediate reward (MODEL.md 7; expectation by the
/// oracle, the other ABSs held at their current cells, a landing move worth
/// 0), all ABSs moving at once.
pub fn greedy_plan(sc: &Scenario, oracle: &mut Oracle) -> Plan {
    let j_abs = sc.num_abs;
    let w = RewardWeights::from(&sc.config.reward);
    let mut cells = sc.start.clone();
    let mut landed = vec![false; j_abs];
    let mut paths: Vec<Vec<usize>> = sc.start.iter().map(|&c| vec![c]).collect();
    let mut next = cells.clone();
    for t in 1..=sc.steps {
        for j in 0..j_abs {
            if landed[j] {
                continue;
            }
            let mask = landing_mask(sc, j, cells[j], t);
            let mut best = (f64::NEG_INFINITY, cells[j]);
            for a in mask.iter() {
                let n = sc.grid.step(cells[j], Action::from_index(a)).expect("inside");
                let value = if n == sc.end[j] {
                    0.0
                } else {
                    let mut trial = cells.clone();
                    trial[j] = n;
                    let rate = oracle.rates(&trial, &landed)[j];
                    let collide = (0..j_abs).any(|o| o != j && !landed[o] && cells[o] == n);
                    w.reward(rate, sc.distance2(n, sc.end[j]), collide)
                };
                if value > best.0 {
                    best = (value, n);
                }
            }
            next[j] = best.1;
        }
        for j in 0..j_abs {
            if !landed[j] {
                cells[j] = next[j];
                paths[j].push(cells[j]);
                landed[j] = cells[j] == sc.end[j];
            }
        }
        if landed.iter().all(|&l| l) {
            break;
        }
    }
    Plan { paths, grid: sc.grid.clone() }
}
