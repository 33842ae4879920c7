//! `skycell channel`: the link budget as CSV.

use anyhow::anyhow;

use crate::cli::ChannelArgs;
use crate::setup::load;
use crate::{Failure, input};

pub fn channel(a: ChannelArgs) -> Result<(), Failure> {
    let (cfg, _) = load(&a.config, &[])?;
    let sc = cfg.validate().map_err(input)?;
    let h = a.altitude_m.unwrap_or(sc.grid.heights_m[0]);
    if !(h.is_finite() && h > 0.0) {
        return Err(input(anyhow!("`--altitude-m` is {h}; must be finite and > 0")));
    }
    if !(a.max_distance_m.is_finite() && a.max_distance_m >= 0.0 && a.max_distance_m <= 1e7) {
        return Err(input(anyhow!("`--max-distance-m` is {}; must be in 0..=1e7", a.max_distance_m)));
    }
    if !(a.step_m.is_finite() && a.step_m > 0.0) || a.max_distance_m / a.step_m > 1e7 {
        return Err(input(anyhow!("`--step-m` is {}; must be > 0 and give at most 1e7 rows", a.step_m)));
    }
    let mut w = csv::Writer::from_writer(std::io::stdout().lock());
    let rows = (a.max_distance_m / a.step_m + 1e-9).floor() as usize;
    for i in 0..=rows {
        w.serialize(sc.channel.budget(h, i as f64 * a.step_m))?;
    }
    w.flush()?;
    Ok(())
}
