//! `[channel]`: the air-to-ground channel, eqs. 4-8 (model 4), the
//! aerial-vehicle models of 3GPP TR 36.777 Annex B (model 13) or a building
//! map (model 14); `model` chooses one of [`crate::channel::MODELS`].

use serde::{Deserialize, Serialize};

pub use crate::channel::Deployment;

/// Small-scale fading model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fading {
    /// |rho|^2 ~ Exp(1), i.i.d. over transmitter, user, sub-channel and step.
    Rayleigh,
    /// |rho|^2 = 1: the mean path loss only.
    None,
}

/// `[channel] map_losses`: the path loss a building map gives its LoS and
/// NLoS links (docs/model.md 14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum MapLosses {
    /// The paper's free-space loss times `eta_los` or `eta_nlos`.
    Excess,
    /// A TR 36.777 environment's LoS or NLoS path loss.
    Aerial(Deployment),
}

/// A name that is none of an enum's values, and the names it has.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown variant `{name}`, expected one of {}", expected.iter().map(|e| format!("`{e}`")).collect::<Vec<_>>().join(", "))]
pub struct UnknownName {
    /// The name given.
    pub name: String,
    /// The names of the values.
    pub expected: Vec<&'static str>,
}

/// Reads and writes each enum as the name of its value (`ALL`, `name`),
/// an unknown name refused as serde words it.
macro_rules! by_name {
    ($($t:ty),+) => {$(
        impl TryFrom<String> for $t {
            type Error = UnknownName;
            fn try_from(name: String) -> Result<Self, UnknownName> {
                Self::ALL
                    .into_iter()
                    .find(|m| m.name() == name)
                    .ok_or_else(|| UnknownName { name, expected: Self::ALL.iter().map(|m| m.name()).collect() })
            }
        }

        impl From<$t> for String {
            fn from(m: $t) -> String {
                m.name().to_string()
            }
        }
    )+};
}

by_name!(MapLosses);

impl MapLosses {
    /// Every choice, in documentation order.
    pub const ALL: [MapLosses; 4] =
        [Self::Excess, Self::Aerial(Deployment::Uma), Self::Aerial(Deployment::Umi), Self::Aerial(Deployment::Rma)];

    /// The TR 36.777 environment whose LoS / NLoS losses a map's links
    /// take; `None` for the excess losses.
    pub fn deployment(self) -> Option<Deployment> {
        match self {
            Self::Excess => None,
            Self::Aerial(e) => Some(e),
        }
    }

    /// The name a config file uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Excess => "excess",
            Self::Aerial(e) => e.name(),
        }
    }
}

section! {
    /// Air-to-ground channel: eqs. 4-8 (docs/model.md 4) or TR 36.777 (docs/model.md 13).
    ChannelConfig {
        /// "al-hourani" (the paper's, eqs. 5-8), "3gpp-uma-av", "3gpp-umi-av" or "3gpp-rma-av" (TR 36.777 Annex B), or "map" (line of sight from a building map).
        model: String = "al-hourani".to_string(),
        /// LoS probability parameter a (eq. 5; al-hourani).
        los_a: f64 = 5.0,
        /// LoS probability parameter b (eq. 5; al-hourani).
        los_b: f64 = 0.5,
        /// Carrier frequency, Hz.
        carrier_hz: f64 = 2e9,
        /// Excess loss of LoS links, linear factor (al-hourani; map with map_losses = "excess").
        eta_los: f64 = 1.0,
        /// Excess loss of NLoS links, linear factor (al-hourani; map with map_losses = "excess").
        eta_nlos: f64 = 20.0,
        /// 3GPP models: false = each link's mean path loss (LoS-probability weighted, linear); true = one frozen draw per (place, user) of its LoS state and log-normal shadowing.
        shadowing: bool = false,
        /// 3GPP models with shadowing: the seed of the LoS states and shadowing, apart from `seed`.
        shadow_seed: u64 = 1,
        /// 3GPP models with shadowing: decorrelation distance of the shadowing over ABS positions, m (0 = the model's NLoS value of TR 38.901 Table 7.5-6: UMa 50, UMi 13, RMa 120).
        shadow_decorrelation_m: f64 = 0.0,
        /// model = "map": the building heights, a NumPy .npy file of a 2-D float64/float32 array in metres, row 0 the southmost (relative to the config file).
        map: String = String::new(),
        /// model = "map": the map's south-west corner [x, y] in the area's coordinates, m.
        map_origin_m: [f64; 2] = [0.0, 0.0],
        /// model = "map": the side of a pixel, m.
        map_pixel_m: f64 = 1.0,
        /// model = "map": the loss of LoS and NLoS links: "excess" (free space times eta_los / eta_nlos) or a TR 36.777 model's LoS / NLoS path loss ("3gpp-uma-av", "3gpp-umi-av", "3gpp-rma-av", no shadowing).
        map_losses: MapLosses = MapLosses::Excess,
        /// "rayleigh" (|rho|^2 ~ Exp(1) per transmitter, user, sub-channel, step) or "none".
        fading: Fading = Fading::Rayleigh,
        /// Sub-channels N, shared by all ABSs.
        subchannels: usize = 8,
        /// Noise power per sub-channel, dBm (-174 dBm/Hz over 1 MHz, 4 dB noise figure).
        noise_dbm: f64 = -110.0,
    }
    rest
    /// The own keys of the channel models registered from outside the library.
    models: ModelKeys
}

/// The own `[channel]` keys of the channel models registered from outside
/// the library, as given (each model reads its own, with its defaults).
pub type ModelKeys = crate::registry::OwnKeys<crate::channel::models::Models>;

impl ChannelConfig {
    /// Sets a registered model's key `key`, as `[channel] key = value`
    /// would.
    pub fn set(&mut self, key: &str, value: impl Into<toml::Value>) {
        self.models.0.insert(key.to_string(), value.into());
    }
}
