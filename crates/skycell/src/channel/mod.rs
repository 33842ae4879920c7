//! The air-to-ground channel (docs/model.md 4 and 13).
//!
//! A [`Channel`] gives the mean gain 1/PL of the link from a transmitter at
//! a position (x, y, height) to a ground user at (x, y): the one seam
//! through which the scenario's table of static users, moving users, the
//! planners and the evaluator see the links. The configured one is chosen
//! by `[channel] model` from the registry [`MODELS`], one line each
//! ([`models`]): [`AlHourani`] (the paper's eqs. 5-8), [`Aerial`] (TR 36.777
//! Annex B's UMa-AV, UMi-AV and RMa-AV, with a frozen draw of each link's
//! LoS state and log-normal shadowing per scenario, [`shadowing`]) and a
//! building [`map`] ([`MapChannel`]); a model written outside the library
//! is added by [`register`]. A statistical model is a [`PathLoss`] (a pure
//! function of height and horizontal distance), and every `PathLoss` is a
//! `Channel`. The gain on a sub-channel is g = |rho|^2 / PL with
//! |rho|^2 ~ Exp(1) (Rayleigh), i.i.d. over transmitter, user, sub-channel
//! and step ([`fading`]).
//!
//! The environment evaluates the mean gain once per (place, user) and
//! multiplies by the fading draw in the hot loop, so the model's cost is
//! paid once.

mod al_hourani;
pub mod fading;
pub mod fit;
pub mod map;
pub mod models;
pub mod shadowing;
mod tr36777;

pub use al_hourani::AlHourani;
pub use map::{HeightMap, LinkLosses, MapChannel, MapError};
pub use models::{ChannelEntry, ChannelModel, MODELS, register};
pub use tr36777::{Aerial, Deployment};

use serde::Serialize;

use crate::geometry::Grid;

/// Speed of light, m/s.
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;

/// Elevation angle in degrees of a transmitter `height_m` above the ground
/// seen from `horizontal_m` away (90 straight under it).
#[inline]
pub fn elevation_deg(height_m: f64, horizontal_m: f64) -> f64 {
    height_m.atan2(horizontal_m).to_degrees()
}

/// Converts dBm to watts.
#[inline]
pub fn dbm_to_w(dbm: f64) -> f64 {
    10f64.powf((dbm - 30.0) / 10.0)
}

/// Converts a linear power ratio to dB.
#[inline]
pub fn to_db(linear: f64) -> f64 {
    10.0 * linear.log10()
}

/// A statistical path-loss model: the large-scale part of every link
/// between a transmitter `height_m` above the ground and a ground user
/// `horizontal_m` away (docs/model.md 4 and 13). Pure functions of the
/// model's parameters. Every `PathLoss` is a [`Channel`].
pub trait PathLoss: std::fmt::Debug + Send + Sync {
    /// Probability of a line-of-sight link, 0..1.
    fn p_los(&self, height_m: f64, horizontal_m: f64) -> f64;
    /// Path loss of the link when it is line of sight, linear.
    fn path_loss_los(&self, height_m: f64, horizontal_m: f64) -> f64;
    /// Path loss of the link when it is not line of sight, linear.
    fn path_loss_nlos(&self, height_m: f64, horizontal_m: f64) -> f64;
    /// Mean path loss, linear: `p_los` times the LoS loss plus `1 - p_los`
    /// times the NLoS loss (eq. 8's average, in linear terms).
    fn path_loss(&self, height_m: f64, horizontal_m: f64) -> f64;
    /// Standard deviation of the log-normal shadowing of a LoS (`los`) or
    /// NLoS link, dB (0 for a model without shadowing).
    fn shadow_sigma_db(&self, height_m: f64, los: bool) -> f64;
    /// The transmitter heights (lo, hi] m the model holds for; `None`: any.
    fn heights_m(&self) -> Option<(f64, f64)> {
        None
    }
}

/// The channel as every link sees it: the mean gain between a transmitter
/// at a position with its height and a ground user at a position.
pub trait Channel: std::fmt::Debug + Send + Sync {
    /// The mean gain 1/PL (linear) of the link from a transmitter at
    /// `from` = [x, y, height] (m) to a ground user at `to` = [x, y].
    fn mean_gain(&self, from: [f64; 3], to: [f64; 2]) -> f64;
    /// The mean gains from a transmitter at `from` to the users at `to`,
    /// into `out` (one call for a row of links: the loop is the model's
    /// own, compiled with it).
    #[inline]
    fn mean_gains(&self, from: [f64; 3], to: &[[f64; 2]], out: &mut [f64]) {
        for (o, &p) in out.iter_mut().zip(to) {
            *o = self.mean_gain(from, p);
        }
    }
    /// The model as a function of height and distance (link budgets, fits,
    /// the shadowing draw); `None` where a link depends on where it is.
    fn statistical(&self) -> Option<&dyn PathLoss> {
        None
    }
    /// The building map behind the model, if there is one.
    fn map(&self) -> Option<&MapChannel> {
        None
    }
    /// The transmitter heights (lo, hi] m the model holds for; `None`: any.
    fn heights_m(&self) -> Option<(f64, f64)> {
        self.statistical().and_then(|m| m.heights_m())
    }
    /// A model that draws each static link once (instead of its mean) gives
    /// the scenario's whole table here: every (place, user) gain,
    /// `[place * K + k]`, and the GBS's at (position, height) to every user.
    /// `None` (the default): the table is [`Channel::mean_gain`] of each.
    fn frozen_gains(
        &self,
        grid: &Grid,
        users: &[[f64; 2]],
        gbs: Option<([f64; 2], f64)>,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let _ = (grid, users, gbs);
        None
    }
}

impl<M: PathLoss> Channel for M {
    #[inline]
    fn mean_gain(&self, from: [f64; 3], to: [f64; 2]) -> f64 {
        1.0 / PathLoss::path_loss(self, from[2], horizontal_m([from[0], from[1]], to))
    }
    fn statistical(&self) -> Option<&dyn PathLoss> {
        Some(self)
    }
}

/// The link budget of `model` at a horizontal distance, for tables and
/// plots.
pub fn budget(m: &dyn PathLoss, height_m: f64, horizontal_m: f64) -> LinkBudget {
    LinkBudget {
        distance_m: horizontal_m,
        elevation_deg: elevation_deg(height_m, horizontal_m),
        p_los: m.p_los(height_m, horizontal_m),
        path_loss_db: to_db(m.path_loss(height_m, horizontal_m)),
        path_loss_los_db: to_db(m.path_loss_los(height_m, horizontal_m)),
        path_loss_nlos_db: to_db(m.path_loss_nlos(height_m, horizontal_m)),
        sigma_los_db: m.shadow_sigma_db(height_m, true),
        sigma_nlos_db: m.shadow_sigma_db(height_m, false),
    }
}

/// One row of `skycell channel`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinkBudget {
    /// Horizontal distance from the transmitter, metres.
    pub distance_m: f64,
    /// Elevation angle, degrees.
    pub elevation_deg: f64,
    /// Probability of line of sight, 0..1.
    pub p_los: f64,
    /// Mean path loss, dB.
    pub path_loss_db: f64,
    /// Path loss of a line-of-sight link, dB.
    pub path_loss_los_db: f64,
    /// Path loss of a non-line-of-sight link, dB.
    pub path_loss_nlos_db: f64,
    /// Shadowing deviation of a LoS link, dB (0: none in the model).
    pub sigma_los_db: f64,
    /// Shadowing deviation of an NLoS link, dB (0: none in the model).
    pub sigma_nlos_db: f64,
}

/// Horizontal distance between two ground positions, metres.
#[inline]
pub fn horizontal_m(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
