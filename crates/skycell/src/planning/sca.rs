//! `sca`: flights off the grid by block coordinate descent over the
//! allocation and the trajectory, the trajectory block by successive convex
//! approximation (docs/optimum.md, "Flights off the grid: sca"; after Wu,
//! Zeng and Zhang, IEEE TWC 2018, adapted to skycell's expected sum-rate).
//!
//! The objective is the planners' own: the expected sum-rate of every step,
//! summed over the window, at positions [x, y, h] per ABS and step, by
//! Monte Carlo over the [`Oracle`]'s fading samples (common random numbers),
//! each sample allocated by best response within the step. The allocation
//! block is that inner solve; the trajectory block moves every (x, y) at
//! once:
//! - the objective is replaced by its first-order expansion at the current
//!   flight (central differences of 0.5 m on the same samples) plus a small
//!   proximal term, a concave quadratic;
//! - the speed limit of every step, |q(t) - q(t - 1)| <= V dt, is kept
//!   exactly as second-order cones;
//! - the collision distance, |q_j - q_o| >= d_min (non-convex), is replaced
//!   by its linearisation at the current flight d0 = q_j - q_o,
//!   2 d0 . d - |d0|^2 >= (1.5 d_min)^2 in the new difference d, which
//!   implies it since |d|^2 >= 2 d0 . d - |d0|^2 for every d, at every
//!   step's instant, a quarter, a half and three quarters into it and the
//!   instant of the current flights' closest approach in it; the flight found is then checked by
//!   the evaluator's own rule (closest approach along each straight step);
//! - a trust region (each coordinate moves at most `[eval] sca_trust_m`)
//!   keeps the expansion honest: a step is taken only if the objective
//!   computed again rises, and the region grows after a good step and
//!   shrinks after a poor one.
//!
//! Each subproblem is a convex QP with second-order cones, solved by
//! Clarabel (a maintained pure-Rust interior-point solver: no system
//! library, and cones as well as quadratics). The objective never falls, so
//! it converges; its limit is a stationary point of the sample-average
//! objective, not an optimum. Starts: the grid optimum's flight (its
//! cells' centres) and the direct flight (each ABS straight to its end at a
//! constant speed, ABS j landing at step T - j ceil(T / 50) so that
//! crossing lines are not met at one instant); a start that collides by the evaluator's rule
//! is skipped and said so. The better of the runs is flown. Heights stay
//! those of the start; with users who move, a battery, an objective other
//! than the sum-rate, or a channel without a smooth gain in the position
//! (a building map, frozen shadowing), `sca` does not apply
//! ([`applies`]).

pub mod bound;

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use serde::{Deserialize, Serialize};

use super::{Context, Oracle, Planned, Planner, Role};
use crate::scenario::Scenario;
use crate::trajectory::{Trajectory, speed_limit_mps};

/// The planner.
pub struct ScaPlanner;

/// One start's run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaRun {
    /// Where it started: "optimum" (the grid optimum's flight) or
    /// "direct" (straight lines).
    pub start: String,
    /// The objective (the expected sum-rate per step, averaged over the
    /// window, bit/s/Hz) at the start and after every step taken.
    pub objective: Vec<f64>,
    /// Subproblems solved (steps tried).
    pub iterations: usize,
    /// Why the start was not run, if it was not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skipped: Option<String>,
    /// Wall time, s.
    pub wall_s: f64,
}

/// The planner's report (compare.json's `sca`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaReport {
    /// Every start's run.
    pub runs: Vec<ScaRun>,
    /// The start whose flight is flown.
    pub chosen: String,
    /// Fading samples per expected rate.
    pub samples: usize,
    /// A certified upper bound on the objective of every flight off the
    /// grid ([`bound::off_grid_bound`]), or why there is none.
    pub bound: Result<f64, String>,
}

impl ScaReport {
    /// The sentence under compare's table: each start's objective at the
    /// start and at the end, its steps and time, and which is flown.
    pub fn line(&self) -> String {
        let runs: Vec<String> = self
            .runs
            .iter()
            .map(|r| match (&r.skipped, r.objective.first(), r.objective.last()) {
                (Some(why), _, _) => format!("from `{}`: not run, {why}", r.start),
                (None, Some(a), Some(b)) => format!(
                    "from `{}` {a:.3} to {b:.3} bit/s/Hz in {} steps taken of {} subproblems ({:.1} s)",
                    r.start,
                    r.objective.len() - 1,
                    r.iterations,
                    r.wall_s
                ),
                _ => format!("from `{}`: no value", r.start),
            })
            .collect();
        let bound = match &self.bound {
            Ok(b) => format!(
                "no flight off the grid exceeds {b:.3} (certified: each ABS alone, every user at its nearest point of the ABS's cell, cells within V dt a step; the grid optimum's bound holds for grid flights only)"
            ),
            Err(why) => format!("no bound is certified for flights off the grid here ({why})"),
        };
        format!(
            "`sca`: the planners' objective (expected rates over {} planner fading samples) {}; the flight from `{}` is flown. Each run climbs that objective off the grid and stops at a stationary point or after `[eval] sca_iterations` subproblems, not a proven optimum; {bound}.\n",
            self.samples,
            runs.join("; "),
            self.chosen
        )
    }
}

/// Whether `sca` applies to the scenario, else why not.
pub fn applies(sc: &Scenario) -> Result<(), String> {
    let c = sc.config();
    if sc.motion.moves() {
        Err("sca plans for users who stand still".into())
    } else if sc.energy().battery_j.is_some() {
        Err("sca does not take a battery (the energy of a flight off the grid is not in its constraints)".into())
    } else if !sc.objective.is_sum_rate() {
        Err("sca maximises the sum-rate only".into())
    } else if sc.channel().statistical().is_none() || c.channel.shadowing {
        Err("sca needs a channel whose mean gain is smooth in the position (a statistical model without frozen shadowing)".into())
    } else {
        Ok(())
    }
}

impl Planner for ScaPlanner {
    fn name(&self) -> &'static str {
        "sca"
    }

    fn about(&self) -> &'static str {
        "flights off the grid: successive convex approximation of the trajectory (speed cones, linearised collision distance, trust region; Clarabel) from the grid optimum and from straight lines"
    }

    fn role(&self) -> Role {
        Role::Analysis
    }

    fn applies(&self, sc: &Scenario) -> Result<(), String> {
        applies(sc)
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let wall = Instant::now();
        let sc = ctx.sc;
        let optimum = match ctx.known_optimum.clone() {
            Some(p) => p.paths,
            None => super::optimum(sc, ctx.samples).plan.paths,
        };
        let starts = [("optimum", Trajectory::of_places(sc, &optimum)), ("direct", straight(sc))];
        let mut best: Option<(f64, Trajectory, &str)> = None;
        let mut runs = Vec::new();
        for (name, start) in starts {
            let t0 = Instant::now();
            let (run, flown) = match collision(sc, &start) {
                Some(at) => (
                    ScaRun {
                        start: name.into(),
                        objective: Vec::new(),
                        iterations: 0,
                        skipped: Some(format!("the start collides ({at})")),
                        wall_s: 0.0,
                    },
                    None,
                ),
                None => {
                    let (tr, objective, iterations) = descend(sc, ctx.oracle, start);
                    let run = ScaRun {
                        start: name.into(),
                        objective,
                        iterations,
                        skipped: None,
                        wall_s: t0.elapsed().as_secs_f64(),
                    };
                    (run, Some(tr))
                }
            };
            if let (Some(tr), Some(&v)) = (flown, run.objective.last())
                && best.as_ref().is_none_or(|b| v > b.0)
            {
                best = Some((v, tr, name));
            }
            runs.push(run);
        }
        let (_, tr, chosen) = best.expect("the grid optimum's flight is a start that does not collide");
        let samples = ctx.oracle.samples;
        let bound = bound::certifiable(sc).map(|()| bound::off_grid_bound(sc, samples).expect("certifiable"));
        let report = ScaReport { runs, chosen: chosen.into(), samples, bound };
        let plan = super::Plan { paths: optimum, grid: sc.grid.clone() };
        Planned {
            policy: Box::new(plan),
            wall_s: Some(wall.elapsed().as_secs_f64()),
            optimum: None,
            flown: Some(tr),
            sca: Some(report),
        }
    }
}

/// How many steps apart the straight flights land: ceil(T / 50).
fn stagger(steps: usize) -> usize {
    steps.div_ceil(50).max(1)
}

/// Each ABS straight from its start to its end at a constant speed, ABS j
/// landing at step T - j ceil(T / 50) (heights linear between the two).
pub fn straight(sc: &Scenario) -> Trajectory {
    let g = sc.grid();
    let abs = (0..sc.num_abs())
        .map(|j| {
            let (a, b) = (g.position(sc.start()[j]), g.position(sc.end()[j]));
            let land = sc.steps().saturating_sub(j * stagger(sc.steps())).max(1);
            (0..=land)
                .map(|t| {
                    let s = t as f64 / land as f64;
                    if t == land { b } else { std::array::from_fn(|i| a[i] + s * (b[i] - a[i])) }
                })
                .collect()
        })
        .collect();
    Trajectory { abs }
}

/// The first collision of a flight by the evaluator's rule (the closest
/// approach of two straight steps below d_min, the one ABS flying after the
/// step, the other flying before it), as "step t, ABSs j and o".
pub fn collision(sc: &Scenario, tr: &Trajectory) -> Option<String> {
    let at = |j: usize, t: usize| tr.abs[j][t.min(tr.abs[j].len() - 1)];
    let land = |j: usize| tr.abs[j].len() - 1;
    for t in 1..=sc.steps() {
        for j in 0..sc.num_abs() {
            if t >= land(j) {
                continue;
            }
            for o in 0..sc.num_abs() {
                if o != j
                    && t <= land(o)
                    && crate::environment::closest2(at(j, t - 1), at(j, t), at(o, t - 1), at(o, t)) < sc.d_min2_m2()
                {
                    return Some(format!("step {t}, ABSs {j} and {o}"));
                }
            }
        }
    }
    None
}

/// The flight's objective: the expected sum-rate of each step, averaged
/// over the window; `per_step[t - 1]` each step's.
fn objective(sc: &Scenario, oracle: &mut Oracle, tr: &Trajectory, per_step: &mut [f64]) -> f64 {
    let j_n = sc.num_abs();
    let (mut at, mut landed) = (vec![[0.0; 3]; j_n], vec![false; j_n]);
    for t in 1..=sc.steps() {
        for j in 0..j_n {
            let p = &tr.abs[j];
            landed[j] = t >= p.len() - 1;
            at[j] = p[t.min(p.len() - 1)];
        }
        per_step[t - 1] = if landed.iter().all(|&l| l) { 0.0 } else { oracle.sum_rate_at_positions(&at, &landed, t) };
    }
    per_step.iter().sum::<f64>() / sc.steps() as f64
}

/// The half-width of the central differences, m.
const H_M: f64 = 0.5;

/// The speed cones' margin below the limit (the solver's rounding).
const SPEED_MARGIN: f64 = 1e-7;

/// The collision distance the linearised constraints keep, in d_min (a
/// margin for the closest approach between the sampled instants).
const COLLISION_MARGIN: f64 = 1.5;

/// The free variables: ABS j's (x, y) after step t for 1 <= t < its
/// landing step; `index[j][t]` the first's column.
struct Layout {
    index: Vec<Vec<Option<usize>>>,
    n: usize,
}

impl Layout {
    fn of(tr: &Trajectory) -> Self {
        let mut n = 0;
        let index = tr
            .abs
            .iter()
            .map(|p| {
                (0..p.len())
                    .map(|t| {
                        (t > 0 && t + 1 < p.len()).then(|| {
                            n += 2;
                            n - 2
                        })
                    })
                    .collect()
            })
            .collect();
        Self { index, n }
    }

    fn col(&self, j: usize, t: usize) -> Option<usize> {
        self.index[j].get(t).copied().flatten()
    }
}

/// Rows `b - A d` in a cone, built as triplets.
#[derive(Default)]
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    /// A row `b - sum coef d[col] >= 0` (or a cone's entry).
    fn push(&mut self, terms: &[(Option<usize>, f64)], b: f64) {
        let r = self.b.len();
        for &(c, v) in terms {
            if let Some(c) = c
                && v != 0.0
            {
                self.i.push(r);
                self.j.push(c);
                self.v.push(v);
            }
        }
        self.b.push(b);
    }
}

/// The trust-region iterations from `start`: the flight, the objective at
/// the start and after every step taken, and the subproblems solved.
fn descend(sc: &Scenario, oracle: &mut Oracle, start: Trajectory) -> (Trajectory, Vec<f64>, usize) {
    let c = sc.config();
    let (steps, j_n) = (sc.steps(), sc.num_abs());
    let layout = Layout::of(&start);
    let mut per_step = vec![0.0; steps];
    let mut tr = start;
    let mut value = objective(sc, oracle, &tr, &mut per_step);
    let mut history = vec![value];
    let mut trust = c.eval.sca_trust_m;
    let reach = speed_limit_mps(sc) * sc.step_s() * (1.0 - SPEED_MARGIN);
    let [x0, x1, y0, y1] = sc.grid().bounds();
    let d_keep = COLLISION_MARGIN * sc.d_min2_m2().sqrt();
    let mut grad = vec![0.0; layout.n];
    let mut solved = 0;
    let (mut at, mut landed) = (vec![[0.0; 3]; j_n], vec![false; j_n]);
    while solved < c.eval.sca_iterations && trust > 1e-3 {
        // 1. The expansion: the gradient of each step's expected sum-rate in
        // the positions of that step (over T, as the objective).
        for t in 1..steps {
            for j in 0..j_n {
                landed[j] = t >= tr.abs[j].len() - 1;
                at[j] = tr.abs[j][t.min(tr.abs[j].len() - 1)];
            }
            for j in 0..j_n {
                let Some(col) = layout.col(j, t) else { continue };
                for k in 0..2 {
                    let mid = at[j][k];
                    at[j][k] = mid + H_M;
                    let up = oracle.sum_rate_at_positions(&at, &landed, t);
                    at[j][k] = mid - H_M;
                    let down = oracle.sum_rate_at_positions(&at, &landed, t);
                    at[j][k] = mid;
                    grad[col + k] = (up - down) / (2.0 * H_M) / steps as f64;
                }
            }
        }
        let g_max = grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        if g_max == 0.0 {
            break;
        }
        // 2. The subproblem in the moves d: max g.d - rho/2 |d|^2.
        solved += 1;
        let Some(d) = subproblem(sc, &tr, &layout, &grad, trust, reach, [x0, x1, y0, y1], d_keep, g_max) else {
            trust *= 0.5;
            continue;
        };
        let predicted: f64 = grad.iter().zip(&d).map(|(g, v)| g * v).sum();
        let mut next = tr.clone();
        for j in 0..j_n {
            for t in 0..next.abs[j].len() {
                if let Some(col) = layout.col(j, t) {
                    next.abs[j][t][0] += d[col];
                    next.abs[j][t][1] += d[col + 1];
                }
            }
        }
        let legal = next.check(sc, 0).is_ok() && collision(sc, &next).is_none();
        let new = if legal { objective(sc, oracle, &next, &mut per_step) } else { f64::NEG_INFINITY };
        let gain = new - value;
        if gain > 0.0 {
            tr = next;
            value = new;
            history.push(value);
            if gain > 0.5 * predicted {
                trust = (2.0 * trust).min(sc.grid().dx.max(sc.grid().dy));
            } else if gain < 0.1 * predicted {
                trust *= 0.5;
            }
            if predicted < 1e-9 * value {
                break;
            }
        } else {
            trust *= 0.5;
        }
    }
    (tr, history, solved)
}

/// One trust-region subproblem as a conic QP: the moves d of the free
/// (x, y) that maximise grad . d - rho/2 |d|^2 under the speed cones, the
/// linearised collision distance, the area and the trust region; `None` if
/// the solver found no solution.
#[allow(clippy::too_many_arguments)]
fn subproblem(
    sc: &Scenario,
    tr: &Trajectory,
    layout: &Layout,
    grad: &[f64],
    trust: f64,
    reach: f64,
    [x0, x1, y0, y1]: [f64; 4],
    d_keep: f64,
    g_max: f64,
) -> Option<Vec<f64>> {
    let n = layout.n;
    let j_n = sc.num_abs();
    let mut lin = Rows::default();
    // The trust region within the area.
    for j in 0..j_n {
        for (t, p) in tr.abs[j].iter().enumerate() {
            let Some(col) = layout.col(j, t) else { continue };
            for (k, (lo, hi)) in [(x0, x1), (y0, y1)].into_iter().enumerate() {
                lin.push(&[(Some(col + k), 1.0)], trust.min(hi - p[k]).max(0.0));
                lin.push(&[(Some(col + k), -1.0)], trust.min(p[k] - lo).max(0.0));
            }
        }
    }
    collision_rows(sc, tr, layout, trust, d_keep, &mut lin);
    let n_lin = lin.b.len();
    // The speed cones: (reach, q(t) - q(t - 1)) in the second-order cone.
    let mut rows = lin;
    let mut cones = vec![SupportedConeT::NonnegativeConeT(n_lin)];
    for j in 0..j_n {
        let p = &tr.abs[j];
        for t in 1..p.len() {
            rows.push(&[], reach);
            for k in 0..2 {
                rows.push(
                    &[(layout.col(j, t).map(|c| c + k), -1.0), (layout.col(j, t - 1).map(|c| c + k), 1.0)],
                    p[t][k] - p[t - 1][k],
                );
            }
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
    let m = rows.b.len();
    let a = CscMatrix::new_from_triplets(m, n, rows.i, rows.j, rows.v);
    // A mild proximal term: the trust region binds wherever the gradient
    // is steep.
    let rho = 0.01 * g_max / trust;
    let p = CscMatrix::new_from_triplets(n, n, (0..n).collect(), (0..n).collect(), vec![rho; n]);
    let q: Vec<f64> = grad.iter().map(|g| -g).collect();
    let settings = DefaultSettings { verbose: false, ..DefaultSettings::default() };
    let mut solver = DefaultSolver::new(&p, &q, &a, &rows.b, &cones, settings).ok()?;
    solver.solve();
    matches!(solver.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
        .then(|| solver.solution.x.clone())
}

/// The linearised collision distance at every step's instant, quarters
/// and current closest approach where two ABSs both fly and may come within `d_keep` of each
/// other in this trust region, as rows of `lin`.
fn collision_rows(sc: &Scenario, tr: &Trajectory, layout: &Layout, trust: f64, d_keep: f64, lin: &mut Rows) {
    let j_n = sc.num_abs();
    let pos = |j: usize, t: usize| tr.abs[j][t.min(tr.abs[j].len() - 1)];
    let horizon = d_keep + 4.0 * trust * std::f64::consts::SQRT_2;
    let pairs = (0..j_n).flat_map(|j| (j + 1..j_n).map(move |o| (j, o)));
    for (j, o) in pairs {
        let last = (tr.abs[j].len() - 1).min(tr.abs[o].len() - 1);
        for t in 1..=last {
            // Instant t, a quarter, a half and three quarters into step t, and
            // the instant of the current flights' closest approach in it:
            // weight w on the positions after step t, 1 - w on those before.
            let (a0, a1, b0, b1) = (pos(j, t - 1), pos(j, t), pos(o, t - 1), pos(o, t));
            let w0: [f64; 2] = std::array::from_fn(|i| a0[i] - b0[i]);
            let dw: [f64; 2] = std::array::from_fn(|i| (a1[i] - a0[i]) - (b1[i] - b0[i]));
            let closest = crate::environment::closest_instant(w0, dw).unwrap_or(1.0);
            for w in [1.0, 0.25, 0.5, 0.75, closest] {
                let lerp =
                    |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| (1.0 - w) * a[i] + w * b[i]) };
                let (pj, po) = (lerp(pos(j, t - 1), pos(j, t)), lerp(pos(o, t - 1), pos(o, t)));
                let d0 = [pj[0] - po[0], pj[1] - po[1]];
                let r2 = d_keep * d_keep - (pj[2] - po[2]).powi(2);
                let n0 = d0[0].hypot(d0[1]);
                if r2 <= 0.0 || n0 > horizon {
                    continue;
                }
                // 2 d0 . (d_j - d_o) >= r^2 - |d0|^2, as b - A d >= 0.
                let mut terms = Vec::with_capacity(8);
                for (s, ws) in [(t - 1, 1.0 - w), (t, w)] {
                    for k in 0..2 {
                        terms.push((layout.col(j, s).map(|c| c + k), -2.0 * ws * d0[k]));
                        terms.push((layout.col(o, s).map(|c| c + k), 2.0 * ws * d0[k]));
                    }
                }
                if terms.iter().any(|&(c, v)| c.is_some() && v != 0.0) {
                    lin.push(&terms, n0 * n0 - r2);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
