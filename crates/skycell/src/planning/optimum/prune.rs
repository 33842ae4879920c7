//! Which joint positions the exact J = 2 DP needs: branch and bound on
//! certified bounds, so that the DP returns the value and the plan of the
//! full table while most positions' expected rates are never computed.
//!
//! The bound. With the exact allocation an ABS's users earn at most, in
//! every fading sample, what they earn with that ABS alone in the sky (its
//! allocation under interference is feasible alone, and every SINR is
//! larger alone; the certified upper bound of [`super::upper_bound`] rests
//! on the same fact). So the expected sum-rate of a joint position
//! (c1, c2) is at most `alone_0[c1] + alone_1[c2]`, and a table that holds
//! the exact rate where it is known and that sum elsewhere (the *mixed*
//! rates) bounds every flight from above. For a both-flying state
//! (t, c1, c2), the best prefix to it ([`forward`]: the mixed rates from
//! the starts, collisions dropped) plus the best continuation from it (the
//! DP's backward values on the mixed rates) is at least the value of every
//! flight through it.
//!
//! The search (`joint::Joint`):
//! 1. each ABS's rates alone; per joint position the separable bound
//!    ([`separable_through`]: each ABS's best alone-in-the-sky flight
//!    through its cell at the same step, the two added), its largest over
//!    the steps at which both can fly there (positions with no such step
//!    are never read by the DP);
//! 2. the exact rates of the [`SHARE`] of positions with the largest
//!    separable bounds, and the DP on them alone (every other position
//!    infeasible): its value V1 is the value of a real flight, so at most
//!    the optimum;
//! 3. the mixed bound through every state; a position is needed only if a
//!    state on it has a bound of at least V1 (less the margin
//!    [`MARGIN_REL`] for the rounding of sums taken in other orders): a
//!    flight through any other position is worth less than V1, so it is
//!    not the optimum and never ties with it;
//! 4. the exact rates of the needed positions not computed yet, and the DP
//!    on all the computed ones.
//!
//! Along the optimal flight every state keeps its full-table value (its
//! best move leads to a kept state; the moves to dropped states were worth
//! less than it), so the value, its bits and the plan are the full table's
//! (the tests compare them with the full table).

use rayon::prelude::*;

use super::{NEG, flying_cells, state_ok};
use crate::geometry::{Grid, MAX_ACTIONS};
use crate::scenario::Scenario;

/// The share of the candidate positions whose exact rates one round of
/// the search computes.
pub(super) const SHARE: f64 = 0.08;

/// Relative margin below the first DP's value: the bounds' sums run in
/// other orders than the DP's, and the alone-in-the-sky rates bound the
/// joint ones up to the rounding of their own sums (about 1e-14 relative);
/// 1e-6 leaves room to spare and costs nothing measurable.
pub(super) const MARGIN_REL: f64 = 1e-6;

/// The both-flying states of every step, compactly: at step t, the cells
/// where each ABS can fly ([`state_ok`]), and the states of step t as a
/// `cells[0][t].len() x cells[1][t].len()` block.
pub(crate) struct Layers {
    /// `cells[j][t]`: ABS j's cells at step t, ascending.
    pub(super) cells: [Vec<Vec<usize>>; 2],
    /// `rank[j][t * C + c]`: the index of c in `cells[j][t]`, or `u32::MAX`.
    pub(super) rank: [Vec<u32>; 2],
    /// Where step t's block starts (`steps + 1` entries and the end).
    pub(super) offset: Vec<usize>,
}

impl Layers {
    pub(super) fn new(sc: &Scenario) -> Self {
        let reach = [sc.reach(0), sc.reach(1)];
        let last = crate::environment::mask::deadline(sc);
        Self::of(&sc.grid, [sc.start[0], sc.start[1]], [sc.end[0], sc.end[1]], reach, (sc.steps, last))
    }

    /// The layers from the grid, the two ABSs' start and end places (and
    /// reach tables with several speeds), T and the step by which they land
    /// (`last` <= T).
    pub(crate) fn of(
        grid: &Grid,
        start: [usize; 2],
        end: [usize; 2],
        reach: [Option<&crate::scenario::Reach>; 2],
        (steps, last): (usize, usize),
    ) -> Self {
        let per = |j: usize| flying_cells(grid, (start[j], end[j]), reach[j], steps, last);
        let ((c0, r0), (c1, r1)) = (per(0), per(1));
        let mut offset = vec![0; steps + 2];
        for t in 0..=steps {
            offset[t + 1] = offset[t] + c0[t].len() * c1[t].len();
        }
        Self { cells: [c0, c1], rank: [r0, r1], offset }
    }

    /// The index of state (t, c1, c2), if both can fly there at step t.
    #[inline]
    pub(super) fn at(&self, c_n: usize, t: usize, c1: usize, c2: usize) -> Option<usize> {
        let (r0, r1) = (self.rank[0][t * c_n + c1], self.rank[1][t * c_n + c2]);
        (r0 != u32::MAX && r1 != u32::MAX).then(|| self.offset[t] + r0 as usize * self.cells[1][t].len() + r1 as usize)
    }

    /// The number of both-flying states (the length of [`forward`]'s
    /// prefixes).
    pub(crate) fn len(&self) -> usize {
        *self.offset.last().expect("steps + 2 entries")
    }

    /// The most both-flying states of one step.
    pub(crate) fn widest(&self) -> usize {
        self.offset.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0)
    }
}

/// The price of the energy of the move from `from` to its neighbour `to`
/// (0 without a price).
#[inline]
fn cost(sc: &Scenario, price: f64, from: usize, to: usize) -> f64 {
    if price == 0.0 {
        return 0.0;
    }
    sc.grid.action_between(from, to).map_or(0.0, |a| price * sc.energy.of_move(&sc.grid, from, a))
}

/// ABS j's best alone-in-the-sky prefix: `g[t * C + c]`, the largest sum of
/// `alone[c_1] + ... + alone[c_t]`, less `price` per joule of its moves,
/// over its flights from the start that are at c after move t (NEG where
/// none).
fn prefix(sc: &Scenario, j: usize, alone: &[f64], price: f64) -> Vec<f64> {
    let c_n = sc.grid.places();
    let mut g = vec![NEG; (sc.steps + 1) * c_n];
    g[sc.start[j]] = 0.0;
    for t in 1..=sc.steps {
        for c in (0..c_n).filter(|&c| state_ok(sc, j, c, t)) {
            let best = (0..sc.grid.actions())
                .filter_map(|a| sc.grid.step(c, a))
                .map(|p| g[(t - 1) * c_n + p] - cost(sc, price, p, c))
                .fold(NEG, f64::max);
            if best > NEG {
                g[t * c_n + c] = best + alone[c];
            }
        }
    }
    g
}

/// Per joint position `c1 * C + c2`: the separable bound's largest value
/// over the steps t >= 1 at which both ABSs can fly there, each ABS's best
/// alone-in-the-sky flight through its cell at t (prefix plus its
/// single-ABS value from there, both at `price` per joule: `single` holds
/// the values at that price); NEG where there is no such step (the DP never
/// reads those positions) or where c1 = c2.
pub(super) fn separable_through(sc: &Scenario, alone: &[Vec<f64>; 2], single: &[Vec<f64>; 2], price: f64) -> Vec<f64> {
    let c_n = sc.grid.places();
    let through: [Vec<f64>; 2] = [0, 1].map(|j| {
        let g = prefix(sc, j, &alone[j], price);
        g.iter().zip(&single[j]).map(|(a, b)| if *a == NEG || *b == NEG { NEG } else { a + b }).collect()
    });
    let mut out = vec![NEG; c_n * c_n];
    out.par_chunks_mut(c_n).enumerate().for_each(|(c1, row)| {
        for t in 1..sc.steps {
            let a0 = through[0][t * c_n + c1];
            if a0 == NEG {
                continue;
            }
            for (c2, o) in row.iter_mut().enumerate() {
                let a1 = through[1][t * c_n + c2];
                if a1 != NEG && c1 != c2 {
                    *o = o.max(a0 + a1);
                }
            }
        }
    });
    out
}

/// How many positions' rates one round of the search computes: [`SHARE`]
/// of the candidates (at least one).
pub(super) fn tranche(candidates: usize) -> usize {
    ((candidates as f64 * SHARE).ceil() as usize).max(1)
}

/// The score at or above which the `keep` largest of `scores` lie (all of
/// them if there are fewer).
pub(super) fn top_threshold(mut scores: Vec<f64>, keep: usize) -> f64 {
    if scores.is_empty() {
        return NEG;
    }
    let at = scores.len() - keep.clamp(1, scores.len());
    *scores.select_nth_unstable_by(at, f64::total_cmp).1
}

/// `x` as an f32 at least as large (a bound stays a bound).
fn up(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) < x { y.next_up() } else { y }
}

/// The best prefix of every both-flying state on the `mixed` rates (rate
/// of the joint position `c1 * C + c2`, earned at every step t >= 1 the
/// ABSs are there) less `price` per joule of both ABSs' moves, from the
/// starts at t = 0, collisions dropped (a relaxation); states in
/// [`Layers`]' order, NEG where unreachable. Kept
/// as f32 rounded up (half the memory; each step's maximum is taken over
/// the rounded prefixes, so every entry stays at least the exact prefix).
pub(super) fn forward(sc: &Scenario, layers: &Layers, mixed: &[f64], price: f64) -> Vec<f32> {
    let c_n = sc.grid.places();
    let mut f = vec![f32::NEG_INFINITY; layers.len()];
    if let Some(i) = layers.at(c_n, 0, sc.start[0], sc.start[1]) {
        f[i] = 0.0;
    }
    // The ranks of a cell's predecessors at t - 1 and the price of each
    // one's move to it.
    let preds = |j: usize, t: usize, c: usize| -> ([(usize, f64); MAX_ACTIONS], usize) {
        let mut p = [(0, 0.0); MAX_ACTIONS];
        let mut n = 0;
        for a in 0..sc.grid.actions() {
            if let Some(q) = sc.grid.step(c, a) {
                let r = layers.rank[j][(t - 1) * c_n + q];
                if r != u32::MAX {
                    p[n] = (r as usize, cost(sc, price, q, c));
                    n += 1;
                }
            }
        }
        (p, n)
    };
    for t in 1..=sc.steps {
        let (done, rest) = f.split_at_mut(layers.offset[t]);
        let prev = &done[layers.offset[t - 1]..];
        let width_prev = layers.cells[1][t - 1].len();
        let cells1 = &layers.cells[1][t];
        if cells1.is_empty() {
            continue;
        }
        let cols: Vec<([(usize, f64); MAX_ACTIONS], usize)> = cells1.iter().map(|&c2| preds(1, t, c2)).collect();
        let block = &mut rest[..layers.offset[t + 1] - layers.offset[t]];
        block.par_chunks_mut(cells1.len()).zip(&layers.cells[0][t]).for_each(|(row, &c1)| {
            let (rows, nr) = preds(0, t, c1);
            for ((o, &c2), &(cp, nc)) in row.iter_mut().zip(cells1).zip(&cols) {
                if c1 == c2 {
                    continue;
                }
                let mut best = NEG;
                for &(p0, k0) in &rows[..nr] {
                    let base = &prev[p0 * width_prev..(p0 + 1) * width_prev];
                    for &(p1, k1) in &cp[..nc] {
                        best = best.max(f64::from(base[p1]) - (k0 + k1));
                    }
                }
                if best > NEG {
                    *o = up(best + mixed[c1 * c_n + c2]);
                }
            }
        });
    }
    f
}
