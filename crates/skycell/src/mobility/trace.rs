//! User traces: recorded positions as CSV, `flight,step,t_s,user,x_m,y_m`.
//!
//! One row per (flight, user, sample): the user's position at `t_s`
//! seconds into the flight (`step` is informative: `skycell trace` writes
//! one row per step, t_s = step x dt). A flight's users are 0..K-1, every
//! one of them in every flight 0..F-1; each user's rows go forward in time.
//! Between rows a position is linear in time; before a user's first row it
//! is that row's, after the last row the last's. Positions must be inside
//! the area. A trace that breaks a rule is refused with the row and the
//! rule. `skycell trace` writes the paths of any config in this format, so
//! a recorded trace and a generated one are interchangeable.

use std::io::{Read, Write};
use std::sync::Arc;

use super::models::{Build, BuiltinModel, Moving, builtin};
use super::{Area, UserPaths};
use crate::config::{Config, UsersConfig};
use crate::error::ConfigError;

/// The `[users] mobility` value of a trace.
pub const NAME: &str = "trace";

/// `[users] mobility = "trace"`, registered in [`super::MODELS`].
pub(super) static MODEL: BuiltinModel = builtin(
    NAME,
    "recorded positions, [users] trace",
    &["trace"],
    Build { check, build: |c| Ok(Moving::Trace(Arc::new(read(c)?))) },
);

/// `[users] trace` is read only with `mobility = "trace"`.
fn check(u: &UsersConfig) -> Result<(), ConfigError> {
    if u.mobility != NAME && !u.trace.is_empty() {
        return Err(ConfigError::invalid(
            "[users] trace",
            format!("{:?}", u.trace),
            "is read only with mobility = \"trace\"; set mobility = \"trace\" or remove it",
        ));
    }
    Ok(())
}

/// The trace `[users] trace` names, read and checked against the area.
fn read(c: &Config) -> Result<Trace, ConfigError> {
    let u = &c.users;
    if u.trace.is_empty() {
        return Err(ConfigError::invalid("[users] trace", "\"\"", "needs a CSV file with mobility = \"trace\""));
    }
    let file = std::fs::File::open(&u.trace)
        .map_err(|e| ConfigError::invalid("[users] trace", format!("{:?}", u.trace), format!("cannot be read: {e}")))?;
    Trace::read(std::io::BufReader::new(file), Area::of(c))
        .map_err(|e| ConfigError::invalid("[users] trace", format!("{:?}", u.trace), e.to_string()))
}

/// The header of a trace.
pub const HEADER: [&str; 6] = ["flight", "step", "t_s", "user", "x_m", "y_m"];

/// Why a trace was refused: the row (1 = the first after the header) where
/// one is to blame, and the rule.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}{rule}", row.map_or(String::new(), |n| format!("row {n}: ")))]
pub struct TraceError {
    /// The row, if one is to blame.
    pub row: Option<usize>,
    /// The rule it breaks.
    pub rule: String,
}

impl TraceError {
    fn row(n: usize, rule: String) -> Self {
        TraceError { row: Some(n), rule }
    }
    fn file(rule: String) -> Self {
        TraceError { row: None, rule }
    }
}

/// One user's samples in one flight: `(t_s, [x, y])`, forward in time.
type Samples = Vec<(f64, [f64; 2])>;

/// Recorded flights: per flight, per user, the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    flights: Vec<Vec<Samples>>,
}

impl Trace {
    /// Flights recorded, F.
    pub fn flights(&self) -> usize {
        self.flights.len()
    }

    /// Users per flight, K.
    pub fn users(&self) -> usize {
        self.flights.first().map_or(0, Vec::len)
    }

    /// Where user k of flight f is at `time_s` (linear between samples).
    pub fn position(&self, f: usize, k: usize, time_s: f64) -> [f64; 2] {
        at(&self.flights[f][k], time_s)
    }

    /// Flight f's paths at steps of `dt` seconds into `out`.
    pub fn fill(&self, f: usize, dt: f64, out: &mut UserPaths) {
        let k = out.users;
        for t in 0..=out.steps {
            for u in 0..k {
                out.xy[t * k + u] = self.position(f, u, t as f64 * dt);
            }
        }
    }

    /// Reads and checks a trace (see the module docs) for users inside
    /// `area`. The error names the row (1 = the first after the header) and
    /// the rule.
    pub fn read(r: impl Read, area: Area) -> Result<Self, TraceError> {
        let mut csv = ::csv::Reader::from_reader(r);
        let header = csv.headers().map_err(|e| TraceError::file(format!("header: {e}")))?.clone();
        if header.iter().collect::<Vec<_>>() != HEADER {
            return Err(TraceError::file(format!(
                "header is `{}`, expected `{}`",
                header.iter().collect::<Vec<_>>().join(","),
                HEADER.join(",")
            )));
        }
        let mut flights: Vec<Vec<Samples>> = Vec::new();
        for (i, row) in csv.records().enumerate() {
            let n = i + 1;
            let row = row.map_err(|e| TraceError::row(n, format!("{e}")))?;
            let (f, t, k, x, y) = row_values(&row, n, &area)?;
            if f >= flights.len() {
                if f > flights.len() + 1_000_000 {
                    return Err(TraceError::row(n, format!("flight {f} is far beyond the flights before it")));
                }
                flights.resize_with(f + 1, Vec::new);
            }
            let users = &mut flights[f];
            if k >= users.len() {
                if k > 1_000_000 {
                    return Err(TraceError::row(n, format!("user {k} exceeds 1000000 users")));
                }
                users.resize_with(k + 1, Vec::new);
            }
            let samples = &mut users[k];
            if let Some(&(prev, _)) = samples.last()
                && t <= prev
            {
                return Err(TraceError::row(
                    n,
                    format!(
                        "user {k} of flight {f} goes backwards in time (t_s = {t} after {prev}); each user's rows must have increasing t_s"
                    ),
                ));
            }
            samples.push((t, [x, y]));
        }
        if flights.is_empty() {
            return Err(TraceError::file("no rows".into()));
        }
        let k = flights.iter().map(Vec::len).max().unwrap_or(0);
        for (f, users) in flights.iter().enumerate() {
            if users.is_empty() {
                return Err(TraceError::file(format!(
                    "flight {f} has no rows (flights must be 0..{})",
                    flights.len() - 1
                )));
            }
            if let Some(u) = (0..k).find(|&u| users.get(u).is_none_or(Vec::is_empty)) {
                return Err(TraceError::file(format!(
                    "flight {f} misses user {u} (every flight must list users 0..{})",
                    k - 1
                )));
            }
        }
        Ok(Self { flights })
    }
}

/// One row's (flight, t_s, user, x, y), each number checked, the position
/// inside `area`; `n` the row's number.
fn row_values(row: &::csv::StringRecord, n: usize, area: &Area) -> Result<(usize, f64, usize, f64, f64), TraceError> {
    if row.len() != 6 {
        return Err(TraceError::row(n, format!("{} columns, expected 6", row.len())));
    }
    let num = |c: usize| -> Result<f64, TraceError> {
        let v: f64 =
            row[c].trim().parse().map_err(|e| TraceError::row(n, format!("{} = {:?}: {e}", HEADER[c], &row[c])))?;
        if v.is_finite() { Ok(v) } else { Err(TraceError::row(n, format!("{} = {v} must be finite", HEADER[c]))) }
    };
    let index = |c: usize| -> Result<usize, TraceError> {
        let v = num(c)?;
        if v < 0.0 || v.fract() != 0.0 || v > 1e9 {
            return Err(TraceError::row(n, format!("{} = {v} must be an index 0, 1, 2, ...", HEADER[c])));
        }
        Ok(v as usize)
    };
    let (f, _step, t, k, x, y) = (index(0)?, index(1)?, num(2)?, index(3)?, num(4)?, num(5)?);
    if x < area.min[0] || x > area.max[0] || y < area.min[1] || y > area.max[1] {
        return Err(TraceError::row(
            n,
            format!(
                "user {k} of flight {f} at ({x}, {y}) leaves the area [{}, {}] x [{}, {}]",
                area.min[0], area.max[0], area.min[1], area.max[1]
            ),
        ));
    }
    Ok((f, t, k, x, y))
}

/// The position at `time_s` of samples in time order (non-empty): linear
/// between two samples, the first before them, the last after them.
pub(super) fn at(s: &[(f64, [f64; 2])], time_s: f64) -> [f64; 2] {
    let i = s.partition_point(|&(t, _)| t <= time_s);
    if i == 0 {
        return s[0].1;
    }
    if i == s.len() {
        return s[s.len() - 1].1;
    }
    let ((t0, a), (t1, b)) = (s[i - 1], s[i]);
    let w = (time_s - t0) / (t1 - t0);
    [a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w]
}

/// Writes flights' paths as a trace: one row per (flight, step, user), t_s =
/// step x `dt`.
pub fn write<'a>(w: impl Write, dt: f64, flights: impl IntoIterator<Item = &'a UserPaths>) -> std::io::Result<()> {
    let mut tw = TraceWriter::new(w)?;
    for (f, p) in flights.into_iter().enumerate() {
        tw.flight(f, p, dt)?;
    }
    tw.finish()
}

/// A trace written one flight at a time (memory for one flight only).
pub struct TraceWriter<W: Write> {
    csv: ::csv::Writer<W>,
}

impl<W: Write> TraceWriter<W> {
    /// The header, written to `w`.
    pub fn new(w: W) -> std::io::Result<Self> {
        let mut csv = ::csv::Writer::from_writer(w);
        csv.write_record(HEADER)?;
        Ok(Self { csv })
    }

    /// Flight `f`'s rows.
    pub fn flight(&mut self, f: usize, p: &UserPaths, dt: f64) -> std::io::Result<()> {
        for t in 0..=p.steps {
            for (k, xy) in p.at(t).iter().enumerate() {
                self.csv.write_record([
                    f.to_string(),
                    t.to_string(),
                    (t as f64 * dt).to_string(),
                    k.to_string(),
                    xy[0].to_string(),
                    xy[1].to_string(),
                ])?;
            }
        }
        Ok(())
    }

    /// Flushes the rows.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.csv.flush()
    }
}
