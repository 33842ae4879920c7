//! The optimum by dynamic programming.
//!
//! Objective (the mission, MODEL.md 9): the users' total expected sum-rate
//! over the flight window, sum_{t=1..T} sum_j E[F1_j(t)], over all joint
//! trajectories: moves on the grid from the start cells, every ABS landed at
//! its final cell by T (a landed ABS is silent and earns 0), never two
//! flying ABSs in one cell. The expected rate at a joint position comes from
//! the [`Oracle`] (Monte Carlo, best-response coupling); it does not depend
//! on t, so:
//!
//! - J = 1: a DP over (t, cell), exact;
//! - J = 2: a DP over (t, cell_1, cell_2), exact for the oracle's rates.
//!   Pruned to the states reachable from the starts that can still land
//!   (parity included: every move flips the parity of ix + iy), with the
//!   expected rate of every reachable pair computed once (in parallel) and
//!   the best joint move of every state kept as one byte;
//! - J > 2: best-response DP: each ABS in turn takes its optimal path
//!   against the others' fixed paths (maximising the total sum-rate), until
//!   no ABS improves. Not a proven optimum.

use std::sync::Arc;

use rayon::prelude::*;

use super::{Oracle, Plan, feasible_cell, hover_plan, landing_mask};
use crate::geometry::Action;
use crate::scenario::Scenario;

/// The result of [`optimum`].
#[derive(Debug, Clone)]
pub struct Optimum {
    /// The optimal joint plan.
    pub plan: Plan,
    /// Its expected average sum-rate (total / T), bits/s/Hz, under the
    /// oracle's rates.
    pub value: f64,
    /// Whether this is the proven optimum (J <= 2) or a best-response fixed
    /// point (J > 2).
    pub proven: bool,
    /// Fading samples per expectation.
    pub samples: usize,
    /// Joint positions whose expected rate was computed.
    pub positions_evaluated: usize,
    /// DP states visited.
    pub states: usize,
    /// Best-response rounds (J > 2), else 0.
    pub rounds: usize,
}

const NEG: f64 = f64::NEG_INFINITY;

/// Cap on the best-response DP's rounds over all ABSs (J > 2); each round
/// re-plans every ABS against the others' paths. Reported in `rounds`.
pub const MAX_BEST_RESPONSE_ROUNDS: usize = 20;

/// Whether ABS j can be flying at `cell` after t moves.
fn state_ok(sc: &Arc<Scenario>, j: usize, cell: usize, t: usize) -> bool {
    let d0 = sc.grid.manhattan(sc.start[j], cell);
    cell != sc.end[j] && d0 <= t && (t - d0).is_multiple_of(2) && sc.grid.manhattan(cell, sc.end[j]) <= sc.steps - t
}

/// Single-ABS DP with a time-dependent reward `r(t, cell)` for being at
/// `cell` after move t (flying) and forbidden cells. Returns
/// `V[t * C + c]`: the best total from (t, c) on (NEG where infeasible).
fn single_values(
    sc: &Arc<Scenario>,
    j: usize,
    r: &dyn Fn(usize, usize) -> f64,
    forbidden: &dyn Fn(usize, usize) -> bool,
) -> Vec<f64> {
    let c_n = sc.grid.cells();
    let t_n = sc.steps;
    let mut v = vec![NEG; (t_n + 1) * c_n];
    for t in (0..t_n).rev() {
        for c in 0..c_n {
            if !state_ok(sc, j, c, t) {
                continue;
            }
            v[t * c_n + c] = best_single_move(sc, j, c, t, r, forbidden, &v).0;
        }
    }
    v
}

/// The best move of ABS j from (t, c): (value, next cell).
fn best_single_move(
    sc: &Arc<Scenario>,
    j: usize,
    c: usize,
    t: usize,
    r: &dyn Fn(usize, usize) -> f64,
    forbidden: &dyn Fn(usize, usize) -> bool,
    v: &[f64],
) -> (f64, usize) {
    let c_n = sc.grid.cells();
    let mut best = (NEG, c);
    for a in landing_mask(sc, j, c, t + 1).iter() {
        let n = sc.grid.step(c, Action::from_index(a)).expect("inside");
        let value = if n == sc.end[j] {
            0.0
        } else if forbidden(t + 1, n) {
            NEG
        } else {
            let rest = v[(t + 1) * c_n + n];
            if rest == NEG { NEG } else { r(t + 1, n) + rest }
        };
        if value > best.0 {
            best = (value, n);
        }
    }
    best
}

/// Follows the single-ABS DP from (t, c) to the landing; appends the cells.
#[allow(clippy::too_many_arguments)]
fn single_path(
    sc: &Arc<Scenario>,
    j: usize,
    mut t: usize,
    mut c: usize,
    r: &dyn Fn(usize, usize) -> f64,
    forbidden: &dyn Fn(usize, usize) -> bool,
    v: &[f64],
    path: &mut Vec<usize>,
) {
    while c != sc.end[j] && t < sc.steps {
        let (_, n) = best_single_move(sc, j, c, t, r, forbidden, v);
        path.push(n);
        c = n;
        t += 1;
    }
}

/// Expected rate of ABS j's users with j alone in the sky, per cell.
fn alone_rates(sc: &Arc<Scenario>, j: usize, samples: usize) -> Vec<f64> {
    let c_n = sc.grid.cells();
    (0..c_n)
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

/// The optimum of the scenario (see the module docs), with `samples` fading
/// samples per expected rate.
pub fn optimum(sc: &Arc<Scenario>, samples: usize) -> Optimum {
    match sc.num_abs {
        1 => optimum_one(sc, samples),
        2 => optimum_two(sc, samples),
        _ => best_response_dp(sc, samples),
    }
}

fn optimum_one(sc: &Arc<Scenario>, samples: usize) -> Optimum {
    let rates = alone_rates(sc, 0, samples);
    let r = |_t: usize, c: usize| rates[c];
    let no = |_t: usize, _c: usize| false;
    let v = single_values(sc, 0, &r, &no);
    let mut path = vec![sc.start[0]];
    single_path(sc, 0, 0, sc.start[0], &r, &no, &v, &mut path);
    let samples = Oracle::new(sc, samples).samples;
    Optimum {
        value: v[sc.start[0]] / sc.steps as f64,
        plan: Plan { paths: vec![path], grid: sc.grid.clone() },
        proven: true,
        samples,
        positions_evaluated: sc.grid.cells(),
        states: v.iter().filter(|x| x.is_finite()).count(),
        rounds: 0,
    }
}

fn optimum_two(sc: &Arc<Scenario>, samples: usize) -> Optimum {
    let c_n = sc.grid.cells();
    let t_n = sc.steps;
    let alone: Vec<Vec<f64>> = (0..2).map(|j| alone_rates(sc, j, samples)).collect();
    let no = |_t: usize, _c: usize| false;
    let r0 = |_t: usize, c: usize| alone[0][c];
    let r1 = |_t: usize, c: usize| alone[1][c];
    let w0 = single_values(sc, 0, &r0, &no);
    let w1 = single_values(sc, 1, &r1, &no);
    // A pair can occur at some t iff both cells are feasible and their
    // parities differ as the starts' do.
    let parity = |c: usize| {
        let (x, y) = sc.grid.coords(c);
        (x + y) % 2
    };
    let rel = parity(sc.start[0]) ^ parity(sc.start[1]);
    let pair_ok = |c1: usize, c2: usize| {
        c1 != c2
            && c1 != sc.end[0]
            && c2 != sc.end[1]
            && (parity(c1) ^ parity(c2)) == rel
            && feasible_cell(sc, 0, c1)
            && feasible_cell(sc, 1, c2)
    };
    // Expected sum-rate of every reachable pair, both flying.
    let both: Vec<f64> = (0..c_n)
        .into_par_iter()
        .map_init(
            || (Oracle::new(sc, samples), vec![0usize; 2]),
            |(o, cells), c1| {
                let mut row = vec![0.0; c_n];
                for c2 in 0..c_n {
                    if pair_ok(c1, c2) {
                        cells[0] = c1;
                        cells[1] = c2;
                        row[c2] = o.sum_rate(cells, &[false, false]);
                    }
                }
                row
            },
        )
        .flatten()
        .collect();
    let evaluated = (0..c_n).map(|c1| (0..c_n).filter(|&c2| pair_ok(c1, c2)).count()).sum::<usize>();
    // Backward induction over t; act[t][pair] = best joint move (a0 * 4 + a1).
    let mut next = vec![NEG; c_n * c_n];
    let mut cur = vec![NEG; c_n * c_n];
    let mut act = vec![u8::MAX; t_n * c_n * c_n];
    let mut states = 0usize;
    for t in (0..t_n).rev() {
        let acts_t = &mut act[t * c_n * c_n..(t + 1) * c_n * c_n];
        let next_ref = &next;
        let counted: usize = cur
            .par_chunks_mut(c_n)
            .zip(acts_t.par_chunks_mut(c_n))
            .enumerate()
            .map(|(c1, (vrow, arow))| {
                let mut count = 0;
                for c2 in 0..c_n {
                    vrow[c2] = NEG;
                    if !(state_ok(sc, 0, c1, t) && state_ok(sc, 1, c2, t)) || (t > 0 && c1 == c2) {
                        continue;
                    }
                    count += 1;
                    let mut best = (NEG, u8::MAX);
                    for a0 in landing_mask(sc, 0, c1, t + 1).iter() {
                        let n0 = sc.grid.step(c1, Action::from_index(a0)).expect("inside");
                        for a1 in landing_mask(sc, 1, c2, t + 1).iter() {
                            let n1 = sc.grid.step(c2, Action::from_index(a1)).expect("inside");
                            let land0 = n0 == sc.end[0];
                            let land1 = n1 == sc.end[1];
                            let value = match (land0, land1) {
                                (true, true) => 0.0,
                                (true, false) => {
                                    let rest = w1[(t + 1) * c_n + n1];
                                    if rest == NEG { NEG } else { alone[1][n1] + rest }
                                }
                                (false, true) => {
                                    let rest = w0[(t + 1) * c_n + n0];
                                    if rest == NEG { NEG } else { alone[0][n0] + rest }
                                }
                                (false, false) => {
                                    if n0 == n1 {
                                        NEG
                                    } else {
                                        let rest = next_ref[n0 * c_n + n1];
                                        if rest == NEG { NEG } else { both[n0 * c_n + n1] + rest }
                                    }
                                }
                            };
                            if value > best.0 {
                                best = (value, (a0 * 4 + a1) as u8);
                            }
                        }
                    }
                    vrow[c2] = best.0;
                    arow[c2] = best.1;
                }
                count
            })
            .sum();
        states += counted;
        std::mem::swap(&mut cur, &mut next);
    }
    // `next` now holds V_0.
    let (s0, s1) = (sc.start[0], sc.start[1]);
    let value = next[s0 * c_n + s1];
    // Follow the joint moves forward; after a landing, the other's single DP.
    let mut paths = vec![vec![s0], vec![s1]];
    let (mut c0, mut c1, mut t) = (s0, s1, 0);
    while t < t_n && c0 != sc.end[0] && c1 != sc.end[1] {
        let a = act[t * c_n * c_n + c0 * c_n + c1];
        if a == u8::MAX {
            break; // infeasible (cannot happen for a validated scenario)
        }
        c0 = sc.grid.step(c0, Action::from_index((a / 4) as usize)).expect("inside");
        c1 = sc.grid.step(c1, Action::from_index((a % 4) as usize)).expect("inside");
        paths[0].push(c0);
        paths[1].push(c1);
        t += 1;
    }
    if c0 != sc.end[0] {
        single_path(sc, 0, t, c0, &r0, &no, &w0, &mut paths[0]);
    }
    if c1 != sc.end[1] {
        single_path(sc, 1, t, c1, &r1, &no, &w1, &mut paths[1]);
    }
    Optimum {
        plan: Plan { paths, grid: sc.grid.clone() },
        value: value / t_n as f64,
        proven: true,
        samples: Oracle::new(sc, samples).samples,
        positions_evaluated: evaluated + 2 * c_n,
        states,
        rounds: 0,
    }
}

/// The cell of a planned path after move t (the final cell once landed),
/// and whether the ABS is still flying then.
fn at(path: &[usize], t: usize) -> (usize, bool) {
    if t < path.len() { (path[t], t + 1 < path.len()) } else { (*path.last().expect("non-empty"), false) }
}

/// Total expected sum-rate of a joint plan under the oracle.
fn plan_value(sc: &Arc<Scenario>, plan: &Plan, oracle: &mut Oracle) -> f64 {
    let mut total = 0.0;
    let mut cells = sc.start.clone();
    let mut landed = vec![false; sc.num_abs];
    for t in 1..=sc.steps {
        for j in 0..sc.num_abs {
            let (c, flying) = at(&plan.paths[j], t);
            cells[j] = c;
            landed[j] = !flying;
        }
        if landed.iter().all(|&l| l) {
            break;
        }
        total += oracle.sum_rate(&cells, &landed);
    }
    total
}

fn best_response_dp(sc: &Arc<Scenario>, samples: usize) -> Optimum {
    let c_n = sc.grid.cells();
    let mut oracle = Oracle::new(sc, samples);
    let (mut plan, _) = hover_plan(sc, &mut oracle);
    let mut value = plan_value(sc, &plan, &mut oracle);
    let mut rounds = 0;
    let mut evaluated = 0;
    let mut states = 0;
    loop {
        rounds += 1;
        let mut improved = false;
        for j in 0..sc.num_abs {
            // Total sum-rate with ABS j at cell c after move t, the others on
            // their paths.
            let others: Vec<Vec<(usize, bool)>> =
                (0..sc.num_abs).map(|o| (0..=sc.steps).map(|t| at(&plan.paths[o], t)).collect()).collect();
            let table: Vec<f64> = (0..(sc.steps + 1) * c_n)
                .into_par_iter()
                .map_init(
                    || (Oracle::new(sc, samples), sc.start.clone(), vec![false; sc.num_abs]),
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
                        o.sum_rate(cells, landed)
                    },
                )
                .collect();
            evaluated += table.iter().filter(|&&x| x != 0.0).count();
            // The others' total when j has landed (a constant for the DP, but
            // it makes landing early cost what it really costs).
            let landed_total: Vec<f64> = (0..=sc.steps)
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
                    if landed.iter().all(|&l| l) { 0.0 } else { oracle.sum_rate(&cells, &landed) }
                })
                .collect();
            // Reward relative to j landed: sum_rate(j at c) - sum_rate(j landed);
            // the constant sum of landed_total is added back by plan_value.
            let r = |t: usize, c: usize| table[t * c_n + c] - landed_total[t];
            let forbidden =
                |t: usize, c: usize| (0..sc.num_abs).any(|k| k != j && others[k][t].1 && others[k][t].0 == c);
            let v = single_values(sc, j, &r, &forbidden);
            states += v.iter().filter(|x| x.is_finite()).count();
            let mut path = vec![sc.start[j]];
            single_path(sc, j, 0, sc.start[j], &r, &forbidden, &v, &mut path);
            let mut trial = plan.clone();
            trial.paths[j] = path;
            let trial_value = plan_value(sc, &trial, &mut oracle);
            if trial_value > value * (1.0 + 1e-12) + 1e-12 {
                plan = trial;
                value = trial_value;
                improved = true;
            }
        }
        if !improved || rounds >= MAX_BEST_RESPONSE_ROUNDS {
            break;
        }
    }
    Optimum {
        plan,
        value: value / sc.steps as f64,
        proven: false,
        samples: oracle.samples,
        positions_evaluated: evaluated,
        states,
        rounds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    /// A tiny scenario: 4 x 4 grid, T steps, the given starts and ends (cells).
    fn tiny(starts: &[(usize, usize)], ends: &[(usize, usize)], steps: usize) -> Arc<Scenario> {
        let mut c = Config::default();
        c.area.grid = 4;
        c.area.x_max = 400.0;
        c.area.y_max = 400.0;
        let centre = |(x, y): (usize, usize)| [x as f64 * 100.0 + 50.0, y as f64 * 100.0 + 50.0];
        c.abs.start = starts.iter().map(|&p| centre(p)).collect();
        c.abs.end = ends.iter().map(|&p| centre(p)).collect();
        c.flight.steps = steps;
        c.users.positions = vec![[120.0, 330.0], [310.0, 90.0], [250.0, 260.0], [40.0, 60.0]];
        c.gbs.position = [200.0, 200.0];
        c.validate().unwrap()
    }

    /// Every path of ABS j that lands by T (as cell lists).
    fn all_paths(sc: &Arc<Scenario>, j: usize) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        let mut stack = vec![vec![sc.start[j]]];
        while let Some(p) = stack.pop() {
            let c = *p.last().unwrap();
            if c == sc.end[j] {
                out.push(p);
                continue;
            }
            let t = p.len() - 1;
            if t == sc.steps {
                continue;
            }
            for a in landing_mask(sc, j, c, t + 1).iter() {
                let mut q = p.clone();
                q.push(sc.grid.step(c, Action::from_index(a)).unwrap());
                stack.push(q);
            }
        }
        out
    }

    /// plan_value with a memo of the oracle's answers (brute force calls it
    /// for the same positions many times).
    fn memo_value(
        sc: &Arc<Scenario>,
        paths: &[&Vec<usize>],
        oracle: &mut Oracle,
        memo: &mut std::collections::BTreeMap<(Vec<usize>, Vec<bool>), f64>,
    ) -> f64 {
        let mut total = 0.0;
        for t in 1..=sc.steps {
            let (cells, flying): (Vec<usize>, Vec<bool>) = paths.iter().map(|p| at(p, t)).unzip();
            let landed: Vec<bool> = flying.iter().map(|f| !f).collect();
            if landed.iter().all(|&l| l) {
                break;
            }
            let key = (cells.clone(), landed.clone());
            total += *memo.entry(key).or_insert_with(|| oracle.sum_rate(&cells, &landed));
        }
        total
    }

    fn collides(a: &[usize], b: &[usize], t_n: usize) -> bool {
        (1..=t_n).any(|t| {
            let (ca, fa) = at(a, t);
            let (cb, fb) = at(b, t);
            fa && fb && ca == cb
        })
    }

    #[test]
    fn one_abs_dp_equals_brute_force() {
        let sc = tiny(&[(0, 0)], &[(3, 2)], 9);
        let opt = optimum(&sc, 8);
        let mut oracle = Oracle::new(&sc, 8);
        let best = all_paths(&sc, 0)
            .into_iter()
            .map(|p| plan_value(&sc, &Plan { paths: vec![p], grid: sc.grid.clone() }, &mut oracle))
            .fold(NEG, f64::max);
        assert!((opt.value * sc.steps as f64 - best).abs() < 1e-9 * best, "dp {} brute {best}", opt.value * 9.0);
        let v = plan_value(&sc, &opt.plan, &mut oracle);
        assert!((v - best).abs() < 1e-9 * best);
    }

    #[test]
    fn two_abs_dp_equals_brute_force() {
        for (starts, ends, steps) in [
            (vec![(0, 0), (3, 3)], vec![(3, 1), (0, 2)], 6),
            (vec![(0, 0), (2, 0)], vec![(2, 2), (0, 2)], 6),
            (vec![(0, 0), (1, 0)], vec![(1, 2), (3, 3)], 7),
        ] {
            let sc = tiny(&starts, &ends, steps);
            let opt = optimum(&sc, 6);
            assert!(opt.proven);
            let mut oracle = Oracle::new(&sc, 6);
            let p0 = all_paths(&sc, 0);
            let p1 = all_paths(&sc, 1);
            let mut best = NEG;
            let mut memo = std::collections::BTreeMap::new();
            for a in &p0 {
                for b in &p1 {
                    if collides(a, b, steps) {
                        continue;
                    }
                    best = best.max(memo_value(&sc, &[a, b], &mut oracle, &mut memo));
                }
            }
            let total = opt.value * steps as f64;
            assert!((total - best).abs() < 1e-9 * best, "{starts:?}: dp {total} brute {best}");
            assert!(!collides(&opt.plan.paths[0], &opt.plan.paths[1], steps));
            let v = plan_value(&sc, &opt.plan, &mut oracle);
            assert!((v - best).abs() < 1e-9 * best, "the plan reaches the value");
            for (j, p) in opt.plan.paths.iter().enumerate() {
                assert_eq!(*p.last().unwrap(), sc.end[j]);
                assert!(p.len() - 1 <= steps);
            }
        }
    }

    #[test]
    fn best_response_dp_is_no_worse_than_its_start_and_lands() {
        let sc = tiny(&[(0, 0), (3, 3), (0, 3)], &[(3, 1), (0, 2), (2, 0)], 7);
        let opt = optimum(&sc, 4);
        assert!(!opt.proven);
        let mut oracle = Oracle::new(&sc, 4);
        let (hover, _) = hover_plan(&sc, &mut oracle);
        assert!(opt.value * 7.0 >= plan_value(&sc, &hover, &mut oracle) - 1e-9);
        for (j, p) in opt.plan.paths.iter().enumerate() {
            assert_eq!(*p.last().unwrap(), sc.end[j]);
        }
    }
}
