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
//! Inside the library the same model would be one file,
//! `mobility/rush_hour.rs`, and one arm in `mobility::model_of` (with its
//! `[users] mobility` value and keys); from outside,
//! `Scenario::with_motion` is the one line that uses it.

use std::sync::Arc;

use skycell::config::Config;
use skycell::mobility::{Area, UserMotion, UserPaths};
use skycell::planning::{self, Planner};
use skycell::rng::{SimRng, unit_f64};

/// Users walking to the centre of the area.
#[derive(Debug)]
struct RushHour {
    /// The slowest and fastest walker, m/s.
    speeds_mps: [f64; 2],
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
    let sc = Config::default().validate().expect("the default config is valid");
    let sc = sc.with_motion(Arc::new(RushHour { speeds_mps: [0.8, 1.6] }));
    let names = ["direct", "greedy", "stale", "mpc-hold", "mpc-velocity", "clairvoyant"];
    let planners: Vec<&dyn Planner> = names.iter().map(|n| planning::find(n).expect("a built-in planner")).collect();
    let cmp = skycell::experiments::compare::compare(&sc, &planners, 10, 8, None);
    print!("{}", skycell::experiments::compare::markdown(&cmp));
    assert!(cmp.methods.iter().all(|r| r.arrival_rate == 1.0), "the deadline mask lands every flight");
}
