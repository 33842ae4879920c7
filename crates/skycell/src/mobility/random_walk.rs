//! Random walk: a direction uniform on [0, 2 pi) and a speed uniform in
//! [`speed_min_mps`, `speed_max_mps`], held for `walk_interval_s`, then new
//! ones, reflected at the area's edges (module docs of [`super`]).

use std::f64::consts::PI;

use std::sync::Arc;

use super::models::{Build, BuiltinModel, Moving, builtin};
use super::{Area, UserMotion, UserPaths, speed_between, speeds};
use crate::config::UsersConfig;
use crate::config::check::positive;
use crate::rng::{SimRng, unit_f64};

/// `[users] mobility = "random-walk"`, registered in [`super::MODELS`].
pub(super) static MODEL: BuiltinModel = builtin(
    "random-walk",
    "a uniform direction and speed for walk_interval_s, reflected at the edges",
    &["speed_min_mps", "speed_max_mps", "walk_interval_s"],
    Build {
        check: |u| {
            speeds(u)?;
            positive("[users] walk_interval_s", u.walk_interval_s).map(|_| ())
        },
        build: |c| Ok(Moving::Model(Arc::new(RandomWalk::of(&c.users)))),
    },
);

/// Random walk's parameters, from `[users]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomWalk {
    /// Lowest and highest speed, m/s.
    pub speed_mps: [f64; 2],
    /// Time between new directions and speeds, s.
    pub walk_interval_s: f64,
}

impl RandomWalk {
    /// The model of `[users]`.
    pub fn of(u: &UsersConfig) -> Self {
        Self { speed_mps: [u.speed_min_mps, u.speed_max_mps], walk_interval_s: u.walk_interval_s }
    }
}

impl UserMotion for RandomWalk {
    fn fill(&self, rng: &mut SimRng, dt: f64, area: &Area, out: &mut UserPaths) {
        let k = out.users;
        let interval = self.walk_interval_s.max(1e-9);
        for u in 0..k {
            let mut p = out.xy[u];
            let mut vel = [0.0; 2];
            let mut until_turn = 0.0;
            let mut unused = [0.0; 2];
            for t in 1..=out.steps {
                let mut left = dt;
                while left > 0.0 {
                    if until_turn <= 0.0 {
                        let phi = 2.0 * PI * unit_f64(rng);
                        let s = speed_between(self.speed_mps, rng);
                        vel = [s * phi.cos(), s * phi.sin()];
                        until_turn = interval;
                    }
                    let used = until_turn.min(left);
                    let mut d = [vel[0] * used, vel[1] * used];
                    p = area.reflect(p, &mut d, &mut unused);
                    // A reflection mirrors the heading too.
                    vel = [d[0].signum() * vel[0].abs(), d[1].signum() * vel[1].abs()];
                    until_turn -= used;
                    left -= used;
                }
                out.xy[t * k + u] = p;
            }
        }
    }
}
