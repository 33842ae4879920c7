//! Gauss-Markov (Liang and Haas, 1999): speed and direction drift around
//! their means with memory `gm_alpha`, reflected at the area's edges
//! (module docs of [`super`]).

use std::f64::consts::PI;

use std::sync::Arc;

use super::models::{Build, BuiltinModel, Moving, builtin};
use super::{Area, UserMotion, UserPaths};
use crate::config::UsersConfig;
use crate::config::check::{in_unit, non_negative};
use crate::error::ConfigError;
use crate::rng::normal_pair;
use crate::rng::{SimRng, unit_f64};

/// `[users] mobility = "gauss-markov"`, registered in [`super::MODELS`].
pub(super) static MODEL: BuiltinModel = builtin(
    "gauss-markov",
    "speed and direction drift around their means with memory gm_alpha, reflected at the edges",
    &["gm_alpha", "gm_mean_speed_mps", "gm_speed_std_mps", "gm_direction_std_rad"],
    Build { check, build: |c| Ok(Moving::Model(Arc::new(GaussMarkov::of(&c.users)))) },
);

/// Its keys: a memory in [0, 1], speeds and deviations >= 0.
fn check(u: &UsersConfig) -> Result<(), ConfigError> {
    in_unit("[users] gm_alpha", u.gm_alpha, false)?;
    non_negative("[users] gm_mean_speed_mps", u.gm_mean_speed_mps)?;
    non_negative("[users] gm_speed_std_mps", u.gm_speed_std_mps)?;
    non_negative("[users] gm_direction_std_rad", u.gm_direction_std_rad)?;
    Ok(())
}

/// Gauss-Markov's parameters, from `[users]`.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussMarkov {
    /// Memory alpha, mean speed (m/s), speed sd (m/s), direction sd (rad).
    pub gm: [f64; 4],
}

impl GaussMarkov {
    /// The model of `[users]`.
    pub fn of(u: &UsersConfig) -> Self {
        Self { gm: [u.gm_alpha, u.gm_mean_speed_mps, u.gm_speed_std_mps, u.gm_direction_std_rad] }
    }
}

impl UserMotion for GaussMarkov {
    fn fill(&self, rng: &mut SimRng, dt: f64, area: &Area, out: &mut UserPaths) {
        let k = out.users;
        let [alpha, mean_s, sd_s, sd_d] = self.gm;
        let keep = (1.0 - alpha * alpha).max(0.0).sqrt();
        for u in 0..k {
            let mut p = out.xy[u];
            let phi0 = 2.0 * PI * unit_f64(rng);
            // Direction as an angle, its mean as a unit vector (mirrored
            // with the heading at an edge).
            let mut mean_dir = [phi0.cos(), phi0.sin()];
            let mut dir = phi0;
            let mut s = mean_s;
            for t in 1..=out.steps {
                let (w1, w2) = normal_pair(rng);
                let d_mean = mean_dir[1].atan2(mean_dir[0]);
                // The heading drifts towards the mean by the short way round.
                let gap = (d_mean - dir + PI).rem_euclid(2.0 * PI) - PI;
                s = (alpha * s + (1.0 - alpha) * mean_s + keep * sd_s * w1).max(0.0);
                dir = dir + (1.0 - alpha) * gap + keep * sd_d * w2;
                let mut d = [s * dt * dir.cos(), s * dt * dir.sin()];
                p = area.reflect(p, &mut d, &mut mean_dir);
                if d[0] != 0.0 || d[1] != 0.0 {
                    dir = d[1].atan2(d[0]);
                }
                out.xy[t * k + u] = p;
            }
        }
    }
}
