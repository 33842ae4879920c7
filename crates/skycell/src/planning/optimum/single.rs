//! The single-ABS DP over (t, cell): one ABS's best path for a
//! time-dependent reward, with cells it may not enter at given steps. J = 1
//! uses it alone; J = 2 after one ABS has landed; J > 2 in every
//! best-response round.

use std::sync::Arc;

use super::{NEG, state_ok};
use crate::environment::mask;
use crate::scenario::Scenario;

/// ABS j's moves as flat tables, built once for the many DPs of a planner:
/// for each place and action (`k = place * A + action`) the place reached
/// ([`Moves::NONE`] where the move leaves the grid or, with a battery and
/// several levels, a full battery cannot pay it and land) and the energy
/// of the move; each place's moves from the start and to the end; for each
/// step, the places where j can be flying ([`state_ok`]), ascending. The
/// DP's moves from (t, c) are
/// then exactly [`crate::planning::landing_mask`]'s at t + 1 with nothing
/// spent (a test).
#[derive(Debug, Clone)]
pub(crate) struct Moves {
    actions: usize,
    last: usize,
    next: Vec<u32>,
    joules: Vec<f64>,
    /// (ix, iy, level) of each place.
    coords: Vec<[u32; 3]>,
    /// Each place's moves from the start and to the end.
    from_start: Vec<u32>,
    end_distance: Vec<u32>,
    end: usize,
    flying: Vec<u32>,
    /// Step t's flying places: `flying[from[t]..from[t + 1]]`.
    from: Vec<usize>,
    /// The most cells a move covers (1 with the paper's moves).
    reach_per_step: usize,
    /// Whether the moves are the paper's (one cell a step, no hover).
    unit: bool,
}

impl Moves {
    /// The place of a move that is not made.
    pub const NONE: u32 = u32::MAX;

    /// ABS j's tables.
    pub fn of(sc: &Scenario, j: usize) -> Self {
        let (grid, end) = (&sc.grid, sc.end[j]);
        let (c_n, actions) = (grid.places(), grid.actions());
        let pays = sc.energy.battery_j.is_some() && !sc.energy.uniform();
        let mut next = vec![Self::NONE; c_n * actions];
        let mut joules = vec![0.0; c_n * actions];
        for c in 0..c_n {
            for a in 0..actions {
                let k = c * actions + a;
                let Some(n) = grid.step(c, a) else { continue };
                joules[k] = sc.energy.of_move(grid, c, a);
                let affords = || match sc.reach(j) {
                    Some(r) => sc.energy.holds(joules[k] + r.land_j(n, None)),
                    None => sc.energy.affords(grid, 0.0, joules[k], n, end),
                };
                if pays && !affords() {
                    continue;
                }
                next[k] = n as u32;
            }
        }
        let coords = (0..c_n)
            .map(|c| {
                let (x, y) = grid.coords(c);
                [x as u32, y as u32, grid.level(c) as u32]
            })
            .collect();
        // With several speeds the fewest moves to the end are the reach
        // table's (`from_start` stays the Manhattan distance: only
        // `flies_between` reads it, and only with the paper's moves).
        let from_start = (0..c_n).map(|c| grid.manhattan(sc.start[j], c) as u32).collect();
        let end_distance = match sc.reach(j) {
            Some(r) => (0..c_n).map(|c| r.to_end(c).min(u32::MAX as usize) as u32).collect(),
            None => (0..c_n).map(|c| grid.manhattan(c, end) as u32).collect(),
        };
        let reach_per_step = grid.sub_instants() as usize;
        let (mut flying, mut from) = (Vec::new(), vec![0]);
        for t in 0..=sc.steps {
            flying.extend((0..c_n).filter(|&c| state_ok(sc, j, c, t)).map(|c| c as u32));
            from.push(flying.len());
        }
        let last = mask::deadline(sc);
        Self {
            actions,
            last,
            next,
            joules,
            coords,
            from_start,
            end_distance,
            end,
            flying,
            from,
            reach_per_step,
            unit: grid.unit_moves(),
        }
    }

    /// The DP's moves from `place` into step t (1..=T): those of
    /// [`crate::planning::landing_mask`] with nothing spent, from the tables.
    #[cfg(test)]
    pub fn mask(&self, place: usize, t: usize) -> crate::geometry::ActionMask {
        let mut m = crate::geometry::ActionMask::NONE;
        for a in 0..self.actions {
            if self.allows(place * self.actions + a, self.last.saturating_sub(t)).is_some() {
                m.insert(a);
            }
        }
        m
    }

    /// The place move `k` reaches, if it is made and leaves at most `left`
    /// moves to the end.
    #[inline]
    fn allows(&self, k: usize, left: usize) -> Option<usize> {
        let n = self.next[k];
        (n != Self::NONE && self.end_distance[n as usize] as usize <= left).then_some(n as usize)
    }

    /// The fewest moves from `place` to the end (`u32::MAX` where none).
    pub(crate) fn to_end(&self, place: usize) -> usize {
        self.end_distance[place] as usize
    }

    /// Whether the ABS, at `here` after move t, can be flying at `c` after
    /// some move t' in s..=until (at most t' - t moves from here).
    pub(crate) fn flies_between(&self, here: usize, t: usize, c: usize, s: usize, until: usize) -> bool {
        let (d0, to_end) = (self.from_start[c] as usize, self.end_distance[c] as usize);
        if !self.unit {
            // Several speeds or hover: a superset (K cells a move at most,
            // no parity).
            let lo = s.max(t + self.manhattan(here, c).div_ceil(self.reach_per_step));
            return c != self.end && to_end <= self.last && lo <= until.min(self.last - to_end);
        }
        let lo = s.max(t + self.manhattan(here, c)).max(d0);
        // The first step of the right parity (the moves from the start).
        let lo = lo + (lo - d0) % 2;
        c != self.end && to_end <= self.last && lo <= until.min(self.last - to_end)
    }

    /// The places where the ABS can be flying after move t.
    pub(crate) fn flying_at(&self, t: usize) -> &[u32] {
        &self.flying[self.from[t]..self.from[t + 1]]
    }

    /// The moves between two places (the grid's Manhattan distance).
    fn manhattan(&self, a: usize, b: usize) -> usize {
        let (p, q) = (self.coords[a], self.coords[b]);
        (p[0].abs_diff(q[0]) + p[1].abs_diff(q[1]) + p[2].abs_diff(q[2])) as usize
    }
}

/// One ABS's DP: its reward `r(t, cell)` for flying at `cell` after move t,
/// less `price` per joule of every move it makes (0: the rates alone), and
/// `forbidden(t, from, cell)`: move t from `from` may not reach `cell` (a
/// cell taken then, or with several speeds a move that meets another's);
/// its moves from `moves` (ABS j's).
pub(crate) struct SingleDp<'a> {
    pub sc: &'a Arc<Scenario>,
    pub j: usize,
    pub moves: &'a Moves,
    pub r: &'a dyn Fn(usize, usize) -> f64,
    pub forbidden: &'a dyn Fn(usize, usize, usize) -> bool,
    pub price: f64,
}

impl SingleDp<'_> {
    /// `V[t * C + c]`: the best total from (t, c) on (NEG where infeasible).
    pub fn values(&self) -> Vec<f64> {
        let mut v = vec![NEG; (self.sc.steps + 1) * self.sc.grid.places()];
        self.values_from(0, self.sc.start[self.j], &mut v);
        v
    }

    /// [`SingleDp::values`] into `v` for the states reachable from `place`
    /// after move `t0` (those at t >= t0 within t - t0 moves of it; NEG
    /// elsewhere): the same values there, for a flight re-planned from
    /// where it is. From the start at t0 = 0 it is `values`.
    pub fn values_from(&self, t0: usize, place: usize, v: &mut [f64]) {
        let sc = self.sc;
        let c_n = sc.grid.places();
        v.fill(NEG);
        for t in (t0..sc.steps).rev() {
            for &c in self.moves.flying_at(t) {
                let c = c as usize;
                if self.moves.manhattan(place, c) <= self.moves.reach_per_step * (t - t0) {
                    v[t * c_n + c] = self.best_move(c, t, v).0;
                }
            }
        }
    }

    /// The DP's move from (t, c) given the values `v`: the next place.
    pub fn next_place(&self, c: usize, t: usize, v: &[f64]) -> usize {
        self.best_move(c, t, v).1
    }

    /// The best move from (t, c) given the values `v`: (value, next cell).
    fn best_move(&self, c: usize, t: usize, v: &[f64]) -> (f64, usize) {
        let (sc, m) = (self.sc, self.moves);
        let c_n = sc.grid.places();
        let left = m.last.saturating_sub(t + 1);
        let mut best = (NEG, c);
        for k in c * m.actions..(c + 1) * m.actions {
            let Some(n) = m.allows(k, left) else { continue };
            let cost = if self.price == 0.0 { 0.0 } else { self.price * m.joules[k] };
            let value = if n == sc.end[self.j] {
                0.0 - cost
            } else if (self.forbidden)(t + 1, c, n) {
                NEG
            } else {
                let rest = v[(t + 1) * c_n + n];
                if rest == NEG { NEG } else { (self.r)(t + 1, n) + rest - cost }
            };
            if value > best.0 {
                best = (value, n);
            }
        }
        best
    }

    /// Follows the DP from (t, c) to the landing; appends the cells to `path`.
    pub fn follow(&self, mut t: usize, mut c: usize, v: &[f64], path: &mut Vec<usize>) {
        while c != self.sc.end[self.j] && t < self.sc.steps {
            let (_, n) = self.best_move(c, t, v);
            path.push(n);
            c = n;
            t += 1;
        }
    }
}
