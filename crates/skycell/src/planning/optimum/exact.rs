//! The exact DP for three ABSs (and any J whose tables fit): over the step
//! and the cells of the ABSs still flying, for every subset of them.
//!
//! A state is a step t and the cells of the ABSs still flying after move t
//! (the others have landed at their ends and are silent). Its value is the
//! best total expected sum-rate from there to the window's end. A joint
//! move is one move of every flying ABS (every combination of their
//! landing masks' moves); it leads to the state, at t + 1, of the ABSs that
//! did not land, worth that position's rate (the oracle's expected
//! sum-rate with exactly those ABSs in the sky, best-response coupling)
//! plus that state's value; two flying ABSs in one cell is no state, and
//! once all have landed nothing more is earned. This is the J = 2 DP's
//! recursion (`joint.rs`) with the subsets made explicit: the subsets are
//! solved from the smallest up, each over every step, so a joint move in
//! which some ABSs land reads the smaller subset's values.
//!
//! Nothing is pruned: the rate of every position some state can take is
//! computed (a subset's states at step t exist only once every ABS outside
//! it can have landed). Those rates, not the DP, are what costs; [`Size`]
//! counts them and the states before anything runs. The best joint move of
//! a state is the first of the largest value with the moves in the order
//! of the ABSs' landing masks, the first ABS's outermost.

use std::sync::Arc;

use rayon::prelude::*;

use super::{NEG, Optimum, flying_cells, upper_bound};
use crate::config::Config;
use crate::error::ConfigError;
use crate::geometry::{Grid, MAX_ACTIONS};
use crate::planning::{Oracle, Plan, landing_mask};
use crate::scenario::Scenario;

/// The most ABSs the exact DP takes: a joint move's code (one action per
/// ABS, base [`MAX_ACTIONS`]) fits a `u16`.
pub const MAX_ABS: usize = 4;

/// `[eval] optimum`'s values.
pub const METHODS: [&str; 3] = [crate::config::OPTIMUM_AUTO, EXACT, BEST_RESPONSE];
const EXACT: &str = "exact";
const BEST_RESPONSE: &str = "best-response";

/// Under `[eval] optimum = "auto"` the exact DP of J >= 3 runs where it
/// computes at most this many positions' rates ([`Size::positions`]) ...
pub const AUTO_POSITIONS: u64 = 1_000_000;
/// ... in at most this many bytes ([`Size::bytes`]).
pub const AUTO_BYTES: u64 = 2 << 30;

/// Checks `[eval] optimum` against the scenario: a known value, and one
/// that applies (best response to J >= 3; the exact DP of J >= 3 to at most
/// [`MAX_ABS`] ABSs, users who stand still and no battery with several
/// levels, which the DP's state does not hold).
pub(crate) fn check(c: &Config) -> Result<(), ConfigError> {
    let m = c.eval.optimum.as_str();
    let refuse = |rule: String| Err(ConfigError::invalid("[eval] optimum", format!("\"{m}\""), rule));
    if !METHODS.contains(&m) {
        return refuse(format!("one of {}", METHODS.join(", ")));
    }
    let j_n = c.abs.start.len();
    if m == BEST_RESPONSE && j_n <= 2 {
        return refuse(format!("applies to three or more ABSs (the optimum of {j_n} is the exact DP)"));
    }
    if m == EXACT
        && let Some(why) = not_exact(c)
    {
        return refuse(why.into());
    }
    Ok(())
}

/// Why the exact DP of J >= 3 does not apply to the config, if it does not.
fn not_exact(c: &Config) -> Option<&'static str> {
    if c.abs.start.len() > MAX_ABS {
        Some("the exact DP takes at most 4 ABSs")
    } else if !c.users.stand_still() {
        Some("the exact DP needs users who stand still")
    } else if c.abs.altitudes_m.len() > 1 && c.abs.battery_j > 0.0 {
        Some("the exact DP does not take a battery with several levels (the energy is not in its state)")
    } else if !crate::memory::places(c).0.unit_moves() {
        Some("the exact DP of three or more ABSs takes one speed (`[abs] speeds_mps` empty)")
    } else if c.eval.objective != crate::objective::SUM_RATE {
        Some("the exact DP of three or more ABSs maximises the sum-rate only")
    } else {
        None
    }
}

/// Whether the optimum of the config's scenario (J >= 3) is the exact DP
/// over every subset of ABSs still flying, and its size.
pub(crate) fn chosen(c: &Config) -> Option<Size> {
    let m = c.eval.optimum.as_str();
    if c.abs.start.len() <= 2 || m == BEST_RESPONSE || not_exact(c).is_some() {
        return None;
    }
    let (grid, start, end) = crate::memory::places(c);
    let geo = Geometry { grid: &grid, start, end, steps: c.flight.steps, last: c.flight.steps };
    let size = Size::of(&geo);
    (m == EXACT || (size.positions <= AUTO_POSITIONS && size.bytes() <= AUTO_BYTES)).then_some(size)
}

/// No joint move (an infeasible state).
const NONE: u16 = u16::MAX;

/// Each ABS's cells, step by step, where it can be flying.
struct Flying {
    /// `cells[j][t]`: ABS j's cells at step t, ascending.
    cells: Vec<Vec<Vec<usize>>>,
    /// `rank[j][t * C + c]`: the index of c in `cells[j][t]`, or `u32::MAX`.
    rank: Vec<Vec<u32>>,
    /// C: the grid's places.
    places: usize,
}

impl Flying {
    fn of(geo: &Geometry<'_>) -> Self {
        let (cells, rank) = (0..geo.start.len())
            .map(|j| flying_cells(geo.grid, (geo.start[j], geo.end[j]), None, geo.steps, geo.last))
            .unzip();
        Self { cells, rank, places: geo.grid.places() }
    }

    /// The index within step t's block of a subset's states of its
    /// `members` at `cells` (the first member's outermost), if each can fly
    /// there then.
    #[inline]
    fn index(&self, members: &[usize], t: usize, cells: &[usize]) -> Option<usize> {
        let c_n = self.places;
        let mut i = 0;
        for (&j, &c) in members.iter().zip(cells) {
            let r = self.rank[j][t * c_n + c];
            if r == u32::MAX {
                return None;
            }
            i = i * self.cells[j][t].len() + r as usize;
        }
        Some(i)
    }
}

/// The base-C index of a position (the first cell outermost).
#[inline]
fn position(c_n: usize, cells: &[usize]) -> usize {
    cells.iter().fold(0, |p, &c| p * c_n + c)
}

/// What the DP's layers depend on: the grid, each ABS's start and end, the
/// window and the step by which every ABS lands.
pub(crate) struct Geometry<'a> {
    pub grid: &'a Grid,
    pub start: Vec<usize>,
    pub end: Vec<usize>,
    pub steps: usize,
    pub last: usize,
}

impl Geometry<'_> {
    /// The first step at which every ABS outside `mask` can have landed.
    fn first(&self, mask: usize) -> usize {
        (0..self.start.len())
            .filter(|&k| mask & (1 << k) == 0)
            .map(|k| self.grid.manhattan(self.start[k], self.end[k]))
            .max()
            .unwrap_or(0)
    }

    /// Step t's width of ABS j (0 before `first`).
    fn width(&self, flying: &Flying, first: usize, j: usize, t: usize) -> usize {
        if t < first { 0 } else { flying.cells[j][t].len() }
    }
}

/// One subset of the ABSs still flying: its states step by step, their
/// values and best joint moves, and its positions' rates.
struct Subset {
    /// Its ABSs, ascending.
    members: Vec<usize>,
    /// Where step t's states start (`steps + 1` entries and the end); a
    /// state's index adds its members' ranks at t in mixed radix (the first
    /// member's outermost).
    offset: Vec<usize>,
    /// Each state's value: the best total from it (NEG: infeasible).
    values: Vec<f64>,
    /// Each state's best joint move ([`NONE`]: none).
    acts: Vec<u16>,
    /// The expected sum-rate of each position (its members' cells in base C,
    /// the first member's outermost) with exactly them flying; NEG where no
    /// state takes it.
    rates: Vec<f64>,
}

/// What the exact DP will hold, counted before it runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// States over every subset and step.
    pub states: u64,
    /// Dense position tables over every subset: sum of C^|S|.
    pub table: u64,
    /// The positions whose rates are computed, at most: per subset, those
    /// at which its members can all fly at one step t >= 1 (two of them in
    /// one cell counted too).
    pub positions: u64,
}

impl Size {
    /// The counts for the geometry.
    pub(crate) fn of(geo: &Geometry<'_>) -> Self {
        let flying = Flying::of(geo);
        let c_n = geo.grid.places() as u64;
        let j_n = geo.start.len();
        let mut size = Size { states: 0, table: 0, positions: 0 };
        for mask in 1..(1usize << j_n) {
            let members: Vec<usize> = (0..j_n).filter(|&j| mask & (1 << j) != 0).collect();
            let first = geo.first(mask);
            let per_t: Vec<u64> = (0..=geo.steps)
                .map(|t| members.iter().map(|&j| geo.width(&flying, first, j, t) as u64).product())
                .collect();
            let table = c_n.saturating_pow(members.len() as u32);
            size.states = size.states.saturating_add(per_t.iter().sum());
            size.table = size.table.saturating_add(table);
            size.positions = size.positions.saturating_add(positions(geo, &members, first));
        }
        size
    }

    /// Bytes: each state's value and move (10 B), the dense tables (8 B a
    /// position, and 1 B while the positions to compute are marked) and the
    /// list of those positions (8 B each).
    pub fn bytes(&self) -> u64 {
        self.states
            .saturating_mul(10)
            .saturating_add(self.table.saturating_mul(9))
            .saturating_add(self.positions.saturating_mul(8))
    }
}

/// The positions (one cell per member) at which every member can fly at
/// one step t >= max(first, 1), two in one cell included. ABS j can fly at
/// c exactly at the steps lo..=hi of lo's parity (lo from its distance to
/// the start, hi from its distance to the end), so a position counts when
/// its members' parities agree and the largest lo is at most the smallest
/// hi: per parity, a histogram of (lo, hi) per member, the last member's
/// counted by a 2D prefix sum.
fn positions(geo: &Geometry<'_>, members: &[usize], first: usize) -> u64 {
    let n = geo.steps + 1;
    let from = first.max(1);
    // hist[j][parity][lo * n + hi]
    let hist: Vec<[Vec<u64>; 2]> = members
        .iter()
        .map(|&j| {
            let mut h = [vec![0u64; n * n], vec![0u64; n * n]];
            for c in 0..geo.grid.places() {
                let (d0, de) = (geo.grid.manhattan(geo.start[j], c), geo.grid.manhattan(c, geo.end[j]));
                if c == geo.end[j] || de > geo.last {
                    continue;
                }
                let lo = if from > d0 { d0 + (from - d0).div_ceil(2) * 2 } else { d0 };
                let hi = geo.last - de;
                if lo <= hi {
                    h[d0 % 2][lo * n + hi] += 1;
                }
            }
            h
        })
        .collect();
    let Some((last, rest)) = hist.split_last() else { return 0 };
    (0..2)
        .map(|par| {
            // at[a][b]: the last member's cells with lo <= a and hi >= b.
            let h = &last[par];
            let mut at = vec![0u64; n * n];
            for a in 0..n {
                for b in (0..n).rev() {
                    let mut v = h[a * n + b];
                    if a > 0 {
                        v += at[(a - 1) * n + b];
                    }
                    if b + 1 < n {
                        v += at[a * n + b + 1];
                    }
                    if a > 0 && b + 1 < n {
                        v -= at[(a - 1) * n + b + 1];
                    }
                    at[a * n + b] = v;
                }
            }
            let bins: Vec<Vec<(usize, usize, u64)>> = rest
                .iter()
                .map(|h| (0..n * n).filter(|&i| h[par][i] > 0).map(|i| (i / n, i % n, h[par][i])).collect())
                .collect();
            combine(&bins, 0, 0, n - 1, &at, n)
        })
        .sum()
}

/// Over the members' (lo, hi) bins from `k` on, with the largest lo and
/// smallest hi so far: how many positions have largest lo <= smallest hi.
fn combine(bins: &[Vec<(usize, usize, u64)>], k: usize, lo: usize, hi: usize, at: &[u64], n: usize) -> u64 {
    if lo > hi {
        return 0;
    }
    if k == bins.len() {
        // The last member's cells with lo' <= hi and hi' >= lo.
        return at[hi * n + lo];
    }
    bins[k].iter().map(|&(a, b, m)| m * combine(bins, k + 1, lo.max(a), hi.min(b), at, n)).sum()
}

/// The geometry of a scenario.
pub(crate) fn geometry(sc: &Scenario) -> Geometry<'_> {
    Geometry {
        grid: &sc.grid,
        start: sc.start.clone(),
        end: sc.end.clone(),
        steps: sc.steps,
        last: crate::environment::mask::deadline(sc),
    }
}

/// The cells of the members of a state from its index within step t's block.
#[inline]
fn decode(flying: &Flying, members: &[usize], t: usize, mut i: usize, cells: &mut [usize]) {
    for k in (0..members.len()).rev() {
        let layer = &flying.cells[members[k]][t];
        cells[k] = layer[i % layer.len()];
        i /= layer.len();
    }
}

/// Whether the first `n` of `cells` are distinct.
#[inline]
fn distinct(cells: &[usize]) -> bool {
    (1..cells.len()).all(|i| !cells[..i].contains(&cells[i]))
}

/// One move of one ABS from its cell at step t.
#[derive(Clone, Copy)]
struct Move {
    a: u8,
    n: usize,
    lands: bool,
}

/// ABS j's moves from c at step t, in its landing mask's order.
fn moves(sc: &Scenario, j: usize, c: usize, t: usize) -> ([Move; MAX_ACTIONS], usize) {
    let mut out = [Move { a: 0, n: 0, lands: false }; MAX_ACTIONS];
    let mut k = 0;
    for a in landing_mask(sc, j, c, t + 1, 0.0).iter() {
        let n = sc.grid.step(c, a).expect("inside");
        out[k] = Move { a: a as u8, n, lands: n == sc.end[j] };
        k += 1;
    }
    (out, k)
}

/// The exact DP of one scenario.
struct Dp<'a> {
    sc: &'a Arc<Scenario>,
    flying: Flying,
    /// By mask of the flying ABSs (index 0 unused).
    subsets: Vec<Subset>,
    states: usize,
    evaluated: usize,
}

impl<'a> Dp<'a> {
    fn new(sc: &'a Arc<Scenario>) -> Self {
        let geo = geometry(sc);
        let flying = Flying::of(&geo);
        let j_n = sc.num_abs;
        let c_n = sc.grid.places();
        let subsets = (0..(1usize << j_n))
            .map(|mask| {
                let members: Vec<usize> = (0..j_n).filter(|&j| mask & (1 << j) != 0).collect();
                let first = geo.first(mask);
                let mut offset = vec![0; sc.steps + 2];
                for t in 0..=sc.steps {
                    let w: usize = members.iter().map(|&j| geo.width(&flying, first, j, t)).product();
                    offset[t + 1] = offset[t] + if mask == 0 { 0 } else { w };
                }
                let n = offset[sc.steps + 1];
                let table = if mask == 0 { 0 } else { c_n.pow(members.len() as u32) };
                Subset { members, offset, values: vec![NEG; n], acts: vec![NONE; n], rates: vec![NEG; table] }
            })
            .collect();
        Self { sc, flying, subsets, states: 0, evaluated: 0 }
    }

    /// Computes the rate of every position a state of the subset `mask`
    /// takes at t >= 1 (its members distinct), in parallel.
    fn rates(&mut self, mask: usize, samples: usize) {
        let s = &self.subsets[mask];
        let k = s.members.len();
        let mut wanted = vec![false; s.rates.len()];
        let mut cells = vec![0; k];
        for t in 1..=self.sc.steps {
            for i in 0..s.offset[t + 1] - s.offset[t] {
                decode(&self.flying, &s.members, t, i, &mut cells);
                if distinct(&cells) {
                    wanted[position(self.sc.grid.places(), &cells)] = true;
                }
            }
        }
        let list: Vec<usize> = (0..wanted.len()).filter(|&p| wanted[p]).collect();
        drop(wanted);
        let (sc, c_n, members) = (self.sc, self.sc.grid.places(), &s.members);
        let values: Vec<f64> = list
            .par_iter()
            .map_init(
                || (Oracle::new(sc, samples), sc.start.clone(), vec![true; sc.num_abs]),
                |(o, cells, landed), &p| {
                    let mut q = p;
                    for &j in members.iter().rev() {
                        cells[j] = q % c_n;
                        landed[j] = false;
                        q /= c_n;
                    }
                    let r = o.sum_rate(cells, landed);
                    for &j in members {
                        (cells[j], landed[j]) = (sc.start[j], true);
                    }
                    r
                },
            )
            .collect();
        self.evaluated += list.len();
        let rates = &mut self.subsets[mask].rates;
        for (&p, v) in list.iter().zip(values) {
            rates[p] = v;
        }
    }
}

/// A subset's states at one step, as a joint move reads them.
#[derive(Clone, Copy)]
struct View<'v> {
    members: &'v [usize],
    /// The step's values, from its first state.
    values: &'v [f64],
    rates: &'v [f64],
}

/// One step of a subset's backward induction: its members' moves and the
/// views of every subset they can lead to.
struct Step<'v> {
    sc: &'v Scenario,
    flying: &'v Flying,
    t: usize,
    /// The subset's ABSs, ascending.
    members: &'v [usize],
    /// Per member, per rank at t: its moves.
    moves: Vec<Vec<([Move; MAX_ACTIONS], usize)>>,
    /// By mask: the subset's step t + 1 (None: no state then).
    next: Vec<Option<View<'v>>>,
}

impl Step<'_> {
    /// The value at step t + 1 of the ABSs of `stay` (a mask) at `cells`
    /// (theirs, ascending): its position's rate plus its state's value
    /// (NEG: no such state).
    #[inline]
    fn after(&self, stay: usize, cells: &[usize]) -> f64 {
        let Some(view) = self.next[stay] else { return NEG };
        if !distinct(cells) {
            return NEG;
        }
        let Some(i) = self.flying.index(view.members, self.t + 1, cells) else { return NEG };
        let p = position(self.sc.grid.places(), cells);
        let rest = view.values[i];
        if rest == NEG { NEG } else { view.rates[p] + rest }
    }

    /// The best joint move from the state whose members have ranks `ranks`
    /// at t: its value and code (first of the largest, the first member's
    /// moves outermost).
    fn best(&self, ranks: &[usize]) -> (f64, u16) {
        let k = ranks.len();
        let mut mv = [&self.moves[0][ranks[0]]; MAX_ABS];
        for i in 1..k {
            mv[i] = &self.moves[i][ranks[i]];
        }
        if mv[..k].iter().any(|m| m.1 == 0) {
            return (NEG, NONE);
        }
        let mut digit = [0usize; MAX_ABS];
        let mut cells = [0usize; MAX_ABS];
        let mut best = (NEG, NONE);
        loop {
            let (mut stay, mut code, mut n) = (0usize, 0u16, 0);
            for i in 0..k {
                let m = mv[i].0[digit[i]];
                code = code * MAX_ACTIONS as u16 + u16::from(m.a);
                if !m.lands {
                    stay |= 1 << self.members[i];
                    cells[n] = m.n;
                    n += 1;
                }
            }
            let value = if stay == 0 { 0.0 } else { self.after(stay, &cells[..n]) };
            if value > best.0 {
                best = (value, code);
            }
            // The next combination, the last member's moves fastest.
            let mut i = k;
            loop {
                if i == 0 {
                    return best;
                }
                i -= 1;
                digit[i] += 1;
                if digit[i] < mv[i].1 {
                    break;
                }
                digit[i] = 0;
            }
        }
    }
}

impl Subset {
    fn empty() -> Self {
        Subset { members: Vec::new(), offset: Vec::new(), values: Vec::new(), acts: Vec::new(), rates: Vec::new() }
    }

    /// Its states' index at step t of its members at `cells`, if each can
    /// fly there then.
    fn at(&self, flying: &Flying, t: usize, cells: &[usize]) -> Option<usize> {
        if self.offset[t] == self.offset[t + 1] {
            return None;
        }
        flying.index(&self.members, t, cells).map(|i| self.offset[t] + i)
    }
}

impl Dp<'_> {
    /// Backward induction over the states of the subset `mask`, its
    /// smaller subsets solved.
    fn backward(&mut self, mask: usize) {
        let mut s = std::mem::replace(&mut self.subsets[mask], Subset::empty());
        let (sc, c_n) = (self.sc, self.sc.grid.places());
        let Subset { members, offset, values, acts, rates } = &mut s;
        let (members, offset, rates) = (&*members, &*offset, &*rates);
        let k = members.len();
        for t in (0..sc.steps).rev() {
            let (lo, hi) = values.split_at_mut(offset[t + 1]);
            let cur = &mut lo[offset[t]..];
            if cur.is_empty() {
                continue;
            }
            let acts = &mut acts[offset[t]..offset[t + 1]];
            let hi = &*hi;
            let next = (0..self.subsets.len())
                .map(|m| {
                    if m == mask {
                        return (offset[t + 1] < offset[t + 2]).then_some(View { members, values: hi, rates });
                    }
                    let sub = &self.subsets[m];
                    let live = m != 0 && m & !mask == 0 && sub.offset[t + 1] < sub.offset[t + 2];
                    live.then(|| View {
                        members: &sub.members,
                        values: &sub.values[sub.offset[t + 1]..],
                        rates: &sub.rates,
                    })
                })
                .collect();
            let moves = members
                .iter()
                .map(|&j| self.flying.cells[j][t].iter().map(|&c| moves(sc, j, c, t)).collect())
                .collect();
            let flying = &self.flying;
            let step = Step { sc, flying, t, members, moves, next };
            let row = cur.len() / flying.cells[members[0]][t].len();
            self.states += cur
                .par_chunks_mut(row)
                .zip(acts.par_chunks_mut(row))
                .enumerate()
                .map(|(r0, (vrow, arow))| {
                    let (mut cells, mut ranks) = ([0usize; MAX_ABS], [0usize; MAX_ABS]);
                    let mut count = 0;
                    for i in 0..row {
                        decode(flying, members, t, r0 * row + i, &mut cells[..k]);
                        if t > 0 && !distinct(&cells[..k]) {
                            continue;
                        }
                        for m in 0..k {
                            ranks[m] = flying.rank[members[m]][t * c_n + cells[m]] as usize;
                        }
                        count += 1;
                        (vrow[i], arow[i]) = step.best(&ranks[..k]);
                    }
                    count
                })
                .sum::<usize>();
        }
        self.subsets[mask] = s;
    }

    /// Follows the best joint moves from the starts: every ABS's path.
    fn follow(&self) -> Vec<Vec<usize>> {
        let sc = self.sc;
        let mut paths: Vec<Vec<usize>> = sc.start.iter().map(|&c| vec![c]).collect();
        let mut mask = (1usize << sc.num_abs) - 1;
        let mut t = 0;
        while mask != 0 && t < sc.steps {
            let s = &self.subsets[mask];
            let cells: Vec<usize> = s.members.iter().map(|&j| *paths[j].last().expect("a start")).collect();
            let code = s.at(&self.flying, t, &cells).map_or(NONE, |i| s.acts[i]);
            if code == NONE {
                break; // infeasible (cannot happen for a validated scenario)
            }
            let mut code = code as usize;
            for &j in s.members.iter().rev() {
                let a = code % MAX_ACTIONS;
                code /= MAX_ACTIONS;
                let c = *paths[j].last().expect("a start");
                let n = sc.grid.step(c, a).expect("inside");
                paths[j].push(n);
                if n == sc.end[j] {
                    mask &= !(1 << j);
                }
            }
            t += 1;
        }
        paths
    }
}

/// The exact optimum of the scenario by the DP over every subset of ABSs
/// still flying (module docs), `samples` fading samples per expected rate.
pub(super) fn optimum_exact(sc: &Arc<Scenario>, samples: usize) -> Optimum {
    assert!(sc.num_abs <= MAX_ABS, "the exact DP takes at most {MAX_ABS} ABSs");
    let mut dp = Dp::new(sc);
    let full = (1usize << sc.num_abs) - 1;
    // Smaller subsets first: a joint move reads the values of the subset
    // of those that did not land.
    let mut masks: Vec<usize> = (1..=full).collect();
    masks.sort_by_key(|m| m.count_ones());
    for &mask in &masks {
        dp.rates(mask, samples);
        dp.backward(mask);
    }
    let s = &dp.subsets[full];
    let total = s.at(&dp.flying, 0, &sc.start).map_or(NEG, |i| s.values[i]);
    let paths = dp.follow();
    Optimum {
        plan: Plan { paths, grid: sc.grid.clone() },
        value: total / sc.steps as f64,
        proven: true,
        samples: Oracle::new(sc, samples).samples,
        positions_evaluated: dp.evaluated,
        states: dp.states,
        rounds: 0,
        upper_bound: upper_bound(sc, samples),
        objective: None,
    }
}
