//! Optima with the energy priced: under a battery with several levels
//! (the Lagrangian dual of the energy constraint, `under_battery`), of an
//! objective that is a ratio of the rates to the energy (the energy
//! efficiency; `ratio`, Dinkelbach's method) and of one that prices the
//! energy (`net`, one solve of the priced DP).
//!
//! With several levels a flight's energy depends on its moves (a climb
//! costs more than a cruise, a descent less), and the battery constraint
//! E_j(flight) <= B_j is not in the DP's state. Price the energy instead:
//! at a price lambda >= 0 per joule the priced DP (the rates less lambda
//! times every move's energy, no battery; `PricedDp`) is exact and gives
//! D(lambda) = max R - lambda (E_1 + ... + E_J) over the landing,
//! collision-free flights. A flight that fits every battery has
//! E_1 + ... + E_J <= B_1 + ... + B_J = B, so its rate R is at most
//! q(lambda) = D(lambda) + lambda B, for every lambda >= 0 (weak duality):
//! each price tried certifies an upper bound, and the least is reported.
//!
//! q is convex and piecewise linear (the upper envelope of the lines
//! R_p + lambda (B - E_p), one per flight p). The prices follow the
//! cutting-plane method: the next price minimises the envelope of the lines
//! of the flights found so far (doubling the price while every flight found
//! overdraws B); when the flight found at that price lies on the envelope
//! there, the envelope's minimum is q's and the search stops (or after
//! [`MAX_PRICES`]). The best found is the best, by its expected rate on the
//! same samples, of the flights found that fit every battery and the
//! repairs of the others (each ABS straight for its end from the first move
//! the battery refuses), and of the flights that take each ABS's path from
//! one flight found and the other's from another; a repair or a mix that
//! brings two ABSs to one place is not counted. The bound and the best found can
//! differ: the dual relaxes the batteries to their sum and has a duality
//! gap in general; the report gives both and the gap.

use std::sync::Arc;

use super::{ObjectiveValue, Optimum, Plan, first_shared, plan_energy, plan_value, repair};
use crate::planning::Oracle;
use crate::scenario::Scenario;

/// The most prices the search tries.
pub const MAX_PRICES: usize = 16;

/// Relative tolerance of the stopping test (the flight found lies on the
/// envelope): the DP's sums and the lines' run in other orders.
const ON_ENVELOPE_REL: f64 = 1e-9;

/// An exact DP over landing, collision-free flights (no battery) that
/// maximises the rates less a price per joule of every move.
pub(super) trait PricedDp {
    /// The best joint plan at `price` per joule and its value: the rates
    /// over the window less `price` times the energy of every move, summed.
    fn solve(&mut self, price: f64) -> (Plan, f64);

    /// Expected rates computed so far.
    fn positions(&self) -> usize;
}

/// The optimum under the batteries from `first`, the DP's optimum without
/// them whose plan overdraws one (see the module docs): the best flight
/// found that fits, not proven, and the least dual bound (at most
/// `first`'s value and its alone-in-the-sky bound). `rounds` counts the
/// prices tried after the price 0 of `first`.
pub(super) fn under_battery(sc: &Arc<Scenario>, samples: usize, first: Optimum, dp: &mut dyn PricedDp) -> Optimum {
    let steps = sc.steps as f64;
    let battery = sc.energy.battery_j.expect("a battery");
    let budget = battery * sc.num_abs as f64;
    let energy = |plan: &Plan| plan_energy(sc, plan);
    let mut oracle = Oracle::new(sc, samples);
    let mut best: Option<(f64, Plan)> = None;
    // A flight that fits (a repair if need be) and keeps the ABSs apart.
    let mut consider = |plan: &Plan| {
        let fit = if plan.paths.iter().all(|p| sc.energy.fits(&sc.grid, p)) { plan.clone() } else { repair(sc, plan) };
        if first_shared(sc.steps, &fit.paths).is_some() {
            return;
        }
        let value = plan_value(sc, &fit, &mut oracle);
        if best.as_ref().is_none_or(|(v, _)| value > *v) {
            best = Some((value, fit));
        }
    };
    // The lines (R, E) of the flights found: R the rates' total.
    let total0 = first.value * steps;
    let mut lines = vec![(total0, energy(&first.plan))];
    let mut bound = total0.min(first.upper_bound * steps);
    let mut found = vec![first.plan.clone()];
    let mut price = 0.0;
    let mut rounds = 0;
    while rounds < MAX_PRICES {
        let all_over = lines.iter().all(|&(_, e)| e > budget);
        price = if all_over {
            if price == 0.0 { total0 / lines[0].1 } else { 2.0 * price }
        } else {
            envelope_min(&lines, budget).0
        };
        let (plan, total) = dp.solve(price);
        rounds += 1;
        let e = energy(&plan);
        bound = bound.min(total + price * budget);
        let on_envelope = !all_over && {
            let model = envelope(&lines, budget, price);
            total + price * budget <= model + ON_ENVELOPE_REL * model.abs()
        };
        lines.push((total + price * e, e));
        found.push(plan);
        if on_envelope {
            break;
        }
    }
    // Each flight found, and with two ABSs each one's path from one flight
    // with the other's from another (at one price one ABS may fit where the
    // other does not).
    for (i, a) in found.iter().enumerate() {
        let partners = if sc.num_abs == 2 { &found[..] } else { &found[i..=i] };
        for b in partners {
            let paths = std::iter::once(a.paths[0].clone()).chain(b.paths[1..].iter().cloned()).collect();
            consider(&Plan { paths, grid: sc.grid.clone() });
        }
    }
    let (value, plan) = best.unwrap_or_else(|| {
        let plan = repair(sc, &first.plan);
        (plan_value(sc, &plan, &mut Oracle::new(sc, samples)), plan)
    });
    Optimum {
        plan,
        value: value / steps,
        proven: false,
        positions_evaluated: dp.positions(),
        rounds,
        upper_bound: bound / steps,
        ..first
    }
}

/// The plan of the largest ratio R / E (the rates' total over the
/// propulsion energy of all ABSs; the objective is a multiple of it, the
/// energy efficiency one) over the landing, collision-free
/// flights, by Dinkelbach's method on the priced DP: from the ratio q of
/// `first` (the DP's optimum of the rates alone), solve
/// F(q) = max R - q E, take the ratio of its flight, repeat. F(q) >= 0 (the
/// flight of ratio q gives 0) and the ratios rise strictly until F(q) = 0,
/// where q is the largest ratio: every flight has R - q E <= 0. At any q,
/// R / E <= q + F(q) / E_min for every flight, E_min the least landing
/// energy of all ABSs: the certified bound. Proven when F(q) is 0 up to
/// the rounding of the DP's sums; `rounds` counts the prices tried.
pub(super) fn ratio(sc: &Arc<Scenario>, samples: usize, first: Optimum, dp: &mut dyn PricedDp) -> Optimum {
    let energy = |plan: &Plan| plan_energy(sc, plan);
    let least: f64 = (0..sc.num_abs).map(|j| sc.energy.to_land(&sc.grid, sc.start[j], sc.end[j])).sum();
    let steps = sc.steps as f64;
    let mut plan = first.plan.clone();
    let mut ratio = first.value * steps / energy(&plan);
    let (mut rounds, mut bound, mut proven) = (0, f64::INFINITY, false);
    while rounds < MAX_PRICES {
        let (next, f) = dp.solve(ratio);
        rounds += 1;
        bound = bound.min(ratio + f.max(0.0) / least);
        let e = energy(&next);
        let r = f + ratio * e;
        if f <= ON_ENVELOPE_REL * r.abs() {
            proven = true;
            break;
        }
        (plan, ratio) = (next, r / e);
    }
    let value = plan_value(sc, &plan, &mut Oracle::new(sc, samples));
    let own = sc.objective.value(value, energy(&plan));
    // The plan's own value is a flight's, so at most the optimum's: a
    // bound below it only by the rounding of sums in other orders is
    // raised to it.
    let bound = sc.objective.of_dp(bound).max(own);
    Optimum {
        objective: Some(ObjectiveValue { value: own, bound }),
        plan,
        value: value / steps,
        proven,
        positions_evaluated: dp.positions(),
        rounds,
        ..first
    }
}

/// The plan of the largest R - `per_joule` E over the landing,
/// collision-free flights (the objective is a positive multiple of it): the
/// priced DP at that price, exact in one solve. Its bound is the DP's
/// value, raised to the plan's own where the sums' order rounds it below.
pub(super) fn net(
    sc: &Arc<Scenario>,
    samples: usize,
    first: Optimum,
    dp: &mut dyn PricedDp,
    per_joule: f64,
) -> Optimum {
    let (plan, f) = dp.solve(per_joule);
    let value = plan_value(sc, &plan, &mut Oracle::new(sc, samples));
    let own = sc.objective.value(value, plan_energy(sc, &plan));
    // f = R - per_joule E of the DP's sums: what the DP maximises, whose
    // objective's value is its bound.
    let bound = sc.objective.of_dp(f).max(own);
    Optimum {
        objective: Some(ObjectiveValue { value: own, bound }),
        plan,
        value: value / sc.steps as f64,
        proven: true,
        positions_evaluated: dp.positions(),
        rounds: 1,
        ..first
    }
}

/// The envelope of the lines at `price`: max over (R, E) of
/// R + price (budget - E).
fn envelope(lines: &[(f64, f64)], budget: f64, price: f64) -> f64 {
    lines.iter().map(|&(r, e)| r + price * (budget - e)).fold(f64::NEG_INFINITY, f64::max)
}

/// The price >= 0 where the envelope of the lines is least, and its value:
/// among 0 and the crossings of two lines (a convex piecewise-linear
/// function is least at a kink or at the end of its domain; the lines
/// include one of positive slope, budget >= E, so the least is finite).
fn envelope_min(lines: &[(f64, f64)], budget: f64) -> (f64, f64) {
    let mut candidates = vec![0.0];
    for (i, &(r1, e1)) in lines.iter().enumerate() {
        for &(r2, e2) in &lines[i + 1..] {
            if e1 != e2 {
                let at = (r1 - r2) / (e1 - e2);
                if at.is_finite() && at > 0.0 {
                    candidates.push(at);
                }
            }
        }
    }
    candidates
        .into_iter()
        .map(|p| (p, envelope(lines, budget, p)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("0 is a candidate")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_envelope_is_least_where_its_lines_cross() {
        // q(p) = max(10 + p (5 - 8), 6 + p (5 - 2)) = max(10 - 3p, 6 + 3p):
        // least at p = 2/3, value 8.
        let (p, v) = envelope_min(&[(10.0, 8.0), (6.0, 2.0)], 5.0);
        assert!((p - 2.0 / 3.0).abs() < 1e-12 && (v - 8.0).abs() < 1e-12, "{p} {v}");
        // Every line rising: least at 0.
        let (p, v) = envelope_min(&[(10.0, 4.0), (6.0, 2.0)], 5.0);
        assert_eq!((p, v), (0.0, 10.0));
    }
}
