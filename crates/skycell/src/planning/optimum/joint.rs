//! The exact J = 2 DP over (t, cell_1, cell_2).
//!
//! Over the states reachable from the starts that can still land (parity
//! included: every move flips the parity of ix + iy + level), with the expected
//! sum-rate of a joint position computed once, in parallel, and only where
//! [`prune`]'s certified bounds say the optimum may pass; the best joint
//! move of every state kept as one byte.

use std::sync::Arc;

use rayon::prelude::*;

use super::prune::{self, Layers};
use super::single::{Moves, SingleDp};
use super::{NEG, Optimum, alone_rates, alone_values, bound_of};
use crate::geometry::MAX_ACTIONS;
use crate::planning::{Oracle, Plan, landing_mask};
use crate::scenario::Scenario;

/// Each ABS's tables alone: its rate alone in the sky per cell and its
/// single-ABS values at a price per joule (what is left after the other has
/// landed).
struct Singles {
    alone: [Vec<f64>; 2],
    single: [Vec<f64>; 2],
    price: f64,
}

impl Singles {
    fn priced(sc: &Arc<Scenario>, moves: &[Moves; 2], alone: &[Vec<f64>; 2], price: f64) -> Self {
        let single = [0, 1].map(|j| alone_values(sc, j, &moves[j], &alone[j], price));
        Self { alone: alone.clone(), single, price }
    }

    /// The mixed rates of [`prune`]: `both[p]` where computed (not NEG),
    /// the two rates alone in the sky added at the other candidates, NEG
    /// elsewhere.
    fn mixed(&self, both: &[f64], candidate: &dyn Fn(usize) -> bool) -> Vec<f64> {
        let c_n = self.alone[0].len();
        (0..c_n * c_n)
            .map(|p| match (both[p] > NEG, candidate(p)) {
                (true, _) => both[p],
                (false, true) => self.alone[0][p / c_n] + self.alone[1][p % c_n],
                (false, false) => NEG,
            })
            .collect()
    }
}

/// Computes the expected sum-rate of every joint position `p = c1 * C + c2`
/// not computed yet (`both[p] == NEG`) for which `want(p)`, in parallel;
/// returns how many.
fn evaluate(sc: &Arc<Scenario>, samples: usize, both: &mut [f64], want: &(dyn Fn(usize) -> bool + Sync)) -> usize {
    let c_n = sc.grid.places();
    both.par_chunks_mut(c_n)
        .enumerate()
        .map_init(
            || None,
            |oracle: &mut Option<Oracle>, (c1, row)| {
                let mut count = 0;
                for (c2, r) in row.iter_mut().enumerate() {
                    if *r == NEG && want(c1 * c_n + c2) {
                        let o = oracle.get_or_insert_with(|| Oracle::new(sc, samples));
                        *r = o.sum_rate(&[c1, c2], &[false, false]);
                        count += 1;
                    }
                }
                count
            },
        )
        .sum()
}

/// One move of one ABS from its cell at step t, for [`backward`].
#[derive(Clone, Copy)]
struct Move {
    /// The action's index.
    a: u8,
    /// The cell it leads to.
    n: usize,
    /// Whether that is the ABS's final cell (it lands).
    lands: bool,
    /// The cell's index among the ABS's cells of step t + 1 (`u32::MAX`:
    /// it cannot fly there then).
    rank: u32,
    /// Its rate alone plus its single-ABS value from there: what the move
    /// is worth once the other has landed (NEG if it cannot land in time).
    alone: f64,
    /// The price of its energy (0 without a price).
    cost: f64,
}

/// ABS j's moves from `c` at step t (its landing mask's order).
fn moves(sc: &Scenario, s: &Singles, layers: &Layers, j: usize, c: usize, t: usize) -> ([Move; MAX_ACTIONS], usize) {
    let c_n = sc.grid.places();
    let mut out = [Move { a: 0, n: 0, lands: false, rank: u32::MAX, alone: NEG, cost: 0.0 }; MAX_ACTIONS];
    let mut k = 0;
    for a in landing_mask(sc, j, c, t + 1, 0.0).iter() {
        let n = sc.grid.step(c, a).expect("inside");
        let rest = s.single[j][(t + 1) * c_n + n];
        out[k] = Move {
            a: a as u8,
            n,
            lands: n == sc.end[j],
            rank: layers.rank[j][(t + 1) * c_n + n],
            alone: if rest == NEG { NEG } else { s.alone[j][n] + rest },
            cost: if s.price == 0.0 { 0.0 } else { s.price * sc.energy.of_move(&sc.grid, c, a) },
        };
        k += 1;
    }
    (out, k)
}

/// The best joint move of a both-flying state whose ABSs have the moves
/// `m0` and `m1`: its value and a0 * 6 + a1 (NEG and u8::MAX: none), the
/// first of the largest in the order a0, then a1. A landing move is worth
/// the other ABS's alone-in-the-sky value from its next cell, two landings
/// 0, a collision nothing, each less the price of both moves' energy;
/// `next` holds the values of step t + 1's both-flying states,
/// `width_next` of them per row.
///
/// With several speeds, `cross` holds the grid and the two ABSs' places:
/// moves that hold one place at a sub-instant of the step
/// ([`crate::geometry::Grid::cross`]) collide, unless both land.
#[inline]
fn best_joint(
    m0: &[Move],
    m1: &[Move],
    both: &[f64],
    (c_n, width_next): (usize, usize),
    next: &[f64],
    cross: Option<(&crate::geometry::Grid, usize, usize)>,
) -> (f64, u8) {
    let mut best = (NEG, u8::MAX);
    for e0 in m0 {
        for e1 in m1 {
            if let Some((grid, c0, c1)) = cross
                && !(e0.lands && e1.lands)
                && grid.cross(c0, e0.a as usize, c1, e1.a as usize)
            {
                continue;
            }
            let value = match (e0.lands, e1.lands) {
                (true, true) => 0.0,
                (true, false) => e1.alone,
                (false, true) => e0.alone,
                (false, false) if e0.n == e1.n || e0.rank == u32::MAX || e1.rank == u32::MAX => NEG,
                (false, false) => {
                    let rest = next[e0.rank as usize * width_next + e1.rank as usize];
                    if rest == NEG { NEG } else { both[e0.n * c_n + e1.n] + rest }
                }
            } - (e0.cost + e1.cost);
            if value > best.0 {
                best = (value, e0.a * MAX_ACTIONS as u8 + e1.a);
            }
        }
    }
    best
}

/// What [`backward`] returns.
struct Backward {
    /// The value of the start state: the optimum's total.
    v0: f64,
    /// The best joint move a0 * 6 + a1 of every both-flying state, in
    /// [`Layers`]' order (without `through`; u8::MAX: none).
    act: Vec<u8>,
    /// States visited.
    states: usize,
    /// With `through`: per joint position `c1 * C + c2`, the largest
    /// prefix plus value over its both-flying states at t >= 1 (NEG where
    /// none is finite).
    max_through: Vec<f64>,
}

/// Backward induction over t on the joint positions' rates `both` (NEG:
/// not computed, as infeasible), over the both-flying states of `layers`;
/// with `through` (their [`prune::forward`] prefixes) also each joint
/// position's largest prefix plus value, and no moves kept.
///
/// The best joint move of a state is the first of the largest value in the
/// order a0, then a1, of the two landing masks; a landing move is worth the
/// other ABS's alone-in-the-sky value from its next cell, two landings 0,
/// a collision nothing.
fn backward(sc: &Scenario, s: &Singles, both: &[f64], layers: &Layers, through: Option<&[f32]>) -> Backward {
    let c_n = sc.grid.places();
    let mut act = if through.is_none() { vec![u8::MAX; layers.len()] } else { Vec::new() };
    let mut max_through = if through.is_some() { vec![NEG; c_n * c_n] } else { Vec::new() };
    let mut next: Vec<f64> = Vec::new();
    let mut states = 0usize;
    for t in (0..sc.steps).rev() {
        let (rows, cols) = (&layers.cells[0][t], &layers.cells[1][t]);
        let width_next = layers.cells[1][t + 1].len();
        let mut cur = vec![NEG; rows.len() * cols.len()];
        if cols.is_empty() {
            next = cur;
            continue;
        }
        let col_moves: Vec<([Move; MAX_ACTIONS], usize)> =
            cols.iter().map(|&c2| moves(sc, s, layers, 1, c2, t)).collect();
        let (start, end) = (layers.offset[t], layers.offset[t + 1]);
        let acts: Vec<&mut [u8]> = if act.is_empty() {
            (0..rows.len()).map(|_| &mut [][..]).collect()
        } else {
            act[start..end].chunks_mut(cols.len()).collect()
        };
        let trows: Vec<&mut [f64]> = if max_through.is_empty() {
            (0..rows.len()).map(|_| &mut [][..]).collect()
        } else {
            max_through
                .chunks_mut(c_n)
                .enumerate()
                .filter(|(c, _)| layers.rank[0][t * c_n + c] != u32::MAX)
                .map(|(_, r)| r)
                .collect()
        };
        let next_ref = &next;
        states += cur
            .par_chunks_mut(cols.len())
            .zip(acts)
            .zip(trows)
            .zip(rows.par_iter())
            .enumerate()
            .map(|(r0, (((vrow, arow), trow), &c1))| {
                let (m0, k0) = moves(sc, s, layers, 0, c1, t);
                let mut count = 0;
                for (r1, (&c2, &(m1, k1))) in cols.iter().zip(&col_moves).enumerate() {
                    if t > 0 && c1 == c2 {
                        continue;
                    }
                    count += 1;
                    // Once per state, not per pair of moves.
                    let cross = sc.grid.may_cross(c1, c2).then_some((&sc.grid, c1, c2));
                    let best = best_joint(&m0[..k0], &m1[..k1], both, (c_n, width_next), next_ref, cross);
                    vrow[r1] = best.0;
                    if !arow.is_empty() {
                        arow[r1] = best.1;
                    }
                    if let (Some(fwd), true) = (through, t > 0) {
                        let f = f64::from(fwd[start + r0 * cols.len() + r1]);
                        if f > NEG && best.0 > NEG {
                            trow[c2] = trow[c2].max(f + best.0);
                        }
                    }
                }
                count
            })
            .sum::<usize>();
        next = cur;
    }
    let v0 = layers.at(c_n, 0, sc.start[0], sc.start[1]).map_or(NEG, |i| next[i - layers.offset[0]]);
    Backward { v0, act, states, max_through }
}

/// The joint positions' rates the exact DP needs, by [`prune`]'s branch
/// and bound (with the dual solver, whose rates the bound does not cover,
/// or without `prunes`: all of them), added to `both` (the rates computed
/// so far, NEG where not yet), and the DP on them; and how many rates were
/// computed.
fn solve(
    sc: &Arc<Scenario>,
    samples: usize,
    s: &Singles,
    layers: &Layers,
    prunes: bool,
    both: &mut [f64],
) -> (Backward, usize) {
    let c_n = sc.grid.places();
    let bound = prune::separable_through(sc, &s.alone, &s.single, s.price);
    let candidate = |p: usize| bound[p] > NEG;
    if !(prunes && matches!(sc.solver, crate::allocation::Solver::Exact)) {
        let n = evaluate(sc, samples, both, &candidate);
        return (backward(sc, s, both, layers, None), n);
    }
    let finite: Vec<f64> = bound.iter().copied().filter(|&b| b > NEG).collect();
    let tranche = prune::tranche(finite.len());
    let first = prune::top_threshold(finite, tranche);
    let mut evaluated = evaluate(sc, samples, both, &|p| candidate(p) && bound[p] >= first);
    loop {
        let dp = backward(sc, s, both, layers, None);
        let v = dp.v0;
        // The missing positions' scores: with a flight found (v, the value
        // of a real flight, at most the optimum), the mixed bound through
        // them, and a flight through one scored below v is not the
        // optimum; without one yet, the separable bound.
        let (score, lb) = if v > NEG {
            let mixed = s.mixed(both, &candidate);
            let fwd = prune::forward(sc, layers, &mixed, s.price);
            (backward(sc, s, &mixed, layers, Some(&fwd)).max_through, v - prune::MARGIN_REL * v.abs())
        } else {
            (bound.clone(), NEG)
        };
        let needed: Vec<f64> =
            (0..c_n * c_n).filter(|&p| candidate(p) && both[p] == NEG && score[p] > lb).map(|p| score[p]).collect();
        if needed.is_empty() {
            return (dp, evaluated);
        }
        drop(dp);
        // All that are needed (then the DP on them is the optimum's), or
        // the next tranche of them by score.
        let all = needed.len() <= tranche;
        let cut = if all { lb } else { prune::top_threshold(needed, tranche) };
        evaluated += evaluate(sc, samples, both, &|p| candidate(p) && score[p] > lb && score[p] >= cut);
        if all {
            return (backward(sc, s, both, layers, None), evaluated);
        }
    }
}

/// The exact optimum of two ABSs, with or without [`prune`]'s branch and bound (without:
/// every joint position's rate, the reference the tests compare with).
#[cfg(test)]
pub(super) fn optimum_two_with(sc: &Arc<Scenario>, samples: usize, prunes: bool) -> Optimum {
    Joint::new(sc, samples, prunes).optimum()
}

/// The J = 2 DP of one scenario, solved at any price per joule: each ABS's
/// rates alone and the joint positions' rates computed so far are kept
/// from one price to the next.
pub(super) struct Joint<'a> {
    sc: &'a Arc<Scenario>,
    samples: usize,
    prunes: bool,
    alone: [Vec<f64>; 2],
    /// Each ABS's moves for its single-ABS DP.
    moves: [Moves; 2],
    layers: Layers,
    /// Joint positions' expected sum-rates, NEG where not computed.
    both: Vec<f64>,
    /// How many of them were computed.
    evaluated: usize,
}

/// One solution of [`Joint`] at a price.
struct Solved {
    plan: Plan,
    /// The rates over the window less the price of the energy, summed.
    total: f64,
    states: usize,
    /// Each ABS's single-ABS values at the price.
    single: [Vec<f64>; 2],
}

impl<'a> Joint<'a> {
    pub(super) fn new(sc: &'a Arc<Scenario>, samples: usize, prunes: bool) -> Self {
        let c_n = sc.grid.places();
        let alone = [alone_rates(sc, 0, samples), alone_rates(sc, 1, samples)];
        let moves = [Moves::of(sc, 0), Moves::of(sc, 1)];
        Self { sc, samples, prunes, alone, moves, layers: Layers::new(sc), both: vec![NEG; c_n * c_n], evaluated: 0 }
    }

    /// The optimum without a price: the rates alone.
    pub(super) fn optimum(&mut self) -> Optimum {
        let sc = self.sc;
        let s = self.solve_at(0.0);
        Optimum {
            plan: s.plan,
            value: s.total / sc.steps as f64,
            proven: true,
            samples: Oracle::new(sc, self.samples).samples,
            positions_evaluated: self.positions(),
            states: s.states,
            rounds: 0,
            // The DP's own single-ABS tables are the bound's.
            upper_bound: bound_of(sc, &s.single),
            objective: None,
        }
    }

    /// The rates whose expectations were computed: the joint positions and
    /// each ABS's alone.
    fn positions(&self) -> usize {
        self.evaluated + 2 * self.sc.grid.places()
    }

    fn solve_at(&mut self, price: f64) -> Solved {
        let sc = self.sc;
        let c_n = sc.grid.places();
        let tb = Singles::priced(sc, &self.moves, &self.alone, price);
        let (Backward { v0, act, states, .. }, evaluated) =
            solve(sc, self.samples, &tb, &self.layers, self.prunes, &mut self.both);
        self.evaluated += evaluated;
        let layers = &self.layers;
        let (s0, s1) = (sc.start[0], sc.start[1]);
        // Follow the joint moves forward; after a landing, the other's single DP.
        let mut paths = vec![vec![s0], vec![s1]];
        let (mut c0, mut c1, mut t) = (s0, s1, 0);
        while t < sc.steps && c0 != sc.end[0] && c1 != sc.end[1] {
            let a = layers.at(c_n, t, c0, c1).map_or(u8::MAX, |i| act[i]);
            if a == u8::MAX {
                break; // infeasible (cannot happen for a validated scenario)
            }
            c0 = sc.grid.step(c0, a as usize / MAX_ACTIONS).expect("inside");
            c1 = sc.grid.step(c1, a as usize % MAX_ACTIONS).expect("inside");
            paths[0].push(c0);
            paths[1].push(c1);
            t += 1;
        }
        let no = |_t: usize, _from: usize, _c: usize| false;
        for (j, c) in [(0, c0), (1, c1)] {
            if c != sc.end[j] {
                let r = |_t: usize, c: usize| tb.alone[j][c];
                SingleDp { sc, j, moves: &self.moves[j], r: &r, forbidden: &no, price }.follow(
                    t,
                    c,
                    &tb.single[j],
                    &mut paths[j],
                );
            }
        }
        Solved { plan: Plan { paths, grid: sc.grid.clone() }, total: v0, states, single: tb.single }
    }
}

impl super::lagrange::PricedDp for Joint<'_> {
    fn solve(&mut self, price: f64) -> (Plan, f64) {
        let s = self.solve_at(price);
        (s.plan, s.total)
    }

    fn positions(&self) -> usize {
        Joint::positions(self)
    }
}

/// For the tests: per joint position, the separable bound, the mixed
/// bound through it with the exact rates where `exact(p)` (the separable
/// one's alone sums elsewhere), and the exact rates of all candidates.
#[cfg(test)]
pub(super) fn bounds(sc: &Arc<Scenario>, samples: usize, exact: &(dyn Fn(usize) -> bool + Sync)) -> [Vec<f64>; 3] {
    let c_n = sc.grid.places();
    let alone = [alone_rates(sc, 0, samples), alone_rates(sc, 1, samples)];
    let s = Singles::priced(sc, &[Moves::of(sc, 0), Moves::of(sc, 1)], &alone, 0.0);
    let bound = prune::separable_through(sc, &s.alone, &s.single, s.price);
    let candidate = |p: usize| bound[p] > NEG;
    let mut both = vec![NEG; c_n * c_n];
    evaluate(sc, samples, &mut both, &candidate);
    let known: Vec<f64> = (0..c_n * c_n).map(|p| if exact(p) { both[p] } else { NEG }).collect();
    let mixed = s.mixed(&known, &candidate);
    let layers = Layers::new(sc);
    let fwd = prune::forward(sc, &layers, &mixed, s.price);
    let through = backward(sc, &s, &mixed, &layers, Some(&fwd)).max_through;
    [bound, through, both]
}
