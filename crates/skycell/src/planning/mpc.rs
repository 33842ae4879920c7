//! `mpc-hold`, `mpc-velocity`, `mpc-joint`, `mpc-perfect`: receding-horizon
//! planners for users who move. At every step t, each flying ABS in turn
//! re-plans its whole flight to the deadline (the single-ABS DP over
//! (t', place) of the optimum) on expected rates predicted from what is
//! known at t, flies the first move, and re-plans at t + 1.
//!
//! What a re-plan at step t knows:
//! - the users' positions after steps 0..=t (never later ones, except for
//!   `mpc-perfect`), turned into predicted positions for t' > t by the
//!   [`Predictor`]: `hold` (the users stand where they are now), `velocity`
//!   (each user keeps the velocity of its last step, p(t) + (t' - t)
//!   (p(t) - p(t - 1)), clamped into the area; `hold` at t = 0), `perfect`
//!   (the true future positions: what a perfect predictor would give, the
//!   bound on what prediction can add);
//! - the other ABSs: decentralised (`mpc-hold`, `mpc-velocity`,
//!   `mpc-perfect`), each ABS holds the others where they are now
//!   (interference and, with association = "nearest", the users they take);
//!   joint (`mpc-joint`, the network planning with `velocity`), each ABS
//!   plans against the others' planned flights (this step's plans of the
//!   ABSs before it, the last step's of those after it: one best-response
//!   sweep per step). Either way the places the ABSs before it chose for
//!   t + 1 are avoided (no collision).
//!
//! Each ABS maximises the predicted total sum-rate of all users with it at
//! a place minus that with it landed (the optimum's objective, as in the
//! best-response DP). The rates are the [`Oracle`]'s (`--samples` fading
//! samples, the configured allocation), computed at a few *frames* of the
//! remaining window and held between them: one frame for `hold` (its
//! prediction does not change with t'), frames at t + 1, t + 2, t + 4,
//! t + 8, ... for `velocity` and the joint planner, every step for
//! `perfect`; only at the places the ABS can still reach and land from,
//! and for the realistic planners every place within [`NEAR`] moves and one
//! per 2 x 2 block beyond (one per 4 x 4 block beyond `[eval]
//! mpc_far_moves` moves, when that is > 0: a faster re-plan). With J = 1 and `perfect`, the re-plans follow
//! the clairvoyant planner's DP to the bit (Bellman's principle on the same
//! rates; a test).
//!
//! With `[users] redraw = "episode"` each evaluation flight is planned on its
//! own users (one closed loop per flight, in parallel), like `clairvoyant`.
//! The battery is not modelled (the flight is flown as planned, masked
//! moves replaced by the first allowed one), as for `clairvoyant`.

use rayon::prelude::*;

use super::optimum::single::{Moves, SingleDp};
use super::{Context, Oracle, PerFlight, Plan, Planned, Planner, Role};
use crate::config::Redraw;
use crate::environment::{Environment, mask};
use crate::mobility::{Area, FlightOf, UserPaths};
use crate::scenario::Scenario;

/// How a receding-horizon planner predicts the users' positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Predictor {
    /// The users stand where they are now.
    Hold,
    /// Each user keeps the velocity of its last step.
    Velocity,
    /// The true future positions (not realisable: an analysis).
    Perfect,
}

impl Predictor {
    /// The steps after `t` at which the rates are computed (ascending, the
    /// first t + 1); a step between two frames uses the earlier one.
    pub fn frames(self, t: usize, steps: usize, out: &mut Vec<usize>) {
        out.clear();
        match self {
            Predictor::Hold => out.push(t + 1),
            Predictor::Velocity => {
                let mut d = 1;
                while t + d <= steps {
                    out.push(t + d);
                    d *= 2;
                }
            }
            Predictor::Perfect => out.extend(t + 1..=steps),
        }
    }

    /// Writes into `pred` the positions known or predicted at step `t`:
    /// those of `truth` after steps 0..=t, predictions after t + 1..=T.
    /// `hold` and `velocity` read `truth` only up to step t.
    pub fn predict(self, truth: &UserPaths, t: usize, area: &Area, pred: &mut UserPaths) {
        let k = truth.users;
        pred.xy[..(t + 1) * k].copy_from_slice(&truth.xy[..(t + 1) * k]);
        let (now, before) = (truth.at(t), truth.at(t.saturating_sub(1)));
        for s in t + 1..=truth.steps {
            let out = &mut pred.xy[s * k..(s + 1) * k];
            match self {
                Predictor::Hold => out.copy_from_slice(now),
                Predictor::Velocity => {
                    let d = (s - t) as f64;
                    for ((o, p), q) in out.iter_mut().zip(now).zip(before) {
                        for a in 0..2 {
                            o[a] = (p[a] + d * (p[a] - q[a])).clamp(area.min[a], area.max[a]);
                        }
                    }
                }
                Predictor::Perfect => out.copy_from_slice(truth.at(s)),
            }
        }
    }
}

/// A receding-horizon method of `skycell compare`: its predictor, and
/// whether the network plans the ABSs jointly.
#[derive(Debug, Clone, Copy)]
pub struct MpcPlanner {
    /// How the users' positions are predicted.
    pub predictor: Predictor,
    /// `false`: each ABS plans against the others held where they are now;
    /// `true`: against the others' planned flights (each ABS's plan of this
    /// step for those before it, of the last step for those after).
    pub joint: bool,
}

/// `mpc-hold`.
pub const HOLD: MpcPlanner = MpcPlanner { predictor: Predictor::Hold, joint: false };
/// `mpc-velocity`.
pub const VELOCITY: MpcPlanner = MpcPlanner { predictor: Predictor::Velocity, joint: false };
/// `mpc-joint`.
pub const JOINT: MpcPlanner = MpcPlanner { predictor: Predictor::Velocity, joint: true };
/// `mpc-perfect`.
pub const PERFECT: MpcPlanner = MpcPlanner { predictor: Predictor::Perfect, joint: false };
/// `mpc-joint-perfect`.
pub const JOINT_PERFECT: MpcPlanner = MpcPlanner { predictor: Predictor::Perfect, joint: true };

impl Planner for MpcPlanner {
    fn name(&self) -> &'static str {
        match (self.predictor, self.joint) {
            (Predictor::Perfect, true) => "mpc-joint-perfect",
            (_, true) => "mpc-joint",
            (Predictor::Hold, false) => "mpc-hold",
            (Predictor::Velocity, false) => "mpc-velocity",
            (Predictor::Perfect, false) => "mpc-perfect",
        }
    }

    fn about(&self) -> &'static str {
        match (self.predictor, self.joint) {
            (Predictor::Perfect, true) => {
                "mpc-joint on the users' true future positions (an analysis: what a perfect predictor gives the network's planning)"
            }
            (_, true) => {
                "the network re-plans every ABS's flight each step against the others' planned flights, users at their last step's velocity (knows: users now and one step ago, every ABS's plan)"
            }
            (Predictor::Hold, false) => {
                "re-plans every step to the deadline on the users' positions now, as if they stood still (knows: users now, ABSs now)"
            }
            (Predictor::Velocity, false) => {
                "re-plans every step to the deadline, each user predicted at its last step's velocity (knows: users now and one step ago, ABSs now)"
            }
            (Predictor::Perfect, false) => {
                "re-plans every step to the deadline on the users' true future positions (an analysis: what a perfect predictor gives)"
            }
        }
    }

    fn role(&self) -> Role {
        match self.predictor {
            Predictor::Perfect => Role::Analysis,
            _ => Role::MovingBaseline,
        }
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let sc = ctx.sc;
        let start = std::time::Instant::now();
        let flights: Vec<u64> = if sc.config.users.redraw == Redraw::Never || !sc.motion.moves() {
            vec![0]
        } else {
            (0..sc.config.eval.flights as u64).collect()
        };
        let samples = ctx.samples;
        // The flights in parallel, and within a flight the places of each
        // table when there are fewer flights than threads.
        let workers = (rayon::current_num_threads() / flights.len()).max(1);
        let make = || (0..workers).map(|_| Oracle::knowing(sc, samples, FlightOf::Eval(0))).collect::<Vec<_>>();
        let plans: Vec<Plan> =
            flights.par_iter().map_init(make, |oracles, &f| closed_loop(sc, *self, f, oracles)).collect();
        let wall_s = Some(start.elapsed().as_secs_f64());
        if plans.len() == 1 {
            let plan = plans.into_iter().next().expect("one flight");
            return Planned { policy: Box::new(plan), wall_s, optimum: None, flown: None, sca: None };
        }
        Planned { policy: Box::new(PerFlight(plans)), wall_s, optimum: None, flown: None, sca: None }
    }
}

/// The flight the receding-horizon loop `mpc` flies in evaluation flight
/// `f`, its rates from `oracles` (one per thread that shares
/// a table's places; their user paths are overwritten with each re-plan's
/// prediction). The rates do not depend on how many oracles there are.
pub fn closed_loop(sc: &std::sync::Arc<Scenario>, mpc: MpcPlanner, f: u64, oracles: &mut [Oracle]) -> Plan {
    let predictor = mpc.predictor;
    let truth = match Environment::for_flight(sc, FlightOf::Eval(f)).user_paths() {
        Some(p) => p.clone(),
        None => static_paths(sc),
    };
    let moving = oracles[0].user_paths().is_some();
    let mut pred = truth.clone();
    let mut lp = Replan::new(sc, mpc.joint);
    let area = Area::of(&sc.config);
    let mut paths: Vec<Vec<usize>> = sc.start.iter().map(|&s| vec![s]).collect();
    for t in 0..sc.steps {
        if lp.landed.iter().all(|&l| l) {
            break;
        }
        if moving {
            predictor.predict(&truth, t, &area, &mut pred);
            oracles.iter_mut().for_each(|o| o.set_user_paths(&pred));
        }
        // Joint plans move the other ABSs along the window: frames as velocity's.
        let framing = if mpc.joint { Predictor::Velocity } else { predictor };
        framing.frames(t, sc.steps, &mut lp.frames);
        let next = lp.step(sc, t, predictor != Predictor::Perfect, oracles);
        for (j, p) in paths.iter_mut().enumerate() {
            if p.last() != Some(&sc.end[j]) {
                p.push(next[j]);
            }
        }
    }
    Plan { paths, grid: sc.grid.clone() }
}

/// Static users as paths (every step at the layout's positions).
fn static_paths(sc: &Scenario) -> UserPaths {
    let k = sc.users.len();
    let mut p = UserPaths::new(k, sc.steps);
    for t in 0..=sc.steps {
        p.xy[t * k..(t + 1) * k].copy_from_slice(&sc.users);
    }
    p
}

/// The moves within which the realistic predictors' tables compute every
/// place's rates.
pub const NEAR: usize = 4;

/// With `coarse`, the place whose rate a place `c` more than [`NEAR`] moves
/// from `here` takes: the south-west place of its 2 x 2 block at its level,
/// or of its 4 x 4 block beyond `[eval] mpc_far_moves` moves (when > 0).
fn anchor(sc: &Scenario, here: usize, c: usize, coarse: bool) -> Option<usize> {
    if !coarse || sc.grid.manhattan(here, c) <= NEAR {
        return None;
    }
    let (ix, iy) = sc.grid.coords(c);
    let far = sc.config.eval.mpc_far_moves;
    let mask = if far > 0 && sc.grid.manhattan(here, c) > far { !3 } else { !1 };
    Some(sc.grid.place(sc.grid.cell(ix & mask, iy & mask), sc.grid.level(c)))
}

/// The state of the loop and the buffers of one re-plan.
struct Replan {
    cells: Vec<usize>,
    landed: Vec<bool>,
    frames: Vec<usize>,
    /// The frame each step t' reads, `frame_of[t']`.
    frame_of: Vec<usize>,
    /// Predicted reward of the re-planning ABS at each frame and place,
    /// `table[f * C + c]`.
    table: Vec<f64>,
    /// Each oracle's share of a table row.
    parts: Vec<Vec<f64>>,
    /// The places of a row whose rates are computed.
    todo: Vec<usize>,
    /// The places of a row that take another's value: (place, from).
    copied: Vec<(usize, usize)>,
    /// The places of a row whose rates are computed, as flags.
    want: Vec<bool>,
    values: Vec<f64>,
    /// Joint planning: each ABS's planned place after every step 0..=T
    /// (its final place from its landing on).
    plans: Option<Vec<Vec<usize>>>,
    /// A planned flight from the re-planning ABS's place.
    path: Vec<usize>,
    /// Each ABS's moves.
    moves: Vec<Moves>,
}

impl Replan {
    fn new(sc: &Scenario, joint: bool) -> Self {
        let c_n = sc.grid.places();
        Self {
            cells: sc.start.clone(),
            landed: vec![false; sc.num_abs],
            frames: Vec::with_capacity(sc.steps),
            frame_of: vec![0; sc.steps + 1],
            table: vec![0.0; sc.steps * c_n],
            parts: Vec::new(),
            todo: Vec::with_capacity(c_n),
            copied: Vec::with_capacity(c_n),
            want: vec![false; c_n],
            values: vec![0.0; (sc.steps + 1) * c_n],
            plans: joint.then(|| sc.start.iter().map(|&p| vec![p; sc.steps + 1]).collect()),
            path: Vec::with_capacity(sc.steps),
            moves: (0..sc.num_abs).map(|j| Moves::of(sc, j)).collect(),
        }
    }

    /// One re-plan after step `t`: every flying ABS in turn plans on the
    /// oracle's (predicted) rates and takes its first move, avoiding the
    /// places the ABSs before it chose. Returns the places after step t + 1
    /// and advances the loop's state to them.
    fn step(&mut self, sc: &std::sync::Arc<Scenario>, t: usize, coarse: bool, oracles: &mut [Oracle]) -> Vec<usize> {
        for (i, w) in self.frames.windows(2).enumerate() {
            self.frame_of[w[0]..w[1]].fill(i);
        }
        let last = *self.frames.last().expect("a frame");
        self.frame_of[last..].fill(self.frames.len() - 1);
        let mut next = self.cells.clone();
        let mut taken: Vec<usize> = Vec::with_capacity(sc.num_abs);
        for j in 0..sc.num_abs {
            if self.landed[j] {
                continue;
            }
            self.fill_table(sc, j, t, coarse, oracles);
            next[j] = self.best_first_move(sc, j, t, &taken);
            if next[j] != sc.end[j] {
                taken.push(next[j]);
            }
        }
        for j in 0..sc.num_abs {
            self.landed[j] |= next[j] == sc.end[j];
        }
        self.cells.clone_from(&next);
        next
    }

    /// ABS j's predicted reward at each frame and each place it can still
    /// reach and land from: the total sum-rate with j there minus that
    /// with j landed, the others where they are now. With `coarse`, a
    /// place more than [`NEAR`] moves away takes the value of its 2 x 2
    /// block's south-west place (when that one is reachable too). Oracle w
    /// of the W computes every W-th place of the list, in parallel.
    fn fill_table(&mut self, sc: &Scenario, j: usize, t: usize, coarse: bool, oracles: &mut [Oracle]) {
        let c_n = sc.grid.places();
        let (here, end, left) = (self.cells[j], sc.end[j], mask::deadline(sc).saturating_sub(t));
        let w_n = oracles.len();
        self.parts.resize_with(w_n, Vec::new);
        for (f, &s) in self.frames.iter().enumerate() {
            let mut landed = self.landed.clone();
            let until = self.frames.get(f + 1).map_or(sc.steps, |&n| n - 1);
            // Within the moves left of here, K cells a move at most (K = 1
            // with the paper's moves: the Manhattan distances).
            let k = sc.grid.sub_instants() as usize;
            let moves = &self.moves[j];
            let reachable = |c: usize| {
                let d = sc.grid.manhattan(here, c);
                c != end && d <= k * (until - t) && d.div_ceil(k).saturating_add(moves.to_end(c)) <= left
            };
            // The places whose rates the DP reads in this frame's steps
            // s..=until: those where j can be flying then, within reach of
            // here (all of them `reachable`). Each takes its own rate or its
            // anchor's, chosen among the places `reachable` keeps.
            let read_to = until.min(sc.steps - 1);
            self.want.fill(false);
            self.todo.clear();
            self.copied.clear();
            for c in (0..c_n).filter(|&c| moves.flies_between(here, t, c, s, read_to)) {
                match anchor(sc, here, c, coarse) {
                    Some(a) if a != c && reachable(a) => {
                        self.copied.push((c, a));
                        self.want[a] = true;
                    }
                    _ => self.want[c] = true,
                }
            }
            self.todo.extend((0..c_n).filter(|&c| self.want[c]));
            let mut cells = self.cells.clone();
            if let Some(plans) = &self.plans {
                for k in (0..sc.num_abs).filter(|&k| k != j && !self.landed[k]) {
                    cells[k] = plans[k][s];
                    landed[k] = cells[k] == sc.end[k];
                }
            }
            landed[j] = true;
            let base = if landed.iter().all(|&l| l) { 0.0 } else { oracles[0].sum_rate_at(&cells, &landed, s) };
            landed[j] = false;
            let (cells, landed, todo) = (&cells, &landed, &self.todo);
            oracles.par_iter_mut().zip(&mut self.parts).enumerate().for_each(|(w, (o, part))| {
                let mut at = cells.clone();
                part.clear();
                part.extend(todo.iter().skip(w).step_by(w_n).map(|&c| {
                    at[j] = c;
                    o.sum_rate_at(&at, landed, s) - base
                }));
            });
            let row = &mut self.table[f * c_n..(f + 1) * c_n];
            row.fill(0.0);
            for (w, part) in self.parts.iter().enumerate() {
                for (&c, &v) in self.todo.iter().skip(w).step_by(w_n).zip(part) {
                    row[c] = v;
                }
            }
            for &(c, a) in &self.copied {
                row[c] = row[a];
            }
        }
    }

    /// ABS j's first move of its best flight on the table, avoiding
    /// `taken` after step t + 1 (ignored when every move is taken: a
    /// collision rather than a missed deadline); with joint planning, the
    /// flight becomes j's plan.
    fn best_first_move(&mut self, sc: &std::sync::Arc<Scenario>, j: usize, t: usize, taken: &[usize]) -> usize {
        let c_n = sc.grid.places();
        let (table, frame_of) = (&self.table, &self.frame_of);
        let r = |s: usize, c: usize| table[frame_of[s] * c_n + c];
        let avoid = |s: usize, _: usize, c: usize| s == t + 1 && taken.contains(&c);
        let free = |_: usize, _: usize, _: usize| false;
        let (here, moves) = (self.cells[j], &self.moves[j]);
        let mut dp = SingleDp { sc, j, moves, r: &r, forbidden: &avoid, price: 0.0 };
        dp.values_from(t, here, &mut self.values);
        if self.values[t * c_n + here] == f64::NEG_INFINITY {
            dp = SingleDp { sc, j, moves, r: &r, forbidden: &free, price: 0.0 };
            dp.values_from(t, here, &mut self.values);
        }
        let Some(plans) = &mut self.plans else {
            return dp.next_place(here, t, &self.values);
        };
        self.path.clear();
        dp.follow(t, here, &self.values, &mut self.path);
        let plan = &mut plans[j];
        plan[t + 1..].fill(sc.end[j]);
        plan[t + 1..t + 1 + self.path.len()].copy_from_slice(&self.path);
        self.path[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::clairvoyant::ClairvoyantPlanner;

    fn moving(j: usize, flights: usize) -> std::sync::Arc<Scenario> {
        let mut c = crate::config::tiny();
        c.abs.start.truncate(j);
        c.abs.end.truncate(j);
        c.users.mobility = "random-waypoint".into();
        c.users.speed_min_mps = 4.0;
        c.users.speed_max_mps = 8.0;
        c.users.pause_s = 0.0;
        c.users.redraw = if flights > 1 { Redraw::Episode } else { Redraw::Never };
        c.eval.flights = flights;
        c.validate().unwrap()
    }

    fn planned(sc: &std::sync::Arc<Scenario>, p: &dyn Planner, f: u64) -> Vec<Vec<usize>> {
        let mut oracle = Oracle::new(sc, 2);
        let mut ctx = Context { sc, oracle: &mut oracle, samples: 2, learned: None, known_optimum: None };
        let planned = p.plan(&mut ctx);
        crate::training::fly(sc, planned.policy.as_ref(), f).path
    }

    #[test]
    fn with_one_abs_and_a_perfect_predictor_it_flies_the_clairvoyant_flight() {
        let sc = moving(1, 3);
        for f in 0..3 {
            let mpc = planned(&sc, &PERFECT, f);
            assert_eq!(mpc, planned(&sc, &ClairvoyantPlanner, f), "flight {f}");
        }
    }

    #[test]
    fn every_predictor_lands_by_the_deadline_without_a_collision() {
        let mut far = moving(2, 3).config.clone();
        far.eval.mpc_far_moves = 2;
        for sc in [moving(2, 3), far.validate().unwrap()] {
            lands_without_a_collision(&sc);
        }
    }

    fn lands_without_a_collision(sc: &std::sync::Arc<Scenario>) {
        for p in [HOLD, VELOCITY, JOINT, PERFECT, JOINT_PERFECT] {
            for f in 0..3 {
                let mut oracles = [Oracle::knowing(sc, 2, FlightOf::Eval(0))];
                let plan = closed_loop(sc, p, f, &mut oracles);
                for (j, path) in plan.paths.iter().enumerate() {
                    assert_eq!(path.last(), Some(&sc.end[j]), "{p:?} flight {f}: ABS {j} lands");
                    assert!(path.len() <= sc.steps + 1);
                    assert!(path.windows(2).all(|w| sc.grid.manhattan(w[0], w[1]) == 1), "one move a step");
                }
                let flying = |j: usize, t: usize| t + 1 < plan.paths[j].len();
                for t in 1..=sc.steps {
                    if flying(0, t) && flying(1, t) {
                        assert_ne!(plan.paths[0][t], plan.paths[1][t], "{p:?} flight {f}: collision at {t}");
                    }
                }
                // The flight as flown is the plan.
                let flown = crate::training::fly(sc, &plan, f).path;
                assert_eq!(flown, plan.paths);
            }
        }
    }

    #[test]
    fn the_flight_does_not_depend_on_how_many_oracles_share_the_tables() {
        let sc = moving(2, 2);
        for p in [HOLD, JOINT] {
            let mut one = [Oracle::knowing(&sc, 2, FlightOf::Eval(0))];
            let mut three: Vec<Oracle> = (0..3).map(|_| Oracle::knowing(&sc, 2, FlightOf::Eval(0))).collect();
            assert_eq!(closed_loop(&sc, p, 1, &mut one), closed_loop(&sc, p, 1, &mut three), "{p:?}");
        }
    }

    #[test]
    fn the_realistic_predictors_never_read_a_later_position() {
        let sc = moving(2, 1);
        let truth = Environment::for_flight(&sc, FlightOf::Eval(0)).user_paths().unwrap().clone();
        let area = Area::of(&sc.config);
        let k = truth.users;
        for t in [0, 1, 5, sc.steps - 1] {
            let mut blind = truth.clone();
            blind.xy[(t + 1) * k..].fill([f64::NAN; 2]);
            for p in [Predictor::Hold, Predictor::Velocity] {
                let (mut a, mut b) = (truth.clone(), truth.clone());
                p.predict(&truth, t, &area, &mut a);
                p.predict(&blind, t, &area, &mut b);
                assert_eq!(a, b, "{p:?} at {t}");
                assert!(a.xy.iter().all(|q| q[0].is_finite() && q[1].is_finite()));
                assert_eq!(&a.xy[..(t + 1) * k], &truth.xy[..(t + 1) * k], "the past as it was");
            }
        }
    }

    #[test]
    fn the_velocity_predictor_extrapolates_the_last_step_inside_the_area() {
        let sc = moving(1, 1);
        let area = Area::of(&sc.config);
        let mut truth = UserPaths::new(2, 10);
        for t in 0..=10 {
            let s = t as f64;
            // One user at 7 m per step east, one still.
            truth.xy[t * 2] = [100.0 + 7.0 * s, 200.0];
            truth.xy[t * 2 + 1] = [300.0, 300.0];
        }
        let mut pred = truth.clone();
        Predictor::Velocity.predict(&truth, 4, &area, &mut pred);
        for t in 5..=10 {
            assert_eq!(pred.at(t)[0], [100.0 + 7.0 * t as f64, 200.0]);
            assert_eq!(pred.at(t)[1], [300.0, 300.0]);
        }
        // Fast enough to leave the area: stopped at its edge.
        for t in 0..=10 {
            truth.xy[t * 2] = [400.0 + 40.0 * t as f64, 200.0];
        }
        Predictor::Velocity.predict(&truth, 4, &area, &mut pred);
        assert_eq!(pred.at(10)[0], [area.max[0], 200.0]);
        // Hold: where they are now.
        Predictor::Hold.predict(&truth, 4, &area, &mut pred);
        assert!((5..=10).all(|t| pred.at(t) == truth.at(4)));
        let mut frames = Vec::new();
        Predictor::Velocity.frames(3, 14, &mut frames);
        assert_eq!(frames, [4, 5, 7, 11]);
        Predictor::Hold.frames(3, 14, &mut frames);
        assert_eq!(frames, [4]);
    }
}
