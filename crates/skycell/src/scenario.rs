//! A validated, pre-computed scenario: what the simulator runs on.
//!
//! [`Config::validate`] checks every key once; afterwards nothing in the hot
//! loop can fail. The mean gains 1/PL of every (cell, user) pair for the ABS
//! altitude and of the GBS to every user are computed here, once.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::allocation::Solver;
use crate::channel::{ChannelModel, dbm_to_w, horizontal_m};
use crate::config::{Arrival, Config, DistanceUnit, Fading, Interference, Layout};
use crate::error::ConfigError;
use crate::geometry::Grid;
use crate::rng::{SimRng as SimRngT, Stream, stream_rng, unit_f64};

/// Largest number of (cell, user) mean-gain entries a scenario may hold
/// (2^26 entries = 512 MiB of f64).
pub const MAX_GAIN_TABLE: usize = 1 << 26;
/// Largest grid side accepted (M^2 x 4 Q-values per ABS must fit in memory).
pub const MAX_GRID: usize = 2000;
/// Largest number of ABSs accepted.
pub const MAX_ABS: usize = 64;
/// Largest number of sub-channels accepted.
pub const MAX_SUBCHANNELS: usize = 4096;

/// The ground base station, when enabled.
#[derive(Debug, Clone, PartialEq)]
pub struct Gbs {
    /// Position, metres.
    pub position: [f64; 2],
    /// Antenna height, metres.
    pub height_m: f64,
    /// Power per sub-channel, watts.
    pub power_w: f64,
}

/// The sizes of a scenario, as reported by `skycell bench` and in
/// `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Size {
    /// Number of ABSs.
    #[serde(rename = "J")]
    pub j: usize,
    /// Number of users.
    #[serde(rename = "K")]
    pub k: usize,
    /// Number of sub-channels.
    #[serde(rename = "N")]
    pub n: usize,
    /// Grid side.
    #[serde(rename = "M")]
    pub m: usize,
    /// Duration of one step (one move of one cell), seconds.
    pub step_s: f64,
}

/// Everything the simulator needs, checked and pre-computed.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The configuration this was built from.
    pub config: Config,
    /// The grid.
    pub grid: Grid,
    /// Number of ABSs, J.
    pub num_abs: usize,
    /// Start cell of each ABS.
    pub start: Vec<usize>,
    /// Final cell of each ABS.
    pub end: Vec<usize>,
    /// Flight window, T steps.
    pub steps: usize,
    /// Arrival rule.
    pub arrival: Arrival,
    /// User positions, metres.
    pub users: Vec<[f64; 2]>,
    /// Users of each ABS, ascending.
    pub users_of: Vec<Vec<usize>>,
    /// Sub-channels, N.
    pub subchannels: usize,
    /// Noise power per sub-channel, watts.
    pub noise_w: f64,
    /// Fading model.
    pub fading: Fading,
    /// The path-loss model.
    pub channel: ChannelModel,
    /// ABS altitude, metres.
    pub altitude_m: f64,
    /// The GBS, if enabled.
    pub gbs: Option<Gbs>,
    /// Mean gain 1/PL from an ABS over cell c to user k: `abs_gain[c * K + k]`.
    pub abs_gain: Vec<f64>,
    /// Mean gain 1/PL from the GBS to user k (empty without a GBS).
    pub gbs_gain: Vec<f64>,
    /// Power budget of an ABS, watts.
    pub p_max_w: f64,
    /// Collision distance squared, m^2.
    pub d_min2_m2: f64,
    /// The allocation solver.
    pub solver: Solver,
    /// The interference coupling.
    pub interference: Interference,
    /// Best response: power tolerance, watts.
    pub br_tolerance_w: f64,
    /// Best response: round cap.
    pub br_max_rounds: usize,
    /// Step duration dt, seconds: cell side / `[abs] speed_mps` (the time
    /// a move takes; what moving users will advance by).
    pub step_s: f64,
}

fn finite(key: &str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() { Ok(v) } else { Err(ConfigError::invalid(key, v, "must be a finite number")) }
}

fn positive(key: &str, v: f64) -> Result<f64, ConfigError> {
    finite(key, v)?;
    if v > 0.0 { Ok(v) } else { Err(ConfigError::invalid(key, v, "must be > 0")) }
}

fn non_negative(key: &str, v: f64) -> Result<f64, ConfigError> {
    finite(key, v)?;
    if v >= 0.0 { Ok(v) } else { Err(ConfigError::invalid(key, v, "must be >= 0")) }
}

fn in_unit(key: &str, v: f64, open_low: bool) -> Result<f64, ConfigError> {
    finite(key, v)?;
    let ok = if open_low { v > 0.0 && v <= 1.0 } else { (0.0..=1.0).contains(&v) };
    let rule = if open_low { "must be in (0, 1]" } else { "must be in [0, 1]" };
    if ok { Ok(v) } else { Err(ConfigError::invalid(key, v, rule)) }
}

/// A finite value in [lo, hi] (keeps every SINR inside f64's range).
fn in_range(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, ConfigError> {
    finite(key, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(ConfigError::invalid(key, v, format!("must be in [{lo}, {hi}] {unit}")))
    }
}

fn fmt_pos(p: [f64; 2]) -> String {
    format!("[{}, {}]", p[0], p[1])
}

impl Config {
    /// Checks every key and builds the scenario. The error names the key, the
    /// value and the rule.
    pub fn validate(&self) -> Result<Arc<Scenario>, ConfigError> {
        let c = self;
        // [area]
        let a = &c.area;
        for (k, v) in
            [("[area] x_min", a.x_min), ("[area] x_max", a.x_max), ("[area] y_min", a.y_min), ("[area] y_max", a.y_max)]
        {
            finite(k, v)?;
        }
        if a.x_max <= a.x_min {
            return Err(ConfigError::invalid(
                "[area] x_max",
                a.x_max,
                format!("must be > `[area] x_min` = {}", a.x_min),
            ));
        }
        if a.y_max <= a.y_min {
            return Err(ConfigError::invalid(
                "[area] y_max",
                a.y_max,
                format!("must be > `[area] y_min` = {}", a.y_min),
            ));
        }
        if a.grid < 2 || a.grid > MAX_GRID {
            return Err(ConfigError::invalid("[area] grid", a.grid, format!("must be in 2..={MAX_GRID}")));
        }
        let grid = Grid::new(a.grid, a.x_min, a.x_max, a.y_min, a.y_max);
        let inside = |p: [f64; 2]| {
            p[0].is_finite()
                && p[1].is_finite()
                && p[0] >= a.x_min
                && p[0] <= a.x_max
                && p[1] >= a.y_min
                && p[1] <= a.y_max
        };

        // [abs]
        let b = &c.abs;
        let altitude_m = in_range("[abs] altitude_m", b.altitude_m, 1.0, 1e5, "m")?;
        let speed = positive("[abs] speed_mps", b.speed_mps)?;
        let p_max_w = positive("[abs] p_max_w", b.p_max_w)?;
        in_range("[abs] p_max_w", p_max_w, 1e-30, 1e6, "W")?;
        let d_min = non_negative("[abs] d_min_m", b.d_min_m)?;
        if b.start.is_empty() {
            return Err(ConfigError::invalid("[abs] start", "[]", "needs at least one ABS"));
        }
        if b.start.len() > MAX_ABS {
            return Err(ConfigError::invalid(
                "[abs] start",
                format!("{} entries", b.start.len()),
                format!("at most {MAX_ABS} ABSs"),
            ));
        }
        if b.end.len() != b.start.len() {
            return Err(ConfigError::invalid(
                "[abs] end",
                format!("{} entries", b.end.len()),
                format!("must have one entry per ABS, like `[abs] start` ({} entries)", b.start.len()),
            ));
        }
        let mut start = Vec::new();
        let mut end = Vec::new();
        for (list, name, out) in [(&b.start, "start", &mut start), (&b.end, "end", &mut end)] {
            for (j, &p) in list.iter().enumerate() {
                let key = format!("[abs] {name}[{j}]");
                if !inside(p) {
                    return Err(ConfigError::invalid(
                        key,
                        fmt_pos(p),
                        format!("must lie inside the area [{}, {}] x [{}, {}] m", a.x_min, a.x_max, a.y_min, a.y_max),
                    ));
                }
                out.push(grid.snap(p));
            }
        }
        for j in 0..start.len() {
            if start[j] == end[j] {
                return Err(ConfigError::invalid(
                    format!("[abs] end[{j}]"),
                    fmt_pos(b.end[j]),
                    format!("is in the start cell of ABS {j} ({}); start and end must differ", fmt_pos(b.start[j])),
                ));
            }
        }

        // [flight]
        let f = &c.flight;
        if f.steps == 0 || f.steps > 1_000_000 {
            return Err(ConfigError::invalid("[flight] steps", f.steps, "must be in 1..=1000000"));
        }
        if f.arrival == Arrival::Deadline {
            for j in 0..start.len() {
                let d = grid.manhattan(start[j], end[j]);
                if d > f.steps {
                    return Err(ConfigError::invalid(
                        format!("[abs] start[{j}]"),
                        fmt_pos(b.start[j]),
                        format!(
                            "is {d} moves from its end cell but `[flight] steps` = {} (arrival = \"deadline\")",
                            f.steps
                        ),
                    ));
                }
            }
        }

        // [users]
        let u = &c.users;
        let users: Vec<[f64; 2]> = match u.layout {
            Layout::Positions => {
                if u.positions.is_empty() {
                    return Err(ConfigError::invalid(
                        "[users] positions",
                        "[]",
                        "needs at least one user with layout = \"positions\"",
                    ));
                }
                for (k, &p) in u.positions.iter().enumerate() {
                    if !inside(p) {
                        return Err(ConfigError::invalid(
                            format!("[users] positions[{k}]"),
                            fmt_pos(p),
                            "must lie inside the area",
                        ));
                    }
                }
                u.positions.clone()
            }
            Layout::Uniform | Layout::Clustered => {
                if u.count == 0 || u.count > 1_000_000 {
                    return Err(ConfigError::invalid("[users] count", u.count, "must be in 1..=1000000"));
                }
                if u.layout == Layout::Clustered {
                    if u.clusters == 0 || u.clusters > u.count {
                        return Err(ConfigError::invalid(
                            "[users] clusters",
                            u.clusters,
                            format!("must be in 1..=`[users] count` ({})", u.count),
                        ));
                    }
                    positive("[users] cluster_radius_m", u.cluster_radius_m)?;
                }
                draw_users(c)
            }
        };
        let k_users = users.len();
        let j_abs = start.len();
        let owner: Vec<usize> = if u.association.is_empty() {
            (0..k_users).map(|k| k % j_abs).collect()
        } else {
            if u.association.len() != k_users {
                return Err(ConfigError::invalid(
                    "[users] association",
                    format!("{} entries", u.association.len()),
                    format!("must list one ABS per user ({k_users} users), or be empty"),
                ));
            }
            for (k, &o) in u.association.iter().enumerate() {
                if o >= j_abs {
                    return Err(ConfigError::invalid(
                        format!("[users] association[{k}]"),
                        o,
                        format!("must be an ABS index in 0..{j_abs}"),
                    ));
                }
            }
            u.association.clone()
        };
        let mut users_of = vec![Vec::new(); j_abs];
        for (k, &o) in owner.iter().enumerate() {
            users_of[o].push(k);
        }

        // [channel]
        let ch = &c.channel;
        finite("[channel] los_a", ch.los_a)?;
        finite("[channel] los_b", ch.los_b)?;
        if ch.los_a < 0.0 {
            return Err(ConfigError::invalid("[channel] los_a", ch.los_a, "must be >= 0"));
        }
        positive("[channel] carrier_hz", ch.carrier_hz)?;
        positive("[channel] eta_los", ch.eta_los)?;
        positive("[channel] eta_nlos", ch.eta_nlos)?;
        if ch.subchannels == 0 || ch.subchannels > MAX_SUBCHANNELS {
            return Err(ConfigError::invalid(
                "[channel] subchannels",
                ch.subchannels,
                format!("must be in 1..={MAX_SUBCHANNELS}"),
            ));
        }
        finite("[channel] noise_dbm", ch.noise_dbm)?;
        if !(-300.0..=100.0).contains(&ch.noise_dbm) {
            return Err(ConfigError::invalid("[channel] noise_dbm", ch.noise_dbm, "must be in -300..=100 dBm"));
        }
        let noise_w = dbm_to_w(ch.noise_dbm);
        let channel = ChannelModel::from(ch);

        // [gbs]
        let g = &c.gbs;
        let gbs = if g.enabled {
            if !(g.position[0].is_finite() && g.position[1].is_finite()) {
                return Err(ConfigError::invalid("[gbs] position", fmt_pos(g.position), "must be finite"));
            }
            in_range("[gbs] height_m", g.height_m, 1.0, 1e5, "m")?;
            non_negative("[gbs] power_w", g.power_w)?;
            in_range("[gbs] power_w", g.power_w, 0.0, 1e6, "W")?;
            Some(Gbs { position: g.position, height_m: g.height_m, power_w: g.power_w })
        } else {
            None
        };

        // [allocation]
        let al = &c.allocation;
        let tol = positive("[allocation] dual_tolerance", al.dual_tolerance)?;
        if tol >= 1.0 {
            return Err(ConfigError::invalid("[allocation] dual_tolerance", tol, "must be < 1"));
        }
        if al.dual_max_iterations == 0 {
            return Err(ConfigError::invalid("[allocation] dual_max_iterations", 0, "must be >= 1"));
        }
        let br_tolerance_w = positive("[allocation] best_response_tolerance_w", al.best_response_tolerance_w)?;
        if al.best_response_max_rounds == 0 {
            return Err(ConfigError::invalid("[allocation] best_response_max_rounds", 0, "must be >= 1"));
        }

        // [reward]
        let r = &c.reward;
        finite("[reward] beta_rate", r.beta_rate)?;
        finite("[reward] beta_distance", r.beta_distance)?;
        finite("[reward] beta_collision", r.beta_collision)?;

        // [learning]
        let l = &c.learning;
        finite("[learning] q_init", l.q_init)?;
        in_unit("[learning] epsilon", l.epsilon, false)?;
        in_unit("[learning] alpha", l.alpha, true)?;
        in_unit("[learning] gamma", l.gamma, false)?;
        in_unit("[learning] epsilon_final", l.epsilon_final, false)?;
        in_unit("[learning] alpha_final", l.alpha_final, true)?;
        if l.episodes == 0 {
            return Err(ConfigError::invalid("[learning] episodes", 0, "must be >= 1"));
        }
        if l.epsilon_schedule == crate::config::Schedule::Visits {
            return Err(ConfigError::invalid(
                "[learning] epsilon_schedule",
                "\"visits\"",
                "is for alpha_schedule only; choose \"constant\", \"linear\" or \"exponential\"",
            ));
        }
        if !(1..=64).contains(&l.n_step) {
            return Err(ConfigError::invalid("[learning] n_step", l.n_step, "must be in 1..=64"));
        }
        if c.eval.flights == 0 {
            return Err(ConfigError::invalid("[eval] flights", 0, "must be >= 1"));
        }

        // Memory: the (cell, user) mean-gain table.
        let entries = grid.cells().saturating_mul(k_users);
        if entries > MAX_GAIN_TABLE {
            return Err(ConfigError::invalid(
                "[area] grid",
                a.grid,
                format!(
                    "{} cells x {k_users} users = {entries} mean gains exceed the limit of {MAX_GAIN_TABLE} (512 MiB); use a smaller grid or fewer users",
                    grid.cells()
                ),
            ));
        }
        let mut abs_gain = Vec::with_capacity(entries);
        for cell in 0..grid.cells() {
            let centre = grid.centre(cell);
            for &p in &users {
                abs_gain.push(channel.mean_gain(altitude_m, horizontal_m(centre, p)));
            }
        }
        let gbs_gain = match &gbs {
            Some(g) => users.iter().map(|&p| channel.mean_gain(g.height_m, horizontal_m(g.position, p))).collect(),
            None => Vec::new(),
        };

        Ok(Arc::new(Scenario {
            config: c.clone(),
            step_s: grid.dx / speed,
            grid,
            num_abs: j_abs,
            start,
            end,
            steps: f.steps,
            arrival: f.arrival,
            users,
            users_of,
            subchannels: ch.subchannels,
            noise_w,
            fading: ch.fading,
            channel,
            altitude_m,
            gbs,
            abs_gain,
            gbs_gain,
            p_max_w,
            d_min2_m2: d_min * d_min,
            solver: Solver::from(al),
            interference: al.interference,
            br_tolerance_w,
            br_max_rounds: al.best_response_max_rounds,
        }))
    }
}

/// Draws the users of a random layout from `[users] seed` alone.
fn draw_users(c: &Config) -> Vec<[f64; 2]> {
    let a = &c.area;
    let u = &c.users;
    let mut rng = stream_rng(u.seed, Stream::Users, &[]);
    let w = a.x_max - a.x_min;
    let h = a.y_max - a.y_min;
    let uniform = |rng: &mut SimRngT| [a.x_min + w * unit_f64(rng), a.y_min + h * unit_f64(rng)];
    match u.layout {
        Layout::Clustered => {
            let centres: Vec<[f64; 2]> = (0..u.clusters).map(|_| uniform(&mut rng)).collect();
            (0..u.count)
                .map(|i| {
                    let c0 = centres[i % centres.len()];
                    // Box-Muller: two independent normals.
                    let r = (-2.0 * (1.0 - unit_f64(&mut rng)).ln()).sqrt() * u.cluster_radius_m;
                    let phi = 2.0 * std::f64::consts::PI * unit_f64(&mut rng);
                    [(c0[0] + r * phi.cos()).clamp(a.x_min, a.x_max), (c0[1] + r * phi.sin()).clamp(a.y_min, a.y_max)]
                })
                .collect()
        }
        _ => (0..u.count).map(|_| uniform(&mut rng)).collect(),
    }
}

impl Scenario {
    /// The paper scenario with the model's defaults.
    pub fn paper() -> Arc<Scenario> {
        Config::default().validate().expect("the default config is valid")
    }

    /// Rows of fading draws in one step, one per (transmitter, user) pair:
    /// (J + 1 if there is a GBS) x K.
    #[inline]
    pub fn transmitter_rows(&self) -> usize {
        (self.num_abs + usize::from(self.gbs.is_some())) * self.users.len()
    }

    /// J, K, N, M.
    pub fn size(&self) -> Size {
        Size { j: self.num_abs, k: self.users.len(), n: self.subchannels, m: self.grid.m, step_s: self.step_s }
    }

    /// The learners' state space.
    pub fn states(&self) -> crate::agent::StateSpace {
        crate::agent::StateSpace { kind: self.config.learning.state, cells: self.grid.cells(), steps: self.steps }
    }

    /// The squared distance between two cells in the configured unit of F2.
    #[inline]
    pub fn distance2(&self, a: usize, b: usize) -> f64 {
        match self.config.reward.distance_unit {
            DistanceUnit::Cell => self.grid.distance2_cells(a, b),
            DistanceUnit::M => self.grid.distance2_m(a, b),
            DistanceUnit::Km => self.grid.distance2_m(a, b) * 1e-6,
        }
    }
}
