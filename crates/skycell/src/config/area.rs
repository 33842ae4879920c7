//! `[area]`: the rectangle flown over and its M x M grid (model 1).

use serde::{Deserialize, Serialize};

section! {
    /// The service area and its grid (docs/model.md 1).
    AreaConfig {
        /// West edge of the area, m.
        x_min: f64 = 0.0,
        /// East edge of the area, m.
        x_max: f64 = 3000.0,
        /// South edge of the area, m.
        y_min: f64 = 0.0,
        /// North edge of the area, m.
        y_max: f64 = 3000.0,
        /// Cells per side M (M x M states); a state's position is its cell centre.
        grid: usize = 30,
        /// Latitude of the point x = 0, y = 0 m, degrees north (WGS 84), for `skycell export`.
        origin_lat_deg: f64 = 0.0,
        /// Longitude of the point x = 0, y = 0 m, degrees east (WGS 84), for `skycell export`.
        origin_lon_deg: f64 = 0.0,
        /// Bearing of the area's y axis, degrees clockwise from true north (0: x east, y north).
        rotation_deg: f64 = 0.0,
    }
}
