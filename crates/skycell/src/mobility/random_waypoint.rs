//! Random waypoint: a target uniform over the area, a speed uniform in
//! [`speed_min_mps`, `speed_max_mps`], straight there, a pause of
//! `pause_s`, again (module docs of [`super`]).

use std::sync::Arc;

use super::models::{Build, BuiltinModel, Moving, builtin};
use super::{Area, UserMotion, UserPaths, speed_between, speeds};
use crate::config::UsersConfig;
use crate::config::check::non_negative;
use crate::rng::SimRng;

/// `[users] mobility = "random-waypoint"`, registered in [`super::MODELS`].
pub(super) static MODEL: BuiltinModel = builtin(
    "random-waypoint",
    "to a uniform point at a uniform speed, pause, again",
    &["speed_min_mps", "speed_max_mps", "pause_s"],
    Build {
        check: |u| {
            speeds(u)?;
            non_negative("[users] pause_s", u.pause_s).map(|_| ())
        },
        build: |c| Ok(Moving::Model(Arc::new(RandomWaypoint::of(&c.users)))),
    },
);

/// Random waypoint's parameters, from `[users]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomWaypoint {
    /// Lowest and highest speed, m/s.
    pub speed_mps: [f64; 2],
    /// Pause at each waypoint, s.
    pub pause_s: f64,
}

impl RandomWaypoint {
    /// The model of `[users]`.
    pub fn of(u: &UsersConfig) -> Self {
        Self { speed_mps: [u.speed_min_mps, u.speed_max_mps], pause_s: u.pause_s }
    }
}

impl UserMotion for RandomWaypoint {
    fn fill(&self, rng: &mut SimRng, dt: f64, area: &Area, out: &mut UserPaths) {
        let k = out.users;
        // Per user, one leg at a time, so a user's draws do not depend on
        // the others'.
        for u in 0..k {
            let mut p = out.xy[u];
            let mut target = area.uniform(rng);
            let mut v = speed_between(self.speed_mps, rng);
            let mut pause = 0.0f64;
            for t in 1..=out.steps {
                let mut left = dt;
                while left > 0.0 {
                    if pause > 0.0 {
                        let used = pause.min(left);
                        pause -= used;
                        left -= used;
                        continue;
                    }
                    let (dx, dy) = (target[0] - p[0], target[1] - p[1]);
                    let dist = dx.hypot(dy);
                    let reach = v * left;
                    if reach < dist {
                        p = [p[0] + dx / dist * reach, p[1] + dy / dist * reach];
                        left = 0.0;
                    } else {
                        p = target;
                        left -= dist / v;
                        pause = self.pause_s;
                        target = area.uniform(rng);
                        v = speed_between(self.speed_mps, rng);
                    }
                }
                out.xy[t * k + u] = p;
            }
        }
    }
}
