//! `[energy] model = "rotary-wing"`: the propulsion power of a rotary-wing
//! ABS (docs/model.md 12), the default.
//!
//! Level flight at speed V takes the power of Zeng, Xu and Zhang, "Energy
//! minimization for wireless communication with rotary-wing UAV", IEEE TWC
//! 18(4), 2019, eq. (12):
//!
//! P(V) = P0 (1 + 3 V^2 / U_tip^2)
//!      + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2)
//!      + (1/2) d0 rho s A V^3,
//!
//! with P0 = (delta / 8) rho s A Omega^3 R^3 (blade profile power),
//! Pi = (1 + k) W^(3/2) / sqrt(2 rho A) (induced power in hover) and
//! v0 = sqrt(W / (2 rho A)) (mean rotor induced velocity in hover). With
//! that paper's Table I values (the `[energy]` defaults) P(0) = 168.5 W,
//! the least power is 126 W near 10.2 m/s and the most distance per joule
//! is near 18.3 m/s.
//!
//! A move up costs P(0) dt + W dh (hovering for the step plus the work
//! against gravity over the level gap dh), a move down P(0) dt.

use std::sync::Arc;

use super::EnergyModel;
use super::models::{BuiltinModel, builtin};
use crate::config::check::{non_negative, positive};
use crate::config::{Config, EnergyConfig};
use crate::error::ConfigError;

/// `[energy] model = "rotary-wing"`, registered in [`super::MODELS`].
pub(super) static MODEL: BuiltinModel = builtin(
    "rotary-wing",
    "Zeng, Xu and Zhang's rotary-wing power, eq. (12), with their Table I",
    &[
        "weight_n",
        "air_density_kg_m3",
        "rotor_radius_m",
        "rotor_area_m2",
        "blade_speed_rad_s",
        "tip_speed_mps",
        "rotor_solidity",
        "fuselage_drag_ratio",
        "induced_correction",
        "profile_drag",
    ],
    build,
);

/// The model of `[energy]`, its keys checked: every parameter finite, the
/// physical sizes > 0, the correction factors >= 0.
fn build(c: &Config) -> Result<Arc<dyn EnergyModel>, ConfigError> {
    let e = &c.energy;
    for (k, v) in [
        ("[energy] weight_n", e.weight_n),
        ("[energy] air_density_kg_m3", e.air_density_kg_m3),
        ("[energy] rotor_radius_m", e.rotor_radius_m),
        ("[energy] rotor_area_m2", e.rotor_area_m2),
        ("[energy] blade_speed_rad_s", e.blade_speed_rad_s),
        ("[energy] tip_speed_mps", e.tip_speed_mps),
        ("[energy] rotor_solidity", e.rotor_solidity),
    ] {
        positive(k, v)?;
    }
    for (k, v) in [
        ("[energy] fuselage_drag_ratio", e.fuselage_drag_ratio),
        ("[energy] induced_correction", e.induced_correction),
        ("[energy] profile_drag", e.profile_drag),
    ] {
        non_negative(k, v)?;
    }
    Ok(Arc::new(RotaryWing::new(e)))
}

/// The rotary-wing power model of eq. (12), its constants computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotaryWing {
    /// Blade profile power in hover P0, W.
    pub p0_w: f64,
    /// Induced power in hover Pi, W.
    pub pi_w: f64,
    /// Mean rotor induced velocity in hover v0, m/s.
    pub v0_mps: f64,
    /// Tip speed U_tip, m/s.
    pub tip_speed_mps: f64,
    /// (1/2) d0 rho s A, the parasite power's factor of V^3, W s^3/m^3.
    pub parasite_w_s3_m3: f64,
    /// Weight W, N.
    pub weight_n: f64,
}

impl RotaryWing {
    /// The model of `[energy]`.
    pub fn new(e: &EnergyConfig) -> Self {
        let (rho, s, a) = (e.air_density_kg_m3, e.rotor_solidity, e.rotor_area_m2);
        Self {
            p0_w: e.profile_drag / 8.0 * rho * s * a * e.blade_speed_rad_s.powi(3) * e.rotor_radius_m.powi(3),
            pi_w: (1.0 + e.induced_correction) * e.weight_n.powf(1.5) / (2.0 * rho * a).sqrt(),
            v0_mps: (e.weight_n / (2.0 * rho * a)).sqrt(),
            tip_speed_mps: e.tip_speed_mps,
            parasite_w_s3_m3: 0.5 * e.fuselage_drag_ratio * rho * s * a,
            weight_n: e.weight_n,
        }
    }

    /// The speed of least power (the endurance speed), m/s, in (0, 60].
    pub fn min_power_speed(&self) -> f64 {
        golden_min(|v| self.power_w(v), 0.0, 60.0)
    }

    /// The speed of most distance per joule (least P(V) / V: the maximum-range
    /// speed), m/s, in (0, 60].
    pub fn max_range_speed(&self) -> f64 {
        golden_min(|v| self.power_w(v) / v, 0.1, 60.0)
    }
}

/// The minimiser of a unimodal `f` on [lo, hi] by golden-section search, to
/// 1e-9 m/s.
fn golden_min(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut fa, mut fb) = (f(a), f(b));
    while hi - lo > 1e-9 {
        if fa < fb {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - r * (hi - lo);
            fa = f(a);
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + r * (hi - lo);
            fb = f(b);
        }
    }
    (lo + hi) / 2.0
}

impl EnergyModel for RotaryWing {
    /// P(V), W: the power of level flight at speed `v` m/s (eq. 12).
    fn power_w(&self, v: f64) -> f64 {
        let v2 = v * v;
        let w2 = self.v0_mps * self.v0_mps;
        let blade = self.p0_w * (1.0 + 3.0 * v2 / (self.tip_speed_mps * self.tip_speed_mps));
        let induced = self.pi_w * ((1.0 + v2 * v2 / (4.0 * w2 * w2)).sqrt() - v2 / (2.0 * w2)).sqrt();
        blade + induced + self.parasite_w_s3_m3 * v2 * v
    }

    /// P(0) dt + W dh.
    fn climb_j(&self, dh_m: f64, step_s: f64) -> f64 {
        self.hover_w() * step_s + self.weight_n * dh_m
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn paper() -> RotaryWing {
        RotaryWing::new(&EnergyConfig::default())
    }

    /// The formula of eq. (12) written out again from the paper's symbols.
    fn eq12(v: f64) -> f64 {
        let (w, rho, r, a, omega, u_tip, s, d0, k, delta) =
            (20.0f64, 1.225f64, 0.4f64, 0.503f64, 300.0f64, 120.0f64, 0.05f64, 0.6f64, 0.1f64, 0.012f64);
        let p0 = delta / 8.0 * rho * s * a * omega.powi(3) * r.powi(3);
        let pi = (1.0 + k) * w.powf(1.5) / (2.0 * rho * a).sqrt();
        let v0 = (w / (2.0 * rho * a)).sqrt();
        p0 * (1.0 + 3.0 * v * v / (u_tip * u_tip))
            + pi * ((1.0 + v.powi(4) / (4.0 * v0.powi(4))).sqrt() - v * v / (2.0 * v0 * v0)).sqrt()
            + 0.5 * d0 * rho * s * a * v.powi(3)
    }

    #[test]
    fn the_papers_known_points() {
        let p = paper();
        // Zeng, Xu and Zhang 2019, Fig. 2 and Section II: hover 168.5 W;
        // least power about 126 W near 10.2 m/s; maximum range near 18.3 m/s.
        assert!((p.hover_w() - 168.5).abs() / 168.5 < 0.01, "{}", p.hover_w());
        assert!((p.p0_w - 79.86).abs() < 0.01 && (p.pi_w - 88.63).abs() < 0.01, "{} {}", p.p0_w, p.pi_w);
        assert!((p.v0_mps - 4.03).abs() < 0.005, "{}", p.v0_mps);
        let v_me = p.min_power_speed();
        assert!((v_me - 10.2).abs() / 10.2 < 0.01, "{v_me}");
        assert!((p.power_w(v_me) - 126.0).abs() / 126.0 < 0.01, "{}", p.power_w(v_me));
        let v_mr = p.max_range_speed();
        assert!((v_mr - 18.3).abs() / 18.3 < 0.01, "{v_mr}");
        for v in [0.0, 1.0, 5.0, 10.0, 18.3, 30.0] {
            assert!((p.power_w(v) - eq12(v)).abs() < 1e-9 * eq12(v), "P({v})");
        }
        // The stationary points by bisection on a finite difference, apart
        // from the golden section.
        let slope = |f: &dyn Fn(f64) -> f64, v: f64| f(v + 1e-6) - f(v - 1e-6);
        let root = |f: &dyn Fn(f64) -> f64| {
            let (mut lo, mut hi) = (1.0, 40.0);
            for _ in 0..60 {
                let mid = (lo + hi) / 2.0;
                if slope(f, mid) < 0.0 { lo = mid } else { hi = mid }
            }
            lo
        };
        assert!((root(&eq12) - v_me).abs() < 1e-3);
        assert!((root(&|v| eq12(v) / v) - v_mr).abs() < 1e-3);
    }
}
