//! Where an ABS can be, and what it takes to land, when the grid has several
//! speeds or hover (docs/model.md 2, 12). With the paper's moves (one cell a
//! step) these are Manhattan distances and their parity, written where they
//! are read; with several speeds a move covers k cells and hover none, so
//! they are tables, built once per ABS by breadth-first search over the
//! grid's moves:
//!
//! - the fewest moves from each place to the final one (a multi-cell move
//!   lands only where it ends);
//! - the places the ABS can be flying at after exactly t moves from its start
//!   (never through its final place: arriving lands);
//! - with a battery, the least energy that lands it from each place within s
//!   moves, s = 0..=T, and with no limit on the moves.

use crate::energy::FlightEnergy;
use crate::geometry::Grid;

/// One ABS's reach tables (see the module's text).
#[derive(Debug, Clone)]
pub struct Reach {
    places: usize,
    end: usize,
    /// The fewest moves from each place to the end (`u32::MAX`: none).
    to_end: Vec<u32>,
    /// Bit `t * P + p`: the ABS can be at p after exactly t moves, flying
    /// (or, at p = end, just landed).
    at: Vec<u64>,
    /// With a battery: the least energy that lands from p within s moves,
    /// `land_j[s * P + p]` for s = 0..=T, then one row without a limit.
    land_j: Vec<f64>,
    steps: usize,
}

impl Reach {
    /// The tables of an ABS from `start` to `end` over `steps` moves (the
    /// landing energies only with `energy` of a battery).
    pub fn new(grid: &Grid, (start, end): (usize, usize), steps: usize, energy: Option<&FlightEnergy>) -> Self {
        let (p_n, a_n) = (grid.places(), grid.actions());
        // The moves are symmetric (each has its reverse, hover its own), so
        // the fewest moves to the end are a search from it.
        let mut to_end = vec![u32::MAX; p_n];
        let mut queue = std::collections::VecDeque::from([end]);
        to_end[end] = 0;
        while let Some(p) = queue.pop_front() {
            for a in 0..a_n {
                if let Some(q) = grid.step(p, a)
                    && to_end[q] == u32::MAX
                {
                    to_end[q] = to_end[p] + 1;
                    queue.push_back(q);
                }
            }
        }
        let words = (p_n * (steps + 1)).div_ceil(64);
        let mut at = vec![0u64; words];
        let set = |at: &mut [u64], t: usize, p: usize| at[(t * p_n + p) / 64] |= 1 << ((t * p_n + p) % 64);
        set(&mut at, 0, start);
        let mut here = vec![start];
        let mut seen = vec![usize::MAX; p_n];
        for t in 1..=steps {
            let mut next = Vec::new();
            for &p in &here {
                if p == end {
                    continue;
                }
                for a in 0..a_n {
                    if let Some(q) = grid.step(p, a)
                        && seen[q] != t
                    {
                        seen[q] = t;
                        set(&mut at, t, q);
                        next.push(q);
                    }
                }
            }
            here = next;
        }
        let land_j = match energy {
            Some(e) if e.battery_j.is_some() => landing_energy(grid, e, end, steps),
            _ => Vec::new(),
        };
        Self { places: p_n, end, to_end, at, land_j, steps }
    }

    /// The fewest moves from `place` to the end (`usize::MAX`: none).
    #[inline]
    pub fn to_end(&self, place: usize) -> usize {
        match self.to_end[place] {
            u32::MAX => usize::MAX,
            d => d as usize,
        }
    }

    /// Whether the ABS can be at `place` after exactly `t` moves (flying, or
    /// at the end just landed).
    #[inline]
    pub fn at(&self, place: usize, t: usize) -> bool {
        let i = t * self.places + place;
        t <= self.steps && self.at[i / 64] & (1 << (i % 64)) != 0
    }

    /// Whether the ABS can be flying at `place` after move `t` and still
    /// land by step `last`.
    #[inline]
    pub fn can_fly(&self, place: usize, t: usize, last: usize) -> bool {
        place != self.end && t <= last && self.at(place, t) && self.to_end(place) <= last - t
    }

    /// The least energy that lands the ABS from `place` within `left`
    /// moves (`None`: no limit), J; infinite where none does. Only with a
    /// battery.
    #[inline]
    pub fn land_j(&self, place: usize, left: Option<usize>) -> f64 {
        let row = left.map_or(self.steps + 1, |s| s.min(self.steps));
        self.land_j[row * self.places + place]
    }
}

/// `land_j[s * P + p]`, s = 0..=T, the least energy landing from p within s
/// moves (a DP over s: the end costs nothing; else the best move and the
/// rest within s - 1), then the row without a limit (the same DP run until
/// it no longer changes).
fn landing_energy(grid: &Grid, energy: &FlightEnergy, end: usize, steps: usize) -> Vec<f64> {
    let (p_n, a_n) = (grid.places(), grid.actions());
    let mut rows = Vec::with_capacity((steps + 2) * p_n);
    let mut prev = vec![f64::INFINITY; p_n];
    prev[end] = 0.0;
    rows.extend_from_slice(&prev);
    let relax = |prev: &[f64]| -> Vec<f64> {
        (0..p_n)
            .map(|p| {
                if p == end {
                    return 0.0;
                }
                let mut best = prev[p];
                for a in 0..a_n {
                    if let Some(q) = grid.step(p, a) {
                        best = best.min(energy.of_move(grid, p, a) + prev[q]);
                    }
                }
                best
            })
            .collect()
    };
    for _ in 1..=steps {
        prev = relax(&prev);
        rows.extend_from_slice(&prev);
    }
    loop {
        let next = relax(&prev);
        if next == prev {
            break;
        }
        prev = next;
    }
    rows.extend_from_slice(&prev);
    rows
}
