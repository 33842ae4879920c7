//! `greedy`: one-step lookahead. At every step each flying ABS takes the
//! allowed move with the best expected immediate reward (docs/model.md 7;
//! expectation by the oracle, the other ABSs held at their current cells, a
//! landing move worth 0), all ABSs moving at once.

use super::{Context, Oracle, Plan, Planned, Planner, Role, landing_mask};
use crate::environment::RewardWeights;
use crate::scenario::Scenario;

/// The `greedy` method.
#[derive(Debug, Clone, Copy, Default)]
pub struct GreedyPlanner;

impl Planner for GreedyPlanner {
    fn name(&self) -> &'static str {
        "greedy"
    }

    fn about(&self) -> &'static str {
        "each step, the allowed move with the best expected immediate reward"
    }

    fn role(&self) -> Role {
        Role::Baseline
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        Planned::policy(greedy_plan(ctx.sc, ctx.oracle))
    }
}

/// Where the flight is: every ABS's place and whether it landed, the step
/// to make (1..=T) and the energy ABS j has spent.
struct Sky<'a> {
    cells: &'a [usize],
    landed: &'a [bool],
    t: usize,
    spent_j: f64,
}

/// ABS j's best next place from `sky` and that move's energy.
fn best_move(sc: &Scenario, w: &RewardWeights, oracle: &mut Oracle, sky: &Sky, j: usize) -> (usize, f64) {
    let (cells, landed) = (sky.cells, sky.landed);
    let mut best = (f64::NEG_INFINITY, cells[j], 0.0);
    for a in landing_mask(sc, j, cells[j], sky.t, sky.spent_j).iter() {
        let n = sc.grid.step(cells[j], a).expect("inside");
        let value = if n == sc.end[j] {
            0.0
        } else {
            let mut trial = cells.to_vec();
            trial[j] = n;
            let rate = w.f1(oracle.rates(&trial, landed), None, j);
            let collide = (0..sc.num_abs).any(|o| o != j && !landed[o] && cells[o] == n);
            w.reward(rate, sc.distance2(n, sc.end[j]), collide)
        };
        let e = sc.energy.of_move(&sc.grid, cells[j], a);
        let value = value - w.beta_energy * e * 1e-3;
        if value > best.0 {
            best = (value, n, e);
        }
    }
    (best.1, best.2)
}

/// The one-step greedy plan.
pub fn greedy_plan(sc: &Scenario, oracle: &mut Oracle) -> Plan {
    let w = RewardWeights::from(&sc.config.reward);
    let mut cells = sc.start.clone();
    let mut landed = vec![false; sc.num_abs];
    let mut paths: Vec<Vec<usize>> = sc.start.iter().map(|&c| vec![c]).collect();
    let mut next = cells.clone();
    let mut spent = vec![0.0; sc.num_abs];
    for t in 1..=sc.steps {
        for j in 0..sc.num_abs {
            if !landed[j] {
                let sky = Sky { cells: &cells, landed: &landed, t, spent_j: spent[j] };
                let (n, e) = best_move(sc, &w, oracle, &sky, j);
                next[j] = n;
                spent[j] += e;
            }
        }
        for j in 0..sc.num_abs {
            if !landed[j] {
                cells[j] = next[j];
                paths[j].push(cells[j]);
                landed[j] = cells[j] == sc.end[j];
            }
        }
        if landed.iter().all(|&l| l) {
            break;
        }
    }
    Plan { paths, grid: sc.grid.clone() }
}
