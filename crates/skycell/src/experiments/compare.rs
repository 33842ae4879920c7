//! `skycell compare`: every method through one evaluator.
//!
//! Each method is a [`Policy`]; all are flown by [`training::evaluate`] on the
//! same scenario with the configured interference coupling and the same
//! fading draws (flight f uses the stream (seed, EvalFading, f) whatever the
//! method: common random numbers). The planners' own expectations use a
//! separate stream (see [`crate::planning`]).

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::agent::QTable;
use crate::objective::Measure;
pub use crate::planning::OptimumInfo;
use crate::planning::greedy::GreedyPlanner;
use crate::planning::hover::HoverPlanner;
use crate::planning::{Context, Oracle, Plan, Planner, Role, name_of};
use crate::policy::Policy;
use crate::report::csv::{records, shortest, shortest_opt};
use crate::report::path_m;
use crate::scenario::Scenario;
use crate::stats::MeanCi;
use crate::training::{self, Evaluation};

/// One row of the comparison.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MethodRow {
    /// Method name (a [`Planner::name`]).
    pub name: String,
    /// Average sum-rate per flight, bits/s/Hz: mean and 95% CI.
    pub avg_sum_rate: MeanCi,
    /// Fraction of (flight, ABS) pairs landed by T.
    pub arrival_rate: f64,
    /// Collision events over all flights.
    pub collisions: u64,
    /// The RL reward (docs/model.md 7) summed over ABSs and steps, per flight.
    pub reward: MeanCi,
    /// Propulsion energy of all ABSs per flight, kJ (docs/model.md 12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_kj: Option<MeanCi>,
    /// Under an `[eval] objective` other than the sum-rate: its value of
    /// the flights' means (the mean sum-rate and the mean energy; for the
    /// energy efficiency the ratio of the means), in its unit.
    #[serde(default, alias = "energy_efficiency", skip_serializing_if = "Option::is_none")]
    pub objective_value: Option<f64>,
    /// 100 (optimum - this) / optimum of the mean average sum-rate (of the
    /// objective's value under another objective), percent (null when the
    /// optimum was not run).
    pub gap_to_optimum_pct: Option<f64>,
    /// Half-width of the gap's paired 95% CI, percent of the reference's
    /// mean: the CI of the per-flight differences of the sum-rates to the
    /// reference row, on the same draws (sum-rate objective only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_ci95_pct: Option<f64>,
    /// Per ABS, the first evaluation flight as `[x_m, y_m]` points (cell
    /// centres, or positions off the grid).
    pub trajectories: Vec<Vec<[f64; 2]>>,
    /// With several altitude levels: per ABS, the height of each point of
    /// `trajectories`, m (empty with one level).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub heights_m: Vec<Vec<f64>>,
    /// Time to plan or train the method, seconds (not reproducible).
    pub plan_wall_s: f64,
    /// Every evaluation flight's cells, per ABS (`actions.csv`; not in
    /// compare.json).
    #[serde(skip)]
    pub flight_paths: Vec<Vec<Vec<usize>>>,
    /// Every evaluation flight's values (`per_flight.csv`; not in
    /// compare.json).
    #[serde(skip)]
    pub per_flight: Vec<super::flights::FlightValues>,
    /// A method that flies off the grid: every evaluation flight's
    /// positions (`positions.csv`; `flight_paths` is then empty). Empty for
    /// a grid method.
    #[serde(skip)]
    pub off_grid: Vec<crate::trajectory::Trajectory>,
}

/// `compare.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Comparison {
    /// skycell version.
    pub version: String,
    /// Evaluation flights per method.
    pub flights: usize,
    /// Monte-Carlo samples of the planners' expectations.
    pub samples: usize,
    /// One row per method.
    pub methods: Vec<MethodRow>,
    /// The optimum's report, if it was run.
    pub optimum: Option<OptimumInfo>,
    /// The clairvoyant planner's report (users who move), with the upper
    /// bound on time-indexed rates, if it was run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clairvoyant: Option<OptimumInfo>,
    /// The learner trained once per seed (`compare --seeds`), if it was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learner_seeds: Option<SeedSpread>,
    /// The path-loss model the scenario ran under (`[channel] model`, and
    /// its shadowing draw if there is one).
    #[serde(default)]
    pub channel: String,
    /// What the optimum maximised and the gaps measure (`[eval]
    /// objective`; absent: the sum-rate).
    #[serde(default = "sum_rate", skip_serializing_if = "Measure::is_sum_rate")]
    pub objective: Measure,
    /// The `sca` planner's iterations, if it ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sca: Option<crate::planning::sca::ScaReport>,
}

fn sum_rate() -> Measure {
    Measure::sum_rate(0)
}

/// The learner over training seeds, every seed flown on the same evaluation
/// flights as the other methods: the spread over seeds apart from the
/// spread over flights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedSpread {
    /// The training seeds, in order; the table's `qlearning` row is the first's.
    pub seeds: Vec<u64>,
    /// Per seed: its average sum-rate over the evaluation flights, bits/s/Hz
    /// (mean and 95% CI over the flights: the fading draws only).
    pub per_seed: Vec<MeanCi>,
    /// Over seeds: the mean of the seeds' means and its 95% CI over seeds
    /// (Student's t), bits/s/Hz.
    pub over_seeds: MeanCi,
}

impl SeedSpread {
    /// The spread of `per_seed` (one evaluation per seed of `seeds`).
    pub fn of(seeds: Vec<u64>, per_seed: Vec<MeanCi>) -> Self {
        let means: Vec<f64> = per_seed.iter().map(|m| m.mean).collect();
        Self { over_seeds: MeanCi::of(&means), seeds, per_seed }
    }

    /// One line for `compare.md`: which spread is which.
    pub fn line(&self, flights: usize) -> String {
        let widest = self.per_seed.iter().map(|m| m.ci95).fold(0.0, f64::max);
        let (lo, hi) = self
            .per_seed
            .iter()
            .map(|m| m.mean)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
        format!(
            "`qlearning` over {} training seeds ({}): {:.3} ± {:.3} bit/s/Hz (95% CI over the seeds' means, which range from {lo:.3} to {hi:.3}); within one seed the ± over the {flights} flights covers the fading draws only (at most ± {widest:.3}). The table's row is seed {}.\n",
            self.seeds.len(),
            self.seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(", "),
            self.over_seeds.mean,
            self.over_seeds.ci95,
            self.seeds[0],
        )
    }
}

/// `policy` flown over `flights` evaluation flights: its row.
pub(crate) fn row(sc: &Arc<Scenario>, name: &str, policy: &dyn Policy, flights: usize, plan_wall_s: f64) -> MethodRow {
    let (e, all) = training::evaluate(sc, policy, flights);
    row_of(sc, name, e, all, plan_wall_s)
}

/// The trajectories `trs` (one per evaluation flight, checked) flown off
/// the grid: their row.
pub fn row_along(
    sc: &Arc<Scenario>,
    name: &str,
    trs: Vec<crate::trajectory::Trajectory>,
    plan_wall_s: f64,
) -> MethodRow {
    let (e, all) = training::evaluate_along(sc, &trs);
    let mut r = row_of(sc, name, e, all, plan_wall_s);
    r.trajectories = trs[0].abs.iter().map(|p| p.iter().map(|q| [q[0], q[1]]).collect()).collect();
    if sc.grid.levels() > 1 {
        r.heights_m = trs[0].abs.iter().map(|p| p.iter().map(|q| q[2]).collect()).collect();
    }
    r.flight_paths = Vec::new();
    r.off_grid = trs;
    r
}

fn row_of(sc: &Arc<Scenario>, name: &str, e: Evaluation, all: Vec<training::Flight>, plan_wall_s: f64) -> MethodRow {
    MethodRow {
        name: name.into(),
        avg_sum_rate: e.avg_sum_rate,
        arrival_rate: e.arrival_rate,
        collisions: e.collisions,
        reward: e.reward,
        energy_kj: Some(e.energy_kj),
        objective_value: (!sc.objective.is_sum_rate())
            .then(|| sc.objective.value(e.avg_sum_rate.mean * sc.steps as f64, e.energy_kj.mean * 1000.0)),
        gap_to_optimum_pct: None,
        gap_ci95_pct: None,
        per_flight: all.iter().map(super::flights::FlightValues::of).collect(),
        trajectories: all[0].path.iter().map(|p| path_m(sc, p)).collect(),
        heights_m: crate::report::path_heights(sc, &all[0].path),
        plan_wall_s,
        flight_paths: all.into_iter().map(|f| f.path).collect(),
        off_grid: Vec::new(),
    }
}

/// Runs the comparison of `planners`, in their order, each flown over
/// `flights` evaluation flights. `learned`: trained Q-tables for the
/// learner (with their training time), if the caller has them.
pub fn compare(
    sc: &Arc<Scenario>,
    planners: &[&dyn Planner],
    flights: usize,
    samples: usize,
    learned: Option<(&[QTable], f64)>,
) -> Comparison {
    let mut rows = Vec::new();
    let (mut optimum, mut clairvoyant, mut sca) = (None, None, None);
    let mut oracle = Oracle::new(sc, samples);
    for planner in planners {
        let start = Instant::now();
        let known_optimum =
            optimum.as_ref().map(|o: &OptimumInfo| Plan { paths: o.paths.clone(), grid: sc.grid.clone() });
        let mut ctx = Context { sc, oracle: &mut oracle, samples, learned, known_optimum };
        let planned = planner.plan(&mut ctx);
        let wall = planned.wall_s.unwrap_or_else(|| start.elapsed().as_secs_f64());
        rows.push(match planned.flown {
            Some(tr) => row_along(sc, planner.name(), vec![tr; flights], wall),
            None => row(sc, planner.name(), planned.policy.as_ref(), flights, wall),
        });
        if planned.sca.is_some() {
            sca = planned.sca;
        }
        match planner.role() {
            Role::Reference => optimum = planned.optimum,
            Role::MovingReference => clairvoyant = planned.optimum,
            _ => {}
        }
    }
    let mut c = Comparison {
        version: crate::VERSION.into(),
        flights,
        samples: oracle.samples,
        methods: rows,
        optimum,
        clairvoyant,
        learner_seeds: None,
        channel: channel_label(&sc.config.channel),
        objective: sc.objective.clone(),
        sca,
    };
    set_gaps(&mut c);
    c
}

/// Every row's gap to the reference row (the optimum, or with users who
/// move the clairvoyant flight), in the measure of the objective (the
/// sum-rate or the energy efficiency), with its paired 95% interval under
/// the sum-rate (the per-flight differences).
pub fn set_gaps(c: &mut Comparison) {
    let Some((name, _)) = reference(c) else { return };
    let measure = |r: &MethodRow| r.objective_value.unwrap_or(r.avg_sum_rate.mean);
    let reference = c.methods.iter().find(|r| r.name == name).map(|r| (measure(r), r.per_flight.clone()));
    let Some((opt, best)) = reference else { return };
    let paired = c.objective.is_sum_rate();
    for r in &mut c.methods {
        // A share of a reference that is not positive (an objective that
        // prices the energy may be) says nothing: no gap.
        r.gap_to_optimum_pct = (opt > 0.0).then(|| 100.0 * (opt - measure(r)) / opt);
        r.gap_ci95_pct = if paired { super::flights::paired_gap_ci95_pct(&r.per_flight, &best) } else { None };
    }
}

/// `[channel] model`, with its shadowing draw if there is one, or a map's
/// 3GPP losses.
pub fn channel_label(c: &crate::config::ChannelConfig) -> String {
    use crate::config::MapLosses;
    if c.shadowing {
        format!("{}, one shadowing draw (shadow_seed {})", c.model, c.shadow_seed)
    } else if c.model == crate::channel::map::MODEL_NAME && c.map_losses != MapLosses::Excess {
        format!("{}, {} losses", c.model, c.map_losses.name())
    } else {
        c.model.clone()
    }
}

/// The optimum and the learner under each channel: one row per comparison
/// (the README's table across path-loss models). Each comparison must have
/// an `optimum` and a `qlearning` row.
pub fn channels_markdown(cs: &[Comparison]) -> Result<String, crate::report::docs::ArtefactError> {
    use crate::report::docs::ArtefactError;
    let mut s = String::from(
        "| channel | optimum (DP value) | its certified bound | optimum flown | recommended learner | learner's gap | greedy | hover |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for c in cs {
        let under = |what: String| ArtefactError::Missing(what).at(format!("the comparison under {}", c.channel));
        let o = c.optimum.as_ref().ok_or_else(|| under("optimum".into()))?;
        let row = |name: &str| c.methods.iter().find(|r| r.name == name).ok_or_else(|| under(format!("{name} row")));
        let (opt, learner) = (row(name_of(Role::Reference))?, row(name_of(Role::Learner))?);
        let cell = |name: &str| row(name).map_or("n/a".to_string(), |r| format!("{:.3}", r.avg_sum_rate.mean));
        s.push_str(&format!(
            "| {} | {:.3} | {} | {:.3} ± {:.3} | {:.3} ± {:.3} | {} | {} | {} |\n",
            if c.channel.is_empty() { "al-hourani" } else { &c.channel },
            o.expected_avg_sum_rate,
            o.upper_bound.map_or("n/a".to_string(), |b| format!("{b:.3}")),
            opt.avg_sum_rate.mean,
            opt.avg_sum_rate.ci95,
            learner.avg_sum_rate.mean,
            learner.avg_sum_rate.ci95,
            learner.gap_to_optimum_pct.map_or("n/a".to_string(), |g| format!("{g:.2}%")),
            cell(GreedyPlanner.name()),
            cell(HoverPlanner.name()),
        ));
    }
    Ok(s)
}

/// The method the gaps are taken against (`optimum`, else `clairvoyant`)
/// and its report, if the comparison has one.
pub fn reference(c: &Comparison) -> Option<(&'static str, &OptimumInfo)> {
    c.optimum
        .as_ref()
        .map(|o| (name_of(Role::Reference), o))
        .or_else(|| c.clairvoyant.as_ref().map(|o| (name_of(Role::MovingReference), o)))
}

/// The configured learner's name in the figures (its row is `qlearning`
/// in the tables): its update rule and, other than the paper's cell, its
/// state ("Q-learning", "model learner, cell-time").
pub fn learner_name(l: &crate::config::LearningConfig) -> String {
    let rule = match l.update.as_str() {
        "q" => "Q-learning".to_string(),
        "double-q" => "double Q-learning".to_string(),
        "n-step" => "n-step Q-learning".to_string(),
        other => format!("{other} learner"),
    };
    match l.state {
        crate::config::StateKind::Cell => rule,
        s => format!(
            "{rule}, {}",
            serde_json::to_value(s).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
        ),
    }
}

/// A method's name in the figures: the learner's by [`learner_name`],
/// the reference's saying whether it is the best flight found rather than
/// a proven optimum.
pub fn figure_label(c: &Comparison, learning: &crate::config::LearningConfig, method: &str) -> String {
    if method == name_of(Role::Learner) { learner_name(learning) } else { label(c, method) }
}

/// A method's name as the figures label it: the reference's says whether
/// it is the best flight found rather than a proven optimum.
pub fn label(c: &Comparison, method: &str) -> String {
    match reference(c) {
        Some((name, o)) if name == method && !o.proven => format!("{method}, best found"),
        _ => method.to_string(),
    }
}

/// `compare.md`: a ready table, then the line on its reference
/// ([`reference_line`]): what it is and, where it is not proven, that it is
/// the best flight found, with the certified range.
pub fn markdown(c: &Comparison) -> String {
    let gap = match reference(c) {
        Some((name, o)) if !o.proven => format!("gap to {name} (best found, not proven)"),
        Some((name, _)) => format!("gap to {name}"),
        None => "gap to optimum".to_string(),
    };
    // With a method off the grid beside it, the reference is the best grid
    // flight, which that method may pass.
    let gap = if c.sca.is_some() { format!("{gap} of grid flights") } else { gap };
    // Under another objective than the sum-rate its column, which the
    // gaps take.
    let efficient = !c.objective.is_sum_rate();
    let (gap, ee_head) = if efficient {
        (format!("{gap} ({})", c.objective.label), format!(" {} ({}) |", c.objective.label, c.objective.unit))
    } else {
        (gap, String::new())
    };
    let mut s = format!(
        "| method | avg sum-rate (bit/s/Hz) | 95% CI | {gap} | arrival | collisions | energy per flight (kJ) |{ee_head} RL reward per flight |\n|---|---:|---:|---:|---:|---:|---:|{}---:|\n",
        if efficient { "---:|" } else { "" }
    );
    for r in &c.methods {
        let gap = match (r.gap_to_optimum_pct, r.gap_ci95_pct) {
            (Some(g), Some(ci)) => format!("{g:.2}% ± {ci:.2}"),
            (Some(g), None) => format!("{g:.2}%"),
            (None, _) => "n/a".to_string(),
        };
        let mut energy = r.energy_kj.map_or("n/a".to_string(), |e| format!("{:.1} ± {:.1}", e.mean, e.ci95));
        if efficient {
            energy += &r.objective_value.map_or(" | n/a".to_string(), |e| format!(" | {e:.3}"));
        }
        s.push_str(&format!(
            "| {} | {:.3} | ± {:.3} | {} | {:.0}% | {} | {energy} | {:.0} ± {:.0} |\n",
            r.name,
            r.avg_sum_rate.mean,
            r.avg_sum_rate.ci95,
            gap,
            r.arrival_rate * 100.0,
            r.collisions,
            r.reward.mean,
            r.reward.ci95
        ));
    }
    if let Some(bound) = c.clairvoyant.as_ref().and_then(|b| b.upper_bound) {
        s.push_str(&format!("| upper bound (every ABS alone, time-indexed rates) | {bound:.3} | | | | | | |\n"));
    }
    if let Some(line) = reference_line(c) {
        s.push('\n');
        s.push_str(&line);
    }
    if let Some(spread) = &c.learner_seeds {
        s.push('\n');
        s.push_str(&spread.line(c.flights));
    }
    if let Some(sca) = &c.sca {
        s.push('\n');
        s.push_str(&sca.line());
    }
    s
}

/// How a reference that is not proven was found: the best-response DP
/// (J > 2, clairvoyant), or under a battery with several levels the DP with
/// its energy priced.
pub fn found_by(o: &OptimumInfo) -> &'static str {
    if o.note.contains("Lagrangian") {
        "that fits the battery: the DP with its energy priced, the Lagrangian dual"
    } else {
        "best-response DP"
    }
}

/// One line on the comparison's reference: what it is (the proven optimum
/// of the DP's objective, or the best flight found), its own value on the
/// planners' samples, the certified range where the bound holds, and what
/// its plan earns flown by the evaluator (the row the gaps are taken
/// against). `None` without an optimum or clairvoyant report.
pub fn reference_line(c: &Comparison) -> Option<String> {
    let (name, o) = reference(c)?;
    if let Some(e) = o.objective {
        return Some(objective_line(c, name, o, e));
    }
    let what = if o.proven {
        "the proven optimum of the DP's objective".to_string()
    } else {
        format!("the best flight found ({}), not a proven optimum", found_by(o))
    };
    let range = match (o.upper_bound, o.certified_gap_pct, o.proven) {
        (Some(b), Some(g), true) => format!("; its certified upper bound is {b:.3} (the value is {g:.2}% below it)"),
        (Some(b), Some(g), false) => format!(
            "; the true optimum of that objective lies in [{:.3}, {b:.3}] (certified gap at most {g:.2}%)",
            o.expected_avg_sum_rate
        ),
        _ => "; no certified bound (the bound needs the exact allocation)".to_string(),
    };
    let flown = c
        .methods
        .iter()
        .find(|r| r.name == name)
        .map_or(String::new(), |r| {
            format!(
                ". Its plan flown on the {} evaluation flights with the configured coupling earns {:.3} ± {:.3}, the row the gaps are taken against",
                c.flights, r.avg_sum_rate.mean, r.avg_sum_rate.ci95
            )
        });
    Some(format!(
        "`{name}`: {what} (expected rates over {} planner fading samples, best-response coupling), value {:.3} bit/s/Hz{range}{flown}.\n",
        o.samples, o.expected_avg_sum_rate
    ))
}

/// [`reference_line`] under another objective than the sum-rate.
fn objective_line(c: &Comparison, name: &str, o: &OptimumInfo, e: crate::planning::optimum::ObjectiveValue) -> String {
    let label = &c.objective.label;
    let what = if o.proven { format!("the largest {label}") } else { format!("the best {label} found, not proven") };
    let flown = c.methods.iter().find(|r| r.name == name).and_then(|r| r.objective_value).map_or(String::new(), |f| {
        format!(
            ". Its plan flown on the {} evaluation flights with the configured coupling gives {f:.3}, the row the gaps are taken against",
            c.flights
        )
    });
    format!(
        "`{name}`: {what} ({}; expected rates over {} planner fading samples, best-response coupling), {:.3} {} at an average sum-rate of {:.3} bit/s/Hz; no flight exceeds {:.3} (certified gap at most {:.2}%){flown}.\n",
        crate::planning::optimum::priced_by(c.objective.form, o.rounds),
        o.samples,
        e.value,
        c.objective.unit,
        o.expected_avg_sum_rate,
        e.bound,
        100.0 * (e.bound - e.value) / e.bound
    )
}

/// `compare.csv`: one row per method (trajectories left out).
pub fn csv(c: &Comparison) -> Vec<u8> {
    #[derive(Serialize)]
    struct Row<'a> {
        method: &'a str,
        #[serde(serialize_with = "shortest")]
        avg_sum_rate_mean: f64,
        #[serde(serialize_with = "shortest")]
        avg_sum_rate_ci95: f64,
        #[serde(serialize_with = "shortest_opt")]
        gap_to_optimum_pct: Option<f64>,
        #[serde(serialize_with = "shortest_opt")]
        gap_ci95_pct: Option<f64>,
        #[serde(serialize_with = "shortest")]
        arrival_rate: f64,
        collisions: u64,
        #[serde(serialize_with = "shortest")]
        reward_mean: f64,
        #[serde(serialize_with = "shortest")]
        reward_ci95: f64,
        #[serde(serialize_with = "shortest_opt")]
        energy_kj_mean: Option<f64>,
        #[serde(serialize_with = "shortest_opt")]
        energy_kj_ci95: Option<f64>,
        #[serde(serialize_with = "shortest_opt", skip_serializing_if = "Option::is_none")]
        objective_value: Option<f64>,
        #[serde(serialize_with = "shortest")]
        plan_wall_s: f64,
        /// Whether the row the gaps are taken against is a proven optimum
        /// (false: the best flight found; empty: no reference ran).
        reference_proven: Option<bool>,
    }
    let proven = reference(c).map(|(_, o)| o.proven);
    records(c.methods.iter().map(|r| Row {
        method: &r.name,
        avg_sum_rate_mean: r.avg_sum_rate.mean,
        avg_sum_rate_ci95: r.avg_sum_rate.ci95,
        gap_to_optimum_pct: r.gap_to_optimum_pct,
        gap_ci95_pct: r.gap_ci95_pct,
        arrival_rate: r.arrival_rate,
        collisions: r.collisions,
        reward_mean: r.reward.mean,
        reward_ci95: r.reward.ci95,
        energy_kj_mean: r.energy_kj.map(|e| e.mean),
        energy_kj_ci95: r.energy_kj.map(|e| e.ci95),
        objective_value: r.objective_value,
        plan_wall_s: r.plan_wall_s,
        reference_proven: proven,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning;

    #[test]
    fn identical_trajectories_give_identical_numbers_and_planners_stay_legal() {
        let sc = crate::config::tiny().validate().unwrap();
        // Every planner that applies; the deep learners' own test flies them
        // at a budget of their own (planning/ppo.rs).
        let all: Vec<_> = planning::PLANNERS
            .all()
            .into_iter()
            .filter(|p| p.applies(&sc).is_ok() && !["ippo", "mappo"].contains(&p.name()))
            .collect();
        let a = compare(&sc, &all, 8, 8, None);
        let b = compare(&sc, &all, 8, 8, None);
        for (x, y) in a.methods.iter().zip(&b.methods) {
            assert_eq!(x.avg_sum_rate, y.avg_sum_rate, "{}", x.name);
            assert_eq!(x.trajectories, y.trajectories);
        }
        // The direct plan flown as a policy and as a fixed plan: same numbers.
        let direct = a.methods.iter().find(|r| r.name == "direct").unwrap();
        let cells: Vec<Vec<usize>> =
            direct.trajectories.iter().map(|p| p.iter().map(|&q| sc.grid.snap(q)).collect()).collect();
        let plan = planning::Plan { paths: cells, grid: sc.grid.clone() };
        let (e, _) = training::evaluate(&sc, &plan, 8);
        assert_eq!(e.avg_sum_rate, direct.avg_sum_rate);
        let opt = a.methods.iter().find(|r| r.name == "optimum").unwrap().avg_sum_rate;
        for r in &a.methods {
            assert_eq!(r.arrival_rate, 1.0, "{} lands", r.name);
            if !r.off_grid.is_empty() {
                // Off the grid: every flight keeps the rules for positions.
                for (f, tr) in r.off_grid.iter().enumerate() {
                    tr.check(&sc, f).unwrap();
                }
                continue;
            }
            // Every move is one cell.
            for p in &r.trajectories {
                for w in p.windows(2) {
                    let d = (w[0][0] - w[1][0]).abs() + (w[0][1] - w[1][1]).abs();
                    assert!((d - 100.0).abs() < 1e-9, "{}: illegal move {w:?}", r.name);
                }
            }
            assert!(r.avg_sum_rate.mean <= opt.mean + opt.ci95 + r.avg_sum_rate.ci95, "{} beats the optimum", r.name);
        }
        assert!(a.optimum.as_ref().unwrap().proven);
    }
}
