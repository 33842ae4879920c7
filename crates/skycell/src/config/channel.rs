//! `[channel]`: the air-to-ground channel, eqs. 4-8 (model 4).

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

section! {
    /// Air-to-ground channel, eqs. 4-8 (docs/model.md 4).
    ChannelConfig {
        /// LoS probability parameter a (eq. 5).
        los_a: f64 = 5.0,
        /// LoS probability parameter b (eq. 5).
        los_b: f64 = 0.5,
        /// Carrier frequency, Hz.
        carrier_hz: f64 = 2e9,
        /// Excess loss of LoS links, linear factor.
        eta_los: f64 = 1.0,
        /// Excess loss of NLoS links, linear factor.
        eta_nlos: f64 = 20.0,
        /// "rayleigh" (|rho|^2 ~ Exp(1) per transmitter, user, sub-channel, step) or "none".
        fading: Fading = Fading::Rayleigh,
        /// Sub-channels N, shared by all ABSs.
        subchannels: usize = 8,
        /// Noise power per sub-channel, dBm (-174 dBm/Hz over 1 MHz, 4 dB noise figure).
        noise_dbm: f64 = -110.0,
    }
}
