//! The exact J = 2 DP over (t, cell_1, cell_2).
//!
//! Pruned to the pairs reachable from the starts that can still land (parity
//! included: every move flips the parity of ix + iy), with the expected
//! sum-rate of every reachable pair computed once, in parallel, and the best
//! joint move of every state kept as one byte.

use std::sync::Arc;

use rayon::prelude::*;

use super::single::SingleDp;
use super::{NEG, Optimum, alone_rates, alone_values, bound_of, state_ok};
use crate::geometry::Action;
use crate::planning::{Oracle, Plan, feasible_cell, landing_mask};
use crate::scenario::Scenario;

/// The two ABSs' tables: each one's rate alone in the sky and its single-ABS
/// values (what is left after the other has landed), and the pairs' rates.
struct Tables {
    alone: [Vec<f64>; 2],
    single: [Vec<f64>; 2],
    /// Expected sum-rate with ABS 0 at c1 and ABS 1 at c2, `both[c1 * C + c2]`.
    both: Vec<f64>,
    /// Positions evaluated by the oracle.
    evaluated: usize,
}

/// Whether ABS 0 at `c1` and ABS 1 at `c2` can occur while both fly.
fn pair_ok(sc: &Scenario, c1: usize, c2: usize) -> bool {
    let parity = |c: usize| {
        let (x, y) = sc.grid.coords(c);
        (x + y) % 2
    };
    let rel = parity(sc.start[0]) ^ parity(sc.start[1]);
    c1 != c2
        && c1 != sc.end[0]
        && c2 != sc.end[1]
        && (parity(c1) ^ parity(c2)) == rel
        && feasible_cell(sc, 0, c1)
        && feasible_cell(sc, 1, c2)
}

fn tables(sc: &Arc<Scenario>, samples: usize) -> Tables {
    let c_n = sc.grid.cells();
    let alone = [alone_rates(sc, 0, samples), alone_rates(sc, 1, samples)];
    let single = [0, 1].map(|j| alone_values(sc, j, &alone[j]));
    let both: Vec<f64> = (0..c_n)
        .into_par_iter()
        .map_init(
            || Oracle::new(sc, samples),
            |o, c1| {
                let mut row = vec![0.0; c_n];
                for c2 in 0..c_n {
                    if pair_ok(sc, c1, c2) {
                        row[c2] = o.sum_rate(&[c1, c2], &[false, false]);
                    }
                }
                row
            },
        )
        .flatten()
        .collect();
    let evaluated = (0..c_n).map(|c1| (0..c_n).filter(|&c2| pair_ok(sc, c1, c2)).count()).sum::<usize>() + 2 * c_n;
    Tables { alone, single, both, evaluated }
}

/// The value of the joint move to (n0, n1) at step t + 1, given the values
/// `next` of step t + 1.
fn joint_value(sc: &Scenario, tb: &Tables, next: &[f64], t: usize, n0: usize, n1: usize) -> f64 {
    let c_n = sc.grid.cells();
    let after_landing = |j: usize, n: usize| {
        let rest = tb.single[j][(t + 1) * c_n + n];
        if rest == NEG { NEG } else { tb.alone[j][n] + rest }
    };
    match (n0 == sc.end[0], n1 == sc.end[1]) {
        (true, true) => 0.0,
        (true, false) => after_landing(1, n1),
        (false, true) => after_landing(0, n0),
        (false, false) if n0 == n1 => NEG,
        (false, false) => {
            let rest = next[n0 * c_n + n1];
            if rest == NEG { NEG } else { tb.both[n0 * c_n + n1] + rest }
        }
    }
}

/// The best joint move from (t, c1, c2): (value, a0 * 4 + a1), with the
/// two ABSs' masks for step t + 1 given.
fn best_joint_move(
    sc: &Scenario,
    tb: &Tables,
    next: &[f64],
    t: usize,
    (c1, m0): (usize, crate::geometry::ActionMask),
    (c2, m1): (usize, crate::geometry::ActionMask),
) -> (f64, u8) {
    let mut best = (NEG, u8::MAX);
    for a0 in m0.iter() {
        let n0 = sc.grid.step(c1, Action::from_index(a0)).expect("inside");
        for a1 in m1.iter() {
            let n1 = sc.grid.step(c2, Action::from_index(a1)).expect("inside");
            let value = joint_value(sc, tb, next, t, n0, n1);
            if value > best.0 {
                best = (value, (a0 * 4 + a1) as u8);
            }
        }
    }
    best
}

/// Backward induction over t: returns V_0 over the pairs, the best joint
/// move `act[t][pair]` and the states visited.
fn backward(sc: &Scenario, tb: &Tables) -> (Vec<f64>, Vec<u8>, usize) {
    let c_n = sc.grid.cells();
    let t_n = sc.steps;
    let mut next = vec![NEG; c_n * c_n];
    let mut cur = vec![NEG; c_n * c_n];
    let mut act = vec![u8::MAX; t_n * c_n * c_n];
    let mut states = 0usize;
    // ABS 1's states and masks of step t, computed once per step.
    let mut ok1 = vec![None; c_n];
    for t in (0..t_n).rev() {
        for (c2, o) in ok1.iter_mut().enumerate() {
            *o = state_ok(sc, 1, c2, t).then(|| landing_mask(sc, 1, c2, t + 1));
        }
        let acts_t = &mut act[t * c_n * c_n..(t + 1) * c_n * c_n];
        let (next_ref, ok1) = (&next, &ok1);
        states += cur
            .par_chunks_mut(c_n)
            .zip(acts_t.par_chunks_mut(c_n))
            .enumerate()
            .map(|(c1, (vrow, arow))| {
                vrow.fill(NEG);
                if !state_ok(sc, 0, c1, t) {
                    return 0;
                }
                let m0 = landing_mask(sc, 0, c1, t + 1);
                let mut count = 0;
                for (c2, m1) in ok1.iter().enumerate() {
                    let Some(m1) = *m1 else { continue };
                    if t > 0 && c1 == c2 {
                        continue;
                    }
                    count += 1;
                    (vrow[c2], arow[c2]) = best_joint_move(sc, tb, next_ref, t, (c1, m0), (c2, m1));
                }
                count
            })
            .sum::<usize>();
        std::mem::swap(&mut cur, &mut next);
    }
    (next, act, states)
}

/// The exact optimum of two ABSs.
pub(super) fn optimum_two(sc: &Arc<Scenario>, samples: usize) -> Optimum {
    let c_n = sc.grid.cells();
    let tb = tables(sc, samples);
    let (v0, act, states) = backward(sc, &tb);
    let (s0, s1) = (sc.start[0], sc.start[1]);
    // Follow the joint moves forward; after a landing, the other's single DP.
    let mut paths = vec![vec![s0], vec![s1]];
    let (mut c0, mut c1, mut t) = (s0, s1, 0);
    while t < sc.steps && c0 != sc.end[0] && c1 != sc.end[1] {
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
    let no = |_t: usize, _c: usize| false;
    for (j, c) in [(0, c0), (1, c1)] {
        if c != sc.end[j] {
            let r = |_t: usize, c: usize| tb.alone[j][c];
            SingleDp { sc, j, r: &r, forbidden: &no }.follow(t, c, &tb.single[j], &mut paths[j]);
        }
    }
    Optimum {
        plan: Plan { paths, grid: sc.grid.clone() },
        value: v0[s0 * c_n + s1] / sc.steps as f64,
        proven: true,
        samples: Oracle::new(sc, samples).samples,
        positions_evaluated: tb.evaluated,
        states,
        rounds: 0,
        // The DP's own single-ABS tables are the bound's.
        upper_bound: bound_of(sc, &tb.single),
    }
}
