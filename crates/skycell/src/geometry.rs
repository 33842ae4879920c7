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
//!
//! With several speeds (`[abs] speeds_mps`, [`Grid::with_speeds`]) a move
//! covers k cells in a step along one axis (k = 0: hover). The actions are
//! then the four horizontal moves at each moving speed, ascending (the first
//! speed keeps indices 0-3), up and down with several levels, and hover
//! last. During a step of k cells the ABS holds, at sub-instant i of the
//! step's K (K the largest k), the cell floor(i k / K) cells along its move
//! ([`Grid::held`]): with one speed K = 1 and only the step's end counts.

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

/// The most actions a place can have: the four horizontal moves at each of
/// at most three moving speeds, up, down and hover.
pub const MAX_ACTIONS: usize = 15;

/// The most moving speeds (`[abs] speeds_mps` without its 0).
pub const MAX_MOVING_SPEEDS: usize = 3;

/// One action's move: the change of (ix, iy, level) and the cells it covers
/// in a step along its axis (its speed in cells per step; 0: vertical or
/// hover).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Move {
    /// Change of ix.
    pub dx: i32,
    /// Change of iy.
    pub dy: i32,
    /// Change of level.
    pub dl: i32,
    /// Cells covered in the step (k; 0 for a vertical move or hover).
    pub cells: u32,
}

impl Move {
    /// Whether the ABS stays where it is (hover).
    #[inline]
    pub fn hovers(self) -> bool {
        self.dx == 0 && self.dy == 0 && self.dl == 0
    }
}

/// A set of allowed actions, one bit per action index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActionMask(pub u16);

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
        let mut bits = self.0;
        std::iter::from_fn(move || {
            (bits != 0).then(|| {
                let a = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                a
            })
        })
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
    /// Cells per step of each speed, ascending (0: hover); `[1]` by default.
    speeds: Vec<u32>,
    /// The actions' moves, in index order.
    moves: Vec<Move>,
    /// Whether the speeds are `[1]` (the paper's moves).
    unit: bool,
    /// The largest cells per step, K.
    big_k: u32,
}

impl Grid {
    /// The grid of M x M cells over `[x_min, x_max] x [y_min, y_max]`, at
    /// one level of height 0 (see [`Grid::with_levels`]).
    pub fn new(m: usize, x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Self {
        let (dx, dy) = ((x_max - x_min) / m as f64, (y_max - y_min) / m as f64);
        let speeds = vec![1];
        let mut g =
            Self { m, x_min, y_min, dx, dy, heights_m: vec![0.0], speeds, moves: Vec::new(), unit: true, big_k: 1 };
        g.moves = g.build_moves();
        g
    }

    /// This grid at the altitude levels `heights_m` (ascending, at least one).
    pub fn with_levels(mut self, heights_m: Vec<f64>) -> Self {
        assert!(!heights_m.is_empty(), "a grid has at least one level");
        self.heights_m = heights_m;
        self.moves = self.build_moves();
        self
    }

    /// This grid with the speeds `cells_per_step` (strictly ascending, 0 =
    /// hover first if present, at most [`MAX_MOVING_SPEEDS`] moving ones,
    /// each below M): see the module's text for the actions' order.
    pub fn with_speeds(mut self, cells_per_step: Vec<u32>) -> Self {
        assert!(cells_per_step.windows(2).all(|w| w[0] < w[1]), "speeds ascend");
        assert!(cells_per_step.iter().any(|&k| k > 0), "an ABS has a moving speed");
        assert!(cells_per_step.iter().filter(|&&k| k > 0).count() <= MAX_MOVING_SPEEDS);
        self.unit = cells_per_step == [1];
        self.big_k = *cells_per_step.last().expect("a speed");
        self.speeds = cells_per_step;
        self.moves = self.build_moves();
        self
    }

    /// The actions' moves in index order.
    fn build_moves(&self) -> Vec<Move> {
        let mut moves = Vec::new();
        for &k in self.speeds.iter().filter(|&&k| k > 0) {
            let k_i = k as i32;
            for (dx, dy) in [(k_i, 0), (-k_i, 0), (0, k_i), (0, -k_i)] {
                moves.push(Move { dx, dy, dl: 0, cells: k });
            }
        }
        if self.levels() > 1 {
            moves.push(Move { dx: 0, dy: 0, dl: 1, cells: 0 });
            moves.push(Move { dx: 0, dy: 0, dl: -1, cells: 0 });
        }
        if self.speeds[0] == 0 {
            moves.push(Move { dx: 0, dy: 0, dl: 0, cells: 0 });
        }
        moves
    }

    /// Whether the moves are the paper's (one speed of one cell per step, no
    /// hover): every move then changes the place by one, and the moves
    /// between places are their Manhattan distance.
    #[inline]
    pub fn unit_moves(&self) -> bool {
        self.unit
    }

    /// The largest cells per step, K (the sub-instants of a step).
    #[inline]
    pub fn sub_instants(&self) -> u32 {
        self.big_k
    }

    /// The move of action `a`.
    #[inline]
    pub fn move_of(&self, a: usize) -> Move {
        self.moves[a]
    }

    /// The action index of hover, if the speeds have one.
    pub fn hover_action(&self) -> Option<usize> {
        self.moves.iter().position(|m| m.hovers())
    }

    /// The name of action `a`: `right`, `left`, `forward`, `backward`, `up`,
    /// `down`, `hover`; a horizontal move with several moving speeds names
    /// its cells per step, as `right x2`.
    pub fn action_name(&self, a: usize) -> String {
        let m = self.moves[a];
        let base = match (m.dx.signum(), m.dy.signum(), m.dl) {
            (1, _, _) => "right",
            (-1, _, _) => "left",
            (_, 1, _) => "forward",
            (_, -1, _) => "backward",
            (_, _, 1) => "up",
            (_, _, -1) => "down",
            _ => "hover",
        };
        if m.cells > 0 && self.speeds.iter().filter(|&&k| k > 0).count() > 1 {
            format!("{base} x{}", m.cells)
        } else {
            base.to_string()
        }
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

    /// Number of actions: 4, or 6 with several levels (and 4 more per
    /// further moving speed, one more with hover).
    #[inline]
    pub fn actions(&self) -> usize {
        self.moves.len()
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

    /// A place's centre at its height, [x, y, h] m: where an ABS at that
    /// place flies.
    #[inline]
    pub fn position(&self, place: usize) -> [f64; 3] {
        let [x, y] = self.centre(place);
        [x, y, self.height_m(place)]
    }

    /// The place a position is exactly at (a cell's centre at one of the
    /// levels), if any.
    #[inline]
    pub fn place_at(&self, pos: [f64; 3]) -> Option<usize> {
        let level = self.level_at(pos[2])?;
        let p = self.place(self.snap([pos[0], pos[1]]), level);
        (self.centre(p) == [pos[0], pos[1]]).then_some(p)
    }

    /// The place nearest a position: the cell that holds it, at the level
    /// of the nearest height (the lower on a tie).
    pub fn nearest_place(&self, pos: [f64; 3]) -> usize {
        let level = (0..self.levels())
            .min_by(|&a, &b| (self.heights_m[a] - pos[2]).abs().total_cmp(&(self.heights_m[b] - pos[2]).abs()))
            .unwrap_or(0);
        self.place(self.snap([pos[0], pos[1]]), level)
    }

    /// The area's bounds, [x_min, x_max, y_min, y_max] m.
    pub fn bounds(&self) -> [f64; 4] {
        let side = self.m as f64;
        [self.x_min, self.x_min + side * self.dx, self.y_min, self.y_min + side * self.dy]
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

    /// The place reached by action `a`, or `None` if it leaves the grid (or
    /// the levels).
    #[inline]
    pub fn step(&self, place: usize, a: usize) -> Option<usize> {
        let mv = self.moves[a];
        let (ix, iy) = self.coords(place);
        let nx = ix as i64 + mv.dx as i64;
        let ny = iy as i64 + mv.dy as i64;
        let nl = self.level(place) as i64 + mv.dl as i64;
        let m = self.m as i64;
        if nx < 0 || ny < 0 || nx >= m || ny >= m || nl < 0 || nl >= self.levels() as i64 {
            None
        } else {
            Some(self.place(self.cell(nx as usize, ny as usize), nl as usize))
        }
    }

    /// The place held at sub-instant `i` (1..=K, [`Grid::sub_instants`]) of
    /// action `a` made from `place` (inside the grid): floor(i k / K) cells
    /// along the move; a vertical move changes level at i = K.
    #[inline]
    pub fn held(&self, place: usize, a: usize, i: u32) -> usize {
        let mv = self.moves[a];
        let big_k = self.sub_instants();
        if mv.cells == 0 {
            return if i >= big_k { self.step(place, a).expect("inside") } else { place };
        }
        let along = (i * mv.cells / big_k) as i64;
        let (ix, iy) = self.coords(place);
        let nx = ix as i64 + mv.dx.signum() as i64 * along;
        let ny = iy as i64 + mv.dy.signum() as i64 * along;
        self.place(self.cell(nx as usize, ny as usize), self.level(place))
    }

    /// Whether two ABSs at `p` and `q` can meet during a step: K > 1 and
    /// at most 2K moves apart (each covers at most K cells). Never with one
    /// speed.
    #[inline]
    pub fn may_cross(&self, p: usize, q: usize) -> bool {
        self.big_k > 1 && self.manhattan(p, q) <= 2 * self.big_k as usize
    }

    /// Whether two ABSs making actions `a` from `p` and `b` from `q` in one
    /// step hold the same place at a sub-instant before the step's end
    /// (never with one speed: K = 1; never beyond [`Grid::may_cross`]).
    #[inline]
    pub fn cross(&self, p: usize, a: usize, q: usize, b: usize) -> bool {
        self.may_cross(p, q) && (1..self.big_k).any(|i| self.held(p, a, i) == self.held(q, b, i))
    }

    /// The action index from `a` to the place `b`, if one move leads there.
    pub fn action_between(&self, a: usize, b: usize) -> Option<usize> {
        (0..self.actions()).find(|&act| self.step(a, act) == Some(b))
    }

    /// The moves that stay inside the grid and the levels.
    #[inline]
    pub fn inside_mask(&self, place: usize) -> ActionMask {
        if self.unit {
            return self.inside_unit(place);
        }
        let (ix, iy) = self.coords(place);
        let (x, y, l) = (ix as i64, iy as i64, self.level(place) as i64);
        let (m, levels) = (self.m as i64, self.levels() as i64);
        let mut mask = ActionMask::NONE;
        for (a, mv) in self.moves.iter().enumerate() {
            let (nx, ny, nl) = (x + mv.dx as i64, y + mv.dy as i64, l + mv.dl as i64);
            if (0..m).contains(&nx) && (0..m).contains(&ny) && (0..levels).contains(&nl) {
                mask.insert(a);
            }
        }
        mask
    }

    /// [`Grid::inside_mask`] with the paper's moves (the hot loop's).
    #[inline]
    fn inside_unit(&self, place: usize) -> ActionMask {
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
        assert_eq!(g.step(0, Action::Left as usize), None);
        assert_eq!(g.step(0, Action::Backward as usize), None);
        assert_eq!(g.step(0, Action::Right as usize), Some(1));
        assert_eq!(g.step(0, Action::Forward as usize), Some(30));
        assert_eq!(g.inside_mask(0).count(), 2);
        assert_eq!(g.inside_mask(g.cell(5, 5)).count(), 4);
    }

    #[test]
    fn levels_add_up_and_down_and_count_in_the_distances() {
        let g = paper().with_levels(vec![50.0, 100.0, 150.0]);
        assert_eq!((g.places(), g.actions()), (2700, 6));
        let low = g.cell(5, 5);
        let mid = g.place(low, 1);
        assert_eq!(g.step(low, Action::Down as usize), None);
        assert_eq!(g.step(low, Action::Up as usize), Some(mid));
        assert_eq!(g.step(mid, Action::Right as usize), Some(g.place(g.cell(6, 5), 1)));
        assert_eq!(g.step(g.place(low, 2), Action::Up as usize), None);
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
