//! A validated, pre-computed scenario: what the simulator runs on.
//!
//! [`Config::validate`](crate::config::Config::validate) checks every key
//! once (`validate.rs`, one function per config section); afterwards nothing
//! in the hot loop can fail. The mean gains 1/PL of every (cell, user) pair
//! for the ABS altitude and of the GBS to every user are computed here,
//! once.

mod layout;
mod reach;
pub use reach::Reach;
pub(crate) mod validate;

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::allocation::Solver;
use crate::channel::Channel;
use crate::config::{Arrival, Config, DistanceUnit, Fading, Interference};
use crate::geometry::Grid;

/// Largest number of (cell, user) mean-gain entries a scenario may hold
/// (2^26 entries = 512 MiB of f64).
pub const MAX_GAIN_TABLE: usize = 1 << 26;
/// Largest grid side accepted (M^2 x 4 Q-values per ABS must fit in memory).
pub const MAX_GRID: usize = 2000;
/// Largest number of ABSs accepted.
pub const MAX_ABS: usize = 64;
/// Largest number of altitude levels accepted.
pub const MAX_LEVELS: usize = 64;
/// Largest number of sub-channels accepted.
pub const MAX_SUBCHANNELS: usize = 4096;

/// The ground base station, when enabled.
#[derive(Debug, Clone, PartialEq)]
pub struct Gbs {
    /// Position, metres.
    pub position: [f64; 2],
    /// Antenna height, metres.
    pub height_m: f64,
    /// Power per sub-channel, watts.
    pub power_w: f64,
}

/// The sizes of a scenario, as reported by `skycell bench` and in
/// `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Size {
    /// Number of ABSs.
    #[serde(rename = "J")]
    pub j: usize,
    /// Number of users.
    #[serde(rename = "K")]
    pub k: usize,
    /// Number of sub-channels.
    #[serde(rename = "N")]
    pub n: usize,
    /// Grid side.
    #[serde(rename = "M")]
    pub m: usize,
    /// Duration of one step (one move of one cell), seconds.
    pub step_s: f64,
}

/// Everything the simulator needs, checked and pre-computed: built only by
/// [`Config::validate`], read through its accessors (one per value; the
/// fields are the library's own), never changed after.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The configuration this was built from.
    pub(crate) config: Config,
    /// The grid.
    pub(crate) grid: Grid,
    /// Number of ABSs, J.
    pub(crate) num_abs: usize,
    /// Start place (cell at its level) of each ABS.
    pub(crate) start: Vec<usize>,
    /// Final place of each ABS.
    pub(crate) end: Vec<usize>,
    /// Flight window, T steps.
    pub(crate) steps: usize,
    /// Arrival rule.
    pub(crate) arrival: Arrival,
    /// User positions, metres.
    pub(crate) users: Vec<[f64; 2]>,
    /// Users of each ABS, ascending.
    pub(crate) users_of: Vec<Vec<usize>>,
    /// Sub-channels, N.
    pub(crate) subchannels: usize,
    /// Noise power per sub-channel, watts.
    pub(crate) noise_w: f64,
    /// Fading model.
    pub(crate) fading: Fading,
    /// The path-loss model.
    pub(crate) channel: Arc<dyn Channel>,
    /// The energy model (`[energy] model`): what flying costs an ABS.
    pub(crate) propulsion: Arc<dyn crate::energy::EnergyModel>,
    /// The energy of every move, and the battery.
    pub(crate) energy: crate::energy::FlightEnergy,
    /// With several speeds or hover, each ABS's reach tables (empty with
    /// the paper's moves).
    pub(crate) reach: Vec<Reach>,
    /// The GBS, if enabled.
    pub(crate) gbs: Option<Gbs>,
    /// Mean gain 1/PL from an ABS at place p (cell at its level) to user k:
    /// `abs_gain[p * K + k]`.
    pub(crate) abs_gain: Vec<f64>,
    /// Mean gain 1/PL from the GBS to user k (empty without a GBS).
    pub(crate) gbs_gain: Vec<f64>,
    /// Power budget of an ABS, watts.
    pub(crate) p_max_w: f64,
    /// Collision distance squared, m^2.
    pub(crate) d_min2_m2: f64,
    /// The allocation solver.
    pub(crate) solver: Solver,
    /// The interference coupling.
    pub(crate) interference: Interference,
    /// Best response: power tolerance, watts.
    pub(crate) br_tolerance_w: f64,
    /// Best response: round cap.
    pub(crate) br_max_rounds: usize,
    /// Step duration dt, seconds: cell side / `[abs] speed_mps` (the time
    /// a move takes; what moving users advance by).
    pub(crate) step_s: f64,
    /// What the optimum maximises and `compare` ranks by (`[eval]
    /// objective`), over this window.
    pub(crate) objective: crate::objective::Measure,
    /// How the users move (`[users] mobility`); static by default.
    pub(crate) motion: crate::mobility::Motion,
    /// `[users] association = "nearest"`: users re-assigned to the nearest
    /// flying ABS at every step (`users_of` holds the assignment at t = 0).
    pub(crate) nearest_each_step: bool,
}

/// Read-only access to every value of a scenario.
impl Scenario {
    /// The validated configuration it was built from: for writing it out
    /// (config.toml, a policy's file) and for what only the config holds
    /// (`[learning]`, `[eval]`); the simulator's values are the accessors
    /// below.
    pub fn config(&self) -> &Config {
        &self.config
    }
    /// ABS j's reach tables with several speeds or hover (`None` with the
    /// paper's moves: Manhattan distances).
    #[inline]
    pub fn reach(&self, j: usize) -> Option<&Reach> {
        self.reach.get(j)
    }
    /// The grid (cells and levels).
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// J, the number of ABSs.
    pub fn num_abs(&self) -> usize {
        self.num_abs
    }
    /// Each ABS's start place.
    pub fn start(&self) -> &[usize] {
        &self.start
    }
    /// Each ABS's final place.
    pub fn end(&self) -> &[usize] {
        &self.end
    }
    /// T, the flight window in steps.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// The arrival rule.
    pub fn arrival(&self) -> Arrival {
        self.arrival
    }
    /// The users' positions at t = 0, m.
    pub fn users(&self) -> &[[f64; 2]] {
        &self.users
    }
    /// The users each ABS serves at t = 0, ascending.
    pub fn users_of(&self) -> &[Vec<usize>] {
        &self.users_of
    }
    /// N, the sub-channels.
    pub fn subchannels(&self) -> usize {
        self.subchannels
    }
    /// The noise power per sub-channel, W.
    pub fn noise_w(&self) -> f64 {
        self.noise_w
    }
    /// The fading model.
    pub fn fading(&self) -> Fading {
        self.fading
    }
    /// The channel model.
    pub fn channel(&self) -> &Arc<dyn Channel> {
        &self.channel
    }
    /// The energy model.
    pub fn propulsion(&self) -> &dyn crate::energy::EnergyModel {
        self.propulsion.as_ref()
    }
    /// The energy of every move, and the battery.
    pub fn energy(&self) -> &crate::energy::FlightEnergy {
        &self.energy
    }
    /// The GBS, if enabled.
    pub fn gbs(&self) -> Option<&Gbs> {
        self.gbs.as_ref()
    }
    /// Mean gains 1/PL from every place to every user: `[p * K + k]`.
    pub fn abs_gain(&self) -> &[f64] {
        &self.abs_gain
    }
    /// Mean gains 1/PL from the GBS to every user (empty without one).
    pub fn gbs_gain(&self) -> &[f64] {
        &self.gbs_gain
    }
    /// An ABS's power budget, W.
    pub fn p_max_w(&self) -> f64 {
        self.p_max_w
    }
    /// The collision distance squared, m^2.
    pub fn d_min2_m2(&self) -> f64 {
        self.d_min2_m2
    }
    /// The allocation solver.
    pub fn solver(&self) -> Solver {
        self.solver
    }
    /// The interference coupling.
    pub fn interference(&self) -> Interference {
        self.interference
    }
    /// Best response: the power tolerance, W, and the round cap.
    pub fn best_response(&self) -> (f64, usize) {
        (self.br_tolerance_w, self.br_max_rounds)
    }
    /// dt, the step's duration, s.
    pub fn step_s(&self) -> f64 {
        self.step_s
    }
    /// The objective over this window.
    pub fn objective(&self) -> &crate::objective::Measure {
        &self.objective
    }
    /// How the users move.
    pub fn motion(&self) -> &crate::mobility::Motion {
        &self.motion
    }
    /// Whether users are re-assigned to the nearest flying ABS every step.
    pub fn nearest_each_step(&self) -> bool {
        self.nearest_each_step
    }
}

impl Scenario {
    /// This scenario with its users moved by `model`, a mobility model
    /// written outside the library (`[users] redraw` and `[users] seed`
    /// as configured; a trace is replaced).
    pub fn with_motion(&self, model: Arc<dyn crate::mobility::UserMotion>) -> Arc<Scenario> {
        let mut sc = self.clone();
        sc.motion.model = Some(model);
        sc.motion.trace = None;
        Arc::new(sc)
    }

    /// The paper scenario with the model's defaults.
    pub fn paper() -> Arc<Scenario> {
        Config::default().validate().expect("the default config is valid")
    }

    /// Rows of fading draws in one step, one per (transmitter, user) pair:
    /// (J + 1 if there is a GBS) x K.
    #[inline]
    pub fn transmitter_rows(&self) -> usize {
        (self.num_abs + usize::from(self.gbs.is_some())) * self.users.len()
    }

    /// J, K, N, M.
    pub fn size(&self) -> Size {
        Size { j: self.num_abs, k: self.users.len(), n: self.subchannels, m: self.grid.m, step_s: self.step_s }
    }

    /// The learners' state space.
    pub fn states(&self) -> crate::agent::StateSpace {
        self.config.state_space()
    }

    /// The squared distance from a position off the grid ([x, y, h] m) to
    /// place `b` in the configured unit of F2: in cells, the offsets in cell
    /// sides (and in level gaps, linear between the levels' heights); a
    /// place's centre gives [`Scenario::distance2`]'s value.
    pub fn distance2_to(&self, pos: [f64; 3], b: usize) -> f64 {
        let g = &self.grid;
        if let Some(a) = g.place_at(pos) {
            return self.distance2(a, b);
        }
        let [bx, by, bh] = g.position(b);
        let (dx, dy) = (pos[0] - bx, pos[1] - by);
        match self.config.reward.distance_unit {
            DistanceUnit::Cell => {
                let dl = if g.levels() > 1 { level_of(&g.heights_m, pos[2]) - g.level(b) as f64 } else { 0.0 };
                (dx / g.dx).powi(2) + (dy / g.dy).powi(2) + dl * dl
            }
            DistanceUnit::M | DistanceUnit::Km => {
                let dh = if g.levels() > 1 { pos[2] - bh } else { 0.0 };
                let m2 = dx * dx + dy * dy + dh * dh;
                if self.config.reward.distance_unit == DistanceUnit::Km { m2 * 1e-6 } else { m2 }
            }
        }
    }

    /// The squared distance between two cells in the configured unit of F2.
    #[inline]
    pub fn distance2(&self, a: usize, b: usize) -> f64 {
        match self.config.reward.distance_unit {
            DistanceUnit::Cell => self.grid.distance2_cells(a, b),
            DistanceUnit::M => self.grid.distance2_m(a, b),
            DistanceUnit::Km => self.grid.distance2_m(a, b) * 1e-6,
        }
    }
}

/// A height's level index, fractional: linear between the levels' heights
/// (ascending), clamped to the first and last.
fn level_of(heights_m: &[f64], h: f64) -> f64 {
    let last = heights_m.len() - 1;
    match heights_m.iter().position(|&x| x >= h) {
        None => last as f64,
        Some(0) => 0.0,
        Some(i) => (i - 1) as f64 + (h - heights_m[i - 1]) / (heights_m[i] - heights_m[i - 1]),
    }
}
