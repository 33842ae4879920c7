//! The air-to-ground channel (paper eqs. 4-8, docs/model.md 4).
//!
//! For a transmitter at height h (m) and horizontal distance L (m) from a
//! ground user:
//! - d = sqrt(L^2 + h^2), elevation theta = atan(h / L) in **degrees**
//!   (90 degrees straight under the transmitter);
//! - P_LoS = 1 / (1 + a exp(-b (theta - a)))  (eq. 5);
//! - FSPL = (4 pi f_c d / c)^2, linear;
//! - mean path loss PL = FSPL (P_LoS eta_LoS + (1 - P_LoS) eta_NLoS), linear
//!   (eqs. 6-8, with the excess losses as linear factors as in the paper);
//! - gain on a sub-channel g = |rho|^2 / PL with |rho|^2 ~ Exp(1) (Rayleigh),
//!   i.i.d. over transmitter, user, sub-channel and step.
//!
//! These are pure functions of [`ChannelModel`]; the environment evaluates
//! the mean gain 1/PL once per (cell, user) and multiplies by the fading draw
//! in the hot loop.

pub mod fading;

use serde::Serialize;

use crate::config::ChannelConfig;

/// Speed of light, m/s.
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;

/// The parameters of the mean path loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelModel {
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

impl From<&ChannelConfig> for ChannelModel {
    fn from(c: &ChannelConfig) -> Self {
        Self { los_a: c.los_a, los_b: c.los_b, carrier_hz: c.carrier_hz, eta_los: c.eta_los, eta_nlos: c.eta_nlos }
    }
}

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

impl ChannelModel {
    /// Probability of a line-of-sight link at elevation `theta_deg` (eq. 5).
    #[inline]
    pub fn p_los(&self, theta_deg: f64) -> f64 {
        1.0 / (1.0 + self.los_a * (-self.los_b * (theta_deg - self.los_a)).exp())
    }

    /// Free-space path loss at distance `d_m`, linear.
    #[inline]
    pub fn fspl(&self, d_m: f64) -> f64 {
        let x = 4.0 * std::f64::consts::PI * self.carrier_hz * d_m / SPEED_OF_LIGHT_MPS;
        x * x
    }

    /// Mean path loss (linear, >= 1 for d >= c / (4 pi f_c)) of a link from
    /// height `height_m` to a ground user `horizontal_m` away.
    #[inline]
    pub fn path_loss(&self, height_m: f64, horizontal_m: f64) -> f64 {
        let d = horizontal_m.hypot(height_m);
        let p = self.p_los(elevation_deg(height_m, horizontal_m));
        self.fspl(d) * (p * self.eta_los + (1.0 - p) * self.eta_nlos)
    }

    /// The mean gain 1 / PL of that link.
    #[inline]
    pub fn mean_gain(&self, height_m: f64, horizontal_m: f64) -> f64 {
        1.0 / self.path_loss(height_m, horizontal_m)
    }

    /// The link budget at a horizontal distance, for tables and plots.
    pub fn budget(&self, height_m: f64, horizontal_m: f64) -> LinkBudget {
        let theta = elevation_deg(height_m, horizontal_m);
        LinkBudget {
            distance_m: horizontal_m,
            elevation_deg: theta,
            p_los: self.p_los(theta),
            path_loss_db: to_db(self.path_loss(height_m, horizontal_m)),
        }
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
}

/// Horizontal distance between two ground positions, metres.
#[inline]
pub fn horizontal_m(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn model() -> ChannelModel {
        ChannelModel::from(&ChannelConfig::default())
    }

    #[test]
    fn p_los_at_theta_equal_a_is_one_over_one_plus_a() {
        let m = model();
        assert_relative_eq!(m.p_los(5.0), 1.0 / 6.0, epsilon = 1e-15);
        assert!(m.p_los(90.0) > 0.999_999);
        assert!(m.p_los(0.0) < 0.1);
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
        let b = m.budget(100.0, 5000.0);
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
