//! What the difference reward (`[reward] rate_of = "difference"`) is aligned
//! with, measured: from one state and one set of fading draws, ABS j's move
//! is changed while the other ABS's move is held, and the change of j's F1
//! is set against the change of the team's total (every ABS's users'
//! achieved sum-rate in the step).
//!
//! F1_j = (team's total) - C_j, where C_j is the other ABSs' users' rate with
//! j's signal left out of their interference, their powers and users as they
//! chose them in the step. So the two changes are equal exactly when the
//! other ABSs' allocation does not react to j's move, and differ by how
//! C_j moves otherwise: with `interference = "previous"` the others
//! allocate against j's previous powers through the current gains (which
//! j's move sets), with `"best-response"` against its current powers, and
//! with `association = "nearest"` their users change with j's position.

use std::sync::Arc;

use skycell::channel::fading::FadingRng;
use skycell::config::{Config, Interference, RateOf};
use skycell::environment::Environment;
use skycell::scenario::Scenario;

/// (change of j's F1, change of the team's total) over every pair of moves
/// of every ABS at `states` states along a fixed walk, the others' moves
/// held; cases where an ABS lands or collides are left out (the reward of a
/// landed ABS is 0 by rule, not by F1).
fn deltas(sc: &Arc<Scenario>, states: usize) -> Vec<(f64, f64)> {
    let beta = sc.config().reward.beta_rate;
    let mut env = Environment::new(sc);
    env.reset();
    let mut rng = FadingRng::new(7);
    let mut out = Vec::new();
    let j_n = sc.num_abs();
    for t in 0..states {
        let masks: Vec<_> = (0..j_n).map(|j| env.mask(j)).collect();
        let base: Vec<usize> = masks.iter().enumerate().map(|(j, m)| m.nth((t + j) % m.count() as usize)).collect();
        for j in 0..j_n {
            let moves: Vec<usize> = masks[j].iter().collect();
            for (x, &a) in moves.iter().enumerate() {
                for &b in &moves[x + 1..] {
                    let run = |act: usize| {
                        let mut e = env.clone();
                        let mut r = rng.clone();
                        let mut acts = base.clone();
                        acts[j] = act;
                        e.step(&acts, &mut r).clone()
                    };
                    let (o1, o2) = (run(a), run(b));
                    let clean = |o: &skycell::environment::StepOutcome| {
                        !o.landed.iter().any(|&l| l) && !o.collided.iter().any(|&c| c)
                    };
                    if clean(&o1) && clean(&o2) {
                        let team = |o: &skycell::environment::StepOutcome| o.rate.iter().sum::<f64>();
                        out.push(((o1.reward[j] - o2.reward[j]) / beta, team(&o1) - team(&o2)));
                    }
                }
            }
        }
        env.step(&base, &mut rng);
        if env.done() {
            break;
        }
    }
    out
}

fn config(edit: impl Fn(&mut Config)) -> Arc<Scenario> {
    let mut c = Config::default();
    c.reward.rate_of = RateOf::Difference;
    c.reward.beta_distance = 0.0;
    c.reward.beta_collision = 0.0;
    edit(&mut c);
    c.validate().unwrap()
}

/// Mean |dF1 - dTeam| over mean |dTeam|.
fn misalignment(d: &[(f64, f64)]) -> f64 {
    let gap: f64 = d.iter().map(|(f, t)| (f - t).abs()).sum();
    let team: f64 = d.iter().map(|(_, t)| t.abs()).sum();
    gap / team
}

#[test]
fn where_the_others_allocation_cannot_react_f1_moves_exactly_with_the_team() {
    // One sub-channel and one user per ABS: the other ABS puts its whole
    // budget on its one user whatever j does, under either coupling.
    for coupling in [Interference::Previous, Interference::BestResponse] {
        let sc = config(|c| {
            c.channel.subchannels = 1;
            c.users.positions = vec![[1200.0, 900.0], [1700.0, 2100.0]];
            c.allocation.interference = coupling;
        });
        let d = deltas(&sc, 40);
        assert!(d.len() > 100, "{coupling:?}: {} cases", d.len());
        for (f, t) in &d {
            assert!((f - t).abs() <= 1e-9 * t.abs().max(1e-3), "{coupling:?}: dF1 {f} vs dTeam {t}");
        }
        // And the changes are not all zero: the test moves something.
        assert!(d.iter().filter(|(_, t)| t.abs() > 1e-6).count() > d.len() / 2);
    }
}

#[test]
fn on_the_paper_scenario_the_alignment_is_close_but_not_exact() {
    for (name, edit) in [
        ("previous", Box::new(|_: &mut Config| {}) as Box<dyn Fn(&mut Config)>),
        ("best-response", Box::new(|c: &mut Config| c.allocation.interference = Interference::BestResponse)),
        (
            "nearest",
            Box::new(|c: &mut Config| {
                c.users.association = skycell::config::Association::Rule(skycell::config::AssociationRule::Nearest)
            }),
        ),
    ] {
        let d = deltas(&config(edit), 60);
        let m = misalignment(&d);
        let same_sign = d.iter().filter(|(f, t)| t.abs() > 1e-6 && f * t > 0.0).count() as f64
            / d.iter().filter(|(_, t)| t.abs() > 1e-6).count() as f64;
        eprintln!("{name}: {} cases, misalignment {m:.4}, same sign {same_sign:.4}", d.len());
        // Not exact: the other ABS's allocation reacts to j's move ...
        assert!(m > 1e-6, "{name}: misalignment {m}");
        // ... but by little: the change of F1 is the team's change to within
        // 2% (mean absolute gap over mean absolute change), with the same
        // sign in at least 99% of the cases that move the team.
        assert!(m < 0.02, "{name}: misalignment {m}");
        assert!(same_sign >= 0.99, "{name}: same sign in {same_sign}");
    }
}

/// The committed preset `name` (configs/), as the learners train on it:
/// the difference reward, no distance or collision term.
fn preset(name: &str, extra: &[&str]) -> Arc<Scenario> {
    let path = format!("{}/../../configs/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let set: Vec<String> = ["reward.rate_of=\"difference\"", "reward.beta_distance=0.0", "reward.beta_collision=0.0"]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect();
    Config::from_toml_with_overrides(&text, &set).unwrap().validate().unwrap()
}

/// (misalignment, share of the same sign) of `sc`'s moves over 30 states.
fn alignment(sc: &Arc<Scenario>) -> (f64, f64) {
    let d = deltas(sc, 30);
    let moving = d.iter().filter(|(_, t)| t.abs() > 1e-6).count();
    assert!(d.len() > 100 && moving > d.len() / 2, "{} cases, {moving} move the team", d.len());
    let same_sign = d.iter().filter(|(f, t)| t.abs() > 1e-6 && f * t > 0.0).count() as f64 / moving as f64;
    (misalignment(&d), same_sign)
}

#[test]
fn the_alignment_loosens_as_the_abss_come_closer_more_than_as_they_grow_in_number() {
    for association in ["\"mod\"", "\"nearest\""] {
        let set = format!("users.association={association}");
        // Four ABSs over the paper's 3 km: as close as two (within 5%, the
        // same sign in 96% of the cases).
        let (m4, s4) = alignment(&preset("four-abs.toml", &[set.as_str()]));
        eprintln!("four-abs {association}: misalignment {m4:.4}, same sign {s4:.4}");
        assert!(m4 > 1e-6 && m4 < 0.05 && s4 >= 0.96, "four-abs {association}: {m4}, {s4}");
        // Over 1 km (the J = 3 suite's base) the others' allocations react
        // to a move much more: loose with two ABSs, looser with three.
        let two = [set.as_str(), "abs.start=[[50.0, 50.0], [950.0, 50.0]]", "abs.end=[[950.0, 950.0], [50.0, 950.0]]"];
        let (m2, s2) = alignment(&preset("three-abs-small.toml", &two));
        let (m3, s3) = alignment(&preset("three-abs-small.toml", &[set.as_str()]));
        eprintln!("1 km {association}: J = 2 {m2:.4} ({s2:.4}), J = 3 {m3:.4} ({s3:.4})");
        assert!(m2 > 0.1 && m3 > m2 && m3 > 5.0 * m4, "1 km {association}: {m2}, {m3}");
        assert!(s3 < s2 && s2 < 0.98 && s3 > 0.8, "1 km {association}: {s2}, {s3}");
    }
}
