//! `hover`: fly-hover-fly. Each ABS flies to the feasible cell with the best
//! expected rate for its users (alone in the sky), circles between it and a
//! neighbour, and leaves just in time to land at step T.

use super::{Context, Oracle, Plan, Planned, Planner, Role, feasible_cell, landing_mask};
use crate::geometry::ActionMask;
use crate::scenario::Scenario;

/// The `hover` method.
#[derive(Debug, Clone, Copy, Default)]
pub struct HoverPlanner;

impl Planner for HoverPlanner {
    fn name(&self) -> &'static str {
        "hover"
    }

    fn about(&self) -> &'static str {
        "fly to the cell with the best expected rate for the ABS's users, circle (hover where the speeds have it), leave just in time"
    }

    fn role(&self) -> Role {
        Role::Baseline
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        Planned::policy(hover_plan(ctx.sc, ctx.oracle).0)
    }
}

/// The allowed move from `cell` that brings an ABS closest to `target`
/// (ties: the lowest action index); `None` if none gets closer.
fn towards(sc: &Scenario, cell: usize, target: usize, mask: ActionMask) -> Option<usize> {
    let now = sc.grid.manhattan(cell, target);
    // The closest (with the paper's moves every closer move is one closer:
    // the lowest index).
    let closer = mask.iter().filter_map(|a| Some((sc.grid.manhattan(sc.grid.step(cell, a)?, target), a)));
    closer.filter(|&(d, _)| d < now).min_by_key(|&(d, _)| d).map(|(_, a)| a)
}

/// The feasible place (not the final one; any cell at any level) with the
/// best expected rate for ABS j's users, j alone in the sky.
fn best_cell(sc: &Scenario, j: usize, oracle: &mut Oracle) -> usize {
    let mut landed = vec![true; sc.num_abs];
    landed[j] = false;
    let mut cells = sc.start.clone();
    let mut best = (f64::NEG_INFINITY, sc.start[j]);
    for c in 0..sc.grid.places() {
        if c == sc.end[j] || !feasible_cell(sc, j, c) {
            continue;
        }
        cells[j] = c;
        let r = oracle.rates(&cells, &landed)[j];
        if r > best.0 {
            best = (r, c);
        }
    }
    best.1
}

/// ABS j's path: to `target`, circling there, then to the end just in time.
fn path_via(sc: &Scenario, j: usize, target: usize) -> Vec<usize> {
    let mut path = vec![sc.start[j]];
    let mut cell = sc.start[j];
    let mut spent = 0.0;
    for t in 1..=sc.steps {
        let mask = landing_mask(sc, j, cell, t, spent);
        let a = if cell == target {
            // Hover where the speeds have it; else circle: step to the
            // neighbour closest to the end.
            let hover = sc.grid.hover_action().filter(|&h| mask.contains(h));
            hover.or_else(|| towards(sc, cell, sc.end[j], mask)).or_else(|| mask.iter().next())
        } else {
            towards(sc, cell, target, mask)
                .or_else(|| towards(sc, cell, sc.end[j], mask))
                .or_else(|| mask.iter().next())
        };
        let Some(a) = a else { break };
        spent += sc.energy.of_move(&sc.grid, cell, a);
        cell = sc.grid.step(cell, a).unwrap_or(cell);
        path.push(cell);
        if cell == sc.end[j] {
            break;
        }
    }
    path
}

/// The fly-hover-fly plan and each ABS's hover cell.
pub fn hover_plan(sc: &Scenario, oracle: &mut Oracle) -> (Plan, Vec<usize>) {
    let best_cells: Vec<usize> = (0..sc.num_abs).map(|j| best_cell(sc, j, oracle)).collect();
    let paths = (0..sc.num_abs).map(|j| path_via(sc, j, best_cells[j])).collect();
    (Plan { paths, grid: sc.grid.clone() }, best_cells)
}
