//! The single-ABS DP over (t, cell): one ABS's best path for a
//! time-dependent reward, with cells it may not enter at given steps. J = 1
//! uses it alone; J = 2 after one ABS has landed; J > 2 in every
//! best-response round.

use std::sync::Arc;

use super::{NEG, state_ok};
use crate::geometry::Action;
use crate::planning::landing_mask;
use crate::scenario::Scenario;

/// One ABS's DP: its reward `r(t, cell)` for flying at `cell` after move t,
/// less `price` per joule of every move it makes (0: the rates alone), and
/// `forbidden(t, cell)`: cells it may not be in after move t.
pub(crate) struct SingleDp<'a> {
    pub sc: &'a Arc<Scenario>,
    pub j: usize,
    pub r: &'a dyn Fn(usize, usize) -> f64,
    pub forbidden: &'a dyn Fn(usize, usize) -> bool,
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
            for c in 0..c_n {
                if sc.grid.manhattan(place, c) <= t - t0 && state_ok(sc, self.j, c, t) {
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
        let sc = self.sc;
        let c_n = sc.grid.places();
        let mut best = (NEG, c);
        for a in landing_mask(sc, self.j, c, t + 1, 0.0).iter() {
            let n = sc.grid.step(c, Action::from_index(a)).expect("inside");
            let cost = if self.price == 0.0 { 0.0 } else { self.price * sc.energy.of_move(&sc.grid, c, a) };
            let value = if n == sc.end[self.j] {
                0.0 - cost
            } else if (self.forbidden)(t + 1, n) {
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
