//! A mobility model written outside the library, flown with the built-in
//! planners for users who move.
//!
//! `rush-hour`: every user walks straight toward the area's centre at its
//! own speed, drawn once per flight from [0.8, 1.6] m/s out of the flight's
//! stream, and stops there. Where the users crowd at the end of the flight
//! is known only to a planner that knows their future (`clairvoyant`);
//! `mpc-velocity` predicts it from their last step.
//!
//! Run: `cargo run --release -p skycell --example custom_mobility`.
//! The model is one type with its one key (`[users] rush_speeds_mps`) and
//! one line, `skycell::mobility::register::<RushHour>()`; from then on
//! `[users] mobility = "rush-hour"` moves the users by it. Inside the
//! library the same type would be one file, `mobility/rush_hour.rs`, and
//! one line in `mobility::MODELS`.

use serde::{Deserialize, Serialize};
use skycell::config::{Config, Section};
use skycell::error::ConfigError;
use skycell::mobility::{Area, MobilityModel, UserMotion, UserPaths};
use skycell::planning::{self, Planner};
use skycell::registry::Params;
use skycell::rng::{SimRng, unit_f64};

/// `[users] rush_speeds_mps`: the model's one key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RushParams {
    rush_speeds_mps: [f64; 2],
}

impl Default for RushParams {
    fn default() -> Self {
        RushParams { rush_speeds_mps: [0.8, 1.6] }
    }
}

impl Section for RushParams {
    const DOC: &'static str = "The rush-hour model's key.";
    const KEYS: &'static [(&'static str, &'static str)] =
        &[("rush_speeds_mps", "mobility = \"rush-hour\": the slowest and fastest walker, m/s.")];
}

impl Params for RushParams {
    fn check(&self) -> Result<(), ConfigError> {
        let [lo, hi] = self.rush_speeds_mps;
        if lo > 0.0 && hi >= lo && hi.is_finite() {
            Ok(())
        } else {
            Err(ConfigError::invalid("[users] rush_speeds_mps", format!("[{lo}, {hi}]"), "must be 0 < lo <= hi"))
        }
    }
}

/// Users walking to the centre of the area.
#[derive(Debug)]
struct RushHour {
    /// The slowest and fastest walker, m/s.
    speeds_mps: [f64; 2],
}

impl MobilityModel for RushHour {
    const NAME: &'static str = "rush-hour";
    const ABOUT: &'static str = "every user walks to the centre at its own speed";
    type Params = RushParams;

    fn new(p: &RushParams, _c: &Config) -> Result<Self, ConfigError> {
        Ok(RushHour { speeds_mps: p.rush_speeds_mps })
    }
}

impl UserMotion for RushHour {
    fn fill(&self, rng: &mut SimRng, dt: f64, area: &Area, out: &mut UserPaths) {
        let centre = [(area.min[0] + area.max[0]) / 2.0, (area.min[1] + area.max[1]) / 2.0];
        let k = out.users;
        let [lo, hi] = self.speeds_mps;
        let step_m: Vec<f64> = (0..k).map(|_| (lo + (hi - lo) * unit_f64(rng)) * dt).collect();
        for t in 1..=out.steps {
            for u in 0..k {
                let p = out.xy[(t - 1) * k + u];
                let (dx, dy) = (centre[0] - p[0], centre[1] - p[1]);
                let left = dx.hypot(dy);
                let f = if left <= step_m[u] { 1.0 } else { step_m[u] / left };
                out.xy[t * k + u] = [p[0] + f * dx, p[1] + f * dy];
            }
        }
    }
}

fn main() {
    skycell::mobility::register::<RushHour>().expect("a new name and key");
    let set = ["users.mobility=\"rush-hour\"".to_string(), "users.rush_speeds_mps=[0.8, 1.6]".to_string()];
    let sc = Config::from_toml_with_overrides("", &set).and_then(|c| c.validate()).expect("a valid config");
    let names = ["direct", "greedy", "stale", "mpc-hold", "mpc-velocity", "clairvoyant"];
    let planners: Vec<&dyn Planner> = names.iter().map(|n| planning::find(n).expect("a built-in planner")).collect();
    let cmp = skycell::experiments::compare::compare(&sc, &planners, 10, 8, None);
    print!("{}", skycell::experiments::compare::markdown(&cmp));
    assert!(cmp.methods.iter().all(|r| r.arrival_rate == 1.0), "the deadline mask lands every flight");
}
