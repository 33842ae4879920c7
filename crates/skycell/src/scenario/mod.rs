//! A validated, pre-computed scenario: what the simulator runs on.
//!
//! [`Config::validate`](crate::config::Config::validate) checks every key
//! once (`validate.rs`, one function per config section); afterwards nothing
//! in the hot loop can fail. The mean gains 1/PL of every (cell, user) pair
//! for the ABS altitude and of the GBS to every user are computed here,
//! once.

mod layout;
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

/// Everything the simulator needs, checked and pre-computed.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The configuration this was built from.
    pub config: Config,
    /// The grid.
    pub grid: Grid,
    /// Number of ABSs, J.
    pub num_abs: usize,
    /// Start place (cell at its level) of each ABS.
    pub start: Vec<usize>,
    /// Final place of each ABS.
    pub end: Vec<usize>,
    /// Flight window, T steps.
    pub steps: usize,
    /// Arrival rule.
    pub arrival: Arrival,
    /// User positions, metres.
    pub users: Vec<[f64; 2]>,
    /// Users of each ABS, ascending.
    pub users_of: Vec<Vec<usize>>,
    /// Sub-channels, N.
    pub subchannels: usize,
    /// Noise power per sub-channel, watts.
    pub noise_w: f64,
    /// Fading model.
    pub fading: Fading,
    /// The path-loss model.
    pub channel: Arc<dyn Channel>,
    /// The propulsion power model (`[energy]`).
    pub propulsion: crate::energy::Propulsion,
    /// The energy of every move, and the battery.
    pub energy: crate::energy::FlightEnergy,
    /// The GBS, if enabled.
    pub gbs: Option<Gbs>,
    /// Mean gain 1/PL from an ABS at place p (cell at its level) to user k:
    /// `abs_gain[p * K + k]`.
    pub abs_gain: Vec<f64>,
    /// Mean gain 1/PL from the GBS to user k (empty without a GBS).
    pub gbs_gain: Vec<f64>,
    /// Power budget of an ABS, watts.
    pub p_max_w: f64,
    /// Collision distance squared, m^2.
    pub d_min2_m2: f64,
    /// The allocation solver.
    pub solver: Solver,
    /// The interference coupling.
    pub interference: Interference,
    /// Best response: power tolerance, watts.
    pub br_tolerance_w: f64,
    /// Best response: round cap.
    pub br_max_rounds: usize,
    /// Step duration dt, seconds: cell side / `[abs] speed_mps` (the time
    /// a move takes; what moving users advance by).
    pub step_s: f64,
    /// How the users move (`[users] mobility`); static by default.
    pub motion: crate::mobility::Motion,
    /// `[users] association = "nearest"`: users re-assigned to the nearest
    /// flying ABS at every step (`users_of` holds the assignment at t = 0).
    pub nearest_each_step: bool,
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
