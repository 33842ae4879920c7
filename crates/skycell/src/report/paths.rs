//! Flights as places: one row per method, flight, step and ABS
//! (`method,flight,step,t_s,abs,x_m,y_m,h_m`), from the moves `skycell
//! train` and `skycell compare` write (`actions.csv`); what `skycell
//! export` turns into other formats.
//!
//! An ABS's rows run from its start (step 0) to its landing (or step T):
//! a landed ABS has no further rows.

use serde::{Deserialize, Serialize};

use super::csv::shortest;
use crate::scenario::Scenario;

/// One ABS's place at one step of one flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathRow {
    /// The method that flew it (a planner's name; `qlearning` for the
    /// configured learner).
    pub method: String,
    /// The evaluation flight (its fading draws and, with users who move,
    /// its day).
    pub flight: usize,
    /// The step, 0 at the start.
    pub step: usize,
    /// Time from the start of the flight, s (step x the step's duration).
    #[serde(serialize_with = "shortest")]
    pub t_s: f64,
    /// The ABS, 0-based.
    pub abs: usize,
    /// East coordinate of its cell centre, m.
    #[serde(serialize_with = "shortest")]
    pub x_m: f64,
    /// North coordinate of its cell centre, m.
    #[serde(serialize_with = "shortest")]
    pub y_m: f64,
    /// Its height above the ground, m.
    #[serde(serialize_with = "shortest")]
    pub h_m: f64,
}

/// The rows of `method`'s flights: `paths[f][j]` the cells ABS j visited
/// in evaluation flight f.
pub fn rows<'a>(sc: &'a Scenario, method: &'a str, paths: &'a [Vec<Vec<usize>>]) -> impl Iterator<Item = PathRow> + 'a {
    paths.iter().enumerate().flat_map(move |(flight, abs)| {
        abs.iter().enumerate().flat_map(move |(j, cells)| {
            cells.iter().enumerate().map(move |(step, &c)| {
                let [x_m, y_m] = sc.grid.centre(c);
                PathRow {
                    method: method.to_string(),
                    flight,
                    step,
                    t_s: step as f64 * sc.step_s,
                    abs: j,
                    x_m,
                    y_m,
                    h_m: sc.grid.height_m(c),
                }
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_cell_centres_at_their_times() {
        let sc = crate::config::tiny().validate().unwrap();
        // Two flights of two ABSs; the second ABS of flight 1 lands early.
        let paths = vec![vec![vec![0, 1, 2], vec![5, 4, 3]], vec![vec![0, 6, 12], vec![5, 11]]];
        let back: Vec<PathRow> = rows(&sc, "direct", &paths).collect();
        assert_eq!(back.len(), 3 + 3 + 3 + 2);
        assert_eq!((back[0].x_m, back[0].y_m, back[0].h_m), (50.0, 50.0, 100.0));
        // Cell 6 of the 6 x 6 grid of 100 m cells is the second row's first.
        let r = &back[7];
        assert_eq!((r.flight, r.step, r.abs, r.x_m, r.y_m), (1, 1, 0, 50.0, 150.0));
        assert_eq!(r.t_s, sc.step_s);
    }
}
