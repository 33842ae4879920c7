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

pub mod trace;

use std::f64::consts::PI;

use crate::config::{Config, Mobility, Redraw};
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

/// The motion model and its parameters, from `[users]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// The model.
    pub model: Mobility,
    /// Same paths every flight, or new ones.
    pub redraw: Redraw,
    /// Step duration dt, seconds.
    pub dt: f64,
    /// The area.
    pub area: Area,
    /// Random waypoint / walk: speed range, m/s.
    pub speed: [f64; 2],
    /// Random waypoint: pause, s.
    pub pause_s: f64,
    /// Random walk: time between new headings, s.
    pub walk_interval_s: f64,
    /// Gauss-Markov: alpha, mean speed, speed sd, direction sd.
    pub gm: [f64; 4],
    /// The stream's seed (`[users] seed`).
    pub seed: u64,
    /// Mobility = "trace": the recorded flights.
    pub trace: Option<std::sync::Arc<trace::Trace>>,
}

impl Motion {
    /// The motion of a config whose step lasts `dt` seconds.
    pub fn of(c: &Config, dt: f64, trace: Option<std::sync::Arc<trace::Trace>>) -> Self {
        let u = &c.users;
        Self {
            model: u.mobility,
            redraw: u.redraw,
            dt,
            area: Area::of(c),
            speed: [u.speed_min_mps, u.speed_max_mps],
            pause_s: u.pause_s,
            walk_interval_s: u.walk_interval_s,
            gm: [u.gm_alpha, u.gm_mean_speed_mps, u.gm_speed_std_mps, u.gm_direction_std_rad],
            seed: u.seed,
            trace,
        }
    }

    /// Whether the users move at all.
    pub fn moves(&self) -> bool {
        self.model != Mobility::Static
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
        let mut rng = self.rng(which);
        match self.model {
            Mobility::Static | Mobility::Trace => {
                for t in 1..=out.steps {
                    out.xy.copy_within(0..k, t * k);
                }
            }
            Mobility::RandomWaypoint => self.random_waypoint(&mut rng, out),
            Mobility::RandomWalk => self.random_walk(&mut rng, out),
            Mobility::GaussMarkov => self.gauss_markov(&mut rng, out),
        }
    }

    fn speed_draw(&self, rng: &mut SimRng) -> f64 {
        self.speed[0] + (self.speed[1] - self.speed[0]) * unit_f64(rng)
    }

    fn random_waypoint(&self, rng: &mut SimRng, out: &mut UserPaths) {
        let k = out.users;
        // Per user, one leg at a time, so a user's draws do not depend on
        // the others'.
        for u in 0..k {
            let mut p = out.xy[u];
            let mut target = self.area.uniform(rng);
            let mut v = self.speed_draw(rng);
            let mut pause = 0.0f64;
            for t in 1..=out.steps {
                let mut left = self.dt;
                while left > 0.0 {
                    if pause > 0.0 {
                        let used = pause.min(left);
                        pause -= used;
                        left -= used;
                        continue;
                    }
                    let (dx, dy) = (target[0] - p[0], target[1] - p[1]);
                    let dist = dx.hypot(dy);
                    let reach = v * left;
                    if reach < dist {
                        p = [p[0] + dx / dist * reach, p[1] + dy / dist * reach];
                        left = 0.0;
                    } else {
                        p = target;
                        left -= dist / v;
                        pause = self.pause_s;
                        target = self.area.uniform(rng);
                        v = self.speed_draw(rng);
                    }
                }
                out.xy[t * k + u] = p;
            }
        }
    }

    fn random_walk(&self, rng: &mut SimRng, out: &mut UserPaths) {
        let k = out.users;
        let interval = self.walk_interval_s.max(1e-9);
        for u in 0..k {
            let mut p = out.xy[u];
            let mut vel = [0.0; 2];
            let mut until_turn = 0.0;
            let mut unused = [0.0; 2];
            for t in 1..=out.steps {
                let mut left = self.dt;
                while left > 0.0 {
                    if until_turn <= 0.0 {
                        let phi = 2.0 * PI * unit_f64(rng);
                        let s = self.speed_draw(rng);
                        vel = [s * phi.cos(), s * phi.sin()];
                        until_turn = interval;
                    }
                    let used = until_turn.min(left);
                    let mut d = [vel[0] * used, vel[1] * used];
                    p = self.area.reflect(p, &mut d, &mut unused);
                    // A reflection mirrors the heading too.
                    vel = [d[0].signum() * vel[0].abs(), d[1].signum() * vel[1].abs()];
                    until_turn -= used;
                    left -= used;
                }
                out.xy[t * k + u] = p;
            }
        }
    }

    fn gauss_markov(&self, rng: &mut SimRng, out: &mut UserPaths) {
        let k = out.users;
        let [alpha, mean_s, sd_s, sd_d] = self.gm;
        let keep = (1.0 - alpha * alpha).max(0.0).sqrt();
        for u in 0..k {
            let mut p = out.xy[u];
            let phi0 = 2.0 * PI * unit_f64(rng);
            // Direction as an angle, its mean as a unit vector (mirrored
            // with the heading at an edge).
            let mut mean_dir = [phi0.cos(), phi0.sin()];
            let mut dir = phi0;
            let mut s = mean_s;
            for t in 1..=out.steps {
                let (w1, w2) = normal_pair(rng);
                let d_mean = mean_dir[1].atan2(mean_dir[0]);
                // The heading drifts towards the mean by the short way round.
                let gap = (d_mean - dir + PI).rem_euclid(2.0 * PI) - PI;
                s = (alpha * s + (1.0 - alpha) * mean_s + keep * sd_s * w1).max(0.0);
                dir = dir + (1.0 - alpha) * gap + keep * sd_d * w2;
                let mut d = [s * self.dt * dir.cos(), s * self.dt * dir.sin()];
                p = self.area.reflect(p, &mut d, &mut mean_dir);
                if d[0] != 0.0 || d[1] != 0.0 {
                    dir = d[1].atan2(d[0]);
                }
                out.xy[t * k + u] = p;
            }
        }
    }
}

/// Two independent standard normals (Box-Muller).
fn normal_pair(rng: &mut SimRng) -> (f64, f64) {
    let r = (-2.0 * (1.0 - unit_f64(rng)).ln()).sqrt();
    let phi = 2.0 * PI * unit_f64(rng);
    (r * phi.cos(), r * phi.sin())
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
