//! The DP against brute-force enumeration on tiny instances.

use super::*;
use crate::config::Config;
use crate::planning::hover::hover_plan;
use crate::planning::landing_mask;

/// A tiny scenario: 4 x 4 grid, T steps, the given starts and ends (cells).
pub(super) fn tiny(starts: &[(usize, usize)], ends: &[(usize, usize)], steps: usize) -> Arc<Scenario> {
    tiny_with(starts, ends, steps, |_| {})
}

/// [`tiny`] with `edit` applied to its config.
pub(super) fn tiny_with(
    starts: &[(usize, usize)],
    ends: &[(usize, usize)],
    steps: usize,
    edit: impl Fn(&mut Config),
) -> Arc<Scenario> {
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
    edit(&mut c);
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
        for a in landing_mask(sc, j, c, t + 1, 0.0).iter() {
            let mut q = p.clone();
            q.push(sc.grid.step(c, a).unwrap());
            stack.push(q);
        }
    }
    out
}

/// plan_value with a memo of the oracle's answers (brute force calls it
/// for the same positions many times).
pub(super) fn memo_value(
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

/// Starts, ends and T of the tiny two-ABS instances.
type TinyPair = (Vec<(usize, usize)>, Vec<(usize, usize)>, usize);

fn tiny_pairs() -> [TinyPair; 3] {
    [
        (vec![(0, 0), (3, 3)], vec![(3, 1), (0, 2)], 6),
        (vec![(0, 0), (2, 0)], vec![(2, 2), (0, 2)], 6),
        (vec![(0, 0), (1, 0)], vec![(1, 2), (3, 3)], 7),
    ]
}

#[test]
fn two_abs_dp_equals_brute_force() {
    for (starts, ends, steps) in tiny_pairs() {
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
    let sc = with_method(&tiny(&[(0, 0), (3, 3), (0, 3)], &[(3, 1), (0, 2), (2, 0)], 7), "best-response");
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

/// A random two-ABS scenario on an m x m grid (m = 5 to 10): random starts
/// and ends, slack, users, association, GBS, power and round cap.
fn random_pair_scenario(case: u64) -> Arc<Scenario> {
    use crate::config::{Association, AssociationRule};
    use crate::rng::{Stream, below, stream_rng, unit_f64};
    let mut rng = stream_rng(case, Stream::Planner, &[7]);
    let m = 5 + below(&mut rng, 6) as usize;
    let side = 100.0;
    let mut c = Config::default();
    c.area.grid = m;
    c.area.x_max = side * m as f64;
    c.area.y_max = side * m as f64;
    let mut cell = || (below(&mut rng, m as u32) as usize, below(&mut rng, m as u32) as usize);
    let (mut starts, mut ends) = (Vec::new(), Vec::new());
    while starts.len() < 2 {
        let (s, e) = (cell(), cell());
        if s != e && !starts.contains(&s) {
            starts.push(s);
            ends.push(e);
        }
    }
    let centre = |(x, y): (usize, usize)| [x as f64 * side + side / 2.0, y as f64 * side + side / 2.0];
    let d = |a: (usize, usize), b: (usize, usize)| a.0.abs_diff(b.0) + a.1.abs_diff(b.1);
    let need = d(starts[0], ends[0]).max(d(starts[1], ends[1]));
    c.abs.start = starts.iter().map(|&p| centre(p)).collect();
    c.abs.end = ends.iter().map(|&p| centre(p)).collect();
    c.flight.steps = need + 1 + below(&mut rng, 9) as usize;
    let k = 2 + below(&mut rng, 14) as usize;
    c.users.positions =
        (0..k).map(|_| [unit_f64(&mut rng) * side * m as f64, unit_f64(&mut rng) * side * m as f64]).collect();
    c.users.association = Association::Rule(
        [AssociationRule::Mod, AssociationRule::Nearest, AssociationRule::NearestStart][case as usize % 3],
    );
    c.gbs.enabled = !case.is_multiple_of(4);
    c.gbs.position = [side * m as f64 / 2.0, side * m as f64 / 3.0];
    c.abs.p_max_w = [0.2, 1e-3, 5.0][case as usize % 3];
    c.allocation.best_response_max_rounds = [100, 3, 1][case as usize % 3];
    c.validate().unwrap()
}

#[test]
fn the_pruned_dp_gives_the_full_tables_optimum_bit_for_bit() {
    let (mut pruned, mut full) = (0, 0);
    for case in 0..24 {
        let sc = random_pair_scenario(case);
        let a = joint::optimum_two_with(&sc, 4, true);
        let b = joint::optimum_two_with(&sc, 4, false);
        assert_eq!(a.value.to_bits(), b.value.to_bits(), "case {case}: {} against {}", a.value, b.value);
        assert_eq!(a.plan, b.plan, "case {case}");
        assert_eq!(a.states, b.states, "case {case}");
        assert_eq!(a.upper_bound.to_bits(), b.upper_bound.to_bits(), "case {case}");
        assert!(a.positions_evaluated <= b.positions_evaluated, "case {case}");
        pruned += a.positions_evaluated;
        full += b.positions_evaluated;
    }
    // The pruning is not idle: on these small grids it still skips positions.
    assert!(pruned < full * 3 / 4, "{pruned} of {full} positions");
}

#[test]
fn the_pruning_bounds_lie_above_every_flight_through_their_position() {
    let more = (vec![(1, 1), (2, 2)], vec![(3, 0), (0, 3)], 8);
    for (starts, ends, steps) in tiny_pairs().into_iter().chain([more]) {
        let sc = tiny(&starts, &ends, steps);
        let c_n = sc.grid.places();
        // The best flight through every joint position, by brute force.
        let mut oracle = Oracle::new(&sc, 6);
        let mut memo = std::collections::BTreeMap::new();
        let mut best_through = vec![NEG; c_n * c_n];
        let mut opt = NEG;
        for a in &all_paths(&sc, 0) {
            for b in &all_paths(&sc, 1) {
                if collides(a, b, steps) {
                    continue;
                }
                let v = memo_value(&sc, &[a, b], &mut oracle, &mut memo);
                opt = opt.max(v);
                for t in 1..=steps {
                    let ((c0, f0), (c1, f1)) = (at(a, t), at(b, t));
                    if f0 && f1 {
                        best_through[c0 * c_n + c1] = best_through[c0 * c_n + c1].max(v);
                    }
                }
            }
        }
        // Exact rates on none, on every third and on every position.
        for (name, keep) in [("none", 0usize), ("a third", 3), ("all", 1)] {
            let exact = |p: usize| keep != 0 && p.is_multiple_of(keep);
            let [separable, through, both] = joint::bounds(&sc, 6, &exact);
            for p in 0..c_n * c_n {
                let v = best_through[p];
                if v == NEG {
                    continue;
                }
                let slack = 1e-12 * v.abs();
                assert!(separable[p] >= v - slack, "{starts:?} {name}: separable {} < {v} at {p}", separable[p]);
                assert!(through[p] >= v - slack, "{starts:?} {name}: mixed {} < {v} at {p}", through[p]);
                // (up to the f32 prefixes' rounding up: 2^-24 per step)
                assert!(
                    through[p] <= separable[p] * (1.0 + 1e-5),
                    "{starts:?} {name}: the mixed bound {} above the separable {}",
                    through[p],
                    separable[p]
                );
                assert!(both[p] > NEG, "{starts:?}: a position some flight passes is a candidate");
            }
            // With every rate exact the bound through the optimum's
            // positions is the optimum itself (up to the f32 prefixes).
            if keep == 1 {
                let top = through.iter().copied().fold(NEG, f64::max);
                assert!(top >= opt && top - opt <= 1e-6 * opt, "{starts:?}: {top} against {opt}");
            }
        }
    }
}

#[test]
fn the_memory_estimate_counts_the_dps_both_flying_states() {
    // The estimate reads the config (it runs before validation) and snaps
    // the cells itself; the DP's layers come from the validated scenario.
    let mut other = Config::default();
    other.abs.start = vec![[1550.0, 50.0], [50.0, 1550.0]];
    other.abs.end = vec![[1550.0, 2950.0], [2950.0, 1550.0]];
    // Levels, starting and ending above the lowest.
    let mut high = Config::default();
    high.abs.altitudes_m = vec![50.0, 100.0, 200.0, 300.0];
    high.abs.start_height_m = vec![100.0, 200.0];
    high.abs.end_height_m = vec![100.0, 50.0];
    for c in [Config::default(), other, high] {
        let sc = c.validate().unwrap();
        let layers = prune::Layers::new(&sc);
        let items = crate::memory::optimum(&c).items;
        let bytes = |tag: &str| items.iter().find(|i| i.what.contains(tag)).map(|i| i.bytes);
        assert_eq!(bytes("both-flying states"), Some(5 * layers.len() as u64));
        assert_eq!(bytes("two steps"), Some(16 * layers.widest() as u64));
    }
}

#[test]
fn a_report_verifies_and_an_edited_one_does_not() {
    for (starts, ends, steps) in [
        (vec![(0, 0), (3, 3)], vec![(3, 1), (0, 2)], 6),
        (vec![(0, 0), (3, 3), (0, 3)], vec![(3, 1), (0, 2), (2, 0)], 7),
    ] {
        let sc = tiny(&starts, &ends, steps);
        let info = OptimumInfo::of(&sc, &optimum(&sc, 6), 0.0);
        assert_eq!(verify(&sc, &info), Ok(()));
        let edited = |f: &dyn Fn(&mut OptimumInfo)| {
            let mut e = info.clone();
            f(&mut e);
            verify(&sc, &e).map_err(|d| d.0)
        };
        let err = edited(&|e| e.expected_avg_sum_rate += 1.0).unwrap_err();
        assert!(err.contains("its plan is worth"), "{err}");
        let err = edited(&|e| e.upper_bound = e.upper_bound.map(|b| b + 1.0)).unwrap_err();
        assert!(err.contains("upper bound"), "{err}");
        let err = edited(&|e| e.certified_gap_pct = Some(0.0)).unwrap_err();
        assert!(err.contains("certified gap"), "{err}");
        let err = edited(&|e| e.proven = !e.proven).unwrap_err();
        assert!(err.contains("proven"), "{err}");
        let err = edited(&|e| e.samples = 7).unwrap_err();
        assert!(err.contains("worth"), "{err}");
        // Another legal-looking flight: a path that jumps, and one that never lands.
        let err = edited(&|e| e.paths[0].swap(1, 2)).unwrap_err();
        assert!(err.contains("not a landing flight"), "{err}");
        let err = edited(&|e| {
            e.paths[0].pop();
        })
        .unwrap_err();
        assert!(err.contains("not a landing flight"), "{err}");
        // Both ABSs parked in one cell.
        let err = edited(&|e| e.paths[1] = e.paths[0].clone()).unwrap_err();
        assert!(err.contains("not a landing flight") || err.contains("share a cell"), "{err}");
    }
}

#[test]
fn the_bound_is_certified_only_with_the_exact_allocation() {
    let exact = tiny(&[(0, 0), (3, 3)], &[(3, 1), (0, 2)], 6);
    let info = OptimumInfo::of(&exact, &optimum(&exact, 6), 0.0);
    assert!(info.upper_bound.is_some() && info.certified_gap_pct.is_some());
    let mut c = exact.config.clone();
    c.allocation.method = crate::config::Method::Dual;
    let dual = c.validate().unwrap();
    let info = OptimumInfo::of(&dual, &optimum(&dual, 6), 0.0);
    assert_eq!((info.upper_bound, info.certified_gap_pct), (None, None));
    assert_eq!(verify(&dual, &info), Ok(()));
}

/// [`tiny`] with a 3 x 3 grid, altitude levels and start and end heights.
fn tiny_3d(
    starts: &[(usize, usize, f64)],
    ends: &[(usize, usize, f64)],
    steps: usize,
    battery_j: f64,
) -> Arc<Scenario> {
    let mut c = Config::default();
    c.area.grid = 3;
    c.area.x_max = 300.0;
    c.area.y_max = 300.0;
    c.abs.altitudes_m = vec![50.0, 120.0, 200.0];
    let centre = |&(x, y, _): &(usize, usize, f64)| [x as f64 * 100.0 + 50.0, y as f64 * 100.0 + 50.0];
    c.abs.start = starts.iter().map(centre).collect();
    c.abs.end = ends.iter().map(centre).collect();
    c.abs.start_height_m = starts.iter().map(|s| s.2).collect();
    c.abs.end_height_m = ends.iter().map(|s| s.2).collect();
    c.abs.battery_j = battery_j;
    c.flight.steps = steps;
    c.users.positions = vec![[120.0, 230.0], [210.0, 90.0], [250.0, 260.0], [40.0, 60.0]];
    c.gbs.position = [150.0, 150.0];
    c.validate().unwrap()
}

/// The best joint flight by enumeration (pairs that never share a place).
fn brute_pair(sc: &Arc<Scenario>, samples: usize) -> f64 {
    brute_pair_by(sc, samples, &|_, _, rates| Some(rates))
}

#[test]
fn the_dp_over_levels_equals_brute_force_and_its_bound_is_above() {
    let cases = [
        (vec![(0, 0, 50.0), (2, 2, 200.0)], vec![(2, 1, 50.0), (0, 1, 120.0)], 5),
        (vec![(0, 0, 120.0), (1, 0, 50.0)], vec![(2, 2, 200.0), (0, 2, 50.0)], 6),
    ];
    for (starts, ends, steps) in cases {
        let sc = tiny_3d(&starts, &ends, steps, 0.0);
        assert_eq!((sc.grid.places(), sc.grid.actions()), (27, 6));
        let opt = optimum(&sc, 4);
        assert!(opt.proven);
        let best = brute_pair(&sc, 4);
        let total = opt.value * steps as f64;
        assert!((total - best).abs() < 1e-9 * best, "{starts:?}: dp {total} brute {best}");
        let bound = opt.upper_bound;
        assert!(bound >= opt.value * (1.0 - 1e-12), "bound {bound} below the optimum {}", opt.value);
        // The plan flies on the levels: every step one move, 3D included.
        for (j, p) in opt.plan.paths.iter().enumerate() {
            assert_eq!(*p.last().unwrap(), sc.end[j]);
            assert!(p.windows(2).all(|w| sc.grid.manhattan(w[0], w[1]) == 1));
        }
    }
}

#[test]
fn with_one_level_a_battery_is_the_deadline_it_pays_for() {
    // A battery for exactly 5 moves of P(V) dt, in a window of 7 steps.
    let per_move = {
        let sc = tiny(&[(0, 0), (3, 3)], &[(3, 1), (0, 2)], 7);
        sc.energy.horizontal_j
    };
    let mut c = tiny(&[(0, 0), (3, 3)], &[(3, 1), (0, 2)], 7).config.clone();
    c.abs.battery_j = 5.0 * per_move;
    let battery = c.validate().unwrap();
    c.abs.battery_j = 0.0;
    c.flight.steps = 5;
    let short = c.validate().unwrap();
    let (a, b) = (optimum(&battery, 4), optimum(&short, 4));
    assert!(a.proven && b.proven);
    assert!((a.value * 7.0 - b.value * 5.0).abs() < 1e-9 * b.value, "{} vs {}", a.value * 7.0, b.value * 5.0);
    assert!((a.value * 7.0 - brute_pair(&battery, 4)).abs() < 1e-9 * b.value);
    for p in &a.plan.paths {
        assert!(p.len() - 1 <= 5, "the plan lands within the battery's 5 moves");
    }
}

/// A joint flight's score from its two paths and its rates' total (`None`:
/// not counted).
type Score<'a> = &'a dyn Fn(&[usize], &[usize], f64) -> Option<f64>;

/// The largest `score(a, b, rates)` over the joint flights that never share
/// a place, by enumeration.
fn brute_pair_by(sc: &Arc<Scenario>, samples: usize, score: Score<'_>) -> f64 {
    let mut oracle = Oracle::new(sc, samples);
    let (p0, p1) = (all_paths(sc, 0), all_paths(sc, 1));
    let mut best = NEG;
    let mut memo = std::collections::BTreeMap::new();
    for a in &p0 {
        for b in &p1 {
            if !collides(a, b, sc.steps)
                && let Some(s) = score(a, b, memo_value(sc, &[a, b], &mut oracle, &mut memo))
            {
                best = best.max(s);
            }
        }
    }
    best
}

fn energy_of(sc: &Scenario, path: &[usize]) -> f64 {
    crate::energy::of_path(&sc.energy, &sc.grid, path)
}

#[test]
fn the_priced_dp_equals_brute_force_at_every_price() {
    let sc = tiny_3d(&[(0, 0, 120.0), (1, 0, 50.0)], &[(2, 2, 200.0), (0, 2, 50.0)], 6, 0.0);
    let plain = optimum(&sc, 4).value * 6.0;
    let typical = plain / (energy_of(&sc, &[sc.start[0]]) + 12.0 * sc.energy.horizontal_j);
    for price in [0.0, 0.2 * typical, typical, 5.0 * typical] {
        let priced = |a: &[usize], b: &[usize], r: f64| Some(r - price * (energy_of(&sc, a) + energy_of(&sc, b)));
        let best = brute_pair_by(&sc, 4, &priced);
        for prunes in [true, false] {
            let (plan, total) = lagrange::PricedDp::solve(&mut joint::Joint::new(&sc, 4, prunes), price);
            assert!((total - best).abs() < 1e-9 * best.abs().max(1.0), "price {price}: dp {total} brute {best}");
            // The plan is worth what the DP says.
            let flown = priced(&plan.paths[0], &plan.paths[1], plan_value(&sc, &plan, &mut Oracle::new(&sc, 4)));
            assert!((flown.unwrap() - total).abs() < 1e-9 * best.abs().max(1.0));
        }
    }
}

#[test]
fn under_a_battery_the_best_found_fits_and_the_dual_bound_is_above_the_brute_force_optimum() {
    let (starts, ends) = ([(0, 0, 120.0), (2, 2, 50.0)], [(1, 0, 120.0), (2, 1, 50.0)]);
    let free = tiny_3d(&starts, &ends, 5, 0.0);
    let plan = optimum(&free, 4).plan;
    let most = plan.paths.iter().map(|p| energy_of(&free, p)).fold(0.0, f64::max);
    let least = (0..2).map(|j| free.energy.to_land(&free.grid, free.start[j], free.end[j])).fold(0.0, f64::max);
    assert!(most > least * 1.05, "the unconstrained plan spends more than landing needs");
    let sc = tiny_3d(&starts, &ends, 5, 0.5 * (most + least));
    let battery = sc.energy.battery_j.unwrap();
    let fits =
        |a: &[usize], b: &[usize], r: f64| (energy_of(&sc, a) <= battery && energy_of(&sc, b) <= battery).then_some(r);
    let best = brute_pair_by(&sc, 4, &fits);
    let opt = optimum(&sc, 4);
    assert!(!opt.proven && opt.rounds >= 1);
    assert!(opt.plan.paths.iter().all(|p| sc.energy.fits(&sc.grid, p)), "the best found fits the battery");
    let (found, bound) = (opt.value * 5.0, opt.upper_bound * 5.0);
    assert!(found <= best * (1.0 + 1e-12), "found {found} above the optimum {best}");
    assert!(bound >= best * (1.0 - 1e-12), "bound {bound} below the optimum {best}");
    // The dual bound is no looser than the DP without the battery.
    assert!(bound <= optimum(&free, 4).value * 5.0 * (1.0 + 1e-12));
    let info = OptimumInfo::of(&sc, &opt, 0.0);
    assert_eq!(verify(&sc, &info), Ok(()));
}

/// The users' bits per Hz over a flight per kJ, from the rates' total, the
/// step and the energy in J (the formula of docs/model.md 12).
fn bits_per_hz_per_kj(rates: f64, step_s: f64, joules: f64) -> f64 {
    rates * step_s / (joules / 1000.0)
}

/// An objective that prices the energy: the average sum-rate less
/// `kj_price` bit/s/Hz per kJ of the flight.
struct NetRate;

crate::config::section! {
    /// NetRate's keys.
    NetRateKeys {
        /// bit/s/Hz per kJ.
        kj_price: f64 = 0.0,
    }
}

impl crate::registry::Params for NetRateKeys {}

impl crate::objective::ObjectiveModel for NetRate {
    const NAME: &'static str = "test-net-rate";
    const ABOUT: &'static str = "the average sum-rate less a price per kJ";
    const LABEL: &'static str = "net rate";
    const UNIT: &'static str = "bit/s/Hz";
    type Params = NetRateKeys;

    fn form(
        p: &NetRateKeys,
        _: &crate::config::Config,
        w: crate::objective::Window,
    ) -> Result<crate::objective::Form, crate::error::ConfigError> {
        let steps = w.steps as f64;
        Ok(crate::objective::Form::Net { per_joule: p.kj_price * steps / 1000.0, scale: 1.0 / steps })
    }
}

#[test]
fn an_objective_that_prices_the_energy_has_the_brute_force_optimum() {
    crate::objective::register::<NetRate>().unwrap();
    let cases = [
        (vec![(0, 0, 120.0), (1, 0, 50.0)], vec![(2, 2, 200.0), (0, 2, 50.0)], 6),
        (vec![(0, 0, 120.0), (2, 2, 50.0)], vec![(1, 0, 120.0), (2, 1, 50.0)], 5),
    ];
    for (starts, ends, steps) in cases {
        for price in [0.0, 0.05, 0.3] {
            let mut c = tiny_3d(&starts, &ends, steps, 0.0).config.clone();
            c.eval.objective = "test-net-rate".into();
            c.eval.set("kj_price", price);
            let sc = c.validate().unwrap();
            // Computed here: R / T - price E / 1000, for every pair of paths.
            let net = |a: &[usize], b: &[usize], r: f64| {
                Some(r / steps as f64 - price * (energy_of(&sc, a) + energy_of(&sc, b)) / 1000.0)
            };
            let best = brute_pair_by(&sc, 4, &net);
            let opt = optimum(&sc, 4);
            let e = opt.objective.expect("the objective's value");
            assert!(opt.proven && opt.rounds == 1);
            assert!((e.value - best).abs() < 1e-9 * best.abs(), "{starts:?} at {price}: dp {} brute {best}", e.value);
            assert!(e.bound >= e.value && e.bound <= best + 1e-9 * best.abs(), "bound {} for {best}", e.bound);
            assert_eq!(verify(&sc, &OptimumInfo::of(&sc, &opt, 0.0)), Ok(()));
        }
    }
}

#[test]
fn the_energy_efficiency_optimum_equals_brute_force_and_its_bound_is_above() {
    let cases = [
        (vec![(0, 0, 120.0), (1, 0, 50.0)], vec![(2, 2, 200.0), (0, 2, 50.0)], 6),
        (vec![(0, 0, 120.0), (2, 2, 50.0)], vec![(1, 0, 120.0), (2, 1, 50.0)], 5),
    ];
    for (starts, ends, steps) in cases {
        let mut c = tiny_3d(&starts, &ends, steps, 0.0).config.clone();
        c.eval.objective = "energy-efficiency".into();
        let sc = c.validate().unwrap();
        let per_kj = |a: &[usize], b: &[usize], r: f64| {
            Some(bits_per_hz_per_kj(r, sc.step_s, energy_of(&sc, a) + energy_of(&sc, b)))
        };
        let best = brute_pair_by(&sc, 4, &per_kj);
        let opt = optimum(&sc, 4);
        let e = opt.objective.expect("an energy efficiency");
        assert!(opt.proven && opt.rounds >= 1);
        assert!((e.value - best).abs() < 1e-9 * best, "{starts:?}: dinkelbach {} brute {best}", e.value);
        assert!(e.bound >= best * (1.0 - 1e-12) && e.bound <= best * (1.0 + 1e-6), "bound {} for {best}", e.bound);
        // The sum-rate optimum is no more efficient, and the report verifies.
        let rate_plan = optimum(&tiny_3d(&starts, &ends, steps, 0.0), 4).plan;
        let rates = plan_value(&sc, &rate_plan, &mut Oracle::new(&sc, 4));
        assert!(per_kj(&rate_plan.paths[0], &rate_plan.paths[1], rates).unwrap() <= best * (1.0 + 1e-12));
        assert_eq!(verify(&sc, &OptimumInfo::of(&sc, &opt, 0.0)), Ok(()));
    }
}

#[test]
fn with_one_abs_the_energy_efficiency_optimum_equals_brute_force() {
    let mut c = tiny_3d(&[(0, 0, 120.0)], &[(2, 1, 50.0)], 6, 0.0).config.clone();
    c.eval.objective = "energy-efficiency".into();
    let sc = c.validate().unwrap();
    let mut oracle = Oracle::new(&sc, 4);
    let best = all_paths(&sc, 0)
        .iter()
        .map(|p| {
            let plan = Plan { paths: vec![p.clone()], grid: sc.grid.clone() };
            bits_per_hz_per_kj(plan_value(&sc, &plan, &mut oracle), sc.step_s, energy_of(&sc, p))
        })
        .fold(NEG, f64::max);
    let opt = optimum(&sc, 4);
    let e = opt.objective.unwrap();
    assert!(opt.proven && (e.value - best).abs() < 1e-9 * best, "dinkelbach {} brute {best}", e.value);
    assert!(e.bound >= e.value && e.bound <= best * (1.0 + 1e-6));
}

/// The best value of every landing, collision-free joint flight, by
/// enumeration (any J), with the oracle's answers memoised.
fn brute_joint(sc: &Arc<Scenario>, samples: usize) -> f64 {
    let all: Vec<Vec<Vec<usize>>> = (0..sc.num_abs).map(|j| all_paths(sc, j)).collect();
    let mut oracle = Oracle::new(sc, samples);
    let mut memo = std::collections::BTreeMap::new();
    let mut pick = vec![0usize; sc.num_abs];
    let mut best = NEG;
    loop {
        let paths: Vec<&Vec<usize>> = (0..sc.num_abs).map(|j| &all[j][pick[j]]).collect();
        let clash = (0..paths.len()).any(|a| (a + 1..paths.len()).any(|b| collides(paths[a], paths[b], sc.steps)));
        if !clash {
            best = best.max(memo_value(sc, &paths, &mut oracle, &mut memo));
        }
        let mut j = sc.num_abs;
        loop {
            if j == 0 {
                return best;
            }
            j -= 1;
            pick[j] += 1;
            if pick[j] < all[j].len() {
                break;
            }
            pick[j] = 0;
        }
    }
}

#[test]
fn the_exact_dp_of_three_abss_equals_brute_force() {
    let cases: [TinyPair; 6] = [
        (vec![(0, 0), (3, 0), (0, 3)], vec![(2, 2), (0, 1), (3, 3)], 5),
        (vec![(0, 0), (1, 0), (2, 0)], vec![(1, 2), (3, 2), (0, 2)], 5),
        (vec![(1, 1), (2, 1), (1, 2)], vec![(2, 2), (1, 1), (2, 1)], 4),
        (vec![(0, 3), (1, 3), (2, 3)], vec![(3, 0), (2, 1), (3, 2)], 6),
        (vec![(0, 2), (1, 3), (3, 3)], vec![(1, 0), (0, 0), (3, 1)], 6),
        (vec![(2, 2), (2, 3), (3, 2)], vec![(3, 0), (1, 1), (0, 3)], 5),
    ];
    for (starts, ends, steps) in cases {
        let sc = tiny(&starts, &ends, steps);
        let opt = exact::optimum_exact(&sc, 4);
        let best = brute_joint(&sc, 4);
        let total = opt.value * steps as f64;
        assert!(opt.proven && (total - best).abs() < 1e-9 * best, "{starts:?}: dp {total} brute {best}");
        // Its plan is a landing, collision-free flight worth the value.
        let mut oracle = Oracle::new(&sc, 4);
        let v = plan_value(&sc, &opt.plan, &mut oracle);
        assert!((v - best).abs() < 1e-9 * best, "{starts:?}: plan {v} brute {best}");
        assert_eq!(first_shared(steps, &opt.plan.paths), None);
        for (j, p) in opt.plan.paths.iter().enumerate() {
            assert_eq!(*p.last().unwrap(), sc.end[j]);
            assert!(p.len() - 1 <= steps && p.windows(2).all(|w| sc.grid.manhattan(w[0], w[1]) == 1));
        }
        assert!(opt.upper_bound * (1.0 + 1e-12) >= opt.value, "the bound lies above");
    }
}

#[test]
fn the_exact_dp_gives_the_pair_dps_optimum_for_two_abss_and_the_single_dps_for_one() {
    for (starts, ends, steps) in tiny_pairs() {
        let sc = tiny(&starts, &ends, steps);
        let (a, b) = (exact::optimum_exact(&sc, 6), optimum(&sc, 6));
        assert!((a.value - b.value).abs() <= 1e-12 * b.value, "{starts:?}: {} vs {}", a.value, b.value);
    }
    let sc = tiny(&[(0, 0)], &[(3, 2)], 9);
    let (a, b) = (exact::optimum_exact(&sc, 8), optimum(&sc, 8));
    assert!((a.value - b.value).abs() <= 1e-12 * b.value && a.plan.paths == b.plan.paths);
}

#[test]
fn the_exact_dp_over_levels_and_of_four_abss_equals_brute_force() {
    let levels =
        tiny_3d(&[(0, 0, 50.0), (2, 0, 120.0), (0, 2, 200.0)], &[(2, 2, 50.0), (0, 1, 50.0), (1, 0, 120.0)], 5, 0.0);
    let four = tiny(&[(0, 0), (3, 0), (0, 3), (3, 3)], &[(1, 2), (2, 2), (2, 1), (1, 1)], 4);
    for sc in [levels, four] {
        let opt = exact::optimum_exact(&sc, 4);
        let (total, best) = (opt.value * sc.steps as f64, brute_joint(&sc, 4));
        assert!((total - best).abs() < 1e-9 * best, "J = {}: dp {total} brute {best}", sc.num_abs);
        let v = plan_value(&sc, &opt.plan, &mut Oracle::new(&sc, 4));
        assert!((v - best).abs() < 1e-9 * best && first_shared(sc.steps, &opt.plan.paths).is_none());
    }
}

/// The scenario with `[eval] optimum = method`.
fn with_method(sc: &Arc<Scenario>, method: &str) -> Arc<Scenario> {
    let mut c = sc.config().clone();
    c.eval.optimum = method.into();
    c.validate().unwrap()
}

#[test]
fn three_abss_are_proven_by_the_exact_dp_and_its_report_verifies() {
    let sc = tiny(&[(0, 2), (1, 3), (3, 3)], &[(1, 0), (0, 0), (3, 1)], 6);
    let (exact, br) = (optimum(&sc, 4), optimum(&with_method(&sc, "best-response"), 4));
    assert!(exact.proven && !br.proven && exact.value >= br.value * (1.0 - 1e-12));
    let info = OptimumInfo::of(&sc, &exact, 0.0);
    assert_eq!(verify(&sc, &info), Ok(()));
    // A best response's report is not the exact DP's, nor the other way.
    assert!(verify(&with_method(&sc, "best-response"), &info).is_err());
    assert!(verify(&sc, &OptimumInfo::of(&sc, &br, 0.0)).is_err());
    // The two are cached apart; J = 2's key has no `exact`.
    assert_ne!(cache_key(&sc, 4), cache_key(&with_method(&sc, "best-response"), 4));
    let pair = tiny(&[(0, 0), (3, 3)], &[(3, 1), (0, 2)], 6);
    assert!(!cache_key(&pair, 4).contains("\"exact\":true") && cache_key(&sc, 4).contains("\"exact\":true"));
}

#[test]
fn the_exact_dps_size_is_counted_before_it_runs() {
    // A 6 x 6 grid, three ABSs: the positions counted bound those computed,
    // within 20% (the count includes two ABSs in one cell).
    let mut c = tiny(&[(0, 0), (3, 0), (0, 3)], &[(2, 2), (0, 1), (3, 3)], 5).config().clone();
    c.area.grid = 6;
    c.area.x_max = 600.0;
    c.area.y_max = 600.0;
    c.abs.start = vec![[50.0, 50.0], [550.0, 50.0], [250.0, 50.0]];
    c.abs.end = vec![[550.0, 550.0], [50.0, 550.0], [350.0, 550.0]];
    c.flight.steps = 14;
    let sc = c.validate().unwrap();
    let size = exact_size(&c).expect("auto runs the exact DP at this size");
    let opt = optimum(&sc, 2);
    let computed = opt.positions_evaluated as u64;
    assert!(size.positions >= computed && size.positions as f64 <= 1.2 * computed as f64, "{size:?} vs {computed}");
    assert!(
        size.states >= opt.states as u64 && size.states as f64 <= 1.2 * opt.states as f64,
        "{size:?} vs {}",
        opt.states
    );
    // The positions counted, by enumeration: for every subset, the
    // positions its members all fly at one step t >= 1.
    let geo = exact::geometry(&sc);
    let mut count = 0u64;
    for mask in 1usize..8 {
        let members: Vec<usize> = (0..3).filter(|&j| mask & (1 << j) != 0).collect();
        let first = (0..3)
            .filter(|&k| mask & (1 << k) == 0)
            .map(|k| sc.grid.manhattan(sc.start[k], sc.end[k]))
            .max()
            .unwrap_or(0);
        let c_n = sc.grid.places();
        let mut seen = std::collections::BTreeSet::new();
        for t in first.max(1)..=sc.steps {
            let fly: Vec<Vec<usize>> = members
                .iter()
                .map(|&j| (0..c_n).filter(|&c| can_fly(geo.grid, sc.start[j], sc.end[j], sc.steps, c, t)).collect())
                .collect();
            let mut idx = vec![0usize; members.len()];
            if fly.iter().any(|f| f.is_empty()) {
                continue;
            }
            loop {
                seen.insert(idx.iter().zip(&fly).map(|(&i, f)| f[i]).collect::<Vec<_>>());
                let mut k = members.len();
                while k > 0 {
                    k -= 1;
                    idx[k] += 1;
                    if idx[k] < fly[k].len() {
                        break;
                    }
                    idx[k] = 0;
                    if k == 0 {
                        k = usize::MAX;
                        break;
                    }
                }
                if k == usize::MAX {
                    break;
                }
            }
        }
        count += seen.len() as u64;
    }
    assert_eq!(size.positions, count);
}

#[test]
fn an_optimum_method_that_does_not_apply_is_refused_by_key() {
    let three = tiny(&[(0, 0), (3, 0), (0, 3)], &[(2, 2), (0, 1), (3, 3)], 5).config().clone();
    let pair = tiny(&[(0, 0), (3, 3)], &[(3, 1), (0, 2)], 6).config().clone();
    let refused = |c: &Config, method: &str, rule: &str| {
        let mut c = c.clone();
        c.eval.optimum = method.into();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("[eval] optimum") && e.contains(&format!("\"{method}\"")) && e.contains(rule), "{e}");
    };
    refused(&three, "fastest", "one of auto, exact, best-response");
    refused(&pair, "best-response", "three or more ABSs");
    let mut moving = three.clone();
    moving.users.mobility = "random-walk".into();
    refused(&moving, "exact", "stand still");
    let mut battery = three.clone();
    battery.abs.altitudes_m = vec![50.0, 100.0];
    battery.abs.battery_j = 1e6;
    refused(&battery, "exact", "battery");
}

#[test]
fn the_dp_tables_hold_the_landing_masks_and_the_flying_places() {
    // One level and several, each without a battery and with one that
    // forbids moves.
    let (s0, e0) = ([(0, 0, 50.0), (2, 2, 200.0)], [(2, 1, 50.0), (0, 1, 120.0)]);
    let levels = tiny_3d(&s0, &e0, 7, 0.0);
    let per_move = levels.energy.of_move(&levels.grid, 0, 0);
    let flat = tiny(&[(0, 0), (3, 3)], &[(3, 1), (0, 2)], 8);
    let mut paid = flat.config.clone();
    paid.abs.battery_j = 6.5 * flat.energy.of_move(&flat.grid, 0, 0);
    let pairs = [(flat, paid.validate().unwrap()), (levels, tiny_3d(&s0, &e0, 7, 4.5 * per_move))];
    let mut differ = [false; 2];
    for (i, pair) in pairs.iter().enumerate() {
        for (b, sc) in [&pair.0, &pair.1].into_iter().enumerate() {
            for j in 0..sc.num_abs {
                let moves = Moves::of(sc, j);
                for t in 0..=sc.steps {
                    let flying: Vec<usize> = (0..sc.grid.places()).filter(|&c| state_ok(sc, j, c, t)).collect();
                    let tabled: Vec<usize> = moves.flying_at(t).iter().map(|&c| c as usize).collect();
                    assert_eq!(tabled, flying, "ABS {j} after move {t}");
                    for c in 0..sc.grid.places() {
                        // From a place j reaches at t, the places it can fly
                        // at in a window of steps.
                        if moves.flying_at(t).contains(&(c as u32)) {
                            for (c2, s, until) in (0..sc.grid.places()).flat_map(|c2| {
                                (t + 1..=sc.steps).flat_map(move |s| (s..=sc.steps).map(move |u| (c2, s, u)))
                            }) {
                                let brute = (s..=until).any(|u| {
                                    sc.grid.manhattan(c, c2) <= u - t && moves.flying_at(u).contains(&(c2 as u32))
                                });
                                assert_eq!(
                                    moves.flies_between(c, t, c2, s, until),
                                    brute,
                                    "{c} at {t}: {c2} in {s}..={until}"
                                );
                            }
                        }
                        let want = landing_mask(sc, j, c, t.max(1), 0.0);
                        assert_eq!(moves.mask(c, t.max(1)), want, "ABS {j} from {c} into {}", t.max(1));
                        differ[i] |= b == 1 && want != landing_mask(&pair.0, j, c, t.max(1), 0.0);
                    }
                }
            }
        }
    }
    assert_eq!(differ, [true; 2], "each battery forbids some moves");
}
