//! The grid (docs/model.md 1-2): cells, their centres, the four moves and the
//! Manhattan distance in cells.
//!
//! A state is a cell `c = iy * M + ix`. Its position is the cell **centre**,
//! x = x_min + (ix + 0.5) dx (the paper's text says centre; its formula gives
//! the corner). A position snaps to the cell that holds it (floor; the upper
//! edge belongs to the last cell).

use serde::{Deserialize, Serialize};

/// One of the four moves (docs/model.md 2). The discriminant is the action index
/// used by the Q-tables.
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
}

impl Action {
    /// All four, in index order.
    pub const ALL: [Action; 4] = [Action::Right, Action::Left, Action::Forward, Action::Backward];

    /// The action with index `i` (0..4).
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
        }
    }
}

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
        (0..4).filter(move |&a| self.contains(a))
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
}

impl Grid {
    /// The grid of M x M cells over `[x_min, x_max] x [y_min, y_max]`.
    pub fn new(m: usize, x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Self {
        Self { m, x_min, y_min, dx: (x_max - x_min) / m as f64, dy: (y_max - y_min) / m as f64 }
    }

    /// Number of cells, M^2.
    #[inline]
    pub fn cells(&self) -> usize {
        self.m * self.m
    }

    /// The cell index of (ix, iy).
    #[inline]
    pub fn cell(&self, ix: usize, iy: usize) -> usize {
        iy * self.m + ix
    }

    /// The (ix, iy) of a cell.
    #[inline]
    pub fn coords(&self, cell: usize) -> (usize, usize) {
        (cell % self.m, cell / self.m)
    }

    /// The centre of a cell, metres.
    #[inline]
    pub fn centre(&self, cell: usize) -> [f64; 2] {
        let (ix, iy) = self.coords(cell);
        [self.x_min + (ix as f64 + 0.5) * self.dx, self.y_min + (iy as f64 + 0.5) * self.dy]
    }

    /// The cell that holds a position inside the area (floor; the upper edge
    /// belongs to the last cell).
    pub fn snap(&self, pos: [f64; 2]) -> usize {
        let ix = (((pos[0] - self.x_min) / self.dx).floor().max(0.0) as usize).min(self.m - 1);
        let iy = (((pos[1] - self.y_min) / self.dy).floor().max(0.0) as usize).min(self.m - 1);
        self.cell(ix, iy)
    }

    /// Manhattan distance between two cells, in cells.
    #[inline]
    pub fn manhattan(&self, a: usize, b: usize) -> usize {
        let (ax, ay) = self.coords(a);
        let (bx, by) = self.coords(b);
        ax.abs_diff(bx) + ay.abs_diff(by)
    }

    /// The cell reached by `action`, or `None` if it leaves the grid.
    #[inline]
    pub fn step(&self, cell: usize, action: Action) -> Option<usize> {
        let (ix, iy) = self.coords(cell);
        let (ddx, ddy) = action.delta();
        let nx = ix as i64 + ddx;
        let ny = iy as i64 + ddy;
        let m = self.m as i64;
        if nx < 0 || ny < 0 || nx >= m || ny >= m { None } else { Some(self.cell(nx as usize, ny as usize)) }
    }

    /// The moves that stay inside the grid.
    #[inline]
    pub fn inside_mask(&self, cell: usize) -> ActionMask {
        let (ix, iy) = self.coords(cell);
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
        mask
    }

    /// Squared Euclidean distance between the centres of two cells, metres^2.
    #[inline]
    pub fn distance2_m(&self, a: usize, b: usize) -> f64 {
        let pa = self.centre(a);
        let pb = self.centre(b);
        (pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2)
    }

    /// Squared distance between two cells in cell units, di^2 + dj^2.
    #[inline]
    pub fn distance2_cells(&self, a: usize, b: usize) -> f64 {
        let (ax, ay) = self.coords(a);
        let (bx, by) = self.coords(b);
        let di = ax.abs_diff(bx) as f64;
        let dj = ay.abs_diff(by) as f64;
        di * di + dj * dj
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
