//! `[users]`: the ground users and their association (model 3).

use serde::{Deserialize, Serialize};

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

/// Whether the users' paths repeat from flight to flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Redraw {
    /// The same paths in every flight (a repeated day).
    Never,
    /// New paths each flight: evaluation flights draw paths training never saw.
    Episode,
}

/// A rule that assigns each user to an ABS.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AssociationRule {
    /// User k to ABS k mod J (the model's default).
    Mod,
    /// At every step, the flying ABS nearest to the user (horizontally).
    Nearest,
    /// The ABS whose start cell is nearest to the user's position at t = 0,
    /// for the whole flight.
    NearestStart,
}

/// `[users] association`: a rule, or one ABS per user.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged, from = "AssociationInput")]
pub enum Association {
    /// "mod", "nearest" or "nearest-start".
    Rule(AssociationRule),
    /// The serving ABS of each user (0-based).
    List(Vec<usize>),
}

/// What a config file may say: a rule or a list; an empty list (earlier
/// versions' way to say "mod") reads as "mod".
#[derive(Deserialize)]
#[serde(untagged)]
enum AssociationInput {
    Rule(AssociationRule),
    List(Vec<usize>),
}

impl From<AssociationInput> for Association {
    fn from(a: AssociationInput) -> Self {
        match a {
            AssociationInput::Rule(r) => Self::Rule(r),
            AssociationInput::List(l) if l.is_empty() => Self::Rule(AssociationRule::Mod),
            AssociationInput::List(l) => Self::List(l),
        }
    }
}

/// The paper scenario's fixed draw of 20 users (model 3), metres.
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

section! {
    /// Ground users (height 0), their association and how they move (docs/model.md 3 and "Mobility").
    UsersConfig {
        /// "positions" (the list below), "uniform" or "clustered" (random, from `[users] seed`).
        layout: Layout = Layout::Positions,
        /// User positions [x, y] in m for layout = "positions" (the paper scenario's fixed draw).
        positions: Vec<[f64; 2]> = PAPER_USERS.to_vec(),
        /// Number of users for the random layouts.
        count: usize = 20,
        /// Seed of the random layouts (their own, independent of the training seed).
        seed: u64 = 1,
        /// Cluster centres for layout = "clustered".
        clusters: usize = 4,
        /// Standard deviation of a cluster around its centre, m.
        cluster_radius_m: f64 = 200.0,
        /// Serving ABS: "mod" (user k to ABS k mod J), "nearest" (the nearest flying ABS at each step), "nearest-start" (nearest start cell at t = 0), or a list of one ABS per user (0-based).
        association: Association = Association::Rule(AssociationRule::Mod),
        /// How users move: "static", "random-waypoint", "random-walk", "gauss-markov" or "trace"; they advance by the step's duration, cell size / `[abs] speed_mps`.
        mobility: String = crate::mobility::STATIC.to_string(),
        /// "never": the same user paths in every flight; "episode": new paths each flight (their own stream from `[users] seed`).
        redraw: Redraw = Redraw::Never,
        /// Random waypoint and random walk: lowest speed, m/s (> 0: random waypoint's speed decay).
        speed_min_mps: f64 = 0.5,
        /// Random waypoint and random walk: highest speed, m/s.
        speed_max_mps: f64 = 1.5,
        /// Random waypoint: pause at each waypoint, s.
        pause_s: f64 = 0.0,
        /// Random walk: time between new directions and speeds, s.
        walk_interval_s: f64 = 60.0,
        /// Gauss-Markov: memory alpha in [0, 1] (0: memoryless, 1: constant velocity).
        gm_alpha: f64 = 0.75,
        /// Gauss-Markov: mean speed, m/s.
        gm_mean_speed_mps: f64 = 1.0,
        /// Gauss-Markov: standard deviation of the speed, m/s.
        gm_speed_std_mps: f64 = 0.3,
        /// Gauss-Markov: standard deviation of the direction, rad.
        gm_direction_std_rad: f64 = 0.4,
        /// mobility = "trace": CSV `flight,step,t_s,user,x_m,y_m` (positions in between interpolated; `skycell trace` writes one).
        trace: String = String::new(),
    }
    rest
    /// The own keys of the mobility models registered from outside the library.
    models: MobilityKeys
}

/// The own `[users]` keys of the mobility models registered from outside
/// the library, as given (each model reads its own, with its defaults).
pub type MobilityKeys = crate::registry::OwnKeys<crate::mobility::models::Models>;

impl UsersConfig {
    /// Whether the users stand still (`mobility = "static"`).
    pub fn stand_still(&self) -> bool {
        self.mobility == crate::mobility::STATIC
    }

    /// Sets a registered model's key `key`, as `[users] key = value` would.
    pub fn set(&mut self, key: &str, value: impl Into<toml::Value>) {
        self.models.0.insert(key.to_string(), value.into());
    }
}
