//! The DP against brute-force enumeration on tiny instances.

use super::*;
use crate::config::Config;
use crate::geometry::Action;
use crate::planning::hover::hover_plan;
use crate::planning::landing_mask;

/// A tiny scenario: 4 x 4 grid, T steps, the given starts and ends (cells).
fn tiny(starts: &[(usize, usize)], ends: &[(usize, usize)], steps: usize) -> Arc<Scenario> {
    let mut c = Config::default();
    c.area.grid = 4;
    c.area.x_max = 400.0;
    c.area.y_max = 400.0;
    let centre = |(x, y): (usize, usize)| [x as f64 * 100.0 + 50.0, y as f64 * 100.0 + 50.0];
    c.abs.start = starts.iter().map(|&p| centre(p)).collect();
    c.abs.end = ends.iter().map(|&p| centre(p)).collect();
    c.flight.steps = steps;
    c.users.positions = vec![[120.0, 330.0], [310.0, 90.0], [250.0, 260.0], [40.0, 60.0]];
    c.gbs.position = [200.0, 200.0];
    c.validate().unwrap()
}

/// Every path of ABS j that lands by T (as cell lists).
fn all_paths(sc: &Arc<Scenario>, j: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut stack = vec![vec![sc.start[j]]];
    while let Some(p) = stack.pop() {
        let c = *p.last().unwrap();
        if c == sc.end[j] {
            out.push(p);
            continue;
        }
        let t = p.len() - 1;
        if t == sc.steps {
            continue;
        }
        for a in landing_mask(sc, j, c, t + 1).iter() {
            let mut q = p.clone();
            q.push(sc.grid.step(c, Action::from_index(a)).unwrap());
            stack.push(q);
        }
    }
    out
}

/// plan_value with a memo of the oracle's answers (brute force calls it
/// for the same positions many times).
fn memo_value(
    sc: &Arc<Scenario>,
    paths: &[&Vec<usize>],
    oracle: &mut Oracle,
    memo: &mut std::collections::BTreeMap<(Vec<usize>, Vec<bool>), f64>,
) -> f64 {
    let mut total = 0.0;
    for t in 1..=sc.steps {
        let (cells, flying): (Vec<usize>, Vec<bool>) = paths.iter().map(|p| at(p, t)).unzip();
        let landed: Vec<bool> = flying.iter().map(|f| !f).collect();
        if landed.iter().all(|&l| l) {
            break;
        }
        let key = (cells.clone(), landed.clone());
        total += *memo.entry(key).or_insert_with(|| oracle.sum_rate(&cells, &landed));
    }
    total
}

fn collides(a: &[usize], b: &[usize], t_n: usize) -> bool {
    (1..=t_n).any(|t| {
        let (ca, fa) = at(a, t);
        let (cb, fb) = at(b, t);
        fa && fb && ca == cb
    })
}

#[test]
fn one_abs_dp_equals_brute_force() {
    let sc = tiny(&[(0, 0)], &[(3, 2)], 9);
    let opt = optimum(&sc, 8);
    let mut oracle = Oracle::new(&sc, 8);
    let best = all_paths(&sc, 0)
        .into_iter()
        .map(|p| plan_value(&sc, &Plan { paths: vec![p], grid: sc.grid.clone() }, &mut oracle))
        .fold(NEG, f64::max);
    assert!((opt.value * sc.steps as f64 - best).abs() < 1e-9 * best, "dp {} brute {best}", opt.value * 9.0);
    let v = plan_value(&sc, &opt.plan, &mut oracle);
    assert!((v - best).abs() < 1e-9 * best);
}

#[test]
fn two_abs_dp_equals_brute_force() {
    for (starts, ends, steps) in [
        (vec![(0, 0), (3, 3)], vec![(3, 1), (0, 2)], 6),
        (vec![(0, 0), (2, 0)], vec![(2, 2), (0, 2)], 6),
        (vec![(0, 0), (1, 0)], vec![(1, 2), (3, 3)], 7),
    ] {
        let sc = tiny(&starts, &ends, steps);
        let opt = optimum(&sc, 6);
        assert!(opt.proven);
        let mut oracle = Oracle::new(&sc, 6);
        let p0 = all_paths(&sc, 0);
        let p1 = all_paths(&sc, 1);
        let mut best = NEG;
        let mut memo = std::collections::BTreeMap::new();
        for a in &p0 {
            for b in &p1 {
                if collides(a, b, steps) {
                    continue;
                }
                best = best.max(memo_value(&sc, &[a, b], &mut oracle, &mut memo));
            }
        }
        let total = opt.value * steps as f64;
        assert!((total - best).abs() < 1e-9 * best, "{starts:?}: dp {total} brute {best}");
        assert!(!collides(&opt.plan.paths[0], &opt.plan.paths[1], steps));
        let v = plan_value(&sc, &opt.plan, &mut oracle);
        assert!((v - best).abs() < 1e-9 * best, "the plan reaches the value");
        for (j, p) in opt.plan.paths.iter().enumerate() {
            assert_eq!(*p.last().unwrap(), sc.end[j]);
            assert!(p.len() - 1 <= steps);
        }
    }
}

#[test]
fn best_response_dp_is_no_worse_than_its_start_and_lands() {
    let sc = tiny(&[(0, 0), (3, 3), (0, 3)], &[(3, 1), (0, 2), (2, 0)], 7);
    let opt = optimum(&sc, 4);
    assert!(!opt.proven);
    let mut oracle = Oracle::new(&sc, 4);
    let (hover, _) = hover_plan(&sc, &mut oracle);
    assert!(opt.value * 7.0 >= plan_value(&sc, &hover, &mut oracle) - 1e-9);
    for (j, p) in opt.plan.paths.iter().enumerate() {
        assert_eq!(*p.last().unwrap(), sc.end[j]);
    }
}

#[test]
fn the_upper_bound_holds_on_every_tiny_instance_and_is_tight_for_one_abs() {
    let one = tiny(&[(0, 0)], &[(3, 2)], 9);
    let opt = optimum(&one, 8);
    assert!((opt.upper_bound - opt.value).abs() <= 1e-12 * opt.value, "J = 1: the bound is the optimum");
    for (starts, ends, steps) in [
        (vec![(0, 0), (3, 3)], vec![(3, 1), (0, 2)], 6),
        (vec![(0, 0), (2, 0)], vec![(2, 2), (0, 2)], 6),
        (vec![(0, 0), (1, 0)], vec![(1, 2), (3, 3)], 7),
        (vec![(0, 0), (3, 3), (0, 3)], vec![(3, 1), (0, 2), (2, 0)], 7),
    ] {
        let sc = tiny(&starts, &ends, steps);
        let opt = optimum(&sc, 6);
        // The exact value (J = 2, checked against brute force above) and the
        // best-response value (J = 3) both lie below the bound.
        assert!(opt.upper_bound >= opt.value * (1.0 - 1e-12), "{starts:?}: {} < {}", opt.upper_bound, opt.value);
        // With other ABSs in the sky the bound is loose, not infinite.
        assert!(opt.upper_bound.is_finite() && opt.upper_bound < 2.0 * opt.value, "{starts:?}");
    }
}

#[test]
fn the_selfish_equilibrium_is_one_no_abs_can_improve_for_itself_and_is_below_the_optimum() {
    for (starts, ends, steps) in [
        (vec![(0, 0), (3, 3)], vec![(3, 1), (0, 2)], 6),
        (vec![(0, 0), (2, 0)], vec![(2, 2), (0, 2)], 6),
        (vec![(0, 0), (1, 0)], vec![(1, 2), (3, 3)], 7),
    ] {
        let sc = tiny(&starts, &ends, steps);
        let mut oracle = Oracle::new(&sc, 6);
        let (hover, _) = hover_plan(&sc, &mut oracle);
        let eq = selfish_equilibrium(&sc, 6, hover);
        let opt = optimum(&sc, 6);
        assert!(
            eq.value <= opt.value * (1.0 + 1e-12),
            "{starts:?}: selfish {} above the optimum {}",
            eq.value,
            opt.value
        );
        assert!(!collides(&eq.plan.paths[0], &eq.plan.paths[1], steps));
        // No flight of ABS j, the other's fixed, gives j's own users more.
        for j in 0..2 {
            let own = plan_rate(&sc, &eq.plan, &mut oracle, Some(j));
            for p in all_paths(&sc, j) {
                if collides(&p, &eq.plan.paths[1 - j], steps) {
                    continue;
                }
                let mut trial = eq.plan.clone();
                trial.paths[j] = p;
                let v = plan_rate(&sc, &trial, &mut oracle, Some(j));
                assert!(v <= own * (1.0 + 1e-9) + 1e-12, "{starts:?}: ABS {j} gains {v} > {own} alone");
            }
            assert_eq!(*eq.plan.paths[j].last().unwrap(), sc.end[j]);
        }
    }
}
