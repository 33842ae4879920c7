//! Every learner variant trains inside the mask (the environment's debug
//! assertion fails on an illegal move), lands every episode under the
//! deadline, is deterministic, and resumes exactly from its saved state.

use skycell::config::{Config, Schedule, StateKind};
use skycell::training::{self, Silent, Trainer};

fn variants() -> Vec<(&'static str, Config)> {
    let base = || {
        let mut c = Config::default();
        c.area.grid = 8;
        c.flight.steps = 20;
        c.abs.start = vec![[50.0, 50.0], [2950.0, 50.0]];
        c.abs.end = vec![[2950.0, 2950.0], [50.0, 2950.0]];
        c.learning.episodes = 60;
        c
    };
    let mut out = vec![("q", base())];
    let mut c = base();
    c.learning.update = "double-q".into();
    out.push(("double-q", c));
    for n in [1, 3, 8] {
        let mut c = base();
        c.learning.update = "n-step".into();
        c.learning.set("n_step", n);
        let name = match n {
            1 => "n-step 1",
            3 => "n-step 3",
            _ => "n-step 8",
        };
        out.push((name, c));
    }
    let mut c = base();
    c.learning.alpha_schedule = Schedule::Visits;
    c.learning.alpha = 1.0;
    c.learning.alpha_final = 0.05;
    out.push(("visits", c));
    let mut c = base();
    c.learning.state = StateKind::CellTime;
    c.learning.update = "double-q".into();
    c.learning.alpha_schedule = Schedule::Visits;
    c.learning.q_init = 500.0;
    out.push(("cell-time double-q visits", c));
    for map in ["cell", "cell-step"] {
        let mut c = base();
        c.learning.state = StateKind::CellTime;
        c.learning.update = "model".into();
        c.learning.set("model_map", map);
        c.learning.epsilon = 0.0;
        out.push((if map == "cell" { "model" } else { "model cell-step" }, c));
    }
    // The recommended map: windows of 20 steps shrunk toward their cell with
    // a prior of 10, on the team reward and the difference reward too.
    let mut c = base();
    c.learning.state = StateKind::CellTime;
    c.learning.update = "model".into();
    c.learning.set("model_map", "cell-window");
    c.learning.set("model_window", 20);
    c.learning.set("model_prior", 10.0);
    c.learning.epsilon = 0.0;
    out.push(("model cell-window prior", c.clone()));
    c.reward.rate_of = skycell::config::RateOf::All;
    out.push(("model cell-window prior, team reward", c.clone()));
    c.reward.rate_of = skycell::config::RateOf::Difference;
    out.push(("model cell-window prior, difference reward", c));
    // What the ABS sees of its users who move, a new day each episode.
    let mut c = base();
    c.learning.state = StateKind::Sight;
    c.learning.sight_radius_m = 800.0;
    c.users.mobility = "random-waypoint".into();
    c.users.speed_min_mps = 5.0;
    c.users.speed_max_mps = 15.0;
    c.users.redraw = skycell::config::Redraw::Episode;
    out.push(("sight, users who move", c));
    out
}

#[test]
fn every_variant_lands_every_episode_and_is_deterministic() {
    for (name, c) in variants() {
        let sc = c.validate().unwrap();
        let a = training::train(&sc, &mut Silent);
        for r in &a.records {
            assert!(r.abs.iter().all(|x| x.arrived), "{name}: episode {} did not land", r.episode);
            assert!(r.avg_sum_rate.is_finite());
        }
        assert!(a.agents.iter().all(|t| t.q.iter().all(|v| v.is_finite())), "{name}");
        let b = training::train(&sc, &mut Silent);
        assert_eq!(a.records, b.records, "{name}: not deterministic");
        assert_eq!(a.agents, b.agents, "{name}");
        let (e, _) = training::evaluate_greedy(&sc, &a.agents, 4);
        assert_eq!(e.arrival_rate, 1.0, "{name}");
    }
}

#[test]
fn variants_differ_from_the_paper_update() {
    let v = variants();
    let q = training::train(&v[0].1.validate().unwrap(), &mut Silent);
    for (name, c) in &v[1..] {
        let r = training::train(&c.validate().unwrap(), &mut Silent);
        if *name == "n-step 1" {
            assert_eq!(r.agents, q.agents, "n-step with n = 1 is the one-step update");
        } else {
            assert_ne!(r.agents, q.agents, "{name} changed nothing");
        }
    }
}

#[test]
fn resuming_with_the_learner_state_equals_an_uninterrupted_run() {
    for (name, c) in variants() {
        let sc = c.validate().unwrap();
        let full = training::train(&sc, &mut Silent);
        let mut t = Trainer::new(&sc);
        let mut records: Vec<_> = (0..25).map(|_| t.run_episode()).collect();
        // Through the checkpoint's JSON, as the CLI does.
        let saved = serde_json::to_string(&t.learners).unwrap();
        let learners = serde_json::from_str(&saved).unwrap();
        let mut t2 = Trainer::resume_with(&sc, t.agents.clone(), learners, t.episode);
        records.extend((25..60).map(|_| t2.run_episode()));
        assert_eq!(records, full.records, "{name}");
        assert_eq!(t2.agents, full.agents, "{name}");
    }
}

/// Free arrival: a flight that has not landed at T is truncated, not
/// terminated, so the last move still bootstraps from the next state.
#[test]
fn truncation_at_t_bootstraps_in_free_mode() {
    let mut c = Config::default();
    c.abs.start = vec![[50.0, 50.0]];
    c.abs.end = vec![[2950.0, 2950.0]];
    c.flight.steps = 1;
    c.flight.arrival = skycell::config::Arrival::Free;
    c.learning.q_init = 100.0;
    c.learning.episodes = 1;
    let sc = c.validate().unwrap();
    let mut t = Trainer::new(&sc);
    let rec = t.run_episode();
    assert_eq!((rec.steps, rec.abs[0].arrived), (1, false));
    let r = rec.abs[0].ret;
    let (alpha, gamma, q0) = (0.1, 0.9, 100.0);
    // The one updated entry: Q(start, a) = q0 + alpha (r + gamma q0 - q0); a
    // terminal target would give q0 + alpha (r - q0).
    let changed: Vec<f64> = t.agents[0].q.iter().copied().filter(|&v| v != q0).collect();
    assert_eq!(changed.len(), 1);
    assert!((changed[0] - (q0 + alpha * (r + gamma * q0 - q0))).abs() < 1e-9, "{changed:?}, r = {r}");
}

/// A golden value of a short training run of the paper scenario: any change
/// to the channel, the allocation, the learner or a random stream moves it.
#[test]
fn a_short_paper_training_is_stable() {
    let mut c = Config::default();
    c.learning.episodes = 30;
    let sc = c.validate().unwrap();
    let run = training::train(&sc, &mut Silent);
    let last = run.records.last().unwrap();
    let sum: f64 = run.records.iter().map(|r| r.avg_sum_rate).sum();
    let q: f64 = run.agents.iter().flat_map(|a| a.q.iter()).sum();
    assert_eq!(
        (last.steps, sum.to_bits(), q.to_bits()),
        GOLDEN_TRAINING,
        "steps {}, sum of avg sum-rates {sum:.17}, sum of Q {q:.17}",
        last.steps
    );
}

/// Sum of avg sum-rates 2746.32846261311897251, sum of Q 128935.88001253479160368.
const GOLDEN_TRAINING: (usize, u64, u64) = (100, 4658257655230392988, 4683596819417531920);
