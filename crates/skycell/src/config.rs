//! The configuration: one serde section per part of the model (MODEL.md's
//! table), with `Default` equal to MODEL.md's defaults. Each default is stated
//! once, here; `configs/paper.toml` is checked against it by a test.
//!
//! A [`Config`] is only data. [`Config::validate`] checks every key and turns
//! it into a [`crate::scenario::Scenario`], the immutable, pre-computed form the
//! simulator runs on ("check once, then never fail").

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// The complete configuration of one scenario and its training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The one seed that drives all randomness of training and evaluation
    /// (the user layout has its own, `[users] seed`).
    pub seed: u64,
    /// The service area and its grid.
    pub area: AreaConfig,
    /// The aerial base stations.
    #[serde(rename = "abs")]
    pub abs: AbsConfig,
    /// The flight window and the arrival rule.
    pub flight: FlightConfig,
    /// The ground users and their association to the ABSs.
    pub users: UsersConfig,
    /// Path loss, fading, sub-channels and noise.
    pub channel: ChannelConfig,
    /// The ground base station that interferes with every user.
    pub gbs: GbsConfig,
    /// The power and sub-channel allocation.
    pub allocation: AllocationConfig,
    /// The weights of the reward.
    pub reward: RewardConfig,
    /// The Q-learning hyper-parameters.
    pub learning: LearningConfig,
    /// The evaluation of a trained policy.
    pub eval: EvalConfig,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            seed: 1,
            area: AreaConfig::default(),
            abs: AbsConfig::default(),
            flight: FlightConfig::default(),
            users: UsersConfig::default(),
            channel: ChannelConfig::default(),
            gbs: GbsConfig::default(),
            allocation: AllocationConfig::default(),
            reward: RewardConfig::default(),
            learning: LearningConfig::default(),
            eval: EvalConfig::default(),
        }
    }
}

/// `[area]`: the rectangle flown over and its M x M grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AreaConfig {
    /// West edge, metres.
    pub x_min: f64,
    /// East edge, metres.
    pub x_max: f64,
    /// South edge, metres.
    pub y_min: f64,
    /// North edge, metres.
    pub y_max: f64,
    /// Cells per side, M (M^2 states).
    pub grid: usize,
}

impl Default for AreaConfig {
    fn default() -> Self {
        Self { x_min: 0.0, x_max: 3000.0, y_min: 0.0, y_max: 3000.0, grid: 30 }
    }
}

/// `[abs]`: the aerial base stations. J is the length of `start` and `end`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AbsConfig {
    /// Flight altitude, metres.
    pub altitude_m: f64,
    /// Speed, metres per second (one move = one cell; dt = cell size / speed).
    pub speed_mps: f64,
    /// Start positions `[x_m, y_m]`, snapped to the cell that holds them.
    pub start: Vec<[f64; 2]>,
    /// Final positions `[x_m, y_m]`, snapped to the cell that holds them.
    pub end: Vec<[f64; 2]>,
    /// Transmit power budget of one ABS over all sub-channels, watts.
    pub p_max_w: f64,
    /// Two flying ABSs closer than this collide, metres.
    pub d_min_m: f64,
}

impl Default for AbsConfig {
    fn default() -> Self {
        Self {
            altitude_m: 100.0,
            speed_mps: 10.0,
            start: vec![[50.0, 50.0], [2950.0, 50.0]],
            end: vec![[2950.0, 2950.0], [50.0, 2950.0]],
            p_max_w: 0.2,
            d_min_m: 5.0,
        }
    }
}

/// How a flight must end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Arrival {
    /// The action set drops every move after which the final cell can no
    /// longer be reached by step T (MODEL.md 2, fill-in): every ABS lands by T.
    Deadline,
    /// No mask (the paper read literally); a flight not landed by T is
    /// truncated, which is not a terminal state.
    Free,
}

/// `[flight]`: the flight window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlightConfig {
    /// Steps in the flight window, T.
    pub steps: usize,
    /// The arrival rule.
    pub arrival: Arrival,
}

impl Default for FlightConfig {
    fn default() -> Self {
        Self { steps: 100, arrival: Arrival::Deadline }
    }
}

/// Where the users stand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// The fixed list `[users] positions`.
    Positions,
    /// `count` users uniformly at random over the area (`[users] seed`).
    Uniform,
    /// `count` users around `clusters` random centres, Gaussian with standard
    /// deviation `cluster_radius_m`, clipped to the area (`[users] seed`).
    Clustered,
}

/// `[users]`: the ground users (height 0, static).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UsersConfig {
    /// How the users are placed.
    pub layout: Layout,
    /// User positions `[x_m, y_m]` for `layout = "positions"`.
    pub positions: Vec<[f64; 2]>,
    /// Number of users for the random layouts.
    pub count: usize,
    /// Seed of the random layouts (their own, so the layout does not change
    /// with training settings).
    pub seed: u64,
    /// Number of cluster centres for `layout = "clustered"`.
    pub clusters: usize,
    /// Standard deviation of a cluster, metres, for `layout = "clustered"`.
    pub cluster_radius_m: f64,
    /// The serving ABS of each user (0-based); empty means user k goes to
    /// ABS k mod J.
    pub association: Vec<usize>,
}

/// The paper scenario's fixed draw of 20 users (MODEL.md 3), metres.
pub const PAPER_USERS: [[f64; 2]; 20] = [
    [2508.0, 2757.0],
    [1242.0, 1038.0],
    [399.0, 464.0],
    [1634.0, 278.0],
    [1562.0, 1953.0],
    [2468.0, 475.0],
    [1844.0, 2283.0],
    [455.0, 684.0],
    [211.0, 564.0],
    [2850.0, 1712.0],
    [1969.0, 2233.0],
    [1173.0, 1128.0],
    [876.0, 1251.0],
    [1834.0, 991.0],
    [1527.0, 2960.0],
    [1030.0, 272.0],
    [222.0, 551.0],
    [1984.0, 1612.0],
    [1752.0, 595.0],
    [692.0, 490.0],
];

impl Default for UsersConfig {
    fn default() -> Self {
        Self {
            layout: Layout::Positions,
            positions: PAPER_USERS.to_vec(),
            count: 20,
            seed: 1,
            clusters: 4,
            cluster_radius_m: 200.0,
            association: Vec::new(),
        }
    }
}

/// Small-scale fading model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fading {
    /// |rho|^2 ~ Exp(1), i.i.d. over transmitter, user, sub-channel and step.
    Rayleigh,
    /// |rho|^2 = 1: the mean path loss only.
    None,
}

/// `[channel]`: the air-to-ground channel (eqs. 4-8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelConfig {
    /// LoS-probability parameter a (eq. 5).
    pub los_a: f64,
    /// LoS-probability parameter b (eq. 5).
    pub los_b: f64,
    /// Carrier frequency, hertz.
    pub carrier_hz: f64,
    /// Excess loss of a LoS link, linear factor.
    pub eta_los: f64,
    /// Excess loss of a NLoS link, linear factor.
    pub eta_nlos: f64,
    /// Small-scale fading.
    pub fading: Fading,
    /// Number of sub-channels N, shared by all ABSs.
    pub subchannels: usize,
    /// Noise power per sub-channel, dBm.
    pub noise_dbm: f64,
}

impl Default for ChannelConfig {
    fn default() -> Self {
        Self {
            los_a: 5.0,
            los_b: 0.5,
            carrier_hz: 2e9,
            eta_los: 1.0,
            eta_nlos: 20.0,
            fading: Fading::Rayleigh,
            subchannels: 8,
            noise_dbm: -110.0,
        }
    }
}

/// `[gbs]`: a ground base station, always on, on every sub-channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GbsConfig {
    /// Whether the GBS exists.
    pub enabled: bool,
    /// Position `[x_m, y_m]`.
    pub position: [f64; 2],
    /// Antenna height, metres.
    pub height_m: f64,
    /// Transmit power per sub-channel, watts.
    pub power_w: f64,
}

impl Default for GbsConfig {
    fn default() -> Self {
        Self { enabled: true, position: [1500.0, 1500.0], height_m: 30.0, power_w: 0.025 }
    }
}

/// How the sub-channels and powers are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Best user per sub-channel and water-filling: the exact optimum.
    Exact,
    /// The paper's Lagrange-dual sub-gradient method (eqs. 19-21).
    Dual,
}

/// How the ABSs' allocations see each other's interference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interference {
    /// Against the other ABSs' powers of the previous step (distributed).
    Previous,
    /// Re-allocate in turns until no power moves by more than a tolerance.
    BestResponse,
}

/// `[allocation]`: the per-step power and sub-channel allocation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AllocationConfig {
    /// The solver.
    pub method: Method,
    /// The interference coupling between ABSs.
    pub interference: Interference,
    /// Dual method: stop when the power budget is met to this relative
    /// tolerance (fill-in).
    pub dual_tolerance: f64,
    /// Dual method: iteration cap (fill-in).
    pub dual_max_iterations: usize,
    /// Best response: stop when no power moves by more than this many watts
    /// (fill-in).
    pub best_response_tolerance_w: f64,
    /// Best response: cap on the rounds over all ABSs (fill-in).
    pub best_response_max_rounds: usize,
}

impl Default for AllocationConfig {
    fn default() -> Self {
        Self {
            method: Method::Exact,
            interference: Interference::Previous,
            dual_tolerance: 1e-9,
            dual_max_iterations: 10_000,
            best_response_tolerance_w: 1e-9,
            best_response_max_rounds: 100,
        }
    }
}

/// The unit of the distance term F2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DistanceUnit {
    /// Grid cells: F2 = di^2 + dj^2 of the cell indices.
    Cell,
    /// Metres between cell centres.
    M,
    /// Kilometres between cell centres.
    Km,
}

/// `[reward]`: r = beta_rate F1 - beta_distance F2 - beta_collision F3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// Weight of the achieved sum-rate F1 (per bit/s/Hz).
    pub beta_rate: f64,
    /// Weight of the squared distance to the final cell F2.
    pub beta_distance: f64,
    /// Weight of the collision indicator F3.
    pub beta_collision: f64,
    /// Unit of the distance in F2.
    pub distance_unit: DistanceUnit,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self { beta_rate: 10.0, beta_distance: 0.25, beta_collision: 1000.0, distance_unit: DistanceUnit::Cell }
    }
}

/// `[learning]`: tabular Q-learning (Algorithm 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearningConfig {
    /// Initial value of every Q entry.
    pub q_init: f64,
    /// Exploration probability.
    pub epsilon: f64,
    /// Learning rate.
    pub alpha: f64,
    /// Discount factor.
    pub gamma: f64,
    /// Training episodes.
    pub episodes: usize,
    /// What an ABS's Q-table is indexed by.
    pub state: StateKind,
    /// How epsilon moves from `epsilon` (first episode) to `epsilon_final`
    /// (last episode).
    pub epsilon_schedule: Schedule,
    /// Exploration probability of the last episode (decaying schedules).
    pub epsilon_final: f64,
    /// How alpha moves from `alpha` to `alpha_final`.
    pub alpha_schedule: Schedule,
    /// Learning rate of the last episode (decaying schedules), and the
    /// floor of the 1/visits rate.
    pub alpha_final: f64,
    /// The update rule.
    pub update: Update,
    /// n of `update = "n-step"`.
    pub n_step: usize,
}

/// `[learning] update`: how a move is learned from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Update {
    /// One-step Q-learning (the paper).
    Q,
    /// Double Q-learning (two tables, act on their mean).
    DoubleQ,
    /// n-step Q-learning (`n_step` rewards, then bootstrap).
    NStep,
}

impl Default for LearningConfig {
    fn default() -> Self {
        Self {
            q_init: 0.0,
            epsilon: 0.1,
            alpha: 0.1,
            gamma: 0.9,
            episodes: 5000,
            state: StateKind::Cell,
            epsilon_schedule: Schedule::Constant,
            epsilon_final: 0.01,
            alpha_schedule: Schedule::Constant,
            alpha_final: 0.01,
            update: Update::Q,
            n_step: 3,
        }
    }
}

/// The state of an ABS's learner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StateKind {
    /// Its cell only (the paper): M^2 states.
    Cell,
    /// Its cell and the steps done (so it knows the steps left, natural
    /// under the deadline): M^2 (T + 1) states. Needs only the ABS's own
    /// clock.
    CellTime,
}

/// A per-episode schedule of a hyper-parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Schedule {
    /// The initial value throughout (the paper).
    Constant,
    /// Linear from the initial to the final value over the episodes.
    Linear,
    /// Geometric from the initial to the final value over the episodes.
    Exponential,
    /// alpha only: alpha / (visits of the state-action pair), floored at
    /// `alpha_final`.
    Visits,
}

impl Schedule {
    /// The value at episode `e` of `episodes`, from `start` to `end`.
    pub fn at(self, start: f64, end: f64, e: usize, episodes: usize) -> f64 {
        let x = if episodes <= 1 { 0.0 } else { e.min(episodes - 1) as f64 / (episodes - 1) as f64 };
        match self {
            Schedule::Constant | Schedule::Visits => start,
            Schedule::Linear => start + (end - start) * x,
            Schedule::Exponential => {
                if start > 0.0 && end > 0.0 {
                    start * (end / start).powf(x)
                } else {
                    start + (end - start) * x
                }
            }
        }
    }
}

/// `[eval]`: the evaluation of a trained policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// Greedy flights, each over its own fading draws.
    pub flights: usize,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self { flights: 100 }
    }
}

impl Config {
    /// Parses a TOML document. Unknown keys and wrong types are errors that
    /// name the key, with line and column.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse(one_line(&e, text)))
    }

    /// Parses a TOML document, then applies `section.key=value` overrides
    /// (the value is a TOML value; a bare word is taken as a string).
    pub fn from_toml_with_overrides(text: &str, overrides: &[String]) -> Result<Self, ConfigError> {
        // Parse the file alone first, so its errors point at its own lines.
        Self::from_toml_str(text)?;
        let mut table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse(one_line(&e, text)))?;
        let base = table.clone();
        for item in overrides {
            apply_override(&mut table, item)?;
        }
        let parse = |t: &toml::Table| -> Result<Config, toml::de::Error> {
            let merged = toml::to_string(t).expect("a TOML table serialises");
            toml::from_str(&merged)
        };
        parse(&table).map_err(|e| {
            // Name the override that breaks the schema (type, variant).
            let culprit = overrides.iter().find(|item| {
                let mut single = base.clone();
                apply_override(&mut single, item).is_ok() && parse(&single).is_err()
            });
            match culprit {
                Some(item) => ConfigError::Override(format!("`--set {item}`: {}", describe_toml_error(&e))),
                None => ConfigError::Override(describe_toml_error(&e)),
            }
        })
    }

    /// The configuration as a TOML document (what `config.toml` holds).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a Config always serialises to TOML")
    }
}

/// A TOML error on one line: `line L, column C: message`.
fn one_line(e: &toml::de::Error, text: &str) -> String {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {col}: {msg}")
        }
        None => msg,
    }
}

/// The message of a TOML error without its source excerpt (the excerpt would
/// show the merged document, not anything the user wrote).
fn describe_toml_error(e: &toml::de::Error) -> String {
    e.message().trim().replace('\n', " ")
}

/// Applies one `section.key=value` (or `key=value` for top-level keys).
fn apply_override(table: &mut toml::Table, item: &str) -> Result<(), ConfigError> {
    let bad = |why: &str| ConfigError::Override(format!("`--set {item}`: {why}"));
    let (path, raw) = item.split_once('=').ok_or_else(|| bad("expected `section.key=value`"))?;
    let path = path.trim();
    let raw = raw.trim();
    let keys: Vec<&str> = path.split('.').map(str::trim).collect();
    if keys.iter().any(|k| k.is_empty()) || keys.len() > 2 {
        return Err(bad("the key must be `section.key` or a top-level `key`"));
    }
    check_known_key(&keys).map_err(|why| bad(&why))?;
    let value = parse_value(raw);
    let mut node = table;
    for section in &keys[..keys.len() - 1] {
        let entry = node.entry(section.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = entry.as_table_mut().ok_or_else(|| bad("that section is not a table"))?;
    }
    node.insert(keys[keys.len() - 1].to_string(), value);
    Ok(())
}

/// Checks a `--set` key against the default configuration's keys, so a typo
/// is named before anything else.
fn check_known_key(keys: &[&str]) -> Result<(), String> {
    let defaults: toml::Table = toml::from_str(&Config::default().to_toml_string()).expect("the default config parses");
    match keys {
        [key] => match defaults.get(*key) {
            Some(toml::Value::Table(_)) => Err(format!("`{key}` is a section; name one of its keys")),
            Some(_) => Ok(()),
            None => Err(format!("unknown key `{key}`")),
        },
        [section, key] => match defaults.get(*section) {
            Some(toml::Value::Table(t)) => {
                if t.contains_key(*key) {
                    Ok(())
                } else {
                    let known: Vec<&str> = t.keys().map(String::as_str).collect();
                    Err(format!("unknown key `{key}` in `[{section}]` (known: {})", known.join(", ")))
                }
            }
            _ => Err(format!("unknown section `[{section}]`")),
        },
        _ => Err("bad key".into()),
    }
}

/// A `--set` value: any TOML value, or else the raw text as a string.
fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

/// One line of documentation per key, shown by `skycell config`:
/// (section, key, text). A test checks every key has one.
pub const KEY_DOCS: &[(&str, &str, &str)] = &[
    ("", "seed", "One seed drives all randomness of training and evaluation."),
    ("area", "x_min", "West edge of the area, m."),
    ("area", "x_max", "East edge of the area, m."),
    ("area", "y_min", "South edge of the area, m."),
    ("area", "y_max", "North edge of the area, m."),
    ("area", "grid", "Cells per side M (M x M states); a state's position is its cell centre."),
    ("abs", "altitude_m", "Flight altitude of every ABS, m."),
    ("abs", "speed_mps", "Speed, m/s; one move = one cell, so a step lasts cell size / speed."),
    ("abs", "start", "Start positions [x, y] in m, snapped to their cells; J = number of entries."),
    ("abs", "end", "Final positions [x, y] in m, one per ABS; reaching it lands the ABS (terminal)."),
    ("abs", "p_max_w", "Transmit power budget of one ABS over all sub-channels, W."),
    ("abs", "d_min_m", "Two flying ABSs closer than this collide (F3 = 1), m."),
    ("flight", "steps", "Flight window T in steps."),
    ("flight", "arrival", "\"deadline\": mask moves that could no longer land by T; \"free\": no mask, truncate at T."),
    ("users", "layout", "\"positions\" (the list below), \"uniform\" or \"clustered\" (random, from [users] seed)."),
    ("users", "positions", "User positions [x, y] in m for layout = \"positions\" (the paper scenario's fixed draw)."),
    ("users", "count", "Number of users for the random layouts."),
    ("users", "seed", "Seed of the random layouts (their own, independent of the training seed)."),
    ("users", "clusters", "Cluster centres for layout = \"clustered\"."),
    ("users", "cluster_radius_m", "Standard deviation of a cluster, m."),
    ("users", "association", "Serving ABS of each user (0-based); empty: user k goes to ABS k mod J."),
    ("channel", "los_a", "LoS probability parameter a (eq. 5)."),
    ("channel", "los_b", "LoS probability parameter b (eq. 5)."),
    ("channel", "carrier_hz", "Carrier frequency, Hz."),
    ("channel", "eta_los", "Excess loss of LoS links, linear factor."),
    ("channel", "eta_nlos", "Excess loss of NLoS links, linear factor."),
    ("channel", "fading", "\"rayleigh\" (|rho|^2 ~ Exp(1) per transmitter, user, sub-channel, step) or \"none\"."),
    ("channel", "subchannels", "Sub-channels N, shared by all ABSs."),
    ("channel", "noise_dbm", "Noise power per sub-channel, dBm (-174 dBm/Hz over 1 MHz, 4 dB noise figure)."),
    ("gbs", "enabled", "A ground base station interfering on every sub-channel."),
    ("gbs", "position", "GBS position [x, y], m."),
    ("gbs", "height_m", "GBS antenna height, m."),
    ("gbs", "power_w", "GBS power per sub-channel, W."),
    (
        "allocation",
        "method",
        "\"exact\" (best user + water-filling, the optimum) or \"dual\" (the paper's eqs. 19-21).",
    ),
    (
        "allocation",
        "interference",
        "\"previous\" (other ABSs' powers of the last step) or \"best-response\" (iterate in the step).",
    ),
    ("allocation", "dual_tolerance", "Dual method: relative tolerance on the power budget."),
    ("allocation", "dual_max_iterations", "Dual method: iteration cap."),
    ("allocation", "best_response_tolerance_w", "Best response: stop when no power moves by more than this, W."),
    ("allocation", "best_response_max_rounds", "Best response: cap on rounds (hits are counted in summary.json)."),
    ("reward", "beta_rate", "Weight of the achieved sum-rate F1 (bit/s/Hz)."),
    ("reward", "beta_distance", "Weight of the squared distance to the final position F2."),
    ("reward", "beta_collision", "Weight of the collision indicator F3."),
    ("reward", "distance_unit", "Unit of the distance in F2: \"cell\", \"m\" or \"km\"."),
    ("learning", "q_init", "Initial value of every Q entry."),
    ("learning", "epsilon", "Exploration probability (uniform over the allowed moves)."),
    ("learning", "alpha", "Learning rate."),
    ("learning", "gamma", "Discount factor."),
    ("learning", "episodes", "Training episodes."),
    (
        "learning",
        "state",
        "Learner state: \"cell\" (the paper) or \"cell-time\" (cell and steps done: knows the steps left).",
    ),
    (
        "learning",
        "epsilon_schedule",
        "\"constant\" (the paper), \"linear\" or \"exponential\" decay from epsilon to epsilon_final.",
    ),
    ("learning", "epsilon_final", "Exploration probability of the last episode (decaying schedules)."),
    (
        "learning",
        "alpha_schedule",
        "\"constant\" (the paper), \"linear\" or \"exponential\" decay from alpha to alpha_final, or \"visits\": alpha / visits of (s, a), floored at alpha_final (needs a counter per entry).",
    ),
    ("learning", "alpha_final", "Learning rate of the last episode (decaying schedules); floor of \"visits\"."),
    (
        "learning",
        "update",
        "\"q\" (the paper), \"double-q\" (two tables, act on their mean: no max bias; twice the memory) or \"n-step\" (n_step rewards then bootstrap; needs the ABS's last n moves).",
    ),
    ("learning", "n_step", "n of update = \"n-step\" (1 = the paper's one-step update)."),
    ("eval", "flights", "Greedy evaluation flights, each over its own fading draws."),
];

/// Section headers' documentation for `skycell config`.
const SECTION_DOCS: &[(&str, &str)] = &[
    ("area", "The service area and its grid (MODEL.md 1)."),
    ("abs", "The aerial base stations (MODEL.md 1)."),
    ("flight", "The flight window and how it ends (MODEL.md 2)."),
    ("users", "Ground users and association (MODEL.md 3)."),
    ("channel", "Air-to-ground channel, eqs. 4-8 (MODEL.md 4)."),
    ("gbs", "Ground base station (MODEL.md 4, fill-in)."),
    ("allocation", "Power and sub-channel allocation, eqs. 15-21 (MODEL.md 6)."),
    ("reward", "r = beta_rate F1 - beta_distance F2 - beta_collision F3, eqs. 13, 22, 23 (MODEL.md 7)."),
    ("learning", "Distributed tabular Q-learning, Algorithm 1 (MODEL.md 8)."),
    ("eval", "Evaluation of the greedy policy (MODEL.md 9)."),
];

impl Config {
    /// The configuration as a commented TOML document, ready to edit
    /// (`skycell config`). Parses back to the same `Config`.
    pub fn to_annotated_toml(&self) -> String {
        let plain = self.to_toml_string();
        let mut out = String::from(
            "# skycell configuration. Every key is optional: a missing key takes the\n\
             # default shown here (MODEL.md's table). Override one with\n\
             # `--set section.key=value`.\n\n",
        );
        let mut section = String::new();
        for line in plain.lines() {
            let trimmed = line.trim();
            if let Some(name) = trimmed.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
                section = name.to_string();
                if let Some((_, doc)) = SECTION_DOCS.iter().find(|(s, _)| *s == name) {
                    out.push_str(&format!("# {doc}\n"));
                }
                out.push_str(line);
                out.push('\n');
                continue;
            }
            if let Some((key, value)) = trimmed.split_once(" = ") {
                if let Some((_, _, doc)) = KEY_DOCS.iter().find(|(s, k, _)| *s == section && *k == key) {
                    out.push_str(&format!("# {doc}\n"));
                }
                if value.starts_with("[[") && value.len() > 80 {
                    // One point per line.
                    let inner = &value[1..value.len() - 1];
                    out.push_str(&format!("{key} = [\n"));
                    for item in inner.split("], ") {
                        let item = item.trim_end_matches(']');
                        out.push_str(&format!("    {item}],\n"));
                    }
                    out.push_str("]\n");
                    continue;
                }
            }
            out.push_str(line);
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annotated_default_parses_back_and_documents_every_key() {
        let text = Config::default().to_annotated_toml();
        assert_eq!(Config::from_toml_str(&text).unwrap(), Config::default());
        let table: toml::Table = toml::from_str(&text).unwrap();
        for (name, value) in &table {
            match value {
                toml::Value::Table(t) => {
                    for key in t.keys() {
                        assert!(KEY_DOCS.iter().any(|(s, k, _)| s == name && k == key), "no doc for [{name}] {key}");
                    }
                }
                _ => assert!(KEY_DOCS.iter().any(|(s, k, _)| s.is_empty() && k == name), "no doc for {name}"),
            }
        }
        assert_eq!(KEY_DOCS.len(), text.lines().filter(|l| l.contains(" = ") && !l.starts_with('#')).count());
    }

    #[test]
    fn the_paper_config_file_equals_the_defaults() {
        let text = include_str!("../../../configs/paper.toml");
        assert_eq!(Config::from_toml_str(text).unwrap(), Config::default());
        assert_eq!(
            text,
            Config::default().to_annotated_toml(),
            "regenerate with `skycell config > configs/paper.toml`"
        );
    }

    #[test]
    fn the_shipped_configs_are_valid() {
        let learner = Config::from_toml_str(include_str!("../../../configs/skycell-learner.toml")).unwrap();
        learner.validate().unwrap();
        assert_eq!(learner.learning.state, StateKind::CellTime);
        assert_eq!(learner.learning.episodes, 20_000);
        assert_eq!(learner.learning.q_init, 5000.0);
        // Only the learner differs from the paper scenario.
        let mut same = learner.clone();
        same.learning = LearningConfig::default();
        assert_eq!(same, Config::default());
        // The fast learner: the same with 3-step returns and 2,000 episodes.
        let fast = Config::from_toml_str(include_str!("../../../configs/skycell-learner-fast.toml")).unwrap();
        fast.validate().unwrap();
        let mut expect = learner.clone();
        expect.learning.update = Update::NStep;
        expect.learning.n_step = 3;
        expect.learning.episodes = 2000;
        assert_eq!(fast, expect);
    }

    #[test]
    fn overrides_apply_and_typos_are_named() {
        let c = Config::from_toml_with_overrides(
            "",
            &["abs.p_max_w=0.1".into(), "flight.arrival=free".into(), "seed=7".into()],
        )
        .unwrap();
        assert_eq!(c.abs.p_max_w, 0.1);
        assert_eq!(c.flight.arrival, Arrival::Free);
        assert_eq!(c.seed, 7);
        let e = Config::from_toml_with_overrides("", &["abs.p_maxw=0.1".into()]).unwrap_err().to_string();
        assert!(e.contains("p_maxw") && e.contains("p_max_w"), "{e}");
        let e = Config::from_toml_with_overrides("", &["abs.p_max_w=big".into()]).unwrap_err().to_string();
        assert!(e.contains("p_max_w") || e.contains("big"), "{e}");
        let e = Config::from_toml_str("[abs]\npmax = 1\n").unwrap_err().to_string();
        assert!(e.contains("pmax") && e.contains("line 2"), "{e}");
    }
}
