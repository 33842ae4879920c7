//! `[channel]`: the air-to-ground channel, eqs. 4-8 (model 4) or the
//! aerial-vehicle models of 3GPP TR 36.777 Annex B (model 13).

use serde::{Deserialize, Serialize};

/// Small-scale fading model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fading {
    /// |rho|^2 ~ Exp(1), i.i.d. over transmitter, user, sub-channel and step.
    Rayleigh,
    /// |rho|^2 = 1: the mean path loss only.
    None,
}

/// The large-scale (path-loss) model of every link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PathLossModel {
    /// The paper's: Al-Hourani's LoS probability over elevation with two
    /// excess losses on free space (eqs. 5-8); keys `los_a`, `los_b`,
    /// `eta_los`, `eta_nlos`.
    #[serde(rename = "al-hourani")]
    AlHourani,
    /// TR 36.777 Annex B, urban macro with aerial vehicles (heights 22.5-300 m).
    #[serde(rename = "3gpp-uma-av")]
    UmaAv,
    /// TR 36.777 Annex B, urban micro with aerial vehicles (heights 22.5-300 m).
    #[serde(rename = "3gpp-umi-av")]
    UmiAv,
    /// TR 36.777 Annex B, rural macro with aerial vehicles (heights 10-300 m).
    #[serde(rename = "3gpp-rma-av")]
    RmaAv,
    /// A building map (`map`): line of sight decided by the buildings, the
    /// link's loss from `map_losses`.
    #[serde(rename = "map")]
    Map,
}

/// `[channel] map_losses`: the path loss a building map gives its LoS and
/// NLoS links (docs/model.md 14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MapLosses {
    /// The paper's free-space loss times `eta_los` or `eta_nlos`.
    #[serde(rename = "excess")]
    Excess,
    /// TR 36.777's UMa-AV LoS or NLoS path loss (heights 22.5-300 m).
    #[serde(rename = "3gpp-uma-av")]
    UmaAv,
    /// TR 36.777's UMi-AV LoS or NLoS path loss (heights 22.5-300 m).
    #[serde(rename = "3gpp-umi-av")]
    UmiAv,
    /// TR 36.777's RMa-AV LoS or NLoS path loss (heights 10-300 m).
    #[serde(rename = "3gpp-rma-av")]
    RmaAv,
}

impl PathLossModel {
    /// Every model, in documentation order.
    pub const ALL: [PathLossModel; 5] = [Self::AlHourani, Self::UmaAv, Self::UmiAv, Self::RmaAv, Self::Map];

    /// The name a config file uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::AlHourani => "al-hourani",
            Self::UmaAv => "3gpp-uma-av",
            Self::UmiAv => "3gpp-umi-av",
            Self::RmaAv => "3gpp-rma-av",
            Self::Map => "map",
        }
    }

    /// The `[channel]` keys that only this model reads.
    pub fn own_keys(self) -> &'static [&'static str] {
        match self {
            Self::AlHourani => &["los_a", "los_b", "eta_los", "eta_nlos"],
            Self::UmaAv | Self::UmiAv | Self::RmaAv => &["shadowing", "shadow_seed", "shadow_decorrelation_m"],
            Self::Map => &["map", "map_origin_m", "map_pixel_m", "map_losses", "eta_los", "eta_nlos"],
        }
    }
}

impl MapLosses {
    /// The TR 36.777 environment whose LoS / NLoS losses a map's links
    /// take; `None` for the excess losses.
    pub fn environment(self) -> Option<crate::channel::Environment> {
        use crate::channel::Environment;
        match self {
            Self::Excess => None,
            Self::UmaAv => Some(Environment::Uma),
            Self::UmiAv => Some(Environment::Umi),
            Self::RmaAv => Some(Environment::Rma),
        }
    }

    /// The name a config file uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Excess => "excess",
            Self::UmaAv => "3gpp-uma-av",
            Self::UmiAv => "3gpp-umi-av",
            Self::RmaAv => "3gpp-rma-av",
        }
    }
}

section! {
    /// Air-to-ground channel: eqs. 4-8 (docs/model.md 4) or TR 36.777 (docs/model.md 13).
    ChannelConfig {
        /// "al-hourani" (the paper's, eqs. 5-8), "3gpp-uma-av", "3gpp-umi-av" or "3gpp-rma-av" (TR 36.777 Annex B), or "map" (line of sight from a building map).
        model: PathLossModel = PathLossModel::AlHourani,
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
}
