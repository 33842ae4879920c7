//! J > 2: the best-response DP. Each ABS in turn takes its optimal path
//! against the others' fixed paths (maximising the total sum-rate) until no
//! ABS improves or [`MAX_BEST_RESPONSE_ROUNDS`] rounds. Not a proven optimum.
//!
//! The same rounds with each ABS maximising its own users' sum-rate
//! ([`Maximand::Own`]) find the ABSs' *selfish equilibrium*: flights none of
//! which its ABS can improve for its own users alone, where independent
//! learners of their own rewards may settle ([`selfish_equilibrium`]).

use std::sync::Arc;

use rayon::prelude::*;

use super::single::{Moves, SingleDp};
use super::{MAX_BEST_RESPONSE_ROUNDS, Optimum, at, move_at, plan_rate, plan_value, state_ok, upper_bound};
use crate::planning::hover::hover_plan;
use crate::planning::{Oracle, Plan};
use crate::scenario::Scenario;

/// Where every ABS is after each move t of a plan: `(cell, flying)`.
pub(super) type Positions = Vec<Vec<(usize, bool)>>;

/// What an ABS's best response maximises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Maximand {
    /// The total sum-rate of all users (the team's, the optimum's).
    Total,
    /// The sum-rate of the ABS's own users (its reward's F1).
    Own,
}

/// The expected total sum-rate (`Maximand::Total`) or ABS j's own users'
/// rate (`Own`) with ABS j at cell c after move t and the others on their
/// paths, `table[t * C + c]` (0 where j cannot be).
pub(super) fn with_j_at(
    sc: &Arc<Scenario>,
    j: usize,
    others: &Positions,
    make: &MakeOracle<'_>,
    objective: Maximand,
) -> Vec<f64> {
    let c_n = sc.grid.places();
    (0..(sc.steps + 1) * c_n)
        .into_par_iter()
        .map_init(
            || (make(), sc.start.clone(), vec![false; sc.num_abs]),
            |(o, cells, landed), i| {
                let (t, c) = (i / c_n, i % c_n);
                if t == 0 || !state_ok(sc, j, c, t) {
                    return 0.0;
                }
                for k in 0..sc.num_abs {
                    (cells[k], landed[k]) = (others[k][t].0, !others[k][t].1);
                }
                cells[j] = c;
                landed[j] = false;
                match objective {
                    Maximand::Total => o.sum_rate_at(cells, landed, t),
                    Maximand::Own => o.rates_at(cells, landed, t)[j],
                }
            },
        )
        .collect()
}

/// The others' total after each move t when j has landed (a constant for
/// j's DP, but it makes landing early cost what it really costs).
fn without_j(sc: &Scenario, j: usize, others: &Positions, oracle: &mut Oracle) -> Vec<f64> {
    (0..=sc.steps)
        .map(|t| {
            if t == 0 {
                return 0.0;
            }
            let mut cells = sc.start.clone();
            let mut landed = vec![true; sc.num_abs];
            for k in 0..sc.num_abs {
                if k != j {
                    (cells[k], landed[k]) = (others[k][t].0, !others[k][t].1);
                }
            }
            if landed.iter().all(|&l| l) { 0.0 } else { oracle.sum_rate_at(&cells, &landed, t) }
        })
        .collect()
}

/// ABS j's best path against the others' paths in `plan`; with the
/// positions evaluated and the DP states.
fn best_path(
    sc: &Arc<Scenario>,
    j: usize,
    moves: &Moves,
    plan: &Plan,
    oracle: &mut Oracle,
    make: &MakeOracle<'_>,
    objective: Maximand,
) -> (Vec<usize>, usize, usize) {
    let c_n = sc.grid.places();
    let others: Positions = (0..sc.num_abs).map(|o| (0..=sc.steps).map(|t| at(&plan.paths[o], t)).collect()).collect();
    let table = with_j_at(sc, j, &others, make, objective);
    let evaluated = table.iter().filter(|&&x| x != 0.0).count();
    // A landed ABS's own users earn nothing.
    let landed_total =
        if objective == Maximand::Own { vec![0.0; sc.steps + 1] } else { without_j(sc, j, &others, oracle) };
    // Reward relative to j landed: sum_rate(j at c) - sum_rate(j landed);
    // the constant sum of landed_total is added back by plan_value.
    let r = |t: usize, c: usize| table[t * c_n + c] - landed_total[t];
    // A cell another flying ABS holds after move t, or with several speeds
    // a move that meets another's move t at a sub-instant (the others'
    // moves found once, not per state).
    let grid = &sc.grid;
    let speeds = grid.sub_instants() > 1;
    // `moved[k][t]`: ABS k's move t (none at t = 0).
    let moves_of = |p: &Vec<usize>| std::iter::once(None).chain((1..=sc.steps).map(|t| move_at(grid, p, t))).collect();
    let moved: Vec<Vec<Option<(usize, usize)>>> =
        if speeds { plan.paths.iter().map(moves_of).collect() } else { Vec::new() };
    let meets = |t: usize, from: usize, c: usize, k: usize| match (moved[k][t], grid.action_between(from, c)) {
        (Some((q, b)), Some(a)) => grid.cross(from, a, q, b),
        _ => false,
    };
    let forbidden = |t: usize, from: usize, c: usize| {
        (0..sc.num_abs)
            .any(|k| k != j && ((others[k][t].1 && others[k][t].0 == c) || (speeds && t > 0 && meets(t, from, c, k))))
    };
    let dp = SingleDp { sc, j, moves, r: &r, forbidden: &forbidden, price: 0.0 };
    let v = dp.values();
    let mut path = vec![sc.start[j]];
    dp.follow(0, sc.start[j], &v, &mut path);
    (path, evaluated, v.iter().filter(|x| x.is_finite()).count())
}

/// A maker of oracles (one per worker thread).
pub(crate) type MakeOracle<'a> = dyn Fn() -> Oracle + Sync + 'a;

/// The best-response DP from the fly-hover-fly plan.
pub(super) fn best_response_dp(sc: &Arc<Scenario>, samples: usize) -> Optimum {
    let make = || Oracle::new(sc, samples);
    let mut o = best_response_dp_with(sc, &make);
    o.upper_bound = upper_bound(sc, samples);
    o
}

/// The best-response DP with the oracles `make` builds (static users, or
/// the time-indexed rates of known user paths); `upper_bound` left 0.
pub(crate) fn best_response_dp_with(sc: &Arc<Scenario>, make: &MakeOracle<'_>) -> Optimum {
    let mut oracle = make();
    let (plan, _) = hover_plan(sc, &mut oracle);
    rounds_from(sc, plan, oracle, make, Maximand::Total)
}

/// Best-response rounds from `plan`: each ABS in turn takes its best path
/// for `objective` against the others' paths, kept if that objective (the
/// total, or the ABS's own users' rate) improves by more than 1e-12
/// relatively, until no ABS changes or [`MAX_BEST_RESPONSE_ROUNDS`] rounds.
fn rounds_from(
    sc: &Arc<Scenario>,
    mut plan: Plan,
    mut oracle: Oracle,
    make: &MakeOracle<'_>,
    objective: Maximand,
) -> Optimum {
    let who = |j: usize| if objective == Maximand::Own { Some(j) } else { None };
    let (mut rounds, mut evaluated, mut states) = (0, 0, 0);
    let moves: Vec<Moves> = (0..sc.num_abs).map(|j| Moves::of(sc, j)).collect();
    loop {
        rounds += 1;
        let mut changed = false;
        for j in 0..sc.num_abs {
            let (path, e, s) = best_path(sc, j, &moves[j], &plan, &mut oracle, make, objective);
            evaluated += e;
            states += s;
            let mut trial = plan.clone();
            trial.paths[j] = path;
            let old = plan_rate(sc, &plan, &mut oracle, who(j));
            if plan_rate(sc, &trial, &mut oracle, who(j)) > old * (1.0 + 1e-12) + 1e-12 {
                plan = trial;
                changed = true;
            }
        }
        if !changed || rounds >= MAX_BEST_RESPONSE_ROUNDS {
            break;
        }
    }
    let value = plan_value(sc, &plan, &mut oracle);
    Optimum {
        plan,
        value: value / sc.steps as f64,
        proven: false,
        samples: oracle.samples,
        positions_evaluated: evaluated,
        states,
        rounds,
        upper_bound: 0.0,
        objective: None,
    }
}

/// The ABSs' selfish equilibrium reached from `from`: each ABS in turn takes
/// the path that maximises its own users' expected sum-rate against the
/// others' paths (kept only if it improves them by more than 1e-12
/// relatively), until no ABS changes or [`MAX_BEST_RESPONSE_ROUNDS`] rounds.
/// `value` is the equilibrium's total (per step), `rounds` the rounds run;
/// not an optimum of anything but each ABS's own flight.
pub fn selfish_equilibrium(sc: &Arc<Scenario>, samples: usize, from: Plan) -> Optimum {
    let make = || Oracle::new(sc, samples);
    rounds_from(sc, from, make(), &make, Maximand::Own)
}
