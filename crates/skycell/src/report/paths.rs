//! `paths.csv`: every evaluation flight's places, one row per method,
//! flight, step and ABS (`method,flight,step,t_s,abs,x_m,y_m,h_m`), what
//! `skycell train` and `skycell compare` flew; `skycell export` reads it.
//!
//! An ABS's rows run from its start (step 0) to its landing (or step T):
//! a landed ABS has no further rows.

use serde::{Deserialize, Serialize};

use super::csv::{records, shortest};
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

/// `paths.csv` of several methods, in the order given.
pub fn csv<'a>(sc: &'a Scenario, methods: impl IntoIterator<Item = (&'a str, &'a [Vec<Vec<usize>>])>) -> Vec<u8> {
    records(methods.into_iter().flat_map(|(m, p)| rows(sc, m, p)))
}

/// Reads `paths.csv`; an error names the row (1-based, the header being
/// row 1) and what is wrong with it.
pub fn read(bytes: &[u8]) -> Result<Vec<PathRow>, String> {
    let mut r = ::csv::Reader::from_reader(bytes);
    let mut out = Vec::new();
    for (i, row) in r.deserialize::<PathRow>().enumerate() {
        let row = row.map_err(|e| format!("row {}: {e}", i + 2))?;
        for (k, v) in [("t_s", row.t_s), ("x_m", row.x_m), ("y_m", row.y_m), ("h_m", row.h_m)] {
            if !v.is_finite() {
                return Err(format!("row {}: `{k}` = {v}: must be finite", i + 2));
            }
        }
        out.push(row);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_cell_centres_at_their_times_and_read_back_equal() {
        let sc = crate::config::tiny().validate().unwrap();
        // Two flights of two ABSs; the second ABS of flight 1 lands early.
        let paths = vec![vec![vec![0, 1, 2], vec![5, 4, 3]], vec![vec![0, 6, 12], vec![5, 11]]];
        let bytes = csv(&sc, [("direct", paths.as_slice())]);
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.starts_with("method,flight,step,t_s,abs,x_m,y_m,h_m\ndirect,0,0,0,0,50,50,100\n"), "{text}");
        let back = read(&bytes).unwrap();
        assert_eq!(back.len(), 3 + 3 + 3 + 2);
        // Cell 6 of the 6 x 6 grid of 100 m cells is the second row's first.
        let r = &back[7];
        assert_eq!((r.flight, r.step, r.abs, r.x_m, r.y_m), (1, 1, 0, 50.0, 150.0));
        assert_eq!(r.t_s, sc.step_s);
        let bad = text.replace("direct,0,1,", "direct,0,x,");
        assert!(read(bad.as_bytes()).unwrap_err().starts_with("row 3: "));
        let nan = text.replacen(",50,50,100", ",NaN,50,100", 1);
        assert!(read(nan.as_bytes()).unwrap_err().contains("`x_m` = NaN"));
    }
}
