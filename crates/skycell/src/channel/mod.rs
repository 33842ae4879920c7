//! The air-to-ground channel (docs/model.md 4 and 13).
//!
//! A link from a transmitter at height h (m) to a ground user at horizontal
//! distance L (m) has a mean path loss PL (linear) from the configured
//! [`Channel`] model, one file each: [`AlHourani`] (the paper's eqs. 5-8) and
//! [`Aerial`] (TR 36.777 Annex B's UMa-AV, UMi-AV and RMa-AV); or, where
//! buildings decide, from a [`map`] ([`MapChannel`]). The gain on
//! a sub-channel is g = |rho|^2 / PL with |rho|^2 ~ Exp(1) (Rayleigh), i.i.d.
//! over transmitter, user, sub-channel and step ([`fading`]); the 3GPP
//! models can freeze one draw of each link's LoS state and log-normal
//! shadowing per scenario ([`shadowing`]).
//!
//! The environment evaluates the mean gain 1/PL once per (place, user) and
//! multiplies by the fading draw in the hot loop, so the model's cost is
//! paid once.

mod al_hourani;
pub mod fading;
pub mod fit;
pub mod map;
pub mod shadowing;
mod tr36777;

pub use al_hourani::AlHourani;
pub use map::{HeightMap, LinkLosses, MapChannel, MapError};
pub use tr36777::{Aerial, Environment};

use serde::Serialize;

use crate::config::{ChannelConfig, PathLossModel};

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

/// A path-loss model: the large-scale part of every link between a
/// transmitter `height_m` above the ground and a ground user `horizontal_m`
/// away (docs/model.md 4 and 13). Pure functions of the model's parameters.
pub trait Channel {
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
}

/// The configured path-loss model (`[channel] model`).
#[derive(Debug, Clone, PartialEq)]
pub enum ChannelModel {
    /// The paper's (eqs. 5-8).
    AlHourani(AlHourani),
    /// One of TR 36.777's aerial-vehicle models (Annex B).
    Aerial(Aerial),
    /// A building map: line of sight from the buildings.
    Map(MapChannel),
}

impl ChannelModel {
    /// The statistical model `[channel]` chooses (a function of height and
    /// distance only); `None` for the map, which the scenario builds from
    /// its file.
    pub fn statistical(c: &ChannelConfig) -> Option<Self> {
        Some(match c.model {
            PathLossModel::AlHourani => Self::AlHourani(AlHourani::from(c)),
            PathLossModel::Aerial(e) => Self::Aerial(Aerial::new(e, c.carrier_hz)),
            PathLossModel::Map => return None,
        })
    }

    /// The model as a function of height and distance; `None` for a map.
    pub fn as_channel(&self) -> Option<&dyn Channel> {
        match self {
            Self::AlHourani(m) => Some(m),
            Self::Aerial(m) => Some(m),
            Self::Map(_) => None,
        }
    }

    /// The mean gain 1 / PL of the link from a transmitter above `from` at
    /// `height_m` to a ground user at `to`.
    #[inline]
    pub fn mean_gain_at(&self, from: [f64; 2], height_m: f64, to: [f64; 2]) -> f64 {
        match self {
            Self::AlHourani(m) => 1.0 / m.path_loss(height_m, horizontal_m(from, to)),
            Self::Aerial(m) => 1.0 / m.path_loss(height_m, horizontal_m(from, to)),
            Self::Map(m) => 1.0 / m.path_loss(from, height_m, to),
        }
    }

    /// The link budget at a horizontal distance, for tables and plots;
    /// `None` for a map (whose links depend on where they are).
    pub fn budget(&self, height_m: f64, horizontal_m: f64) -> Option<LinkBudget> {
        let m = self.as_channel()?;
        Some(LinkBudget {
            distance_m: horizontal_m,
            elevation_deg: elevation_deg(height_m, horizontal_m),
            p_los: m.p_los(height_m, horizontal_m),
            path_loss_db: to_db(m.path_loss(height_m, horizontal_m)),
            path_loss_los_db: to_db(m.path_loss_los(height_m, horizontal_m)),
            path_loss_nlos_db: to_db(m.path_loss_nlos(height_m, horizontal_m)),
            sigma_los_db: m.shadow_sigma_db(height_m, true),
            sigma_nlos_db: m.shadow_sigma_db(height_m, false),
        })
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
