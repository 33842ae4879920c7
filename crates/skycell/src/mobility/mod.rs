//! Users who move (docs/model.md, "Mobility"): where every user is at each
//! step of a flight.
//!
//! A flight's [`UserPaths`] hold each user's position at t = 0 (the
//! layout's positions, or the trace's) and after each of the T steps; a
//! step lasts dt = cell size / `[abs] speed_mps` seconds. The generated
//! models draw from their own stream, (`[users] seed`, Mobility, flight):
//! the same paths whatever the training seed, learner or thread count, and
//! with `[users] redraw = "never"` the same paths in every flight. Users
//! never leave the area: random waypoint aims at points inside it, random
//! walk and Gauss-Markov reflect at its edges (their direction mirrored).
//!
//! The models:
//! - **random waypoint**: a target uniform over the area, a speed uniform in
//!   [`speed_min_mps`, `speed_max_mps`], straight there, a pause of
//!   `pause_s`, again. The minimum speed must be > 0: with 0 the average
//!   speed decays towards 0 over a run (Yoon, Liu and Noble, "Random
//!   waypoint considered harmful", 2003). Its time-average speed (no pause)
//!   is (v_max - v_min) / ln(v_max / v_min), below the mean of the speed
//!   draw: slow legs last longer.
//! - **random walk**: a direction uniform on [0, 2 pi) and a speed uniform in
//!   [`speed_min_mps`, `speed_max_mps`], held for `walk_interval_s`, then new
//!   ones; time-average speed (v_min + v_max) / 2.
//! - **Gauss-Markov** (Liang and Haas, 1999): per step,
//!   s' = a s + (1 - a) s_mean + sqrt(1 - a^2) sigma_s w and
//!   d' = a d + (1 - a) d_mean + sqrt(1 - a^2) sigma_d w', w, w' standard
//!   normal, a = `gm_alpha`; the user moves s' dt along d'. Each user's mean
//!   direction is its first direction (uniform), mirrored with it at an
//!   edge. a = 1 keeps the first speed and direction (a straight line);
//!   a = 0 draws them afresh each step around the means. Speeds below 0 are
//!   clipped to 0.
//! - **trace**: recorded positions ([`trace`]), linear in time between rows.

pub mod gauss_markov;
pub mod models;
pub mod random_walk;
pub mod random_waypoint;
pub mod sumo;
pub mod trace;

pub use models::{MODELS, MobilityEntry, MobilityModel, Moving, STATIC, register};

use std::sync::Arc;

use crate::config::{Config, Redraw, UsersConfig};
use crate::error::ConfigError;
use crate::rng::{SimRng, Stream, stream_rng, unit_f64};

/// Which flight the paths are for (their random stream).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightOf {
    /// Training episode e.
    Train(u64),
    /// Evaluation flight f.
    Eval(u64),
}

/// Every user's position at t = 0..=T of one flight.
#[derive(Debug, Clone, PartialEq)]
pub struct UserPaths {
    /// Users, K.
    pub users: usize,
    /// Steps, T (positions at 0..=T).
    pub steps: usize,
    /// Position of user k after step t: `xy[t * K + k]`, metres.
    pub xy: Vec<[f64; 2]>,
}

impl UserPaths {
    /// Paths of `users` users over `steps` steps, all at the origin.
    pub fn new(users: usize, steps: usize) -> Self {
        Self { users, steps, xy: vec![[0.0; 2]; (steps + 1) * users] }
    }

    /// Every user's position after step `t` (clamped to T).
    #[inline]
    pub fn at(&self, t: usize) -> &[[f64; 2]] {
        let t = t.min(self.steps);
        &self.xy[t * self.users..(t + 1) * self.users]
    }
}

/// The rectangle the users stay in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Area {
    /// Lower corner, metres.
    pub min: [f64; 2],
    /// Upper corner, metres.
    pub max: [f64; 2],
}

impl Area {
    /// The config's `[area]`.
    pub fn of(c: &Config) -> Self {
        Self { min: [c.area.x_min, c.area.y_min], max: [c.area.x_max, c.area.y_max] }
    }

    fn uniform(&self, rng: &mut SimRng) -> [f64; 2] {
        [
            self.min[0] + (self.max[0] - self.min[0]) * unit_f64(rng),
            self.min[1] + (self.max[1] - self.min[1]) * unit_f64(rng),
        ]
    }

    /// `p + v` reflected into the area; mirrors the components of `v` (and
    /// of `mean`, the direction it drifts to) that hit an edge. Returns the
    /// new position.
    fn reflect(&self, p: [f64; 2], v: &mut [f64; 2], mean: &mut [f64; 2]) -> [f64; 2] {
        let mut q = [p[0] + v[0], p[1] + v[1]];
        for a in 0..2 {
            let (lo, hi) = (self.min[a], self.max[a]);
            let w = hi - lo;
            if w <= 0.0 {
                q[a] = lo;
                continue;
            }
            // Unfold onto a period of 2w, then fold back.
            let r = (q[a] - lo).rem_euclid(2.0 * w);
            let flips = ((q[a] - lo) / w).floor() as i64;
            q[a] = if r <= w { lo + r } else { lo + 2.0 * w - r };
            if flips.rem_euclid(2) == 1 {
                v[a] = -v[a];
                mean[a] = -mean[a];
            }
        }
        q
    }
}

/// A model of how the users move: one file under `mobility/` each and one
/// line in [`MODELS`]. It writes the positions after steps 1..=T of a
/// flight into `out`, the positions at t = 0 being in `out.at(0)`, drawing
/// from `rng` (the flight's own stream), each step lasting `dt` seconds,
/// every position inside `area`.
pub trait UserMotion: Send + Sync + std::fmt::Debug {
    /// Fills `out`'s steps 1..=T (see the trait's docs).
    fn fill(&self, rng: &mut SimRng, dt: f64, area: &Area, out: &mut UserPaths);
}

/// `speed_min_mps` > 0 and `speed_max_mps` >= it (random waypoint and
/// random walk).
fn speeds(u: &UsersConfig) -> Result<(), ConfigError> {
    if !(u.speed_min_mps.is_finite() && u.speed_min_mps > 0.0) {
        return Err(ConfigError::invalid(
            "[users] speed_min_mps",
            u.speed_min_mps,
            "must be a finite number > 0 (with 0 the average speed of random waypoint decays towards 0)",
        ));
    }
    crate::config::check::finite("[users] speed_max_mps", u.speed_max_mps)?;
    if u.speed_max_mps < u.speed_min_mps {
        return Err(ConfigError::invalid(
            "[users] speed_max_mps",
            u.speed_max_mps,
            format!("must be >= `[users] speed_min_mps` ({})", u.speed_min_mps),
        ));
    }
    Ok(())
}

/// How the users move in a scenario: the model (or the trace) and the
/// flights' streams.
#[derive(Debug, Clone)]
pub struct Motion {
    /// The generated model; `None`: static users or a trace.
    pub model: Option<Arc<dyn UserMotion>>,
    /// Same paths every flight, or new ones.
    pub redraw: Redraw,
    /// Step duration dt, seconds.
    pub dt: f64,
    /// The area.
    pub area: Area,
    /// The stream's seed (`[users] seed`).
    pub seed: u64,
    /// Mobility = "trace": the recorded flights.
    pub trace: Option<Arc<trace::Trace>>,
}

impl Motion {
    /// The motion of a config whose step lasts `dt` seconds, its users
    /// moved as `moving`.
    pub fn of(c: &Config, dt: f64, moving: Moving) -> Self {
        let (model, trace) = match moving {
            Moving::Still => (None, None),
            Moving::Model(m) => (Some(m), None),
            Moving::Trace(t) => (None, Some(t)),
        };
        Self { model, redraw: c.users.redraw, dt, area: Area::of(c), seed: c.users.seed, trace }
    }

    /// Whether the users move at all.
    pub fn moves(&self) -> bool {
        self.model.is_some() || self.trace.is_some()
    }

    /// The stream of a flight's paths: one for every flight with redraw =
    /// "never", else one per training episode and per evaluation flight.
    fn rng(&self, which: FlightOf) -> SimRng {
        let units: &[u64] = match (self.redraw, which) {
            (Redraw::Never, _) => &[0],
            (Redraw::Episode, FlightOf::Train(e)) => &[1, e],
            (Redraw::Episode, FlightOf::Eval(f)) => &[2, f],
        };
        stream_rng(self.seed, Stream::Mobility, units)
    }

    /// The index of a flight's recorded paths in a trace of `n` flights:
    /// flight 0 with redraw = "never", else the flight's index modulo `n`.
    fn trace_flight(&self, which: FlightOf, n: usize) -> usize {
        match (self.redraw, which) {
            (Redraw::Never, _) => 0,
            (Redraw::Episode, FlightOf::Train(i) | FlightOf::Eval(i)) => (i % n as u64) as usize,
        }
    }

    /// Writes flight `which`'s paths into `out` (sized K users x T steps),
    /// starting from `start` (the layout's positions; a trace has its own).
    /// Allocates nothing when `out` is already sized.
    pub fn fill(&self, which: FlightOf, start: &[[f64; 2]], out: &mut UserPaths) {
        let k = out.users;
        if let Some(tr) = &self.trace {
            tr.fill(self.trace_flight(which, tr.flights()), self.dt, out);
            return;
        }
        out.xy[..k].copy_from_slice(&start[..k]);
        match &self.model {
            Some(model) => model.fill(&mut self.rng(which), self.dt, &self.area, out),
            None => {
                for t in 1..=out.steps {
                    out.xy.copy_within(0..k, t * k);
                }
            }
        }
    }
}

/// A speed uniform in `range`, m/s.
fn speed_between(range: [f64; 2], rng: &mut SimRng) -> f64 {
    range[0] + (range[1] - range[0]) * unit_f64(rng)
}

/// The nearest of `points` to `user` (horizontal distance; ties to the
/// lower index) among those not `landed` (the flying ABSs; all false: any),
/// `None` when every point has landed.
#[inline]
pub fn nearest_flying(user: [f64; 2], points: impl Iterator<Item = [f64; 2]>, landed: &[bool]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, q) in points.enumerate() {
        if landed[i] {
            continue;
        }
        let d = (user[0] - q[0]).powi(2) + (user[1] - q[1]).powi(2);
        if best.is_none_or(|(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

#[cfg(test)]
mod tests;
