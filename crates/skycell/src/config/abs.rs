//! `[abs]`: the aerial base stations (model 1). J is the length of `start`
//! and `end`.

use serde::{Deserialize, Deserializer, Serialize};

section! {
    /// The aerial base stations (docs/model.md 1).
    AbsConfig {
        /// The altitude levels an ABS may fly at, m, ascending (one level: every ABS flies at
        /// that height and moves in 2D, the paper; several: up and down join the four moves).
        /// A single number is one level (the key `altitude_m` is read as this one).
        #[serde(alias = "altitude_m", deserialize_with = "one_or_many")]
        altitudes_m: Vec<f64> = vec![100.0],
        /// Speed, m/s; one move = one cell, so a step lasts cell size / speed.
        speed_mps: f64 = 10.0,
        /// The speeds an ABS may choose each step, m/s, ascending: each a whole multiple k of
        /// `speed_mps` (a move of k cells along one axis in a step), 0 hovering in place, at most
        /// three moving ones. Empty: `speed_mps` alone, no hover (the paper).
        speeds_mps: Vec<f64> = vec![],
        /// Vertical speed, m/s: a move up or down climbs or descends one level gap at this
        /// speed and hovers for the rest of the step (the gap must be climbed within a step).
        climb_mps: f64 = 10.0,
        /// Start positions [x, y] in m, snapped to their cells; J = number of entries.
        start: Vec<[f64; 2]> = vec![[50.0, 50.0], [2950.0, 50.0]],
        /// Final positions [x, y] in m, one per ABS; reaching it lands the ABS (terminal).
        end: Vec<[f64; 2]> = vec![[2950.0, 2950.0], [50.0, 2950.0]],
        /// Start heights, m, one per ABS, each one of `altitudes_m`; empty: the lowest level.
        start_height_m: Vec<f64> = vec![],
        /// Final heights, m, one per ABS, each one of `altitudes_m`; empty: the lowest level.
        end_height_m: Vec<f64> = vec![],
        /// Transmit power budget of one ABS over all sub-channels, W.
        p_max_w: f64 = 0.2,
        /// Two flying ABSs closer than this collide (F3 = 1), m (3D distance with several levels).
        d_min_m: f64 = 5.0,
        /// Battery of each ABS, J (0: none). Moves that would leave too little energy to reach
        /// the final position by the deadline are masked, so a flight never runs dry.
        battery_j: f64 = 0.0,
    }
}

/// A number or a list of numbers, as a list.
fn one_or_many<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(f64),
        Many(Vec<f64>),
    }
    Ok(match OneOrMany::deserialize(d)? {
        OneOrMany::One(x) => vec![x],
        OneOrMany::Many(v) => v,
    })
}
