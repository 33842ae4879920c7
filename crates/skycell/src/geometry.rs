//! The grid (docs/model.md 1-2): cells, their centres, the moves and the
//! Manhattan distance in moves.
//!
//! A column is a cell `c = iy * M + ix` of the M x M grid. Its position is the
//! cell **centre**, x = x_min + (ix + 0.5) dx (the paper's text says centre;
//! its formula gives the corner). A position snaps to the cell that holds it
//! (floor; the upper edge belongs to the last cell).
//!
//! With several altitude levels (`[abs] altitudes_m`), a place is a cell at a
//! level, `p = level * M^2 + c`, and the moves are the four horizontal ones
//! plus up and down. With one level (the paper) a place is its cell and there
//! are four moves: every index below is the 2D one.

use serde::{Deserialize, Serialize};

/// One of the moves (docs/model.md 2): four horizontal ones, and up and down
/// when there are several altitude levels. The discriminant is the action
/// index used by the Q-tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Action {
    /// +x.
    Right = 0,
    /// -x.
    Left = 1,
    /// +y.
    Forward = 2,
    /// -y.
    Backward = 3,
    /// One altitude level up (only with several levels).
    Up = 4,
    /// One altitude level down (only with several levels).
    Down = 5,
}

impl Action {
    /// All six, in index order (the first four are the horizontal moves).
    pub const ALL: [Action; 6] =
        [Action::Right, Action::Left, Action::Forward, Action::Backward, Action::Up, Action::Down];

    /// The action with index `i` (0..6).
    pub fn from_index(i: usize) -> Action {
        Self::ALL[i]
    }

    /// The change of (ix, iy).
    pub fn delta(self) -> (i64, i64) {
        match self {
            Action::Right => (1, 0),
            Action::Left => (-1, 0),
            Action::Forward => (0, 1),
            Action::Backward => (0, -1),
            Action::Up | Action::Down => (0, 0),
        }
    }

    /// The change of level.
    pub fn climb(self) -> i64 {
        match self {
            Action::Up => 1,
            Action::Down => -1,
            _ => 0,
        }
    }
}

/// The most actions a place can have (four moves, up, down).
pub const MAX_ACTIONS: usize = 6;

/// A set of allowed actions, one bit per action index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActionMask(pub u8);

impl ActionMask {
    /// No action allowed.
    pub const NONE: ActionMask = ActionMask(0);

    /// Whether action index `a` is allowed.
    #[inline]
    pub fn contains(self, a: usize) -> bool {
        self.0 & (1 << a) != 0
    }

    /// Adds action index `a`.
    #[inline]
    pub fn insert(&mut self, a: usize) {
        self.0 |= 1 << a;
    }

    /// Number of allowed actions.
    #[inline]
    pub fn count(self) -> u32 {
        self.0.count_ones()
    }

    /// Whether no action is allowed.
    #[inline]
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The allowed action indices, ascending.
    pub fn iter(self) -> impl Iterator<Item = usize> {
        (0..MAX_ACTIONS).filter(move |&a| self.contains(a))
    }

    /// The `i`-th allowed action index (0-based, ascending).
    #[inline]
    pub fn nth(self, i: usize) -> usize {
        let mut bits = self.0;
        for _ in 0..i {
            bits &= bits - 1;
        }
        bits.trailing_zeros() as usize
    }
}

/// The M x M grid over the area.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Cells per side, M.
    pub m: usize,
    /// West edge, metres.
    pub x_min: f64,
    /// South edge, metres.
    pub y_min: f64,
    /// Cell width, metres.
    pub dx: f64,
    /// Cell height, metres.
    pub dy: f64,
    /// The altitude levels, metres, ascending (one: the paper's 2D flight).
    pub heights_m: Vec<f64>,
}

impl Grid {
    /// The grid of M x M cells over `[x_min, x_max] x [y_min, y_max]`, at
    /// one level of height 0 (see [`Grid::with_levels`]).
    pub fn new(m: usize, x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Self {
        Self { m, x_min, y_min, dx: (x_max - x_min) / m as f64, dy: (y_max - y_min) / m as f64, heights_m: vec![0.0] }
    }

    /// This grid at the altitude levels `heights_m` (ascending, at least one).
    pub fn with_levels(mut self, heights_m: Vec<f64>) -> Self {
        assert!(!heights_m.is_empty(), "a grid has at least one level");
        self.heights_m = heights_m;
        self
    }

    /// Number of cells of one level, M^2.
    #[inline]
    pub fn cells(&self) -> usize {
        self.m * self.m
    }

    /// Number of altitude levels, L.
    #[inline]
    pub fn levels(&self) -> usize {
        self.heights_m.len()
    }

    /// Number of places (cell, level), M^2 L: the states of a flight.
    #[inline]
    pub fn places(&self) -> usize {
        self.cells() * self.levels()
    }

    /// Number of actions: 4, or 6 with several levels.
    #[inline]
    pub fn actions(&self) -> usize {
        if self.levels() > 1 { MAX_ACTIONS } else { 4 }
    }

    /// The cell index of (ix, iy) (a place at the lowest level).
    #[inline]
    pub fn cell(&self, ix: usize, iy: usize) -> usize {
        iy * self.m + ix
    }

    /// The place of `cell` at `level`.
    #[inline]
    pub fn place(&self, cell: usize, level: usize) -> usize {
        level * self.cells() + cell
    }

    /// The cell (column) of a place.
    #[inline]
    pub fn column(&self, place: usize) -> usize {
        place % self.cells()
    }

    /// The level of a place.
    #[inline]
    pub fn level(&self, place: usize) -> usize {
        if self.levels() > 1 { place / self.cells() } else { 0 }
    }

    /// The level whose height is `h_m` exactly, if any.
    pub fn level_at(&self, h_m: f64) -> Option<usize> {
        self.heights_m.iter().position(|&x| x == h_m)
    }

    /// The height of a place, metres.
    #[inline]
    pub fn height_m(&self, place: usize) -> f64 {
        self.heights_m[self.level(place)]
    }

    /// The (ix, iy) of a place's cell.
    #[inline]
    pub fn coords(&self, place: usize) -> (usize, usize) {
        let cell = if self.levels() > 1 { self.column(place) } else { place };
        (cell % self.m, cell / self.m)
    }

    /// The centre of a place's cell, metres.
    #[inline]
    pub fn centre(&self, place: usize) -> [f64; 2] {
        let (ix, iy) = self.coords(place);
        [self.x_min + (ix as f64 + 0.5) * self.dx, self.y_min + (iy as f64 + 0.5) * self.dy]
    }

    /// The cell that holds a position inside the area (floor; the upper edge
    /// belongs to the last cell).
    pub fn snap(&self, pos: [f64; 2]) -> usize {
        let ix = (((pos[0] - self.x_min) / self.dx).floor().max(0.0) as usize).min(self.m - 1);
        let iy = (((pos[1] - self.y_min) / self.dy).floor().max(0.0) as usize).min(self.m - 1);
        self.cell(ix, iy)
    }

    /// Manhattan distance between two places, in moves (cells plus levels).
    #[inline]
    pub fn manhattan(&self, a: usize, b: usize) -> usize {
        let (ax, ay) = self.coords(a);
        let (bx, by) = self.coords(b);
        ax.abs_diff(bx) + ay.abs_diff(by) + self.level(a).abs_diff(self.level(b))
    }

    /// The place reached by `action`, or `None` if it leaves the grid (or
    /// the levels).
    #[inline]
    pub fn step(&self, place: usize, action: Action) -> Option<usize> {
        let (ix, iy) = self.coords(place);
        let (ddx, ddy) = action.delta();
        let nx = ix as i64 + ddx;
        let ny = iy as i64 + ddy;
        let nl = self.level(place) as i64 + action.climb();
        let m = self.m as i64;
        if nx < 0 || ny < 0 || nx >= m || ny >= m || nl < 0 || nl >= self.levels() as i64 {
            None
        } else {
            Some(self.place(self.cell(nx as usize, ny as usize), nl as usize))
        }
    }

    /// The action index from `a` to the neighbouring place `b`, if one move
    /// leads there.
    pub fn action_between(&self, a: usize, b: usize) -> Option<usize> {
        Action::ALL.iter().find(|&&act| self.step(a, act) == Some(b)).map(|&act| act as usize)
    }

    /// The moves that stay inside the grid and the levels.
    #[inline]
    pub fn inside_mask(&self, place: usize) -> ActionMask {
        let (ix, iy) = self.coords(place);
        let mut mask = ActionMask::NONE;
        if ix + 1 < self.m {
            mask.insert(Action::Right as usize);
        }
        if ix > 0 {
            mask.insert(Action::Left as usize);
        }
        if iy + 1 < self.m {
            mask.insert(Action::Forward as usize);
        }
        if iy > 0 {
            mask.insert(Action::Backward as usize);
        }
        if self.levels() > 1 {
            let l = self.level(place);
            if l + 1 < self.levels() {
                mask.insert(Action::Up as usize);
            }
            if l > 0 {
                mask.insert(Action::Down as usize);
            }
        }
        mask
    }

    /// Squared Euclidean distance between two places (their cells' centres
    /// at their heights), metres^2.
    #[inline]
    pub fn distance2_m(&self, a: usize, b: usize) -> f64 {
        let pa = self.centre(a);
        let pb = self.centre(b);
        let flat = (pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2);
        if self.levels() > 1 { flat + (self.height_m(a) - self.height_m(b)).powi(2) } else { flat }
    }

    /// Squared distance between two places in move units, di^2 + dj^2 (+
    /// dl^2, the levels apart, with several levels).
    #[inline]
    pub fn distance2_cells(&self, a: usize, b: usize) -> f64 {
        let (ax, ay) = self.coords(a);
        let (bx, by) = self.coords(b);
        let di = ax.abs_diff(bx) as f64;
        let dj = ay.abs_diff(by) as f64;
        let dl = self.level(a).abs_diff(self.level(b)) as f64;
        di * di + dj * dj + dl * dl
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Grid {
        Grid::new(30, 0.0, 3000.0, 0.0, 3000.0)
    }

    #[test]
    fn centres_and_snapping() {
        let g = paper();
        assert_eq!(g.snap([50.0, 50.0]), 0);
        assert_eq!(g.centre(0), [50.0, 50.0]);
        assert_eq!(g.snap([2950.0, 50.0]), 29);
        assert_eq!(g.snap([3000.0, 3000.0]), 899, "the upper edge belongs to the last cell");
        assert_eq!(g.snap([100.0, 0.0]), 1, "a cell edge belongs to the upper cell (floor)");
        assert_eq!(g.centre(g.cell(29, 29)), [2950.0, 2950.0]);
    }

    #[test]
    fn moves_stay_inside() {
        let g = paper();
        assert_eq!(g.step(0, Action::Left), None);
        assert_eq!(g.step(0, Action::Backward), None);
        assert_eq!(g.step(0, Action::Right), Some(1));
        assert_eq!(g.step(0, Action::Forward), Some(30));
        assert_eq!(g.inside_mask(0).count(), 2);
        assert_eq!(g.inside_mask(g.cell(5, 5)).count(), 4);
    }

    #[test]
    fn levels_add_up_and_down_and_count_in_the_distances() {
        let g = paper().with_levels(vec![50.0, 100.0, 150.0]);
        assert_eq!((g.places(), g.actions()), (2700, 6));
        let low = g.cell(5, 5);
        let mid = g.place(low, 1);
        assert_eq!(g.step(low, Action::Down), None);
        assert_eq!(g.step(low, Action::Up), Some(mid));
        assert_eq!(g.step(mid, Action::Right), Some(g.place(g.cell(6, 5), 1)));
        assert_eq!(g.step(g.place(low, 2), Action::Up), None);
        assert_eq!(g.inside_mask(low).count(), 5);
        assert_eq!(g.inside_mask(mid).count(), 6);
        assert_eq!(g.manhattan(0, g.place(g.cell(29, 29), 2)), 60);
        assert_eq!(g.distance2_cells(low, g.place(g.cell(8, 9), 2)), 9.0 + 16.0 + 4.0);
        assert!((g.distance2_m(low, g.place(low, 2)) - 100.0 * 100.0).abs() < 1e-9);
        assert_eq!((g.column(mid), g.level(mid), g.height_m(mid)), (low, 1, 100.0));
        assert_eq!(g.centre(mid), g.centre(low));
        // One level: places are cells and there are four moves.
        assert_eq!((paper().places(), paper().actions()), (900, 4));
    }

    #[test]
    fn mask_nth() {
        let m = ActionMask(0b1010);
        assert_eq!(m.nth(0), 1);
        assert_eq!(m.nth(1), 3);
    }

    #[test]
    fn distances() {
        let g = paper();
        assert_eq!(g.manhattan(0, g.cell(29, 29)), 58);
        assert_eq!(g.distance2_cells(0, g.cell(3, 4)), 25.0);
        assert!((g.distance2_m(0, g.cell(3, 4)) - 250_000.0).abs() < 1e-6);
    }
}
