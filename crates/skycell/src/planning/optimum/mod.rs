//! `optimum`: the true optimum of a scenario by dynamic programming.
//!
//! Objective (the mission, not the RL reward): the users' total expected
//! sum-rate over the flight window, sum_{t=1..T} sum_j E[F1_j(t)], over all
//! joint trajectories: moves on the grid from the start cells, every ABS
//! landed at its final cell by T (a landed ABS is silent and earns 0), never
//! two flying ABSs in one cell. The expected rate at a joint position comes
//! from the [`Oracle`] (Monte Carlo, best-response coupling); it does not
//! depend on t, so:
//!
//! - J = 1: a DP over (t, cell), exact (`single.rs`);
//! - J = 2: a DP over (t, cell_1, cell_2), exact for the oracle's rates
//!   (`joint.rs`);
//! - J = 3 and 4, where it fits (`[eval] optimum`): a DP over (t, the cells
//!   of the ABSs still flying) for every subset of them, exact
//!   (`exact.rs`);
//! - else, J > 2: the best-response DP, not a proven optimum
//!   (`best_response.rs`).

pub(crate) mod best_response;
pub use best_response::selfish_equilibrium;

mod exact;
pub use exact::{AUTO_BYTES, AUTO_POSITIONS, MAX_ABS, METHODS, Size};
mod joint;
pub mod lagrange;
pub(crate) mod prune;
pub(crate) mod single;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_speeds;

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Context, Oracle, Plan, Planned, Planner, Role, feasible_cell};
use crate::scenario::Scenario;
use single::{Moves, SingleDp};

/// The result of [`optimum`].
#[derive(Debug, Clone)]
pub struct Optimum {
    /// The optimal joint plan.
    pub plan: Plan,
    /// Its expected average sum-rate (total / T), bits/s/Hz, under the
    /// oracle's rates.
    pub value: f64,
    /// Whether this is the proven optimum (J <= 2, or the exact DP of
    /// J >= 3) or a best-response fixed point.
    pub proven: bool,
    /// Fading samples per expectation.
    pub samples: usize,
    /// Joint positions whose expected rate was computed.
    pub positions_evaluated: usize,
    /// DP states visited.
    pub states: usize,
    /// Best-response rounds (J > 2); with the energy priced (J <= 2, under
    /// a battery with several levels or the energy-efficiency objective)
    /// the prices tried; else 0.
    pub rounds: usize,
    /// A certified upper bound on `value` ([`upper_bound`]), bits/s/Hz.
    pub upper_bound: f64,
    /// Under an `[eval] objective` other than the sum-rate: the plan's
    /// value of it and its certified bound.
    pub objective: Option<ObjectiveValue>,
}

/// A plan's value of the objective and its certified bound, in the
/// objective's unit ([`lagrange`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveValue {
    /// The plan's, from its expected rates on the oracle's samples and the
    /// propulsion energy of all ABSs.
    pub value: f64,
    /// At least the value of every landing, collision-free flight, on the
    /// same rates.
    pub bound: f64,
}

/// What the optimum reports about itself in `compare.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct OptimumInfo {
    /// Proven optimum (J <= 2, or the exact DP of J >= 3) or best-response
    /// fixed point.
    pub proven: bool,
    /// Wall time of the DP, seconds (not reproducible).
    pub wall_s: f64,
    /// Peak resident memory of the process after the DP, MiB (filled in by
    /// the binary; 0 if unknown).
    pub peak_memory_mb: f64,
    /// Fading samples per expected rate.
    pub samples: usize,
    /// The DP's own value: expected average sum-rate under the oracle.
    pub expected_avg_sum_rate: f64,
    /// Joint positions whose expected rate was computed.
    pub positions_evaluated: usize,
    /// DP states visited.
    pub states: usize,
    /// Best-response rounds (J > 2); with the energy priced (J <= 2, under
    /// a battery with several levels or the energy-efficiency objective)
    /// the prices tried.
    pub rounds: usize,
    /// An upper bound on the DP's own value (`expected_avg_sum_rate`) on the
    /// same samples: every ABS alone in the sky, no collision constraint
    /// (see [`upper_bound`]), bits/s/Hz. Null under `[allocation] method =
    /// "dual"`, where the argument does not hold (the dual method's rate
    /// alone need not bound its rate under interference).
    pub upper_bound: Option<f64>,
    /// 100 (upper_bound - expected_avg_sum_rate) / upper_bound: how far,
    /// at most, the reported optimum is from the true one on the same
    /// samples, percent; null where `upper_bound` is.
    pub certified_gap_pct: Option<f64>,
    /// What the optimum is, in words.
    pub note: String,
    /// Taken from the optimum cache (`wall_s` is then the original DP's).
    #[serde(default)]
    pub from_cache: bool,
    /// The optimal plan: per ABS, its cells (`iy * M + ix`) from start to
    /// landing.
    #[serde(default)]
    pub paths: Vec<Vec<usize>>,
    /// Under an `[eval] objective` other than the sum-rate: the plan's
    /// value of it and its certified bound, in the objective's unit (then
    /// `proven` says the priced DP reached the largest value).
    #[serde(default, alias = "efficiency", skip_serializing_if = "Option::is_none")]
    pub objective: Option<ObjectiveValue>,
}

impl OptimumInfo {
    /// The report of `opt`, computed in `wall_s` seconds.
    pub fn of(sc: &Scenario, opt: &Optimum, wall_s: f64) -> Self {
        let note = if let Some(e) = opt.objective {
            format!(
                "{} {} {:.4} {} (certified bound {:.4}): {}, on expected rates from {} fading samples (best-response coupling)",
                if opt.proven { "the largest" } else { "the best found" },
                sc.objective.label,
                e.value,
                sc.objective.unit,
                e.bound,
                priced_by(sc.objective.form, opt.rounds),
                opt.samples
            )
        } else if opt.proven {
            format!(
                "exact DP over all joint trajectories that land by T without collisions, on expected rates from {} fading samples (best-response coupling)",
                opt.samples
            )
        } else if sc.num_abs <= 2 {
            format!(
                "the best flight found that fits the battery, by the exact DP with the energy priced (the Lagrangian dual of the battery constraint, {}) on expected rates from {} fading samples; not a proven optimum, its upper bound is the least of the dual's bounds",
                prices(opt.rounds),
                opt.samples
            )
        } else {
            format!(
                "best-response DP (J = {} > 2): each ABS optimal against the others' fixed paths until none improves; not a proven optimum",
                sc.num_abs
            )
        };
        // The bound's argument needs the exact allocation (module docs of
        // [`upper_bound`]); under the dual method nothing is certified.
        let certified = matches!(sc.solver, crate::allocation::Solver::Exact);
        let upper_bound = certified.then_some(opt.upper_bound);
        OptimumInfo {
            proven: opt.proven,
            wall_s,
            peak_memory_mb: 0.0,
            samples: opt.samples,
            expected_avg_sum_rate: opt.value,
            positions_evaluated: opt.positions_evaluated,
            states: opt.states,
            rounds: opt.rounds,
            upper_bound,
            certified_gap_pct: upper_bound.map(|b| 100.0 * (b - opt.value) / b),
            note,
            from_cache: false,
            paths: opt.plan.paths.clone(),
            objective: opt.objective,
        }
    }
}

/// How the priced DP finds the optimum of an objective of `form`, and the
/// prices it tried (`rounds`).
pub fn priced_by(form: crate::objective::Form, rounds: usize) -> String {
    match form {
        crate::objective::Form::Net { per_joule, .. } => {
            format!("the exact DP with the energy priced at {per_joule:.6e} bit/s/Hz per J")
        }
        _ => format!("Dinkelbach's method over the exact DP with the energy priced, {}", prices(rounds)),
    }
}

/// "1 price", "n prices".
pub fn prices(n: usize) -> String {
    if n == 1 { "1 price".into() } else { format!("{n} prices") }
}

/// The size of the exact DP of J >= 3 (over every subset of ABSs still
/// flying) when `[eval] optimum` chooses it for the config; None when the
/// optimum is best response or J <= 2.
pub fn exact_size(c: &crate::config::Config) -> Option<Size> {
    exact::chosen(c)
}

/// Checks `[eval] optimum` against the config (a known value that applies).
pub(crate) fn check_method(c: &crate::config::Config) -> Result<(), crate::error::ConfigError> {
    exact::check(c)
}

/// Whether the optimum of the scenario is proven: J <= 2, or the exact DP
/// of J >= 3 ran.
fn proves(sc: &Scenario) -> bool {
    sc.num_abs <= 2 || exact::chosen(&sc.config).is_some()
}

/// What the optimum of a scenario depends on, as canonical JSON: the
/// scenario's keys (all but `[learning]`, `[reward]` and `[eval]`, which the
/// optimum does not read: it forbids collisions whatever the RL reward),
/// the objective's measure when it is not the sum-rate, the fading samples per
/// expected rate and the version of the DP. Equal keys, equal optimum: the key of an
/// optimum cache.
pub fn cache_key(sc: &Scenario, samples: usize) -> String {
    let mut c = serde_json::to_value(&sc.config).expect("a config serialises");
    let map = c.as_object_mut().expect("a config is a table");
    map.remove("learning");
    map.remove("reward");
    map.remove("eval");
    // The objective is what the optimum reads of `[eval]`: its measure
    // (name, form with its prices, window), there only when it is not the
    // sum-rate, so the sum-rate optima keep their keys.
    if !sc.objective.is_sum_rate() {
        map.insert("objective".into(), serde_json::to_value(&sc.objective).expect("a measure serialises"));
    }
    // J >= 3: whether the exact DP ran (best response's keys unchanged).
    if sc.num_abs > 2 && proves(sc) {
        map.insert("exact".into(), serde_json::Value::Bool(true));
    }
    serde_json::json!({ "dp": DP_VERSION, "samples": samples, "scenario": c }).to_string()
}

/// The version of the optimum's DP and its oracle: bump it when a change
/// moves any optimum, so cached ones are not reused.
pub const DP_VERSION: u32 = 2;

/// Relative tolerance of [`verify`]: the re-flown plan's value and the
/// recomputed bound sum the same rates in other orders than the DP.
const VERIFY_REL: f64 = 1e-9;

/// Checks an optimum report taken from elsewhere (a cache) against the
/// scenario before it is reported: its plan is a legal flight of every ABS
/// (from its start, one move a step, landed by T, never two flying ABSs in
/// one cell), the plan re-flown on the report's samples gives the report's
/// value, `proven` is what the DP proves for this J, and the upper bound is
/// recomputed and equal. The error says what disagrees.
pub fn verify(sc: &Arc<Scenario>, info: &OptimumInfo) -> Result<(), crate::error::Disagreement> {
    let disagree = crate::error::Disagreement;
    let j_n = sc.num_abs;
    if info.paths.len() != j_n {
        return Err(disagree(format!("{} paths for {j_n} ABSs", info.paths.len())));
    }
    for (j, path) in info.paths.iter().enumerate() {
        let legal = path.first() == Some(&sc.start[j])
            && path.last() == Some(&sc.end[j])
            && path.len() <= sc.steps + 1
            && path.iter().all(|&c| c < sc.grid.places())
            && path.windows(2).all(|w| sc.grid.action_between(w[0], w[1]).is_some())
            && path[..path.len() - 1].iter().all(|&c| c != sc.end[j]);
        if !legal {
            return Err(disagree(format!("the path of ABS {j} is not a landing flight of this scenario")));
        }
    }
    if let Some(t) = first_shared(sc.steps, &info.paths) {
        return Err(disagree(format!("two ABSs share a cell after move {t}")));
    }
    if let Some(t) = first_crossing(&sc.grid, &info.paths) {
        return Err(disagree(format!("two ABSs hold one place during move {t}")));
    }
    // With levels and a battery a J <= 2 plan may be the repaired one
    // (`optimum`): not proven, its bound the DP's value.
    let battery = sc.energy.battery_j.filter(|_| !sc.energy.uniform());
    let repaired = battery.is_some() && !info.proven && j_n <= 2;
    let efficient = !sc.objective.is_sum_rate();
    if efficient != info.objective.is_some() {
        return Err(disagree("its objective is not the scenario's".into()));
    }
    if info.proven != proves(sc) && !repaired && !efficient {
        return Err(disagree(format!("proven = {} for J = {j_n}", info.proven)));
    }
    if battery.is_some() && !info.paths.iter().all(|p| sc.energy.fits(&sc.grid, p)) {
        return Err(disagree("a path does not fit the battery".into()));
    }
    let mut oracle = Oracle::new(sc, info.samples);
    if oracle.samples != info.samples {
        return Err(disagree(format!("{} samples where this scenario takes {}", info.samples, oracle.samples)));
    }
    let plan = Plan { paths: info.paths.clone(), grid: sc.grid.clone() };
    let value = plan_value(sc, &plan, &mut oracle) / sc.steps as f64;
    let close = |a: f64, b: f64| (a - b).abs() <= VERIFY_REL * a.abs().max(b.abs());
    if !close(value, info.expected_avg_sum_rate) {
        return Err(disagree(format!("its plan is worth {value} on its samples, not {}", info.expected_avg_sum_rate)));
    }
    if let Some(e) = info.objective {
        let flown = sc.objective.value(value * sc.steps as f64, plan_energy(sc, &plan));
        if !close(flown, e.value) || e.bound < e.value * (1.0 - VERIFY_REL) {
            return Err(disagree(format!(
                "its {} is {} (bound {}), flown {flown}",
                sc.objective.label, e.value, e.bound
            )));
        }
    }
    let bound = matches!(sc.solver, crate::allocation::Solver::Exact).then(|| upper_bound(sc, info.samples));
    let same_bound = match (bound, info.upper_bound) {
        // The DP's value, between the plan's and every ABS alone.
        (Some(a), Some(b)) if repaired => b <= a * (1.0 + VERIFY_REL) && b >= value * (1.0 - VERIFY_REL),
        (Some(a), Some(b)) => close(a, b),
        (None, None) => true,
        _ => false,
    };
    if !same_bound {
        return Err(disagree(format!("its upper bound is {:?}, recomputed {bound:?}", info.upper_bound)));
    }
    let bound = if repaired { info.upper_bound } else { bound };
    let gap = bound.map(|b| 100.0 * (b - info.expected_avg_sum_rate) / b);
    let same_gap = match (gap, info.certified_gap_pct) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-6,
        (None, None) => true,
        _ => false,
    };
    if !same_gap {
        return Err(disagree(format!("its certified gap is {:?}, recomputed {gap:?}", info.certified_gap_pct)));
    }
    Ok(())
}

/// An optimum computed earlier (a cache), flown as the `optimum` method:
/// its report, plan included.
#[derive(Debug, Clone)]
pub struct KnownOptimum(pub OptimumInfo);

impl Planner for KnownOptimum {
    fn name(&self) -> &'static str {
        OptimumPlanner.name()
    }

    fn about(&self) -> &'static str {
        OptimumPlanner.about()
    }

    fn role(&self) -> Role {
        OptimumPlanner.role()
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let plan = Plan { paths: self.0.paths.clone(), grid: ctx.sc.grid.clone() };
        let info = OptimumInfo { from_cache: true, ..self.0.clone() };
        Planned { policy: Box::new(plan), wall_s: Some(info.wall_s), optimum: Some(info), flown: None, sca: None }
    }
}

/// Cap on the best-response DP's rounds over all ABSs (J > 2); each round
/// re-plans every ABS against the others' paths. Reported in `rounds`.
pub const MAX_BEST_RESPONSE_ROUNDS: usize = 20;

const NEG: f64 = f64::NEG_INFINITY;

/// The `optimum` method of `skycell compare`.
#[derive(Debug, Clone, Copy, Default)]
pub struct OptimumPlanner;

impl Planner for OptimumPlanner {
    fn name(&self) -> &'static str {
        "optimum"
    }

    fn about(&self) -> &'static str {
        "dynamic programming over joint trajectories: exact for J <= 2 and, where it fits, J = 3 and 4 ([eval] optimum); else best response"
    }

    fn role(&self) -> Role {
        Role::Reference
    }

    fn memory(&self, c: &crate::config::Config) -> crate::memory::Estimate {
        crate::memory::optimum(c)
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let start = std::time::Instant::now();
        let opt = optimum(ctx.sc, ctx.samples);
        let wall_s = start.elapsed().as_secs_f64();
        let info = OptimumInfo::of(ctx.sc, &opt, wall_s);
        Planned { policy: Box::new(opt.plan), wall_s: Some(wall_s), optimum: Some(info), flown: None, sca: None }
    }
}

/// The optimum of the scenario (see the module docs), with `samples` fading
/// samples per expected rate.
///
/// With several levels and a battery the DP runs without the battery (the
/// energy spent is not part of its state): when its plan fits every
/// battery it is the optimum under the battery too (the battery only
/// removes flights). Otherwise, for J <= 2, [`lagrange`] prices the energy:
/// the best flight found that fits, not proven, with the Lagrangian dual's
/// certified bound; for J > 2 the best-response plan is repaired (each ABS
/// straight for its end from the first move the battery refuses).
pub fn optimum(sc: &Arc<Scenario>, samples: usize) -> Optimum {
    let fits = |opt: &Optimum| sc.energy.uniform() || opt.plan.paths.iter().all(|p| sc.energy.fits(&sc.grid, p));
    use crate::objective::Form;
    let finish = |opt: Optimum, dp: &mut dyn lagrange::PricedDp| match (sc.objective.form, fits(&opt)) {
        (Form::Ratio { .. }, _) => lagrange::ratio(sc, samples, opt, dp),
        (Form::Net { per_joule, .. }, _) => lagrange::net(sc, samples, opt, dp, per_joule),
        (Form::SumRate, true) => opt,
        (Form::SumRate, false) => lagrange::under_battery(sc, samples, opt, dp),
    };
    match sc.num_abs {
        1 => {
            let (opt, mut one) = optimum_one(sc, samples);
            finish(opt, &mut one)
        }
        2 => {
            let mut dp = joint::Joint::new(sc, samples, true);
            let opt = dp.optimum();
            finish(opt, &mut dp)
        }
        _ if proves(sc) => exact::optimum_exact(sc, samples),
        _ => {
            let mut opt = best_response::best_response_dp(sc, samples);
            if !fits(&opt) {
                opt.plan = repair(sc, &opt.plan);
                opt.value = plan_value(sc, &opt.plan, &mut Oracle::new(sc, samples)) / sc.steps as f64;
            }
            opt
        }
    }
}

/// A plan that fits the batteries made from one that may not (several
/// levels): each ABS follows its path until the battery refuses a move,
/// then flies straight for its end.
fn repair(sc: &Scenario, plan: &Plan) -> Plan {
    let direct = crate::policy::Direct { grid: &sc.grid, end: &sc.end };
    let mut rng = crate::rng::stream_rng(0, crate::rng::Stream::Planner, &[]);
    let paths = (0..sc.num_abs)
        .map(|j| {
            let mut path = vec![sc.start[j]];
            let (mut c, mut spent, mut off) = (sc.start[j], 0.0, false);
            for t in 1..=sc.steps {
                let mask = super::landing_mask(sc, j, c, t, spent);
                let planned = plan.paths[j].get(t).and_then(|&n| sc.grid.action_between(c, n));
                off |= !planned.is_some_and(|a| mask.contains(a));
                let a = match planned {
                    Some(a) if !off => a,
                    _ => crate::policy::Policy::act(&direct, j, c, t, &crate::agent::Seen::NOTHING, mask, &mut rng),
                };
                spent += sc.energy.of_move(&sc.grid, c, a);
                c = sc.grid.step(c, a).expect("allowed");
                path.push(c);
                if c == sc.end[j] {
                    break;
                }
            }
            path
        })
        .collect();
    Plan { paths, grid: sc.grid.clone() }
}

/// A certified upper bound on the optimum's value (the expected average
/// sum-rate, on the oracle's samples), for any J: drop the ABS-to-ABS
/// interference and the collision constraint, and each ABS's best path is a
/// single-ABS DP over (t, cell) on its users' rates with it alone in the
/// sky. The bound holds sample by sample: with the exact allocation, an
/// ABS's rate alone is at least its rate under any interference (its
/// allocation under interference is feasible alone, and every SINR is
/// larger alone), and dropping a constraint can only raise a maximum.
pub fn upper_bound(sc: &Arc<Scenario>, samples: usize) -> f64 {
    let alone: Vec<Vec<f64>> = (0..sc.num_abs).map(|j| alone_rates(sc, j, samples)).collect();
    let values: Vec<Vec<f64>> =
        alone.iter().enumerate().map(|(j, rates)| alone_values(sc, j, &Moves::of(sc, j), rates, 0.0)).collect();
    bound_of(sc, &values)
}

/// The upper bound of [`upper_bound`] with time-indexed rates: each ABS
/// alone in the sky, its users where `make`'s oracles know them to be at
/// each step (users who move). The same argument holds step by step.
pub fn upper_bound_timed(sc: &Arc<Scenario>, make: &best_response::MakeOracle<'_>) -> f64 {
    let c_n = sc.grid.places();
    // Every other ABS landed at every step: j alone in the sky.
    let nobody: Vec<Vec<(usize, bool)>> = sc.end.iter().map(|&e| vec![(e, false); sc.steps + 1]).collect();
    let values: Vec<Vec<f64>> = (0..sc.num_abs)
        .map(|j| {
            let table = best_response::with_j_at(sc, j, &nobody, make, best_response::Maximand::Total);
            let r = |t: usize, c: usize| table[t * c_n + c];
            let no = |_t: usize, _from: usize, _c: usize| false;
            SingleDp { sc, j, moves: &Moves::of(sc, j), r: &r, forbidden: &no, price: 0.0 }.values()
        })
        .collect();
    bound_of(sc, &values)
}

/// ABS j's single-ABS DP values on its rates alone in the sky, `rates[c]`,
/// less `price` per joule of its moves (`moves`: j's).
fn alone_values(sc: &Arc<Scenario>, j: usize, moves: &Moves, rates: &[f64], price: f64) -> Vec<f64> {
    let r = |_t: usize, c: usize| rates[c];
    let no = |_t: usize, _from: usize, _c: usize| false;
    SingleDp { sc, j, moves, r: &r, forbidden: &no, price }.values()
}

/// The bound from each ABS's alone-in-the-sky DP values (t = 0 row at its
/// start cell), per step of the window.
fn bound_of(sc: &Scenario, values: &[Vec<f64>]) -> f64 {
    values.iter().enumerate().map(|(j, v)| v[sc.start[j]]).sum::<f64>() / sc.steps as f64
}

/// The first move (1-based) during which two flights hold one place at a
/// sub-instant before its end ([`crate::geometry::Grid::cross`]; never with
/// one speed), unless both land with it (each path ends on its final place).
pub(crate) fn first_crossing(grid: &crate::geometry::Grid, paths: &[Vec<usize>]) -> Option<usize> {
    if grid.sub_instants() == 1 {
        return None;
    }
    let steps = paths.iter().map(Vec::len).max().unwrap_or(1).saturating_sub(1);
    (1..=steps).find(|&t| {
        paths.iter().enumerate().any(|(i, p)| {
            paths[i + 1..].iter().any(|q| match (move_at(grid, p, t), move_at(grid, q, t)) {
                _ if p.len() == t + 1 && q.len() == t + 1 => false,
                (Some((a, x)), Some((b, y))) => grid.cross(a, x, b, y),
                _ => false,
            })
        })
    })
}

/// Move t (1-based) of a flight along `path`: the place it is made from and
/// its action (`None` once the flight has landed).
pub(crate) fn move_at(grid: &crate::geometry::Grid, path: &[usize], t: usize) -> Option<(usize, usize)> {
    let (a, b) = (*path.get(t - 1)?, *path.get(t)?);
    Some((a, grid.action_between(a, b)?))
}

/// Whether ABS j can be flying at `cell` after t moves.
fn state_ok(sc: &Scenario, j: usize, cell: usize, t: usize) -> bool {
    let last = crate::environment::mask::deadline(sc);
    match sc.reach(j) {
        Some(r) => r.can_fly(cell, t, last),
        None => can_fly(&sc.grid, sc.start[j], sc.end[j], last, cell, t),
    }
}

/// [`state_ok`] from the grid, the ABS's start and end places and the step
/// `last` by which it lands, with the paper's moves.
fn can_fly(grid: &crate::geometry::Grid, start: usize, end: usize, last: usize, cell: usize, t: usize) -> bool {
    let d0 = grid.manhattan(start, cell);
    cell != end && d0 <= t && t <= last && (t - d0).is_multiple_of(2) && grid.manhattan(cell, end) <= last - t
}

/// One ABS's cells step by step where it can be flying ([`can_fly`], or
/// with several speeds its reach tables `reach`): `cells[t]` ascending, and
/// `rank[t * C + c]` the index of c in `cells[t]` (`u32::MAX` where it
/// cannot be there then).
pub(crate) fn flying_cells(
    grid: &crate::geometry::Grid,
    (start, end): (usize, usize),
    reach: Option<&crate::scenario::Reach>,
    steps: usize,
    last: usize,
) -> (Vec<Vec<usize>>, Vec<u32>) {
    let c_n = grid.places();
    let mut rank = vec![u32::MAX; (steps + 1) * c_n];
    let ok = |c: usize, t: usize| match reach {
        Some(r) => r.can_fly(c, t, last),
        None => can_fly(grid, start, end, last, c, t),
    };
    let cells = (0..=steps)
        .map(|t| {
            let cs: Vec<usize> = (0..c_n).filter(|&c| ok(c, t)).collect();
            for (i, &c) in cs.iter().enumerate() {
                rank[t * c_n + c] = i as u32;
            }
            cs
        })
        .collect();
    (cells, rank)
}

/// Expected rate of ABS j's users with j alone in the sky, per cell.
fn alone_rates(sc: &Arc<Scenario>, j: usize, samples: usize) -> Vec<f64> {
    (0..sc.grid.places())
        .into_par_iter()
        .map_init(
            || Oracle::new(sc, samples),
            |o, c| {
                if c == sc.end[j] || !feasible_cell(sc, j, c) {
                    return 0.0;
                }
                let mut cells = sc.start.clone();
                cells[j] = c;
                let mut landed = vec![true; sc.num_abs];
                landed[j] = false;
                o.rates(&cells, &landed)[j]
            },
        )
        .collect()
}

/// The J = 1 DP at any price per joule, on the ABS's rates alone.
struct One<'a> {
    sc: &'a Arc<Scenario>,
    rates: Vec<f64>,
    moves: Moves,
}

impl One<'_> {
    /// The best plan at `price`, its value and the DP's values.
    fn solve_with_values(&self, price: f64) -> (Plan, f64, Vec<f64>) {
        let (sc, rates) = (self.sc, &self.rates);
        let r = |_t: usize, c: usize| rates[c];
        let no = |_t: usize, _from: usize, _c: usize| false;
        let dp = SingleDp { sc, j: 0, moves: &self.moves, r: &r, forbidden: &no, price };
        let v = dp.values();
        let mut path = vec![sc.start[0]];
        dp.follow(0, sc.start[0], &v, &mut path);
        let total = v[sc.start[0]];
        (Plan { paths: vec![path], grid: sc.grid.clone() }, total, v)
    }
}

impl lagrange::PricedDp for One<'_> {
    fn solve(&mut self, price: f64) -> (Plan, f64) {
        let (plan, total, _) = self.solve_with_values(price);
        (plan, total)
    }

    fn positions(&self) -> usize {
        self.sc.grid.places()
    }
}

fn optimum_one(sc: &Arc<Scenario>, samples: usize) -> (Optimum, One<'_>) {
    let one = One { sc, rates: alone_rates(sc, 0, samples), moves: Moves::of(sc, 0) };
    let (plan, total, v) = one.solve_with_values(0.0);
    let opt = Optimum {
        value: total / sc.steps as f64,
        plan,
        proven: true,
        samples: Oracle::new(sc, samples).samples,
        positions_evaluated: sc.grid.places(),
        states: v.iter().filter(|x| x.is_finite()).count(),
        rounds: 0,
        // Alone in the sky is the problem itself: the bound is the optimum.
        upper_bound: bound_of(sc, std::slice::from_ref(&v)),
        objective: None,
    };
    (opt, one)
}

/// The first move (1..=`steps`) after which two flying ABSs of `paths`
/// share a place, if any.
fn first_shared(steps: usize, paths: &[Vec<usize>]) -> Option<usize> {
    (1..=steps).find(|&t| {
        let flying: Vec<usize> = paths.iter().map(|p| at(p, t)).filter(|&(_, f)| f).map(|(c, _)| c).collect();
        (1..flying.len()).any(|i| flying[..i].contains(&flying[i]))
    })
}

/// The propulsion energy of every ABS's flight of `plan`, J, in all.
fn plan_energy(sc: &Scenario, plan: &Plan) -> f64 {
    plan.paths.iter().map(|p| crate::energy::of_path(&sc.energy, &sc.grid, p)).sum()
}

/// The cell of a planned path after move t (the final cell once landed),
/// and whether the ABS is still flying then.
fn at(path: &[usize], t: usize) -> (usize, bool) {
    if t < path.len() { (path[t], t + 1 < path.len()) } else { (*path.last().expect("non-empty"), false) }
}

/// Total expected sum-rate of a joint plan under the oracle.
fn plan_value(sc: &Scenario, plan: &Plan, oracle: &mut Oracle) -> f64 {
    plan_rate(sc, plan, oracle, None)
}

/// The expected sum-rate over a joint plan of every ABS's users (`who` =
/// None) or of ABS j's own (`Some(j)`; nothing once j has landed).
fn plan_rate(sc: &Scenario, plan: &Plan, oracle: &mut Oracle, who: Option<usize>) -> f64 {
    let mut total = 0.0;
    let mut cells = sc.start.clone();
    let mut landed = vec![false; sc.num_abs];
    for t in 1..=sc.steps {
        for j in 0..sc.num_abs {
            let (c, flying) = at(&plan.paths[j], t);
            cells[j] = c;
            landed[j] = !flying;
        }
        match who {
            None if landed.iter().all(|&l| l) => break,
            None => total += oracle.sum_rate_at(&cells, &landed, t),
            Some(j) if landed[j] => break,
            Some(j) => total += oracle.rates_at(&cells, &landed, t)[j],
        }
    }
    total
}
