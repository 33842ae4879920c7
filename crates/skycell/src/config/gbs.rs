//! `[gbs]`: a ground base station, always on, on every sub-channel (model 4,
//! fill-in).

use serde::{Deserialize, Serialize};

section! {
    /// Ground base station (docs/model.md 4, fill-in).
    GbsConfig {
        /// A ground base station interfering on every sub-channel.
        enabled: bool = true,
        /// GBS position [x, y], m.
        position: [f64; 2] = [1500.0, 1500.0],
        /// GBS antenna height, m.
        height_m: f64 = 30.0,
        /// GBS power per sub-channel, W.
        power_w: f64 = 0.025,
    }
}
