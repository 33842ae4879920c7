//! Extending skycell from outside the library, as docs/extending.md shows:
//! a planner and a mobility model written here, flown through the library's
//! own comparison and environment.

use std::sync::Arc;

use skycell::config::Config;
use skycell::environment::Environment;
use skycell::experiments::compare::compare;
use skycell::geometry::ActionMask;
use skycell::mobility::{Area, UserMotion, UserPaths};
use skycell::planning::{self, Context, Planned, Planner, Role};
use skycell::policy::Policy;
use skycell::rng::SimRng;
use skycell::scenario::Scenario;

/// Every user walks east at `speed_mps`, stopping at the area's edge.
#[derive(Debug)]
struct East {
    speed_mps: f64,
}

impl UserMotion for East {
    fn fill(&self, _rng: &mut SimRng, dt: f64, area: &Area, out: &mut UserPaths) {
        let k = out.users;
        for t in 1..=out.steps {
            for u in 0..k {
                let p = out.xy[(t - 1) * k + u];
                out.xy[t * k + u] = [(p[0] + self.speed_mps * dt).min(area.max[0]), p[1]];
            }
        }
    }
}

/// Always the lowest-index allowed move.
struct FirstMove;

impl Policy for FirstMove {
    fn act(&self, _j: usize, _cell: usize, _t: usize, mask: ActionMask, _rng: &mut SimRng) -> usize {
        mask.nth(0)
    }
}

struct FirstMovePlanner;

impl Planner for FirstMovePlanner {
    fn name(&self) -> &'static str {
        "first-move"
    }
    fn about(&self) -> &'static str {
        "the lowest-index allowed move, every step"
    }
    fn role(&self) -> Role {
        Role::Baseline
    }
    fn plan<'a>(&self, _ctx: &mut Context<'a>) -> Planned<'a> {
        Planned::policy(FirstMove)
    }
}

fn tiny() -> Arc<Scenario> {
    let mut c = Config::default();
    c.area.grid = 6;
    c.area.x_max = 600.0;
    c.area.y_max = 600.0;
    c.abs.start = vec![[50.0, 50.0], [550.0, 50.0]];
    c.abs.end = vec![[550.0, 550.0], [50.0, 550.0]];
    c.flight.steps = 14;
    c.users.positions = vec![[100.0, 400.0], [500.0, 200.0], [300.0, 300.0], [50.0, 550.0]];
    c.gbs.position = [300.0, 300.0];
    c.eval.flights = 4;
    c.validate().unwrap()
}

#[test]
fn a_mobility_model_written_outside_moves_the_users_of_the_environment() {
    let still = tiny();
    let sc = still.with_motion(Arc::new(East { speed_mps: 2.0 }));
    assert!(sc.motion.moves());
    let mut env = Environment::new(&sc);
    env.reset();
    let dt = sc.step_s;
    for t in 0..=sc.steps {
        for (k, p) in env.user_positions(t).iter().enumerate() {
            let want = (still.users[k][0] + 2.0 * dt * t as f64).min(600.0);
            assert!((p[0] - want).abs() < 1e-9 && p[1] == still.users[k][1], "user {k} after step {t}: {p:?}");
        }
    }
    // The step reads them: the same flight earns other rates than with the
    // users standing still.
    let fly = |sc: &Arc<Scenario>| {
        let planners: Vec<&dyn Planner> = vec![planning::find("direct").unwrap()];
        compare(sc, &planners, 4, 4, None).methods[0].avg_sum_rate.mean
    };
    let (moving, standing) = (fly(&sc), fly(&still));
    assert!(moving.is_finite() && (moving - standing).abs() > 1e-6, "{moving} vs {standing}");
}

#[test]
fn a_planner_written_outside_is_compared_beside_the_built_in_ones() {
    let sc = tiny();
    let planners: Vec<&dyn Planner> = vec![planning::find("direct").unwrap(), &FirstMovePlanner];
    let c = compare(&sc, &planners, 4, 4, None);
    assert_eq!(c.methods.iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["direct", "first-move"]);
    let first = &c.methods[1];
    // Its flights are legal and land (the deadline mask forces them home).
    assert_eq!(first.arrival_rate, 1.0);
    for p in &first.trajectories {
        for w in p.windows(2) {
            assert!(((w[0][0] - w[1][0]).abs() + (w[0][1] - w[1][1]).abs() - 100.0).abs() < 1e-9);
        }
    }
}
