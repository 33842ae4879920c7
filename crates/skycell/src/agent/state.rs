//! `[learning] state`: what a row of an ABS's Q-table stands for. Each kind
//! needs only what the ABS itself knows online (its cell; its own clock;
//! where the users it serves are now).

use serde::{Deserialize, Serialize};

/// The state of an ABS's learner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StateKind {
    /// Its cell only (the paper): M^2 states.
    Cell,
    /// Its cell and the steps done (so it knows the steps left, natural
    /// under the deadline): M^2 (T + 1) states. Needs only the ABS's own
    /// clock.
    CellTime,
    /// What it sees of the users it serves now ([`Sight`]), not its cell:
    /// 17 states, the same in every cell, so what it learns on one day's
    /// traffic carries over to the next. Needs the served users' positions
    /// now (positioning reports), nothing of the future.
    Sight,
}

/// What ABS j observes online at a step: its own position and the users'
/// positions now, and which of them it serves (the association of the last
/// step; at t = 0 the scenario's).
#[derive(Debug, Clone, Copy)]
pub struct Seen<'a> {
    /// The centre of the ABS's cell, metres.
    pub at: [f64; 2],
    /// Half the sides of a cell, metres.
    pub half: [f64; 2],
    /// Every user's position now, metres.
    pub users: &'a [[f64; 2]],
    /// The indices of the users it serves.
    pub served: &'a [usize],
}

impl Seen<'_> {
    /// Nothing observed (no user served).
    pub const NOTHING: Seen<'static> = Seen { at: [0.0; 2], half: [0.0; 2], users: &[], served: &[] };
}

/// What an ABS sees of its users ([`StateKind::Sight`]), one of 17:
/// - 1..=8: the sector (east, north-east, north, north-west, west,
///   south-west, south, south-east; 45 degrees each, centred on those
///   directions) that holds the most of its served users within
///   `[learning] sight_radius_m` of its cell's centre, leaving out those in
///   its own cell (ties: the first sector in that order);
/// - 9..=16: with none of them there, the sector of the centroid of all the
///   users it serves;
/// - 0: no user served, or that centroid inside its own cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Sight(pub u8);

impl Sight {
    /// Nothing to go to.
    pub const NONE: Sight = Sight(0);
    /// The number of sights.
    pub const COUNT: usize = 17;

    /// The sight of `seen` with users counted within `radius_m`.
    pub fn of(seen: &Seen, radius_m: f64) -> Sight {
        let (c, half) = (seen.at, seen.half);
        let inside = |dx: f64, dy: f64| dx.abs() <= half[0] && dy.abs() <= half[1];
        let mut count = [0u32; 8];
        let mut sum = [0.0; 2];
        for &u in seen.served {
            let p = seen.users[u];
            let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
            if dx * dx + dy * dy <= radius_m * radius_m && !inside(dx, dy) {
                count[octant(dx, dy) as usize] += 1;
            }
            sum[0] += p[0];
            sum[1] += p[1];
        }
        let best = (0..8).fold(0, |b, i| if count[i] > count[b] { i } else { b });
        if count[best] > 0 {
            return Sight(1 + best as u8);
        }
        if seen.served.is_empty() {
            return Sight::NONE;
        }
        let n = seen.served.len() as f64;
        let (dx, dy) = (sum[0] / n - c[0], sum[1] / n - c[1]);
        if inside(dx, dy) { Sight::NONE } else { Sight(9 + octant(dx, dy)) }
    }
}

/// The sector (0 = east, counter-clockwise, 45 degrees each, centred on its
/// direction) of a non-zero vector, by comparisons with tan(22.5 degrees).
fn octant(dx: f64, dy: f64) -> u8 {
    const TAN_22_5: f64 = std::f64::consts::SQRT_2 - 1.0;
    let (ax, ay) = (dx.abs(), dy.abs());
    if ay <= TAN_22_5 * ax {
        return if dx > 0.0 { 0 } else { 4 };
    }
    if ax <= TAN_22_5 * ay {
        return if dy > 0.0 { 2 } else { 6 };
    }
    match (dx > 0.0, dy > 0.0) {
        (true, true) => 1,
        (false, true) => 3,
        (false, false) => 5,
        (true, false) => 7,
    }
}

/// What a Q-table row stands for: `[learning] state`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSpace {
    /// Cell only, cell and steps done, or sight.
    pub kind: StateKind,
    /// Number of cells, M^2.
    pub cells: usize,
    /// The flight window T.
    pub steps: usize,
    /// `[learning] sight_radius_m` (read by `sight` only).
    pub sight_radius_m: f64,
}

impl StateSpace {
    /// Number of states (saturating: a config that overflows is refused by
    /// validation).
    pub fn count(&self) -> usize {
        match self.kind {
            StateKind::Cell => self.cells,
            StateKind::CellTime => self.cells.saturating_mul(self.steps.saturating_add(1)),
            StateKind::Sight => Sight::COUNT,
        }
    }

    /// Whether the state reads what the ABS sees of its users.
    #[inline]
    pub fn sees(&self) -> bool {
        self.kind == StateKind::Sight
    }

    /// The state of an ABS at `cell` after `done` steps (0..=T), seeing
    /// `seen` (read only by `sight`).
    #[inline]
    pub fn index(&self, cell: usize, done: usize, seen: &Seen) -> usize {
        match self.kind {
            StateKind::Cell => cell,
            StateKind::CellTime => done.min(self.steps) * self.cells + cell,
            StateKind::Sight => Sight::of(seen, self.sight_radius_m).0 as usize,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::unit_f64;

    /// The sector by the angle, computed with atan2 (independent of the
    /// comparisons above).
    fn by_angle(dx: f64, dy: f64) -> u8 {
        let a = dy.atan2(dx).to_degrees().rem_euclid(360.0);
        (((a + 22.5) / 45.0).floor() as u8) % 8
    }

    #[test]
    fn the_sector_agrees_with_the_angle_away_from_the_borders() {
        let mut rng = crate::rng::stream_rng(3, crate::rng::Stream::Users, &[]);
        for _ in 0..10_000 {
            let (dx, dy) = (2.0 * unit_f64(&mut rng) - 1.0, 2.0 * unit_f64(&mut rng) - 1.0);
            let a = dy.atan2(dx).to_degrees().rem_euclid(45.0);
            if (a - 22.5).abs() < 1e-6 {
                continue;
            }
            assert_eq!(octant(dx, dy), by_angle(dx, dy), "({dx}, {dy})");
        }
    }

    fn seen<'a>(users: &'a [[f64; 2]], served: &'a [usize]) -> Seen<'a> {
        Seen { at: [150.0, 150.0], half: [50.0, 50.0], users, served }
    }

    #[test]
    fn the_sight_of_a_few_layouts_by_hand() {
        let users =
            [[450.0, 150.0], [150.0, 450.0], [160.0, 140.0], [-150.0, -150.0], [150.0, 1150.0], [1150.0, 1150.0]];
        let s = |served: &[usize]| Sight::of(&seen(&users, served), 500.0);
        assert_eq!(s(&[]), Sight::NONE, "no user");
        assert_eq!(s(&[2]), Sight::NONE, "the only user in the cell");
        assert_eq!(s(&[0]), Sight(1), "east, 300 m");
        assert_eq!(s(&[1]), Sight(3), "north, 300 m");
        assert_eq!(s(&[3]), Sight(6), "south-west, 424 m");
        // East and north hold one each: the first sector, east.
        assert_eq!(s(&[1, 0]), Sight(1));
        // North holds two within 500 m? The second is 1000 m away: not
        // counted, so one north against one east, east first.
        assert_eq!(s(&[0, 1, 4]), Sight(1));
        assert_eq!(s(&[1, 1, 0]), Sight(3), "two north beat one east");
        // None within 500 m: the centroid of (150, 1150) and (1150, 1150) is
        // (650, 1150): 500 m east and 1000 m north of the cell's centre, at 63
        // degrees, in the north-east sector.
        assert_eq!(s(&[4, 5]), Sight(9 + 1));
        assert_eq!(s(&[5]), Sight(9 + 1), "north-east, far");
        // The user in the cell is left out of the count, not of the centroid.
        assert_eq!(s(&[2, 4]), Sight(9 + 2));
        assert!((0..=16).contains(&s(&[0, 1, 2, 3, 4, 5]).0));
    }

    #[test]
    fn the_sight_state_ignores_the_cell_and_the_clock() {
        let s = StateSpace { kind: StateKind::Sight, cells: 4, steps: 3, sight_radius_m: 500.0 };
        assert_eq!(s.count(), 17);
        let users = [[450.0, 150.0]];
        let v = seen(&users, &[0]);
        assert_eq!(s.index(0, 0, &v), 1);
        assert_eq!(s.index(3, 2, &v), 1);
        let far = StateSpace { sight_radius_m: 100.0, ..s };
        assert_eq!(far.index(0, 0, &v), 9, "beyond the radius: the centroid's sector");
    }
}
