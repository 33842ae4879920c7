use super::*;
use crate::experiments::compare::compare;
use crate::planning::PLANNERS;

fn run(c: crate::config::Config) -> crate::experiments::compare::Comparison {
    let sc = c.validate().unwrap();
    let planners: Vec<&dyn Planner> = ["optimum", "sca"].iter().map(|n| PLANNERS.find(n).unwrap()).collect();
    compare(&sc, &planners, 4, 8, None)
}

#[test]
fn sca_climbs_from_the_grid_optimum_and_flies_a_legal_flight() {
    let mut c = crate::config::tiny();
    c.eval.sca_iterations = 30;
    let sc = c.clone().validate().unwrap();
    let cmp = run(c);
    let report = cmp.sca.as_ref().unwrap();
    let opt = cmp.optimum.as_ref().unwrap();
    let from_opt = report.runs.iter().find(|r| r.start == "optimum").unwrap();
    // The start is the grid optimum's flight: its value is the DP's, the
    // same samples and the same gains at the cells' centres.
    assert!((from_opt.objective[0] - opt.expected_avg_sum_rate).abs() < 1e-9 * opt.expected_avg_sum_rate);
    for r in &report.runs {
        assert!(r.iterations <= 30);
        assert!(r.objective.windows(2).all(|w| w[1] > w[0]), "{:?}", r.objective);
    }
    assert!(*from_opt.objective.last().unwrap() > from_opt.objective[0]);
    let row = cmp.methods.iter().find(|m| m.name == "sca").unwrap();
    assert_eq!(row.off_grid.len(), 4);
    for (f, tr) in row.off_grid.iter().enumerate() {
        tr.check(&sc, f).unwrap();
        assert_eq!(collision(&sc, tr), None);
    }
    assert_eq!(row.collisions, 0);
    assert_eq!(row.arrival_rate, 1.0);
    assert!(row.flight_paths.is_empty());
}

#[test]
fn the_direct_start_flies_straight_and_lands_staggered() {
    let sc = crate::config::tiny().validate().unwrap();
    let tr = straight(&sc);
    tr.check(&sc, 0).unwrap();
    assert_eq!((tr.abs[0].len(), tr.abs[1].len()), (sc.steps() + 1, sc.steps()));
    // Halfway, ABS 0 is at the midpoint of its start and end.
    let mid = tr.abs[0][sc.steps() / 2];
    assert!((mid[0] - 300.0).abs() < 1e-9 && (mid[1] - 300.0).abs() < 1e-9, "{mid:?}");
    // Crossing diagonals (50, 50) -> (550, 550) and (550, 50) -> (50, 550):
    // with both landing at T they would meet at the centre.
    let mut both = tr.clone();
    both.abs[1] = (0..=sc.steps())
        .map(|t| {
            let s = t as f64 / sc.steps() as f64;
            [550.0 - 500.0 * s, 50.0 + 500.0 * s, 100.0]
        })
        .collect();
    assert!(collision(&sc, &both).is_some());
    assert_eq!(collision(&sc, &tr), None);
}

#[test]
fn sca_does_not_apply_where_its_model_does_not_hold() {
    let mut c = crate::config::tiny();
    c.users.mobility = "random-walk".into();
    assert!(applies(&c.validate().unwrap()).unwrap_err().contains("users who stand still"));
    let mut c = crate::config::tiny();
    c.eval.objective = "energy-efficiency".into();
    assert!(applies(&c.validate().unwrap()).unwrap_err().contains("sum-rate only"));
    assert_eq!(applies(&crate::config::tiny().validate().unwrap()), Ok(()));
}

#[test]
fn the_linearised_collision_distance_implies_the_true_one() {
    // |d|^2 >= 2 d0 . d - |d0|^2 >= r^2 for any d0, d on a lattice.
    let r2 = 25.0;
    for (a, b) in [(3.0, 4.0), (-2.0, 0.5), (10.0, -7.0)] {
        for i in -20..=20 {
            for k in -20..=20 {
                let d = [i as f64 * 0.7, k as f64 * 0.7];
                let lin = 2.0 * (a * d[0] + b * d[1]) - (a * a + b * b);
                if lin >= r2 {
                    assert!(d[0] * d[0] + d[1] * d[1] >= r2);
                }
            }
        }
    }
}

#[test]
fn the_off_grid_bound_lies_above_every_flight_found_and_the_grid_optimum() {
    let mut c = crate::config::tiny();
    c.eval.sca_iterations = 30;
    let cmp = run(c);
    let report = cmp.sca.as_ref().unwrap();
    let bound = *report.bound.as_ref().unwrap();
    let opt = cmp.optimum.as_ref().unwrap();
    assert!(bound >= opt.expected_avg_sum_rate, "{bound} vs {}", opt.expected_avg_sum_rate);
    for r in &report.runs {
        assert!(r.objective.iter().all(|&v| v <= bound), "{:?} above {bound}", r.objective);
    }
    // Not certified where the gain need not fall with the distance.
    let mut c = crate::config::tiny();
    c.channel.eta_nlos = 0.5 * c.channel.eta_los;
    assert!(bound::certifiable(&c.validate().unwrap()).unwrap_err().contains("eta_nlos >= eta_los"));
}

#[test]
fn al_hourani_s_gain_falls_with_the_distance_under_the_bound_s_conditions() {
    let sc = crate::config::Config::default().validate().unwrap();
    bound::certifiable(&sc).unwrap();
    let ch = sc.channel();
    let mut last = f64::INFINITY;
    for i in 0..=5000 {
        let g = ch.mean_gain([i as f64, 0.0, 100.0], [0.0, 0.0]);
        assert!(g <= last, "at {i} m");
        last = g;
    }
}
