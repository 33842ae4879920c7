//! Propulsion energy (docs/model.md 12): the energy model of `[energy]
//! model` (one of [`MODELS`]: the rotary-wing model of Zeng, Xu and Zhang
//! by default, `rotary_wing.rs`) gives the power of level flight at a
//! speed and the energy of a climb or a descent; [`FlightEnergy`] turns it
//! into the energy of every move of a step and of the cheapest landing,
//! and the battery test.
//!
//! A step lasts dt. A horizontal move flies one cell at `[abs] speed_mps`
//! for the whole step: P(V) dt; with several speeds (`[abs] speeds_mps`) a
//! move of k cells flies at k V, P(k V) dt, and hover costs P(0) dt. A vertical move climbs or descends one level
//! gap dh at `[abs] climb_mps` and hovers for the rest of the step. The model
//! says what a climb and a descent cost (the rotary-wing model: a move up
//! P(0) dt + W dh whatever v_z, the hover power plus the work against
//! gravity; a move down P(0) dt, the rotors still carry the weight and no
//! energy is recovered, a bound from above on descent). A landed ABS spends
//! nothing.

mod models;
pub mod rotary_wing;

pub use models::{EnergyEntry, EnergyModelType, MODELS, Models, register};
pub use rotary_wing::RotaryWing;

use crate::geometry::Grid;

/// An energy model: what flying costs an ABS.
pub trait EnergyModel: std::fmt::Debug + Send + Sync {
    /// P(V), W: the power of level flight at speed `v` m/s; P(0) hovering.
    fn power_w(&self, v: f64) -> f64;

    /// The energy of a move up by `dh_m` m in a step of `step_s` s, J.
    fn climb_j(&self, dh_m: f64, step_s: f64) -> f64;

    /// The energy of a move down by `dh_m` m in a step of `step_s` s, J
    /// (by default hovering for the step).
    fn descent_j(&self, dh_m: f64, step_s: f64) -> f64 {
        let _ = dh_m;
        self.power_w(0.0) * step_s
    }

    /// P(0), W: hovering.
    fn hover_w(&self) -> f64 {
        self.power_w(0.0)
    }
}

/// The energy of every move of one step, J, and of the cheapest landing.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightEnergy {
    /// Energy of action a made from level l: `move_j[l * A + a]` (A the
    /// grid's actions).
    pub move_j: Vec<f64>,
    /// The grid's actions, A.
    actions: usize,
    /// Whether every move costs the same (one level, one speed, no hover).
    same_cost: bool,
    /// Energy of a horizontal move, J: P(V) dt.
    pub horizontal_j: f64,
    /// Least energy from level l to level e: `vertical_j[l * L + e]` (the
    /// direct climbs or descents).
    pub vertical_j: Vec<f64>,
    /// Number of levels, L.
    levels: usize,
    /// Battery per ABS, J (`None`: no battery).
    pub battery_j: Option<f64>,
}

/// The relative slack of the battery test (rounding of sums of moves).
pub const BATTERY_SLACK: f64 = 1e-9;

impl FlightEnergy {
    /// The moves' energies on `grid` for steps of `step_s` seconds at
    /// `speed_mps`, with the battery `battery_j` (0: none).
    pub fn new(p: &dyn EnergyModel, grid: &Grid, speed_mps: f64, step_s: f64, battery_j: f64) -> Self {
        let (levels, actions) = (grid.levels(), grid.actions());
        let hover = p.hover_w() * step_s;
        let horizontal_j = p.power_w(speed_mps) * step_s;
        let gap = |l: usize| grid.heights_m[l + 1] - grid.heights_m[l];
        let (up, down) =
            ((0..actions).find(|&a| grid.move_of(a).dl > 0), (0..actions).find(|&a| grid.move_of(a).dl < 0));
        let mut move_j = vec![0.0; levels * actions];
        for l in 0..levels {
            for a in 0..actions {
                let mv = grid.move_of(a);
                move_j[l * actions + a] = match (mv.dl, mv.cells) {
                    (1, _) if l + 1 < levels => p.climb_j(gap(l), step_s),
                    (-1, _) if l > 0 => p.descent_j(gap(l - 1), step_s),
                    (_, 0) => hover,
                    (_, k) => p.power_w(k as f64 * speed_mps) * step_s,
                };
            }
        }
        let mut vertical_j = vec![0.0; levels * levels];
        for from in 0..levels {
            for to in 0..levels {
                vertical_j[from * levels + to] = if to > from {
                    (from..to).map(|l| move_j[l * actions + up.expect("levels climb")]).sum()
                } else {
                    (to + 1..=from).map(|l| move_j[l * actions + down.expect("levels descend")]).sum()
                };
            }
        }
        let same_cost = levels == 1 && grid.unit_moves();
        Self {
            move_j,
            actions,
            same_cost,
            horizontal_j,
            vertical_j,
            levels,
            battery_j: (battery_j > 0.0).then_some(battery_j),
        }
    }

    /// The energy of `action` made from `place`, J.
    #[inline]
    pub fn of_move(&self, grid: &Grid, place: usize, action: usize) -> f64 {
        self.move_j[grid.level(place) * self.actions + action]
    }

    /// The least energy that takes an ABS from `place` to `end` with the
    /// paper's moves (one speed of one cell a step), J: the horizontal moves
    /// and the direct climbs or descents (any other flight adds moves, each
    /// of positive energy). With several speeds the scenario's landing
    /// tables give it ([`crate::scenario::Reach`]).
    #[inline]
    pub fn to_land(&self, grid: &Grid, place: usize, end: usize) -> f64 {
        let (x, y) = grid.coords(place);
        let (ex, ey) = grid.coords(end);
        let flat = (x.abs_diff(ex) + y.abs_diff(ey)) as f64 * self.horizontal_j;
        if self.levels > 1 { flat + self.vertical_j[grid.level(place) * self.levels + grid.level(end)] } else { flat }
    }

    /// Whether the battery holds `joules` (within its relative slack;
    /// always without a battery).
    #[inline]
    pub fn holds(&self, joules: f64) -> bool {
        self.battery_j.is_none_or(|b| joules <= b * (1.0 + BATTERY_SLACK))
    }

    /// Whether a move of energy `move_j` from an ABS that has spent
    /// `spent_j`, reaching `next`, still leaves enough to land at `end`.
    #[inline]
    pub fn affords(&self, grid: &Grid, spent_j: f64, move_j: f64, next: usize, end: usize) -> bool {
        self.battery_j.is_none() || self.holds(spent_j + move_j + self.to_land(grid, next, end))
    }

    /// Whether the flight along `path` stays within the battery.
    pub fn fits(&self, grid: &Grid, path: &[usize]) -> bool {
        self.battery_j.is_none() || self.holds(of_path(self, grid, path))
    }

    /// Whether every move costs the same (one level, one speed, no hover):
    /// the energy spent is then the moves made times
    /// [`FlightEnergy::horizontal_j`], and a battery is a deadline (see
    /// [`FlightEnergy::battery_steps`]).
    pub fn uniform(&self) -> bool {
        self.same_cost
    }

    /// With one level and a battery B: the most moves it pays for,
    /// floor(B (1 + slack) / (P(V) dt)). An ABS must then land by this step
    /// (each move costs P(V) dt, and a landing flight from any place needs
    /// its Manhattan distance in moves): the battery is exactly a deadline.
    pub fn battery_steps(&self) -> Option<usize> {
        let b = self.battery_j?;
        Some((b * (1.0 + BATTERY_SLACK) / self.horizontal_j).floor() as usize)
    }
}

/// The energy of a straight flight from `a` to `b` (positions [x, y, h],
/// m) in one step of `step_s` s, J (docs/model.md 12, flights off the
/// grid): level flight at the horizontal speed v = |b - a|_xy / dt, P(v) dt,
/// plus what a climb (or a descent) of |dh| adds to hovering through the
/// step. A grid move is one case: a horizontal move of k cells P(k V) dt,
/// hover P(0) dt, a level change the model's climb or descent, the same
/// bits as [`FlightEnergy::of_move`].
pub fn of_segment(p: &dyn EnergyModel, a: [f64; 3], b: [f64; 3], step_s: f64) -> f64 {
    let v = (b[0] - a[0]).hypot(b[1] - a[1]) / step_s;
    let dh = b[2] - a[2];
    let vertical = || if dh > 0.0 { p.climb_j(dh, step_s) } else { p.descent_j(-dh, step_s) };
    match (v == 0.0, dh == 0.0) {
        (_, true) => p.power_w(v) * step_s,
        (true, false) => vertical(),
        (false, false) => p.power_w(v) * step_s + (vertical() - p.hover_w() * step_s),
    }
}

/// The energy of a flight along `path` (the places from the start, one per
/// step, to the landing or the last step), J.
pub fn of_path(energy: &FlightEnergy, grid: &Grid, path: &[usize]) -> f64 {
    of_moves(energy, grid, path).sum()
}

/// The energy of each move of a flight along `path`, J (as [`of_path`]).
pub fn of_moves<'a>(energy: &'a FlightEnergy, grid: &'a Grid, path: &'a [usize]) -> impl Iterator<Item = f64> + 'a {
    path.windows(2).map(|w| grid.action_between(w[0], w[1]).map_or(0.0, |a| energy.of_move(grid, w[0], a)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::rotary_wing::tests::paper;
    use crate::geometry::Action;

    #[test]
    fn moves_cost_their_power_over_the_step_and_climbs_their_work() {
        let p = paper();
        let grid = Grid::new(4, 0.0, 400.0, 0.0, 400.0).with_levels(vec![50.0, 100.0, 200.0]);
        let e = FlightEnergy::new(&p, &grid, 10.0, 10.0, 0.0);
        let hover = p.hover_w() * 10.0;
        assert_eq!(e.horizontal_j, p.power_w(10.0) * 10.0);
        let low = grid.cell(1, 1);
        let mid = grid.place(low, 1);
        assert_eq!(e.of_move(&grid, low, Action::Up as usize), hover + 20.0 * 50.0);
        assert_eq!(e.of_move(&grid, mid, Action::Up as usize), hover + 20.0 * 100.0);
        assert_eq!(e.of_move(&grid, mid, Action::Down as usize), hover);
        // The cheapest landing: 2 + 2 moves across, two levels down.
        let end = grid.cell(3, 3);
        assert!((e.to_land(&grid, grid.place(low, 2), end) - (4.0 * e.horizontal_j + 2.0 * hover)).abs() < 1e-9);
        assert!(
            (e.to_land(&grid, low, grid.place(end, 2)) - (4.0 * e.horizontal_j + 2.0 * hover + 3000.0)).abs() < 1e-9
        );
        // A path's energy is its moves'.
        let path = [low, grid.cell(2, 1), grid.place(grid.cell(2, 1), 1), grid.place(grid.cell(2, 2), 1)];
        let want = 2.0 * e.horizontal_j + hover + 1000.0;
        assert!((of_path(&e, &grid, &path) - want).abs() < 1e-9);
        assert_eq!(e.battery_j, None);
    }

    #[test]
    fn one_level_makes_the_battery_a_deadline() {
        let p = paper();
        let grid = Grid::new(30, 0.0, 3000.0, 0.0, 3000.0);
        let e = FlightEnergy::new(&p, &grid, 10.0, 10.0, 60.0 * p.power_w(10.0) * 10.0);
        assert!(e.uniform());
        assert_eq!(e.battery_steps(), Some(60));
        // docs/model.md 12 and configs/battery.toml: 1,260 J a move at the
        // paper's 10 m/s and 10 s steps; 90 kJ pays for 71 moves.
        assert_eq!(e.horizontal_j.round(), 1260.0);
        assert_eq!(FlightEnergy::new(&p, &grid, 10.0, 10.0, 90_000.0).battery_steps(), Some(71));
        // At step t (1-based) with t - 1 moves spent, a move to a place d moves
        // from the end is affordable exactly when t + d <= 60.
        let end = grid.cell(29, 29);
        for t in 1..=70usize {
            for d in 0..=58usize {
                let next = grid.cell(29 - d.min(29), 29 - d.saturating_sub(29));
                let spent: f64 = (0..t - 1).map(|_| e.horizontal_j).sum();
                assert_eq!(e.affords(&grid, spent, e.horizontal_j, next, end), t + d <= 60, "t {t} d {d}");
            }
        }
    }
}
