//! The allowed moves A(s, t) (docs/model.md 2, 12), written once for the
//! learners, the environment, the planners and the DP.
//!
//! The move made at step t (1..=T) must stay inside the grid (and the
//! levels); in deadline mode it must also leave the ABS at most T - t moves
//! (Manhattan distance in moves) from its final place, so that every ABS
//! lands by step T. With a battery, it must also leave enough energy to land:
//! with one level every move costs the same, and the battery is the deadline
//! of the moves it pays for ([`FlightEnergy::battery_steps`]); with several
//! levels the energy spent so far is tested against the cheapest landing.
//!
//! [`FlightEnergy::battery_steps`]: crate::energy::FlightEnergy::battery_steps

use crate::config::Arrival;
use crate::geometry::{Action, ActionMask};
use crate::scenario::{Reach, Scenario};

/// The last step by which an ABS must land under `arrival`: T in deadline
/// mode, and with one level the moves the battery pays for; `None` when
/// nothing forces a landing.
#[inline]
pub fn land_by(sc: &Scenario, arrival: Arrival) -> Option<usize> {
    match arrival {
        Arrival::Deadline => Some(deadline(sc)),
        Arrival::Free => battery_deadline(sc),
    }
}

/// The step by which every plan lands (deadline mode): T, or with one level
/// and a battery the moves it pays for if fewer.
#[inline]
pub fn deadline(sc: &Scenario) -> usize {
    battery_deadline(sc).map_or(sc.steps, |b| b.min(sc.steps))
}

/// With one level and a battery, the moves it pays for.
#[inline]
fn battery_deadline(sc: &Scenario) -> Option<usize> {
    if sc.energy.uniform() { sc.energy.battery_steps() } else { None }
}

/// A(s, t) of ABS j for the move made at step `t` (1..=T) from `place`,
/// under the arrival rule `arrival` (the environment passes the configured
/// one; the planners pass [`Arrival::Deadline`]: every plan lands by T),
/// having spent `spent_j` joules (read only with a battery and several
/// levels).
#[inline]
pub fn allowed(sc: &Scenario, j: usize, place: usize, t: usize, arrival: Arrival, spent_j: f64) -> ActionMask {
    if let Some(reach) = sc.reach(j) {
        return allowed_by(sc, reach, place, t, arrival, spent_j);
    }
    let inside = sc.grid.inside_mask(place);
    let mut mask = match land_by(sc, arrival) {
        None => inside,
        Some(last) => {
            let left_after = last.saturating_sub(t);
            // In cell coordinates: one division for each cell, not one per
            // move (the hot loop calls this for every ABS at every step).
            let (x, y) = sc.grid.coords(place);
            let (ex, ey) = sc.grid.coords(sc.end[j]);
            let (l, el) = (sc.grid.level(place) as i64, sc.grid.level(sc.end[j]) as i64);
            let (x, y, ex, ey) = (x as i64, y as i64, ex as i64, ey as i64);
            let mut mask = ActionMask::NONE;
            for a in inside.iter() {
                let act = Action::from_index(a);
                let (dx, dy) = act.delta();
                let d =
                    (x + dx - ex).unsigned_abs() + (y + dy - ey).unsigned_abs() + (l + act.climb() - el).unsigned_abs();
                if d <= left_after as u64 {
                    mask.insert(a);
                }
            }
            mask
        }
    };
    if sc.energy.battery_j.is_some() && !sc.energy.uniform() {
        let mut paid = ActionMask::NONE;
        for a in mask.iter() {
            let next = sc.grid.step(place, a).expect("inside the grid");
            if sc.energy.affords(&sc.grid, spent_j, sc.energy.of_move(&sc.grid, place, a), next, sc.end[j]) {
                paid.insert(a);
            }
        }
        mask = paid;
    }
    mask
}

/// [`allowed`] with several speeds or hover, from ABS j's reach tables:
/// the move must stay inside, leave at most the steps left moves to the
/// end (deadline mode), and with a battery leave the energy of the cheapest
/// landing within those steps.
fn allowed_by(sc: &Scenario, reach: &Reach, place: usize, t: usize, arrival: Arrival, spent_j: f64) -> ActionMask {
    let left = land_by(sc, arrival).map(|last| last.saturating_sub(t));
    let mut mask = ActionMask::NONE;
    for a in sc.grid.inside_mask(place).iter() {
        let next = sc.grid.step(place, a).expect("inside the grid");
        if left.is_some_and(|s| reach.to_end(next) > s) {
            continue;
        }
        if sc.energy.battery_j.is_some()
            && !sc.energy.holds(spent_j + sc.energy.of_move(&sc.grid, place, a) + reach.land_j(next, left))
        {
            continue;
        }
        mask.insert(a);
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use std::sync::Arc;

    /// The paper grid with ABS 0 from the corner cell 0 to the far corner,
    /// 58 moves away, and T steps.
    fn corner_to_corner(steps: usize) -> Arc<Scenario> {
        let mut c = Config::default();
        c.flight.steps = steps;
        c.abs.start = vec![[50.0, 50.0]];
        c.abs.end = vec![[2950.0, 2950.0]];
        c.validate().unwrap()
    }

    #[test]
    fn the_deadline_drops_exactly_the_moves_that_could_no_longer_land() {
        let sc = corner_to_corner(60);
        let (right, fwd) = (0, 2);
        let middle = sc.grid.cell(10, 10); // 38 moves from the end cell (29, 29)
        // Step 22 leaves 38 steps after the move: moves away (to 39) are dropped.
        let m = allowed(&sc, 0, middle, 22, Arrival::Deadline, 0.0);
        assert_eq!(m.iter().collect::<Vec<_>>(), vec![right, fwd]);
        // Step 21 leaves 39: every move still lands.
        assert_eq!(allowed(&sc, 0, middle, 21, Arrival::Deadline, 0.0).count(), 4);
        // Free mode never drops a move inside the grid.
        assert_eq!(allowed(&sc, 0, middle, 60, Arrival::Free, 0.0).count(), 4);
        // Two moves from the end at step T: no move lands in time.
        let near = sc.grid.cell(28, 28);
        assert!(allowed(&sc, 0, near, 60, Arrival::Deadline, 0.0).is_empty());
        // One move from the end at step T: only the landing move.
        let next_to = sc.grid.cell(28, 29);
        assert_eq!(allowed(&sc, 0, next_to, 60, Arrival::Deadline, 0.0).iter().collect::<Vec<_>>(), vec![right]);
        // The corner start: only two moves exist at all.
        assert_eq!(allowed(&sc, 0, 0, 1, Arrival::Deadline, 0.0).count(), 2);
    }
}
