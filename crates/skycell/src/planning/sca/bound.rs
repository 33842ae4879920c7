//! A certified upper bound on the planners' objective for every flight off
//! the grid (docs/optimum.md, "What the grid costs").
//!
//! The grid optimum's bound (each ABS alone in the sky, its best grid path)
//! does not hold off the grid: a position between cells can serve users
//! better than any centre. This one relaxes further:
//! - drop the ABS-to-ABS interference and the collision distance (the grid
//!   bound's argument: with the exact allocation an ABS's users earn at
//!   least as much alone, sample by sample);
//! - anywhere in a cell, give every user the gain of the cell's point
//!   nearest to it: the mean gain falls with the horizontal distance at a
//!   fixed height (shown below for the model), and the exact allocation's
//!   value does not fall when any gain rises, so this bounds the ABS's rate
//!   at every position of the cell;
//! - let the ABS move from a cell to any cell whose nearest point lies
//!   within V dt of it, and keep only that it can still reach its end
//!   within the steps left.
//!
//! The best such cell path is a DP over (step, cell). Al-Hourani's mean
//! gain falls with the distance when `los_a` and `los_b` are > 0 (the LoS
//! probability falls with the elevation angle's decrease) and `eta_los`
//! <= `eta_nlos` (an NLoS link loses more), as the free-space loss grows:
//! the bound is given under those conditions with one level, and not
//! otherwise.

use std::sync::Arc;

use rayon::prelude::*;

use crate::environment::{Environment, GainSource};
use crate::planning::Oracle;
use crate::scenario::Scenario;

/// Each ABS's gains at the point of its cell nearest each user (static
/// users, one level).
#[derive(Debug)]
struct NearestPoint;

impl GainSource for NearestPoint {
    fn fill(&self, sc: &Scenario, cells: &[usize], _t: usize, out: &mut [f64]) {
        let (g, k) = (sc.grid(), sc.users().len());
        for (j, &c) in cells.iter().enumerate() {
            let [x, y] = g.centre(c);
            let (hx, hy) = (0.5 * g.dx, 0.5 * g.dy);
            for (o, u) in out[j * k..(j + 1) * k].iter_mut().zip(sc.users()) {
                let near = [u[0].clamp(x - hx, x + hx), u[1].clamp(y - hy, y + hy), g.height_m(c)];
                *o = sc.channel().mean_gain(near, *u);
            }
        }
        if sc.gbs().is_some() {
            out[cells.len() * k..].copy_from_slice(sc.gbs_gain());
        }
    }
}

/// Whether the bound's monotonicity holds for the scenario (see the
/// module docs), else why not.
pub fn certifiable(sc: &Scenario) -> Result<(), String> {
    let c = &sc.config().channel;
    if sc.grid().levels() > 1 {
        Err("one level only".into())
    } else if c.model != "al-hourani" {
        Err(format!("shown for Al-Hourani's model only, not `{}`", c.model))
    } else if !(c.los_a > 0.0 && c.los_b > 0.0 && c.eta_nlos >= c.eta_los) {
        Err("needs los_a > 0, los_b > 0 and eta_nlos >= eta_los".into())
    } else {
        Ok(())
    }
}

/// The bound on the planners' objective (the expected sum-rate per step,
/// averaged over the window, on `samples` planner fading samples) of every
/// flight off the grid; `None` where [`certifiable`] does not hold.
pub fn off_grid_bound(sc: &Arc<Scenario>, samples: usize) -> Option<f64> {
    certifiable(sc).ok()?;
    let (g, steps) = (sc.grid(), sc.steps());
    let reach = crate::trajectory::speed_limit_mps(sc) * sc.step_s();
    let cells = g.cells();
    // The gap between two cells' boxes, m.
    let gap = |a: usize, b: usize| {
        let ((ax, ay), (bx, by)) = (g.coords(a), g.coords(b));
        let dx = (ax.abs_diff(bx) as f64 - 1.0).max(0.0) * g.dx;
        let dy = (ay.abs_diff(by) as f64 - 1.0).max(0.0) * g.dy;
        dx.hypot(dy)
    };
    // From a cell's box to a point.
    let to = |c: usize, p: [f64; 3]| {
        let [x, y] = g.centre(c);
        let dx = ((p[0] - x).abs() - 0.5 * g.dx).max(0.0);
        let dy = ((p[1] - y).abs() - 0.5 * g.dy).max(0.0);
        dx.hypot(dy)
    };
    let span = (reach / g.dx.min(g.dy)).ceil() as isize + 1;
    let next: Vec<Vec<usize>> = (0..cells)
        .map(|c| {
            let (x, y) = g.coords(c);
            let mut out = Vec::new();
            for dy in -span..=span {
                for dx in -span..=span {
                    let (nx, ny) = (x as isize + dx, y as isize + dy);
                    if (0..g.m as isize).contains(&nx) && (0..g.m as isize).contains(&ny) {
                        let n = g.cell(nx as usize, ny as usize);
                        if gap(c, n) <= reach * (1.0 + 1e-12) {
                            out.push(n);
                        }
                    }
                }
            }
            out
        })
        .collect();
    let mut total = 0.0;
    for j in 0..sc.num_abs() {
        let rates = nearest_point_rates(sc, j, samples);
        let end = g.position(sc.end()[j]);
        // value[c]: the best rates from step t on, flying at c after step t.
        let mut value = vec![0.0; cells];
        for t in (1..steps).rev() {
            let ok = |c: usize| to(c, end) <= (steps - t) as f64 * reach * (1.0 + 1e-12);
            value = (0..cells)
                .map(|c| {
                    if !ok(c) {
                        return f64::NEG_INFINITY;
                    }
                    let later =
                        if t + 1 < steps { next[c].iter().map(|&n| value[n]).fold(0.0f64, f64::max) } else { 0.0 };
                    rates[c] + later
                })
                .collect();
        }
        let start = sc.start()[j];
        total += next[start].iter().map(|&n| value[n]).fold(0.0f64, f64::max);
    }
    Some(total / steps as f64)
}

/// ABS j's expected rate alone in the sky at each cell, every user at its
/// nearest point of the cell.
fn nearest_point_rates(sc: &Arc<Scenario>, j: usize, samples: usize) -> Vec<f64> {
    (0..sc.grid().cells())
        .into_par_iter()
        .map_init(
            || Oracle::with_env(sc, samples, Environment::with_gains(sc, Arc::new(NearestPoint))),
            |o, c| {
                let mut cells = sc.start().to_vec();
                cells[j] = c;
                let mut landed = vec![true; sc.num_abs()];
                landed[j] = false;
                o.rates(&cells, &landed)[j]
            },
        )
        .collect()
}
