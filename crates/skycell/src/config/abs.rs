//! `[abs]`: the aerial base stations (model 1). J is the length of `start`
//! and `end`.

use serde::{Deserialize, Serialize};

section! {
    /// The aerial base stations (docs/model.md 1).
    AbsConfig {
        /// Flight altitude of every ABS, m.
        altitude_m: f64 = 100.0,
        /// Speed, m/s; one move = one cell, so a step lasts cell size / speed.
        speed_mps: f64 = 10.0,
        /// Start positions [x, y] in m, snapped to their cells; J = number of entries.
        start: Vec<[f64; 2]> = vec![[50.0, 50.0], [2950.0, 50.0]],
        /// Final positions [x, y] in m, one per ABS; reaching it lands the ABS (terminal).
        end: Vec<[f64; 2]> = vec![[2950.0, 2950.0], [50.0, 2950.0]],
        /// Transmit power budget of one ABS over all sub-channels, W.
        p_max_w: f64 = 0.2,
        /// Two flying ABSs closer than this collide (F3 = 1), m.
        d_min_m: f64 = 5.0,
    }
}
