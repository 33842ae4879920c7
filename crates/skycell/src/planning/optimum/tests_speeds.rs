//! Several speeds and hover (`[abs] speeds_mps`): the masks, the DP and the
//! joint DP against brute force over every sequence of moves, with the
//! moves, the landing and the collisions during a move written here again
//! from their definitions (docs/model.md 2).

use super::tests::{memo_value, tiny_with};
use super::*;
use crate::config::Config;
use crate::planning::landing_mask;

/// Hover, one cell and two cells a step on the 4 x 4 grid.
fn speeds(c: &mut Config) {
    c.abs.speeds_mps = vec![0.0, 10.0, 20.0];
}

/// The moves written out: (dx, dy, cells) in the grid's action order.
const MOVES: [(i64, i64, i64); 9] =
    [(1, 0, 1), (-1, 0, 1), (0, 1, 1), (0, -1, 1), (2, 0, 2), (-2, 0, 2), (0, 2, 2), (0, -2, 2), (0, 0, 0)];

/// (x, y) after move `a` from (x, y), if inside the 4 x 4 grid.
fn moved((x, y): (i64, i64), a: usize) -> Option<(i64, i64)> {
    let (dx, dy, _) = MOVES[a];
    let (nx, ny) = (x + dx, y + dy);
    ((0..4).contains(&nx) && (0..4).contains(&ny)).then_some((nx, ny))
}

fn cell((x, y): (i64, i64)) -> usize {
    (y * 4 + x) as usize
}

fn xy(c: usize) -> (i64, i64) {
    ((c % 4) as i64, (c / 4) as i64)
}

/// Every flight of ABS j from its start that lands within T moves, by
/// enumerating every sequence of moves inside the grid: (places, actions).
fn every_flight(sc: &Scenario, j: usize) -> Vec<(Vec<usize>, Vec<usize>)> {
    let mut out = Vec::new();
    let mut stack = vec![(vec![sc.start[j]], Vec::new())];
    while let Some((p, acts)) = stack.pop() {
        let c = *p.last().unwrap();
        if c == sc.end[j] {
            out.push((p, acts));
            continue;
        }
        if p.len() - 1 == sc.steps {
            continue;
        }
        for a in 0..MOVES.len() {
            if let Some(n) = moved(xy(c), a) {
                let (mut q, mut b) = (p.clone(), acts.clone());
                q.push(cell(n));
                b.push(a);
                stack.push((q, b));
            }
        }
    }
    out
}

/// The cell held at sub-instant i of 2 by move `a` from `c`: floor(i k / 2)
/// cells along.
fn held(c: usize, a: usize, i: i64) -> usize {
    let (dx, dy, k) = MOVES[a];
    let along = i * k / 2;
    let (x, y) = xy(c);
    cell((x + dx.signum() * along, y + dy.signum() * along))
}

/// Whether two flights share a place after a move (both flying) or at the
/// middle sub-instant of a move both make.
fn collide(a: &(Vec<usize>, Vec<usize>), b: &(Vec<usize>, Vec<usize>), steps: usize) -> bool {
    (1..=steps).any(|t| {
        let (ca, fa) = at(&a.0, t);
        let (cb, fb) = at(&b.0, t);
        let end_shared = fa && fb && ca == cb;
        let during = t <= a.1.len()
            && t <= b.1.len()
            && !(t == a.1.len() && t == b.1.len())
            && held(a.0[t - 1], a.1[t - 1], 1) == held(b.0[t - 1], b.1[t - 1], 1);
        end_shared || during
    })
}

#[test]
fn the_moves_are_the_grids() {
    let sc = tiny_with(&[(0, 0)], &[(3, 3)], 6, speeds);
    assert_eq!(sc.grid.actions(), 9);
    let names: Vec<String> = (0..9).map(|a| sc.grid.action_name(a)).collect();
    assert_eq!(names[..5], ["right x1", "left x1", "forward x1", "backward x1", "right x2"]);
    assert_eq!(names[8], "hover");
    for c in 0..16 {
        for a in 0..9 {
            assert_eq!(sc.grid.step(c, a), moved(xy(c), a).map(cell), "cell {c} action {a}");
            if sc.grid.step(c, a).is_some() {
                assert_eq!(sc.grid.held(c, a, 1), held(c, a, 1));
                assert_eq!(sc.grid.held(c, a, 2), sc.grid.step(c, a).unwrap());
            }
        }
    }
}

#[test]
fn the_mask_keeps_exactly_the_moves_after_which_a_landing_flight_exists() {
    let sc = tiny_with(&[(0, 0)], &[(3, 2)], 4, speeds);
    // The fewest moves to land from each cell, by enumeration over lengths.
    let lands_within = |c: usize, s: usize| -> bool {
        let mut here = vec![c];
        for _ in 0..=s {
            if here.contains(&sc.end[0]) {
                return true;
            }
            here = here.iter().flat_map(|&p| (0..9).filter_map(move |a| moved(xy(p), a).map(cell))).collect();
        }
        false
    };
    for c in 0..16 {
        for t in 1..=4 {
            let want: Vec<usize> =
                (0..9).filter(|&a| moved(xy(c), a).is_some_and(|n| lands_within(cell(n), 4 - t))).collect();
            let got: Vec<usize> = landing_mask(&sc, 0, c, t, 0.0).iter().collect();
            assert_eq!(got, want, "cell {c} step {t}");
        }
    }
}

#[test]
fn one_abs_dp_with_speeds_equals_brute_force() {
    let sc = tiny_with(&[(0, 0)], &[(3, 2)], 5, speeds);
    let opt = optimum(&sc, 8);
    assert!(opt.proven);
    let mut oracle = Oracle::new(&sc, 8);
    let flights = every_flight(&sc, 0);
    let best = flights
        .iter()
        .map(|(p, _)| plan_value(&sc, &Plan { paths: vec![p.clone()], grid: sc.grid.clone() }, &mut oracle))
        .fold(NEG, f64::max);
    let total = opt.value * sc.steps as f64;
    assert!((total - best).abs() < 1e-9 * best, "dp {total} brute {best}");
    // The hover move is used: the best flight stays somewhere.
    assert!(opt.plan.paths[0].windows(2).any(|w| w[0] == w[1]), "{:?}", opt.plan.paths[0]);
}

#[test]
fn two_abs_dp_with_speeds_equals_brute_force_without_collisions_during_moves() {
    for (starts, ends, steps) in
        [(vec![(0, 0), (3, 3)], vec![(3, 1), (0, 2)], 4), (vec![(0, 0), (2, 0)], vec![(3, 0), (0, 0)], 3)]
    {
        let sc = tiny_with(&starts, &ends, steps, speeds);
        let opt = optimum(&sc, 4);
        assert!(opt.proven);
        let mut oracle = Oracle::new(&sc, 4);
        let (f0, f1) = (every_flight(&sc, 0), every_flight(&sc, 1));
        let (mut best, mut memo) = (NEG, std::collections::BTreeMap::new());
        let mut crossing = 0;
        for a in &f0 {
            for b in &f1 {
                if collide(a, b, steps) {
                    crossing += 1;
                    continue;
                }
                best = best.max(memo_value(&sc, &[&a.0, &b.0], &mut oracle, &mut memo));
            }
        }
        assert!(crossing > 0, "{starts:?}: some pair collides");
        let total = opt.value * steps as f64;
        assert!((total - best).abs() < 1e-9 * best.abs().max(1.0), "{starts:?}: dp {total} brute {best}");
        let acts = |p: &[usize]| p.windows(2).map(|w| sc.grid.action_between(w[0], w[1]).unwrap()).collect();
        let plan: Vec<(Vec<usize>, Vec<usize>)> = opt.plan.paths.iter().map(|p| (p.clone(), acts(p))).collect();
        assert!(!collide(&plan[0], &plan[1], steps));
        assert_eq!(first_crossing(&sc.grid, &opt.plan.paths), None);
    }
}

#[test]
fn a_move_over_another_abs_is_a_collision_in_the_environment() {
    // ABS 0 flies two cells right over (1, 0), where ABS 1 hovers.
    let sc = tiny_with(&[(0, 0), (1, 0)], &[(3, 3), (1, 3)], 8, speeds);
    let mut env = crate::environment::Environment::new(&sc);
    let mut rng = crate::channel::fading::FadingRng::for_stream(1, crate::rng::Stream::EvalFading, &[0]);
    let out = env.step(&[4, 8], &mut rng);
    assert_eq!(out.cell, vec![2, 1]);
    assert_eq!(out.collided, vec![true, true]);
    // Hovering beside it is none.
    env.reset();
    let out = env.step(&[2, 8], &mut rng);
    assert_eq!(out.collided, vec![false, false]);
    // The energy of each move is its speed's power over the step.
    let dt = sc.step_s;
    let p = sc.propulsion.as_ref();
    assert_eq!(sc.energy.of_move(&sc.grid, 0, 8), p.power_w(0.0) * dt);
    assert_eq!(sc.energy.of_move(&sc.grid, 0, 4), p.power_w(20.0) * dt);
    assert_eq!(sc.energy.of_move(&sc.grid, 0, 0), p.power_w(10.0) * dt);
}

#[test]
fn best_response_with_speeds_keeps_three_abss_apart_during_their_moves() {
    for (starts, ends) in [
        (vec![(0, 0), (3, 0), (0, 3)], vec![(3, 3), (0, 2), (3, 1)]),
        (vec![(0, 0), (2, 0), (1, 3)], vec![(3, 0), (0, 1), (1, 0)]),
    ] {
        let sc = tiny_with(&starts, &ends, 6, speeds);
        let opt = optimum(&sc, 4);
        assert!(!opt.proven, "J = 3 with speeds is best response");
        assert_eq!(first_crossing(&sc.grid, &opt.plan.paths), None, "{starts:?} {:?}", opt.plan.paths);
        assert_eq!(first_shared(sc.steps, &opt.plan.paths), None, "{starts:?}");
    }
}
