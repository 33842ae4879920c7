//! The paper's path loss (eqs. 4-8, docs/model.md 4): Al-Hourani's LoS
//! probability over elevation with two excess losses on free space.
//!
//! For a transmitter at height h (m) and horizontal distance L (m) from a
//! ground user:
//! - d = sqrt(L^2 + h^2), elevation theta = atan(h / L) in **degrees**
//!   (90 degrees straight under the transmitter);
//! - P_LoS = 1 / (1 + a exp(-b (theta - a)))  (eq. 5);
//! - FSPL = (4 pi f_c d / c)^2, linear;
//! - mean path loss PL = FSPL (P_LoS eta_LoS + (1 - P_LoS) eta_NLoS), linear
//!   (eqs. 6-8, with the excess losses as linear factors as in the paper).

use std::sync::Arc;

use super::models::{BuiltinModel, builtin};
use super::{Channel, PathLoss, SPEED_OF_LIGHT_MPS, elevation_deg};
use crate::config::check::{finite, positive};
use crate::config::{ChannelConfig, Config};
use crate::error::ConfigError;

/// `[channel] model = "al-hourani"`, registered in [`super::MODELS`].
pub(super) static MODEL: BuiltinModel =
    builtin("al-hourani", "the paper's, eqs. 5-8", &["los_a", "los_b", "eta_los", "eta_nlos"], build);

/// The paper's model of `[channel]`, its keys checked.
fn build(c: &Config) -> Result<Arc<dyn Channel>, ConfigError> {
    let ch = &c.channel;
    finite("[channel] los_a", ch.los_a)?;
    finite("[channel] los_b", ch.los_b)?;
    if ch.los_a < 0.0 {
        return Err(ConfigError::invalid("[channel] los_a", ch.los_a, "must be >= 0"));
    }
    excess_losses(ch)?;
    Ok(Arc::new(AlHourani::from(ch)))
}

/// `eta_los` and `eta_nlos`: linear factors > 0.
pub(super) fn excess_losses(ch: &ChannelConfig) -> Result<(), ConfigError> {
    positive("[channel] eta_los", ch.eta_los)?;
    positive("[channel] eta_nlos", ch.eta_nlos)?;
    Ok(())
}

/// The parameters of the paper's mean path loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlHourani {
    /// LoS parameter a.
    pub los_a: f64,
    /// LoS parameter b.
    pub los_b: f64,
    /// Carrier frequency, Hz.
    pub carrier_hz: f64,
    /// Excess loss of LoS links, linear.
    pub eta_los: f64,
    /// Excess loss of NLoS links, linear.
    pub eta_nlos: f64,
}

impl From<&ChannelConfig> for AlHourani {
    fn from(c: &ChannelConfig) -> Self {
        Self { los_a: c.los_a, los_b: c.los_b, carrier_hz: c.carrier_hz, eta_los: c.eta_los, eta_nlos: c.eta_nlos }
    }
}

impl AlHourani {
    /// Probability of a line-of-sight link at elevation `theta_deg` (eq. 5).
    #[inline]
    pub fn p_los_at(&self, theta_deg: f64) -> f64 {
        1.0 / (1.0 + self.los_a * (-self.los_b * (theta_deg - self.los_a)).exp())
    }

    /// Free-space path loss at distance `d_m`, linear.
    #[inline]
    pub fn fspl(&self, d_m: f64) -> f64 {
        let x = 4.0 * std::f64::consts::PI * self.carrier_hz * d_m / SPEED_OF_LIGHT_MPS;
        x * x
    }
}

impl PathLoss for AlHourani {
    #[inline]
    fn p_los(&self, height_m: f64, horizontal_m: f64) -> f64 {
        self.p_los_at(elevation_deg(height_m, horizontal_m))
    }

    fn path_loss_los(&self, height_m: f64, horizontal_m: f64) -> f64 {
        self.fspl(horizontal_m.hypot(height_m)) * self.eta_los
    }

    fn path_loss_nlos(&self, height_m: f64, horizontal_m: f64) -> f64 {
        self.fspl(horizontal_m.hypot(height_m)) * self.eta_nlos
    }

    /// FSPL (P eta_LoS + (1 - P) eta_NLoS), in this order of operations.
    #[inline]
    fn path_loss(&self, height_m: f64, horizontal_m: f64) -> f64 {
        let d = horizontal_m.hypot(height_m);
        let p = self.p_los(height_m, horizontal_m);
        self.fspl(d) * (p * self.eta_los + (1.0 - p) * self.eta_nlos)
    }

    fn shadow_sigma_db(&self, _height_m: f64, _los: bool) -> f64 {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channel::{budget, dbm_to_w, to_db};
    use approx::assert_relative_eq;

    fn model() -> AlHourani {
        AlHourani::from(&ChannelConfig::default())
    }

    #[test]
    fn p_los_at_theta_equal_a_is_one_over_one_plus_a() {
        let m = model();
        assert_relative_eq!(m.p_los_at(5.0), 1.0 / 6.0, epsilon = 1e-15);
        assert!(m.p_los_at(90.0) > 0.999_999);
        assert!(m.p_los_at(0.0) < 0.1);
    }

    #[test]
    fn fspl_at_one_km_and_2ghz() {
        // 20 log10(4 pi d f / c) = 98.47 dB at 1 km, 2 GHz.
        let m = model();
        assert_relative_eq!(to_db(m.fspl(1000.0)), 98.468383, epsilon = 1e-3);
    }

    #[test]
    fn straight_under_is_ninety_degrees_and_los() {
        let m = model();
        assert_eq!(elevation_deg(100.0, 0.0), 90.0);
        assert_relative_eq!(elevation_deg(100.0, 100.0), 45.0, epsilon = 1e-12);
        // Under the ABS: PL ~ FSPL(100 m) = 78.47 dB, LoS almost surely.
        assert_relative_eq!(to_db(m.path_loss(100.0, 0.0)), 78.468383, epsilon = 1e-3);
    }

    #[test]
    fn far_links_are_nlos_and_lose_13_db_more() {
        let m = model();
        let b = budget(&m, 100.0, 5000.0);
        assert!(b.p_los < 0.05);
        let free = to_db(m.fspl(5000f64.hypot(100.0)));
        let excess = b.path_loss_db - free;
        assert!(excess > 12.0 && excess < to_db(20.0) + 1e-9, "excess {excess}");
    }

    #[test]
    fn noise_default_is_minus_110_dbm() {
        assert_relative_eq!(dbm_to_w(-110.0), 1e-14, max_relative = 1e-12);
        assert_relative_eq!(dbm_to_w(30.0), 1.0, max_relative = 1e-12);
    }

    #[test]
    fn path_loss_grows_with_distance() {
        let m = model();
        let mut last = 0.0;
        for i in 0..100 {
            let pl = m.path_loss(100.0, i as f64 * 50.0);
            assert!(pl > last);
            last = pl;
        }
    }
}
