//! Flights off the grid (docs/model.md 2, "Flights off the grid"): each
//! ABS's position [x, y, h] m at every step, flown by the one evaluator
//! ([`crate::training::fly_along`], [`crate::environment::Environment::step_to`]).
//! A grid flight is one case: its places' centres at their heights.
//!
//! A trajectory is refused, never repaired, when it breaks a rule of the
//! scenario: a first position that is not the ABS's start, a step longer
//! than the speed limit (the fastest speed of `[abs] speeds_mps`, or
//! `speed_mps`, for the step's dt), a climb or descent faster than `[abs]
//! climb_mps`, a position outside the area or the levels' heights (with one
//! level, any other height), a position after the ABS landed, or an ABS
//! that has not landed while the window goes on; each named by its flight,
//! step and ABS and the value.

use serde::{Deserialize, Serialize};

use crate::report::csv::{records, shortest};
use crate::scenario::Scenario;

/// One flight off the grid: per ABS its positions [x, y, h] m from the
/// start (step 0) to its landing (the step it reaches its final place's
/// centre) or the window's end.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// `abs[j][t]`: ABS j's position after step t.
    pub abs: Vec<Vec<[f64; 3]>>,
}

/// Why a trajectory cannot be flown.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("positions: {place}: {rule}")]
pub struct TrajectoryError {
    /// Where: the row, or the flight, step and ABS.
    pub place: String,
    /// What is wrong, with the value.
    pub rule: String,
}

fn refuse(place: impl Into<String>, rule: impl Into<String>) -> TrajectoryError {
    TrajectoryError { place: place.into(), rule: rule.into() }
}

/// The relative slack of the speed and climb limits and of the area's
/// bounds (a solver's rounding).
pub const SLACK: f64 = 1e-9;

/// The fastest horizontal speed of the scenario, m/s: the largest of
/// `[abs] speeds_mps`, else `speed_mps`.
pub fn speed_limit_mps(sc: &Scenario) -> f64 {
    let g = sc.grid();
    let k = (0..g.actions()).map(|a| g.move_of(a).cells).max().unwrap_or(1).max(1);
    k as f64 * sc.config().abs.speed_mps
}

/// The largest height change in one step, m: `[abs] climb_mps` x dt (0 with
/// one level).
pub fn climb_limit_m(sc: &Scenario) -> f64 {
    if sc.grid().levels() > 1 { sc.config().abs.climb_mps * sc.step_s() } else { 0.0 }
}

impl Trajectory {
    /// The flight through the centres of `paths` (per ABS its places).
    pub fn of_places(sc: &Scenario, paths: &[Vec<usize>]) -> Self {
        Self { abs: paths.iter().map(|p| p.iter().map(|&c| sc.grid().position(c)).collect()).collect() }
    }

    /// Whether every rule of the module docs holds in `sc`; `flight` names
    /// the flight in the error.
    pub fn check(&self, sc: &Scenario, flight: usize) -> Result<(), TrajectoryError> {
        let g = sc.grid();
        if self.abs.len() != sc.num_abs() {
            return Err(refuse(
                format!("flight {flight}"),
                format!("{} ABSs: the scenario has {}", self.abs.len(), sc.num_abs()),
            ));
        }
        for (j, pos) in self.abs.iter().enumerate() {
            let at = |t: usize| format!("flight {flight}, step {t}, ABS {j}");
            let (start, end) = (g.position(sc.start()[j]), g.position(sc.end()[j]));
            match pos.first() {
                None => return Err(refuse(at(0), "missing: no position")),
                Some(&p) if p != start => {
                    return Err(refuse(at(0), format!("{p:?} is not the ABS's start {start:?}")));
                }
                _ => {}
            }
            for t in 0..pos.len() {
                check_step(sc, pos, t, end).map_err(|rule| refuse(at(t), rule))?;
            }
            let last = *pos.last().expect("a start");
            let steps = pos.len() - 1;
            if steps > sc.steps() {
                return Err(refuse(
                    format!("flight {flight}, ABS {j}"),
                    format!("{steps} steps, more than the window's {}", sc.steps()),
                ));
            }
            if !crate::environment::landed_at(last, end) && steps < sc.steps() {
                return Err(refuse(at(steps + 1), "missing: the ABS has not landed and the window goes on"));
            }
        }
        Ok(())
    }
}

/// Whether position `t` of one ABS's positions `pos` keeps the area, the
/// heights, the landing and the limits of the step before it, else why not.
fn check_step(sc: &Scenario, pos: &[[f64; 3]], t: usize, end: [f64; 3]) -> Result<(), String> {
    let g = sc.grid();
    let [x0, x1, y0, y1] = g.bounds();
    let (h0, h1) = (g.heights_m[0], *g.heights_m.last().expect("a level"));
    let (v_max, climb) = (speed_limit_mps(sc), climb_limit_m(sc));
    let tol = |span: f64| span * SLACK;
    let p = pos[t];
    if !p.iter().all(|v| v.is_finite()) {
        return Err(format!("{p:?} is not a position"));
    }
    let (sx, sy) = (tol(x1 - x0), tol(y1 - y0));
    if p[0] < x0 - sx || p[0] > x1 + sx || p[1] < y0 - sy || p[1] > y1 + sy {
        return Err(format!("({}, {}) m is outside the area [{x0}, {x1}] x [{y0}, {y1}] m", p[0], p[1]));
    }
    if p[2] < h0 - tol(h0) || p[2] > h1 + tol(h1) {
        let allowed = if g.levels() > 1 { format!("[{h0}, {h1}] m") } else { format!("{h0} m (one level)") };
        return Err(format!("height {} m outside {allowed}", p[2]));
    }
    if t == 0 {
        return Ok(());
    }
    let q = pos[t - 1];
    if crate::environment::landed_at(q, end) {
        return Err(format!("a position after the ABS landed at step {}", t - 1));
    }
    let flat = (p[0] - q[0]).hypot(p[1] - q[1]);
    if flat > v_max * sc.step_s() * (1.0 + SLACK) {
        return Err(format!(
            "{flat} m from step {}: faster than the speed limit {v_max} m/s ({} m in a step of {} s)",
            t - 1,
            v_max * sc.step_s(),
            sc.step_s()
        ));
    }
    let dh = (p[2] - q[2]).abs();
    if dh > climb * (1.0 + SLACK) + tol(h1) {
        return Err(format!("climbs {dh} m from step {}: more than `[abs] climb_mps` x dt = {climb} m", t - 1));
    }
    Ok(())
}

/// One position of one ABS after one step (`positions.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PositionRow {
    /// The method (optional in a file to score: one method per file).
    #[serde(default)]
    pub method: String,
    /// The evaluation flight.
    pub flight: usize,
    /// The step, 0 the start.
    pub step: usize,
    /// The ABS, 0-based.
    pub abs: usize,
    /// Position, m.
    #[serde(serialize_with = "shortest")]
    pub x_m: f64,
    /// Position, m.
    #[serde(serialize_with = "shortest")]
    pub y_m: f64,
    /// Height, m.
    #[serde(serialize_with = "shortest")]
    pub h_m: f64,
}

/// The columns a positions file must have.
pub const COLUMNS: [&str; 6] = ["flight", "step", "abs", "x_m", "y_m", "h_m"];

/// Whether a CSV's header is that of a positions file.
pub fn is_positions_csv(bytes: &[u8]) -> bool {
    let head = bytes.split(|&b| b == b'\n').next().unwrap_or_default();
    let head = String::from_utf8_lossy(head);
    let cols: Vec<&str> = head.trim().split(',').collect();
    COLUMNS.iter().all(|c| cols.contains(c))
}

/// `positions.csv` of several methods: `method,flight,step,abs,x_m,y_m,h_m`.
pub fn positions_csv<'a>(methods: impl IntoIterator<Item = (&'a str, &'a [Trajectory])>) -> Vec<u8> {
    records(methods.into_iter().flat_map(|(method, flights)| {
        flights.iter().enumerate().flat_map(move |(flight, tr)| {
            tr.abs.iter().enumerate().flat_map(move |(abs, pos)| {
                pos.iter().enumerate().map(move |(step, p)| PositionRow {
                    method: method.to_string(),
                    flight,
                    step,
                    abs,
                    x_m: p[0],
                    y_m: p[1],
                    h_m: p[2],
                })
            })
        })
    }))
}

/// Every method of a positions CSV (in the order they first appear; rows
/// without a method are one method, "") with its flights 0..`flights`, each
/// checked against `sc`.
pub fn read_csv(
    bytes: &[u8],
    sc: &Scenario,
    flights: usize,
) -> Result<Vec<(String, Vec<Trajectory>)>, TrajectoryError> {
    let mut r = crate::report::csv::reader_with(bytes, &COLUMNS).map_err(|e| refuse("the header", e))?;
    let mut methods: Vec<(String, Vec<Trajectory>)> = Vec::new();
    for (i, row) in r.deserialize::<PositionRow>().enumerate() {
        let line = i + 2;
        let row = row.map_err(|e| refuse(format!("row {line}"), e.to_string()))?;
        let at = || format!("row {line} (flight {}, step {}, ABS {})", row.flight, row.step, row.abs);
        if row.flight >= flights {
            return Err(refuse(at(), format!("flight out of range: the evaluation has flights 0..={}", flights - 1)));
        }
        if row.abs >= sc.num_abs() {
            return Err(refuse(at(), format!("ABS out of range: the scenario has ABSs 0..={}", sc.num_abs() - 1)));
        }
        let m = match methods.iter().position(|(m, _)| *m == row.method) {
            Some(m) => m,
            None => {
                let empty = Trajectory { abs: vec![Vec::new(); sc.num_abs()] };
                methods.push((row.method.clone(), vec![empty; flights]));
                methods.len() - 1
            }
        };
        let seq = &mut methods[m].1[row.flight].abs[row.abs];
        if row.step != seq.len() {
            return Err(refuse(
                at(),
                format!("expected step {} next (steps run 0, 1, 2, ... per flight and ABS)", seq.len()),
            ));
        }
        seq.push([row.x_m, row.y_m, row.h_m]);
    }
    if methods.is_empty() {
        return Err(refuse("the file", "has no rows"));
    }
    for (_, fl) in &methods {
        for (f, tr) in fl.iter().enumerate() {
            tr.check(sc, f)?;
        }
    }
    Ok(methods)
}

#[cfg(test)]
mod tests;
