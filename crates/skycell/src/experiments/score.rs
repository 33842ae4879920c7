//! Scoring an outside method: its moves, one per flight, step and ABS (an
//! `actions.csv` of the form `skycell compare` writes), flown by the one
//! evaluator of `compare` on its evaluation flights (the same fading draws
//! and, with users who move, the same days), so that its row stands beside
//! compare's rows and its gap to the reference pairs flight by flight.
//!
//! A move the scenario does not allow is refused, never replaced: one that
//! leaves the grid or the levels, one the deadline mask (or the battery)
//! forbids at that step, one after the ABS landed, a missing step before
//! it lands; each named by flight, step and ABS.

use std::sync::{Arc, Mutex};

use super::compare::MethodRow;
use super::flights::ActionRow;
use crate::agent::Seen;
use crate::geometry::ActionMask;
use crate::planning::Plan;
use crate::policy::Policy;
use crate::rng::SimRng;
use crate::scenario::Scenario;

/// Why an action file cannot be scored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("actions: {place}: {rule}")]
pub struct ScoreError {
    /// Where: the row, or the flight, step and ABS.
    pub place: String,
    /// What is wrong.
    pub rule: String,
}

fn refuse(place: impl Into<String>, rule: impl Into<String>) -> ScoreError {
    ScoreError { place: place.into(), rule: rule.into() }
}

/// Each evaluation flight's paths: per ABS its places from the start to
/// its landing.
pub type FlightPaths = Vec<Vec<Vec<usize>>>;

/// The moves of a CSV with columns `flight,step,abs,action` (and
/// optionally `method`: with `method` given, its rows only), as each
/// flight's paths (per ABS its places from the start to its landing),
/// for flights 0..`flights` of `sc`.
pub fn read_csv(
    bytes: &[u8],
    sc: &Scenario,
    flights: usize,
    method: Option<&str>,
) -> Result<Vec<Vec<Vec<usize>>>, ScoreError> {
    let rows = csv_rows(bytes)?;
    moves_of(rows.iter().filter(|(_, r)| method.is_none_or(|m| m == r.method)), sc, flights)
}

/// Every method of such a CSV (in the order they first appear) with its
/// flights' paths, the file read once.
pub fn read_csv_methods(bytes: &[u8], sc: &Scenario, flights: usize) -> Result<Vec<(String, FlightPaths)>, ScoreError> {
    let rows = csv_rows(bytes)?;
    let mut methods: Vec<&str> = Vec::new();
    for (_, r) in &rows {
        if !methods.contains(&r.method.as_str()) {
            methods.push(&r.method);
        }
    }
    methods
        .iter()
        .map(|&m| Ok((m.to_string(), moves_of(rows.iter().filter(|(_, r)| r.method == m), sc, flights)?)))
        .collect()
}

/// The rows of such a CSV with their line numbers (the header is line 1).
fn csv_rows(bytes: &[u8]) -> Result<Vec<(usize, ActionRow)>, ScoreError> {
    let mut r = crate::report::csv::reader_with(bytes, &["flight", "step", "abs", "action"])
        .map_err(|e| refuse("the header", e))?;
    r.deserialize::<ActionRow>()
        .enumerate()
        .map(|(i, row)| row.map(|row| (i + 2, row)).map_err(|e| refuse(format!("row {}", i + 2), e.to_string())))
        .collect()
}

/// The paths of `rows` (one method's), each checked against `sc`.
fn moves_of<'a>(
    rows: impl Iterator<Item = &'a (usize, ActionRow)>,
    sc: &Scenario,
    flights: usize,
) -> Result<Vec<Vec<Vec<usize>>>, ScoreError> {
    let mut moves: Vec<Vec<Vec<usize>>> = vec![vec![Vec::new(); sc.num_abs]; flights];
    for (line, row) in rows {
        let at = || format!("row {line} (flight {}, step {}, ABS {})", row.flight, row.step, row.abs);
        if row.flight >= flights {
            return Err(refuse(
                at(),
                format!("flight out of range: the scenario's evaluation has flights 0..={}", flights - 1),
            ));
        }
        if row.abs >= sc.num_abs {
            return Err(refuse(at(), format!("ABS out of range: the scenario has ABSs 0..={}", sc.num_abs - 1)));
        }
        if row.action >= sc.grid.actions() {
            return Err(refuse(at(), format!("action {} outside 0..={}", row.action, sc.grid.actions() - 1)));
        }
        let seq = &mut moves[row.flight][row.abs];
        if row.step != seq.len() {
            return Err(refuse(
                at(),
                format!("expected step {} next (steps run 0, 1, 2, ... per flight and ABS)", seq.len()),
            ));
        }
        seq.push(row.action);
    }
    moves.iter().enumerate().map(|(f, abs)| paths_of(sc, f, abs)).collect()
}

/// The moves of a `.npy` array of shape (flights, steps, J) (float64,
/// int64 or int32): entry `[f][t][j]` is ABS j's action at step t of flight
/// f, and -1 once it has landed (every later entry too), as each flight's
/// paths.
pub fn read_npy(bytes: &[u8], sc: &Scenario, flights: usize) -> Result<Vec<Vec<Vec<usize>>>, ScoreError> {
    let (shape, values) = crate::report::npy::read_numbers(bytes).map_err(|e| refuse("the .npy file", e.rule))?;
    let [f_n, t_n, j_n] = shape[..] else {
        return Err(refuse("the .npy file", format!("shape {shape:?}: expected (flights, steps, ABSs)")));
    };
    if f_n != flights || t_n != sc.steps || j_n != sc.num_abs {
        return Err(refuse(
            "the .npy file",
            format!("shape ({f_n}, {t_n}, {j_n}): the scenario needs ({flights}, {}, {})", sc.steps, sc.num_abs),
        ));
    }
    let mut out = Vec::with_capacity(flights);
    for f in 0..flights {
        let mut moves = vec![Vec::new(); j_n];
        for j in 0..j_n {
            let mut landed = false;
            for t in 0..t_n {
                let v = values[(f * t_n + t) * j_n + j];
                let at = || format!("flight {f}, step {t}, ABS {j}");
                if v.is_nan() || v.fract() != 0.0 {
                    return Err(refuse(at(), format!("{v} is not an action index")));
                }
                match v {
                    -1.0 => landed = true,
                    _ if landed => return Err(refuse(at(), format!("action {v} after -1 (landed)"))),
                    _ if v < 0.0 || v >= sc.grid.actions() as f64 => {
                        return Err(refuse(
                            at(),
                            format!("action {v} outside 0..={} (or -1 once landed)", sc.grid.actions() - 1),
                        ));
                    }
                    _ => moves[j].push(v as usize),
                }
            }
        }
        out.push(paths_of(sc, f, &moves)?);
    }
    Ok(out)
}

/// Each ABS's places from its moves in flight `f`.
fn paths_of(sc: &Scenario, f: usize, moves: &[Vec<usize>]) -> Result<Vec<Vec<usize>>, ScoreError> {
    moves
        .iter()
        .enumerate()
        .map(|(j, acts)| {
            let mut path = vec![sc.start[j]];
            for (step, &a) in acts.iter().enumerate() {
                let at = format!("flight {f}, step {step}, ABS {j}");
                let here = *path.last().expect("a start");
                if here == sc.end[j] {
                    return Err(refuse(at, format!("a move after the ABS landed at step {}", path.len() - 1)));
                }
                let next =
                    sc.grid.step(here, a).ok_or_else(|| refuse(at.clone(), format!("action {a} leaves the grid")))?;
                path.push(next);
            }
            let (last, steps) = (*path.last().expect("a start"), path.len() - 1);
            if last != sc.end[j] && steps < sc.steps {
                return Err(refuse(
                    format!("flight {f}, step {steps}, ABS {j}"),
                    "missing: the ABS has not landed and the window goes on",
                ));
            }
            if steps > sc.steps {
                return Err(refuse(
                    format!("flight {f}, ABS {j}"),
                    format!("{steps} moves, more than the window's {} steps", sc.steps),
                ));
            }
            Ok(path)
        })
        .collect()
}

/// The flights' paths as a policy that refuses to be forced: a move the
/// mask forbids is recorded (the first by flight, step and ABS) and
/// replaced by an allowed one only to finish the flight.
pub struct Scored {
    plans: Vec<Checked>,
}

/// The first refused move, as (flight, step, ABS).
type First = Arc<Mutex<Option<(usize, usize, usize)>>>;

struct Checked {
    flight: usize,
    plan: Plan,
    refused: First,
}

impl Policy for Checked {
    fn act(&self, j: usize, cell: usize, t: usize, seen: &Seen, mask: ActionMask, rng: &mut SimRng) -> usize {
        let wanted = self.plan.paths[j].get(t).and_then(|&next| self.plan.grid.action_between(cell, next));
        match wanted {
            Some(a) if mask.contains(a) => a,
            _ => {
                // The flights fly in parallel: keep the first in order.
                let mut first = self.refused.lock().unwrap_or_else(|e| e.into_inner());
                let this = (self.flight, t - 1, j);
                *first = Some(first.map_or(this, |f| f.min(this)));
                self.plan.act(j, cell, t, seen, mask, rng)
            }
        }
    }
}

impl Policy for Scored {
    fn act(&self, j: usize, cell: usize, t: usize, seen: &Seen, mask: ActionMask, rng: &mut SimRng) -> usize {
        self.plans[0].act(j, cell, t, seen, mask, rng)
    }

    fn for_flight(&self, f: u64) -> Option<&dyn Policy> {
        self.plans.get(f as usize).map(|p| p as &dyn Policy)
    }
}

/// Flies `paths` (one per evaluation flight) through compare's evaluator:
/// the method's row under `name`, or the first move the scenario refuses.
pub fn score(sc: &Arc<Scenario>, name: &str, paths: Vec<Vec<Vec<usize>>>) -> Result<MethodRow, ScoreError> {
    let refused: First = Arc::new(Mutex::new(None));
    let flights = paths.len();
    let plans = paths
        .into_iter()
        .enumerate()
        .map(|(flight, p)| Checked { flight, plan: Plan { paths: p, grid: sc.grid.clone() }, refused: refused.clone() })
        .collect();
    let row = super::compare::row(sc, name, &Scored { plans }, flights, 0.0);
    match *refused.lock().unwrap_or_else(|e| e.into_inner()) {
        Some((f, step, j)) => Err(refuse(
            format!("flight {f}, step {step}, ABS {j}"),
            "the move is not allowed there (the deadline mask or the battery forbids it)",
        )),
        None => Ok(row),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::flights::actions_csv;

    #[test]
    fn a_method_s_own_moves_scored_give_its_row_bit_for_bit() {
        let sc = crate::config::tiny().validate().unwrap();
        let direct = crate::policy::Direct { grid: &sc.grid, end: &sc.end };
        let flown = super::super::compare::row(&sc, "direct", &direct, 4, 0.0);
        let csv = actions_csv(&sc, [("direct", flown.flight_paths.as_slice())]);
        let paths = read_csv(&csv, &sc, 4, Some("direct")).unwrap();
        let scored = score(&sc, "direct", paths).unwrap();
        assert_eq!(scored.avg_sum_rate, flown.avg_sum_rate);
        assert_eq!(scored.reward, flown.reward);
        assert_eq!(scored.energy_kj, flown.energy_kj);
        assert_eq!(scored.per_flight, flown.per_flight);
    }

    #[test]
    fn bad_moves_are_refused_by_flight_step_and_abs() {
        let sc = crate::config::tiny().validate().unwrap();
        let direct = crate::policy::Direct { grid: &sc.grid, end: &sc.end };
        let flown = super::super::compare::row(&sc, "direct", &direct, 2, 0.0);
        let good = String::from_utf8(actions_csv(&sc, [("direct", flown.flight_paths.as_slice())])).unwrap();
        let read = |text: &str| read_csv(text.as_bytes(), &sc, 2, None).unwrap_err().to_string();
        assert!(read("flight,step,abs\n0,0,0\n").contains("no column action"));
        assert!(read(&good.replace("direct,0,0,0,", "direct,0,0,0,x")).contains("row 2"));
        assert!(read(&good.replacen("direct,0,0,0,0", "direct,0,0,0,9", 1)).contains("action 9 outside 0..=3"));
        // ABS 0 starts in the south-west corner: -x leaves the grid.
        assert!(read(&good.replacen("direct,0,0,0,0", "direct,0,0,0,1", 1)).contains("action 1 leaves the grid"));
        // A flight left out.
        let one: String = good.lines().filter(|l| !l.starts_with("direct,1,")).map(|l| format!("{l}\n")).collect();
        assert!(read(&one).contains("flight 1, step 0, ABS 0: missing"), "{}", read(&one));
        // A move the deadline forbids: ABS 0 goes back and forth before its
        // end instead of landing, until the window is over.
        let mut paths = read_csv(good.as_bytes(), &sc, 2, None).unwrap();
        let p = &mut paths[0][0];
        let (a, b) = (p[p.len() - 2], p[p.len() - 1]);
        // Back and forth at the end instead of landing: over the window.
        for _ in 0..sc.steps {
            p.insert(p.len() - 1, a);
            p.insert(p.len() - 1, b);
        }
        p.truncate(sc.steps + 1);
        let e = score(&sc, "x", paths).unwrap_err().to_string();
        assert!(e.contains("flight 0") && e.contains("ABS 0") && e.contains("not allowed"), "{e}");
    }
}
