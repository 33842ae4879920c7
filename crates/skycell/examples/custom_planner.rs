//! A planner written outside the library, compared beside the built-in ones.
//!
//! `nearest-user`: each ABS flies towards the user of its own that is
//! nearest to its start, hovers there (stepping back and forth), and leaves
//! just in time to land at step T. It knows the users' positions but not the
//! channel, so it sits between `direct` and the model-based `hover`.
//!
//! Run: `cargo run --release -p skycell --example custom_planner`.
//! Inside the library the same planner would be one file,
//! `planning/nearest_user.rs`, and one line in `planning::PLANNERS`; the CLI
//! (`compare --methods`), `compare.json` and the Python package then list it.

use std::sync::Arc;

use skycell::agent::Seen;
use skycell::config::Config;
use skycell::geometry::ActionMask;
use skycell::planning::{Context, Planned, Planner, Role};
use skycell::policy::Policy;
use skycell::rng::SimRng;
use skycell::scenario::Scenario;

/// Flies to a fixed target cell per ABS, then keeps within one move of it
/// until it must leave to land by T.
struct ToTarget {
    sc: Arc<Scenario>,
    target: Vec<usize>,
}

impl Policy for ToTarget {
    fn act(&self, j: usize, cell: usize, _t: usize, _seen: &Seen, mask: ActionMask, _rng: &mut SimRng) -> usize {
        let grid = &self.sc.grid();
        let goal = if cell == self.target[j] { self.sc.end()[j] } else { self.target[j] };
        // The allowed move that gets closest to the goal (the mask already
        // forces the ABS home in time).
        mask.iter()
            .min_by_key(|&a| grid.step(cell, a).map_or(usize::MAX, |n| grid.manhattan(n, goal)))
            .expect("a flying ABS always has a move")
    }
}

/// The `nearest-user` method.
struct NearestUser;

impl Planner for NearestUser {
    fn name(&self) -> &'static str {
        "nearest-user"
    }

    fn about(&self) -> &'static str {
        "fly to the own user nearest to the start, hover there, leave just in time"
    }

    fn role(&self) -> Role {
        Role::Baseline
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let sc = ctx.sc;
        let target = (0..sc.num_abs())
            .map(|j| {
                let start = sc.grid().centre(sc.start()[j]);
                let d2 = |k: usize| (sc.users()[k][0] - start[0]).powi(2) + (sc.users()[k][1] - start[1]).powi(2);
                let nearest = sc.users_of()[j].iter().copied().min_by(|&a, &b| d2(a).total_cmp(&d2(b)));
                nearest.map_or(sc.end()[j], |k| sc.grid().snap(sc.users()[k]))
            })
            .collect();
        Planned::policy(ToTarget { sc: Arc::clone(sc), target })
    }
}

fn main() {
    let mut cfg = Config::default();
    cfg.learning.episodes = 500; // a short training for the learner's row
    let sc = cfg.validate().expect("the default config is valid");
    // Ours, registered by one line: a baseline, so compare's default
    // methods now hold it (last). All of them but the (slow) optimum.
    skycell::planning::register(NearestUser).expect("a new name");
    let names = skycell::planning::default_names(sc.config());
    let planners: Vec<&dyn Planner> =
        names.iter().filter(|n| **n != "optimum").filter_map(|n| skycell::planning::find(n)).collect();
    let cmp = skycell::experiments::compare::compare(&sc, &planners, 20, 16, None);
    print!("{}", skycell::experiments::compare::markdown(&cmp));
    let ours = cmp.methods.iter().find(|r| r.name == "nearest-user").expect("our row");
    assert_eq!(ours.arrival_rate, 1.0, "the deadline mask lands every flight");
}
