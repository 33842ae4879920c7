//! The seam between where the users are and the step: the mean gains 1/PL
//! (docs/model.md 4) of every (transmitter, user) pair in one step.
//!
//! The step multiplies each row of N fading draws by the mean gain of its
//! (transmitter, user) pair; a [`GainSource`] says what that mean gain is.
//! Users who never move ([`StaticUsers`], the default) read the table of
//! every (cell, user) pair that [`Scenario`] computed once. A source for
//! users who move computes the gains of the step's positions instead, and
//! the step itself does not change.

use crate::scenario::Scenario;

/// Where the step's mean gains come from.
pub trait GainSource: std::fmt::Debug + Send + Sync {
    /// Writes the mean gain (linear, 1/PL) of step `t` with the ABSs at
    /// `cells`: `out[j * K + k]` from ABS j to user k, then
    /// `out[J * K + k]` from the GBS when there is one: one entry per row of
    /// draws, [`Scenario::transmitter_rows`] in all. Called once per step and
    /// once per expected rate, so it must not allocate.
    fn fill(&self, sc: &Scenario, cells: &[usize], t: usize, out: &mut [f64]);
}

/// Users who stand still: the scenario's per-(cell, user) table, whatever
/// the step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StaticUsers;

impl GainSource for StaticUsers {
    #[inline]
    fn fill(&self, sc: &Scenario, cells: &[usize], _t: usize, out: &mut [f64]) {
        let k = sc.users.len();
        for (j, &c) in cells.iter().enumerate() {
            out[j * k..(j + 1) * k].copy_from_slice(&sc.abs_gain[c * k..(c + 1) * k]);
        }
        if sc.gbs.is_some() {
            out[cells.len() * k..].copy_from_slice(&sc.gbs_gain);
        }
    }
}

/// The mean gains of step `t` for users at `positions` (moving users): the
/// same formula as the scenario's static table (docs/model.md 4), from each
/// ABS's cell centre at its place's height and from the GBS. J x K (+ K)
/// path-loss evaluations; allocates nothing.
#[inline]
pub fn fill_moving(sc: &Scenario, positions: &[[f64; 2]], cells: &[usize], out: &mut [f64]) {
    let k = positions.len();
    for (j, &c) in cells.iter().enumerate() {
        row(sc, sc.grid.centre(c), sc.grid.height_m(c), positions, &mut out[j * k..(j + 1) * k]);
    }
    if let Some(g) = &sc.gbs {
        row(sc, g.position, g.height_m, positions, &mut out[cells.len() * k..]);
    }
}

/// The mean gains of a step with the ABSs at positions `at` ([x, y, h] m,
/// off the grid) and the users at `users` (`moving`: they move, and the
/// GBS's gains are computed too): each ABS's row is the scenario's table
/// where its position is a place's centre (so a flight through the centres
/// has the gains of its moves, whatever the channel), else the channel's at
/// the position. Allocates nothing.
#[inline]
pub fn fill_at(sc: &Scenario, users: &[[f64; 2]], moving: bool, at: &[[f64; 3]], out: &mut [f64]) {
    let k = users.len();
    for (j, &a) in at.iter().enumerate() {
        let dst = &mut out[j * k..(j + 1) * k];
        match sc.grid.place_at(a) {
            Some(c) if !moving => dst.copy_from_slice(&sc.abs_gain[c * k..(c + 1) * k]),
            _ => sc.channel.mean_gains(a, users, dst),
        }
    }
    if let Some(g) = &sc.gbs {
        if moving {
            row(sc, g.position, g.height_m, users, &mut out[at.len() * k..]);
        } else {
            out[at.len() * k..].copy_from_slice(&sc.gbs_gain);
        }
    }
}

/// The mean gains from a transmitter at `from`, `h` m up, to the users at
/// `positions`.
#[inline]
fn row(sc: &Scenario, from: [f64; 2], h: f64, positions: &[[f64; 2]], out: &mut [f64]) {
    sc.channel.mean_gains([from[0], from[1], h], positions, out);
}

/// [`fill_moving`] with each place's gains to the users kept for the step
/// they were computed at: the expected rates of many places at one step (a
/// planner's table) compute each (place, user) gain once. Filled lazily,
/// place by place; a new step or new paths start afresh. The same bits as
/// [`fill_moving`].
#[derive(Debug, Clone)]
pub(crate) struct PlaceGains {
    /// The step the kept gains are of (`None`: none kept).
    t: Option<usize>,
    /// Bumped at every new step; a place's row is current when its stamp
    /// equals it.
    epoch: u64,
    stamp: Vec<u64>,
    /// `table[place * K + k]`.
    table: Vec<f64>,
    gbs: Vec<f64>,
}

impl PlaceGains {
    pub(crate) fn new(sc: &Scenario) -> Self {
        let k = sc.users.len();
        let places = sc.grid.places();
        Self { t: None, epoch: 0, stamp: vec![0; places], table: vec![0.0; places * k], gbs: vec![0.0; k] }
    }

    /// Forgets every kept gain (the users' paths changed).
    pub(crate) fn clear(&mut self) {
        self.t = None;
    }

    /// [`fill_moving`] for step `t`, the users at `positions`.
    #[inline]
    pub(crate) fn fill(&mut self, sc: &Scenario, positions: &[[f64; 2]], t: usize, cells: &[usize], out: &mut [f64]) {
        let k = positions.len();
        if self.t != Some(t) {
            self.t = Some(t);
            self.epoch += 1;
            if let Some(g) = &sc.gbs {
                row(sc, g.position, g.height_m, positions, &mut self.gbs);
            }
        }
        for (j, &c) in cells.iter().enumerate() {
            let kept = &mut self.table[c * k..(c + 1) * k];
            if self.stamp[c] != self.epoch {
                self.stamp[c] = self.epoch;
                row(sc, sc.grid.centre(c), sc.grid.height_m(c), positions, kept);
            }
            out[j * k..(j + 1) * k].copy_from_slice(kept);
        }
        if sc.gbs.is_some() {
            out[cells.len() * k..].copy_from_slice(&self.gbs);
        }
    }
}
