//! `[learning] state = "sight"`: what an ABS sees of its users online. The
//! evaluator shows every policy the users where they are now (never later)
//! and the users the ABS serves; the learner's row is the sight of that.

use std::sync::{Arc, Mutex};

use skycell::agent::{Seen, Sight};
use skycell::config::{Config, Redraw, StateKind};
use skycell::environment::Environment;
use skycell::geometry::ActionMask;
use skycell::mobility::FlightOf;
use skycell::policy::Policy;
use skycell::rng::SimRng;
use skycell::scenario::Scenario;
use skycell::training::{self, Trainer};

fn moving() -> Arc<Scenario> {
    let mut c = Config::default();
    c.area.grid = 10;
    c.flight.steps = 30;
    c.users.mobility = "random-waypoint".into();
    c.users.speed_min_mps = 5.0;
    c.users.speed_max_mps = 15.0;
    c.users.redraw = Redraw::Episode;
    c.learning.state = StateKind::Sight;
    c.validate().unwrap()
}

/// What each call saw: (ABS, step, cell, its position, the users, served).
type Seens = Vec<(usize, usize, usize, [f64; 2], Vec<[f64; 2]>, Vec<usize>)>;

/// Flies the lowest allowed move and writes down what it was shown.
struct Recorder(Mutex<Seens>);

impl Policy for Recorder {
    fn act(&self, j: usize, cell: usize, t: usize, seen: &Seen, mask: ActionMask, _rng: &mut SimRng) -> usize {
        self.0.lock().unwrap().push((j, t, cell, seen.at, seen.users.to_vec(), seen.served.to_vec()));
        mask.nth(0)
    }
}

#[test]
fn a_policy_sees_the_users_where_they_are_now_and_the_ones_it_serves() {
    let sc = moving();
    let rec = Recorder(Mutex::new(Vec::new()));
    let f = 2;
    training::fly(&sc, &rec, f);
    let truth = Environment::for_flight(&sc, FlightOf::Eval(f)).user_paths().unwrap().clone();
    let seen = rec.0.into_inner().unwrap();
    assert!(seen.len() >= 2 * 10, "both ABSs decide every step until they land");
    for (j, t, cell, at, users, served) in seen {
        // Decided before step t: the positions after t - 1 steps, not later.
        assert_eq!(users, truth.at(t - 1), "ABS {j} at step {t}");
        assert_ne!(users, truth.at(t), "the users moved in step {t}: the next positions are not shown");
        assert_eq!(at, sc.grid().centre(cell));
        // Association "mod": ABS j serves users j, j + 2, ...
        assert_eq!(served, (j..sc.users().len()).step_by(2).collect::<Vec<_>>());
    }
}

#[test]
fn the_learner_updates_the_row_of_what_it_saw() {
    let mut c = moving().config().clone();
    c.abs.start.truncate(1);
    c.abs.end.truncate(1);
    c.learning.q_init = 0.0;
    c.learning.epsilon = 1.0;
    let sc = c.validate().unwrap();
    let mut t = Trainer::new(&sc);
    assert_eq!(t.agents[0].states, Sight::COUNT);
    // Every step's (row, action) from the environment of the same episode.
    let mut env = Environment::new(&sc);
    env.begin_flight(FlightOf::Train(0));
    let rec = t.run_episode();
    assert!(rec.steps > 0);
    let half = [0.5 * sc.grid().dx, 0.5 * sc.grid().dy];
    let first =
        Seen { at: sc.grid().centre(sc.start()[0]), half, users: env.user_positions(0), served: env.users_of(0) };
    let row = Sight::of(&first, c.learning.sight_radius_m).0 as usize;
    // The first move's row took the first update: one entry of it is no
    // longer q_init (rewards are not zero), and the table has 17 rows only.
    let q = &t.agents[0].q;
    assert_eq!(q.len(), 17 * sc.grid().actions());
    let a = sc.grid().actions();
    assert!(q[row * a..(row + 1) * a].iter().any(|&v| v != 0.0), "row {row} updated");
}
