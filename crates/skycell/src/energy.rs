//! Propulsion energy of a rotary-wing ABS (docs/model.md 12).
//!
//! Level flight at speed V takes the power of Zeng, Xu and Zhang, "Energy
//! minimization for wireless communication with rotary-wing UAV", IEEE TWC
//! 18(4), 2019, eq. (12):
//!
//! P(V) = P0 (1 + 3 V^2 / U_tip^2)
//!      + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2)
//!      + (1/2) d0 rho s A V^3,
//!
//! with P0 = (delta / 8) rho s A Omega^3 R^3 (blade profile power),
//! Pi = (1 + k) W^(3/2) / sqrt(2 rho A) (induced power in hover) and
//! v0 = sqrt(W / (2 rho A)) (mean rotor induced velocity in hover). With
//! that paper's Table I values (the `[energy]` defaults) P(0) = 168.5 W,
//! the least power is 126 W near 10.2 m/s and the most distance per joule
//! is near 18.3 m/s.
//!
//! A step lasts dt. A horizontal move flies one cell at `[abs] speed_mps`
//! for the whole step: P(V) dt. A vertical move climbs or descends one level
//! gap dh at `[abs] climb_mps` and hovers for the rest of the step. Climbing
//! at a slow vertical speed v_z takes about P(0) + W v_z (the hover power plus
//! the work against gravity), so a move up costs P(0) dt + W dh whatever
//! v_z; a move down costs P(0) dt (the rotors still carry the weight; no
//! energy is recovered: a bound from above on descent). A landed ABS spends
//! nothing.

use crate::config::EnergyConfig;
use crate::geometry::{Action, Grid, MAX_ACTIONS};

/// The rotary-wing power model of eq. (12), its constants computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Propulsion {
    /// Blade profile power in hover P0, W.
    pub p0_w: f64,
    /// Induced power in hover Pi, W.
    pub pi_w: f64,
    /// Mean rotor induced velocity in hover v0, m/s.
    pub v0_mps: f64,
    /// Tip speed U_tip, m/s.
    pub tip_speed_mps: f64,
    /// (1/2) d0 rho s A, the parasite power's factor of V^3, W s^3/m^3.
    pub parasite_w_s3_m3: f64,
    /// Weight W, N.
    pub weight_n: f64,
}

impl Propulsion {
    /// The model of `[energy]`.
    pub fn new(e: &EnergyConfig) -> Self {
        let (rho, s, a) = (e.air_density_kg_m3, e.rotor_solidity, e.rotor_area_m2);
        Self {
            p0_w: e.profile_drag / 8.0 * rho * s * a * e.blade_speed_rad_s.powi(3) * e.rotor_radius_m.powi(3),
            pi_w: (1.0 + e.induced_correction) * e.weight_n.powf(1.5) / (2.0 * rho * a).sqrt(),
            v0_mps: (e.weight_n / (2.0 * rho * a)).sqrt(),
            tip_speed_mps: e.tip_speed_mps,
            parasite_w_s3_m3: 0.5 * e.fuselage_drag_ratio * rho * s * a,
            weight_n: e.weight_n,
        }
    }

    /// P(V), W: the power of level flight at speed `v` m/s (eq. 12).
    pub fn power_w(&self, v: f64) -> f64 {
        let v2 = v * v;
        let w2 = self.v0_mps * self.v0_mps;
        let blade = self.p0_w * (1.0 + 3.0 * v2 / (self.tip_speed_mps * self.tip_speed_mps));
        let induced = self.pi_w * ((1.0 + v2 * v2 / (4.0 * w2 * w2)).sqrt() - v2 / (2.0 * w2)).sqrt();
        blade + induced + self.parasite_w_s3_m3 * v2 * v
    }

    /// P(0) = P0 + Pi, W: hovering.
    pub fn hover_w(&self) -> f64 {
        self.power_w(0.0)
    }

    /// The speed of least power (the endurance speed), m/s, in (0, 60].
    pub fn min_power_speed(&self) -> f64 {
        golden_min(|v| self.power_w(v), 0.0, 60.0)
    }

    /// The speed of most distance per joule (least P(V) / V: the maximum-range
    /// speed), m/s, in (0, 60].
    pub fn max_range_speed(&self) -> f64 {
        golden_min(|v| self.power_w(v) / v, 0.1, 60.0)
    }
}

/// The minimiser of a unimodal `f` on [lo, hi] by golden-section search, to
/// 1e-9 m/s.
fn golden_min(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut fa, mut fb) = (f(a), f(b));
    while hi - lo > 1e-9 {
        if fa < fb {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - r * (hi - lo);
            fa = f(a);
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + r * (hi - lo);
            fb = f(b);
        }
    }
    (lo + hi) / 2.0
}

/// The energy of every move of one step, J, and of the cheapest landing.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightEnergy {
    /// Energy of action a made from level l: `move_j[l * MAX_ACTIONS + a]`.
    pub move_j: Vec<f64>,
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
    pub fn new(p: &Propulsion, grid: &Grid, speed_mps: f64, step_s: f64, battery_j: f64) -> Self {
        let levels = grid.levels();
        let hover = p.hover_w() * step_s;
        let horizontal_j = p.power_w(speed_mps) * step_s;
        let gap = |l: usize| grid.heights_m[l + 1] - grid.heights_m[l];
        let mut move_j = vec![0.0; levels * MAX_ACTIONS];
        for l in 0..levels {
            for a in Action::ALL {
                move_j[l * MAX_ACTIONS + a as usize] = match a {
                    Action::Up if l + 1 < levels => hover + p.weight_n * gap(l),
                    Action::Up | Action::Down => hover,
                    _ => horizontal_j,
                };
            }
        }
        let mut vertical_j = vec![0.0; levels * levels];
        for from in 0..levels {
            for to in 0..levels {
                vertical_j[from * levels + to] = if to > from {
                    (from..to).map(|l| move_j[l * MAX_ACTIONS + Action::Up as usize]).sum()
                } else {
                    (to + 1..=from).map(|l| move_j[l * MAX_ACTIONS + Action::Down as usize]).sum()
                };
            }
        }
        Self { move_j, horizontal_j, vertical_j, levels, battery_j: (battery_j > 0.0).then_some(battery_j) }
    }

    /// The energy of `action` made from `place`, J.
    #[inline]
    pub fn of_move(&self, grid: &Grid, place: usize, action: usize) -> f64 {
        self.move_j[grid.level(place) * MAX_ACTIONS + action]
    }

    /// The least energy that takes an ABS from `place` to `end`, J: the
    /// horizontal moves and the direct climbs or descents (any other flight
    /// adds moves, each of positive energy).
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

    /// Whether every move costs the same (one level): the energy spent is
    /// then the moves made times [`FlightEnergy::horizontal_j`], and a
    /// battery is a deadline (see [`FlightEnergy::battery_steps`]).
    pub fn uniform(&self) -> bool {
        self.levels == 1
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

    fn paper() -> Propulsion {
        Propulsion::new(&EnergyConfig::default())
    }

    /// The formula of eq. (12) written out again from the paper's symbols.
    fn eq12(v: f64) -> f64 {
        let (w, rho, r, a, omega, u_tip, s, d0, k, delta) =
            (20.0f64, 1.225f64, 0.4f64, 0.503f64, 300.0f64, 120.0f64, 0.05f64, 0.6f64, 0.1f64, 0.012f64);
        let p0 = delta / 8.0 * rho * s * a * omega.powi(3) * r.powi(3);
        let pi = (1.0 + k) * w.powf(1.5) / (2.0 * rho * a).sqrt();
        let v0 = (w / (2.0 * rho * a)).sqrt();
        p0 * (1.0 + 3.0 * v * v / (u_tip * u_tip))
            + pi * ((1.0 + v.powi(4) / (4.0 * v0.powi(4))).sqrt() - v * v / (2.0 * v0 * v0)).sqrt()
            + 0.5 * d0 * rho * s * a * v.powi(3)
    }

    #[test]
    fn the_papers_known_points() {
        let p = paper();
        // Zeng, Xu and Zhang 2019, Fig. 2 and Section II: hover 168.5 W;
        // least power about 126 W near 10.2 m/s; maximum range near 18.3 m/s.
        assert!((p.hover_w() - 168.5).abs() / 168.5 < 0.01, "{}", p.hover_w());
        assert!((p.p0_w - 79.86).abs() < 0.01 && (p.pi_w - 88.63).abs() < 0.01, "{} {}", p.p0_w, p.pi_w);
        assert!((p.v0_mps - 4.03).abs() < 0.005, "{}", p.v0_mps);
        let v_me = p.min_power_speed();
        assert!((v_me - 10.2).abs() / 10.2 < 0.01, "{v_me}");
        assert!((p.power_w(v_me) - 126.0).abs() / 126.0 < 0.01, "{}", p.power_w(v_me));
        let v_mr = p.max_range_speed();
        assert!((v_mr - 18.3).abs() / 18.3 < 0.01, "{v_mr}");
        for v in [0.0, 1.0, 5.0, 10.0, 18.3, 30.0] {
            assert!((p.power_w(v) - eq12(v)).abs() < 1e-9 * eq12(v), "P({v})");
        }
        // The stationary points by bisection on a finite difference, apart
        // from the golden section.
        let slope = |f: &dyn Fn(f64) -> f64, v: f64| f(v + 1e-6) - f(v - 1e-6);
        let root = |f: &dyn Fn(f64) -> f64| {
            let (mut lo, mut hi) = (1.0, 40.0);
            for _ in 0..60 {
                let mid = (lo + hi) / 2.0;
                if slope(f, mid) < 0.0 { lo = mid } else { hi = mid }
            }
            lo
        };
        assert!((root(&eq12) - v_me).abs() < 1e-3);
        assert!((root(&|v| eq12(v) / v) - v_mr).abs() < 1e-3);
    }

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
