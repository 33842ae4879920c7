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
    /// Ground users (height 0, static) and their association (docs/model.md 3).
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
        /// Serving ABS of each user (0-based); empty: user k goes to ABS k mod J.
        association: Vec<usize> = Vec::new(),
    }
}
