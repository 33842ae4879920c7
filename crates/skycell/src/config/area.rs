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
    }
}
