//! The aerial-vehicle channel models of 3GPP TR 36.777 (V15.0.0), Annex B
//! (docs/model.md 13): LoS probability (Table B-1), path loss (Table B-2)
//! and shadow-fading deviation (Table B-3) of urban macro (UMa-AV), urban
//! micro (UMi-AV) and rural macro (RMa-AV) links with an aerial end at
//! height h_UT.
//!
//! The report describes a terrestrial base station and an aerial user; the
//! formulas are applied by reciprocity with the ABS (or the GBS) as the
//! elevated end at height h and the ground user on the ground, so
//! d3D = sqrt(d2D^2 + h^2) as in the paper's model. Frequencies are in GHz
//! and distances in metres, as in the report; log is log10.
//!
//! - LoS probability: P = 1 if d2D <= d1, else d1/d2D + exp(-d2D/p1)(1 - d1/d2D);
//!   UMa-AV (22.5 < h <= 100 m): p1 = 4300 log h - 3800, d1 = max(460 log h - 700, 18),
//!   P = 1 above 100 m; UMi-AV (22.5 < h <= 300 m): p1 = 233.98 log h - 0.95,
//!   d1 = max(294.05 log h - 432.94, 18); RMa-AV (10 < h <= 40 m):
//!   p1 = max(15021 log h - 16053, 1000), d1 = max(1350.8 log h - 1602, 18),
//!   P = 1 above 40 m.
//! - Path loss, dB: UMa-AV LoS 28.0 + 22 log d3D + 20 log fc, NLoS
//!   -17.5 + (46 - 7 log h) log d3D + 20 log(40 pi fc / 3); UMi-AV LoS
//!   max(FSPL, 30.9 + (22.25 - 0.5 log h) log d3D + 20 log fc) with
//!   FSPL = 20 log(40 pi d3D fc / 3), NLoS max(LoS, 32.4 + (43.2 - 7.6 log h) log d3D + 20 log fc);
//!   RMa-AV LoS max(23.9 - 1.8 log h, 20) log d3D + 20 log(40 pi fc / 3), NLoS
//!   max(LoS, -12 + (35 - 5.3 log h) log d3D + 20 log(40 pi fc / 3)).
//! - Shadowing deviation, dB: UMa-AV LoS 4.64 exp(-0.0066 h), NLoS 6;
//!   UMi-AV LoS max(5 exp(-0.01 h), 2), NLoS 8; RMa-AV LoS 4.2 exp(-0.0046 h), NLoS 6.
//!
//! Heights outside the model's range are refused when the scenario is
//! validated ([`Deployment::heights_m`]); horizontal distances beyond the
//! report's (4 km urban, 10 km rural, [`Deployment::max_distance_m`]) are
//! extrapolated with the same formulas.

use std::sync::Arc;

use super::models::{BuiltinModel, builtin};
use super::shadowing::Shadowed;
use super::{Channel, PathLoss};
use crate::config::Config;
use crate::config::check::non_negative;
use crate::error::ConfigError;

/// Which of the report's three deployment scenarios (its "environments").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Deployment {
    /// Urban macro (UMa-AV).
    Uma,
    /// Urban micro (UMi-AV).
    Umi,
    /// Rural macro (RMa-AV).
    Rma,
}

impl Deployment {
    /// The three, in the report's order.
    pub const ALL: [Deployment; 3] = [Self::Uma, Self::Umi, Self::Rma];

    /// The name a config file uses (`[channel] model`, `map_losses`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Uma => "3gpp-uma-av",
            Self::Umi => "3gpp-umi-av",
            Self::Rma => "3gpp-rma-av",
        }
    }

    /// The environment a config file's name means.
    pub fn named(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }

    /// The heights the aerial formulas hold for, metres: above the first,
    /// at most the second.
    pub fn heights_m(self) -> (f64, f64) {
        match self {
            Self::Uma | Self::Umi => (22.5, 300.0),
            Self::Rma => (10.0, 300.0),
        }
    }

    /// Whether the aerial formulas hold at height `h_m` ([`Self::heights_m`]).
    pub fn holds_at(self, h_m: f64) -> bool {
        let (lo, hi) = self.heights_m();
        h_m > lo && h_m <= hi
    }

    /// The horizontal distance the report gives the path loss for, metres.
    pub fn max_distance_m(self) -> f64 {
        match self {
            Self::Uma | Self::Umi => 4_000.0,
            Self::Rma => 10_000.0,
        }
    }

    /// The shadowing's decorrelation distance of NLoS links, TR 38.901
    /// Table 7.5-6, metres.
    pub fn decorrelation_m(self) -> f64 {
        match self {
            Self::Uma => 50.0,
            Self::Umi => 13.0,
            Self::Rma => 120.0,
        }
    }

    /// (p1, d1) of Table B-1 at height `h`, or `None` where P_LoS = 1.
    fn los_parameters(self, h: f64) -> Option<(f64, f64)> {
        let lh = h.log10();
        match self {
            Self::Uma if h > 100.0 => None,
            Self::Uma => Some((4300.0 * lh - 3800.0, (460.0 * lh - 700.0).max(18.0))),
            Self::Umi => Some((233.98 * lh - 0.95, (294.05 * lh - 432.94).max(18.0))),
            Self::Rma if h > 40.0 => None,
            Self::Rma => Some(((15021.0 * lh - 16053.0).max(1000.0), (1350.8 * lh - 1602.0).max(18.0))),
        }
    }
}

/// One of TR 36.777's aerial models at one carrier frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aerial {
    /// The environment.
    pub deployment: Deployment,
    /// Carrier frequency, GHz.
    pub carrier_ghz: f64,
}

/// dB to linear.
#[inline]
fn from_db(db: f64) -> f64 {
    10f64.powf(db / 10.0)
}

impl Aerial {
    /// The model of `environment` at `carrier_hz`.
    pub fn new(deployment: Deployment, carrier_hz: f64) -> Self {
        Self { deployment, carrier_ghz: carrier_hz / 1e9 }
    }

    /// LoS path loss, dB (Table B-2).
    pub fn los_db(&self, h: f64, horizontal_m: f64) -> f64 {
        let (lh, ld, fc) = (h.log10(), horizontal_m.hypot(h).log10(), self.carrier_ghz);
        let free_constant = 20.0 * (40.0 * std::f64::consts::PI * fc / 3.0).log10();
        match self.deployment {
            Deployment::Uma => 28.0 + 22.0 * ld + 20.0 * fc.log10(),
            Deployment::Umi => {
                let free = 20.0 * ld + free_constant;
                free.max(30.9 + (22.25 - 0.5 * lh) * ld + 20.0 * fc.log10())
            }
            Deployment::Rma => (23.9 - 1.8 * lh).max(20.0) * ld + free_constant,
        }
    }

    /// NLoS path loss, dB (Table B-2).
    pub fn nlos_db(&self, h: f64, horizontal_m: f64) -> f64 {
        let (lh, ld, fc) = (h.log10(), horizontal_m.hypot(h).log10(), self.carrier_ghz);
        let free_constant = 20.0 * (40.0 * std::f64::consts::PI * fc / 3.0).log10();
        match self.deployment {
            Deployment::Uma => -17.5 + (46.0 - 7.0 * lh) * ld + free_constant,
            Deployment::Umi => self.los_db(h, horizontal_m).max(32.4 + (43.2 - 7.6 * lh) * ld + 20.0 * fc.log10()),
            Deployment::Rma => self.los_db(h, horizontal_m).max(-12.0 + (35.0 - 5.3 * lh) * ld + free_constant),
        }
    }
}

impl PathLoss for Aerial {
    fn p_los(&self, height_m: f64, horizontal_m: f64) -> f64 {
        match self.deployment.los_parameters(height_m) {
            None => 1.0,
            Some((_, d1)) if horizontal_m <= d1 => 1.0,
            Some((p1, d1)) => d1 / horizontal_m + (-horizontal_m / p1).exp() * (1.0 - d1 / horizontal_m),
        }
    }

    fn path_loss_los(&self, height_m: f64, horizontal_m: f64) -> f64 {
        from_db(self.los_db(height_m, horizontal_m))
    }

    fn path_loss_nlos(&self, height_m: f64, horizontal_m: f64) -> f64 {
        from_db(self.nlos_db(height_m, horizontal_m))
    }

    fn path_loss(&self, height_m: f64, horizontal_m: f64) -> f64 {
        let p = self.p_los(height_m, horizontal_m);
        let los = self.path_loss_los(height_m, horizontal_m);
        if p >= 1.0 { los } else { p * los + (1.0 - p) * self.path_loss_nlos(height_m, horizontal_m) }
    }

    fn shadow_sigma_db(&self, h: f64, los: bool) -> f64 {
        match (self.deployment, los) {
            (Deployment::Uma, true) => 4.64 * (-0.0066 * h).exp(),
            (Deployment::Umi, true) => (5.0 * (-0.01 * h).exp()).max(2.0),
            (Deployment::Rma, true) => 4.2 * (-0.0046 * h).exp(),
            (Deployment::Uma | Deployment::Rma, false) => 6.0,
            (Deployment::Umi, false) => 8.0,
        }
    }

    fn heights_m(&self) -> Option<(f64, f64)> {
        Some(self.deployment.heights_m())
    }
}

/// The `[channel]` fields the TR 36.777 models read.
const KEYS: &[&str] = &["shadowing", "shadow_seed", "shadow_decorrelation_m"];

/// `[channel] model = "3gpp-uma-av"`, registered in [`super::MODELS`].
pub(super) static UMA: BuiltinModel =
    builtin("3gpp-uma-av", "TR 36.777 Annex B, urban macro with aerial vehicles", KEYS, |c| build(c, Deployment::Uma));
/// `[channel] model = "3gpp-umi-av"`.
pub(super) static UMI: BuiltinModel =
    builtin("3gpp-umi-av", "TR 36.777 Annex B, urban micro with aerial vehicles", KEYS, |c| build(c, Deployment::Umi));
/// `[channel] model = "3gpp-rma-av"`.
pub(super) static RMA: BuiltinModel =
    builtin("3gpp-rma-av", "TR 36.777 Annex B, rural macro with aerial vehicles", KEYS, |c| build(c, Deployment::Rma));

/// The model of `env` from `[channel]`, with its frozen shadowing draw if
/// asked; its keys and heights checked.
fn build(c: &Config, env: Deployment) -> Result<Arc<dyn Channel>, ConfigError> {
    let ch = &c.channel;
    non_negative("[channel] shadow_decorrelation_m", ch.shadow_decorrelation_m)?;
    heights_hold(c, env, env.name())?;
    let model = Aerial::new(env, ch.carrier_hz);
    if !ch.shadowing {
        return Ok(Arc::new(model));
    }
    if !c.users.stand_still() {
        return Err(ConfigError::invalid(
            "[channel] shadowing",
            true,
            format!(
                "is one draw per (place, user) of users who stand still; [users] mobility is {:?}",
                c.users.mobility
            ),
        ));
    }
    let decorrelation_m = match ch.shadow_decorrelation_m {
        0.0 => env.decorrelation_m(),
        d => d,
    };
    Ok(Arc::new(Shadowed { model, seed: ch.shadow_seed, decorrelation_m }))
}

/// Every ABS level and the GBS inside the heights `env` holds for
/// (`model`: how the config chose it).
pub(super) fn heights_hold(c: &Config, env: Deployment, model: &str) -> Result<(), ConfigError> {
    let (lo, hi) = env.heights_m();
    let rule = || format!("{model} holds for heights in ({lo}, {hi}] m");
    if let Some(&h) = c.abs.altitudes_m.iter().find(|&&h| !env.holds_at(h)) {
        return Err(ConfigError::invalid("[abs] altitudes_m", h, rule()));
    }
    let g = &c.gbs;
    if g.enabled && !env.holds_at(g.height_m) {
        return Err(ConfigError::invalid("[gbs] height_m", g.height_m, rule()));
    }
    Ok(())
}
