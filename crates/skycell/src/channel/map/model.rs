//! `[channel] model = "map"`: the registry's entry of the building map
//! (docs/model.md 14), built from its file and checked against the area.

use std::sync::Arc;

use super::{HeightMap, LinkLosses, MapChannel};
use crate::channel::al_hourani::excess_losses;
use crate::channel::models::{BuiltinModel, builtin};
use crate::channel::tr36777::heights_hold;
use crate::channel::{Aerial, AlHourani, Channel};
use crate::config::check::{fmt_pos, positive};
use crate::config::{ChannelConfig, Config};
use crate::error::ConfigError;

/// The `[channel] model` value of a building map.
pub const MODEL_NAME: &str = "map";

/// `[channel] model = "map"`, registered in [`crate::channel::MODELS`].
pub(crate) static MODEL: BuiltinModel = builtin(
    MODEL_NAME,
    "line of sight from a building map",
    &["map", "map_origin_m", "map_pixel_m", "map_losses", "eta_los", "eta_nlos"],
    |c| Ok(Arc::new(MapChannel::new(Arc::new(building_map(c)?), map_losses(c)?))),
);

impl Channel for MapChannel {
    #[inline]
    fn mean_gain(&self, from: [f64; 3], to: [f64; 2]) -> f64 {
        1.0 / self.path_loss([from[0], from[1]], from[2], to)
    }
    fn map(&self) -> Option<&MapChannel> {
        Some(self)
    }
}

/// `[channel] map`: the file read and checked, covering the area (what
/// stands under the ABSs, the users and the GBS is checked with the scenario).
fn building_map(c: &Config) -> Result<HeightMap, ConfigError> {
    let ch = &c.channel;
    let key = "[channel] map";
    if ch.map.is_empty() {
        return Err(ConfigError::invalid(key, "\"\"", "model = \"map\" needs a map file (.npy of building heights)"));
    }
    if !(ch.map_origin_m[0].is_finite() && ch.map_origin_m[1].is_finite()) {
        return Err(ConfigError::invalid("[channel] map_origin_m", fmt_pos(ch.map_origin_m), "must be finite"));
    }
    positive("[channel] map_pixel_m", ch.map_pixel_m)?;
    let bytes = std::fs::read(&ch.map)
        .map_err(|e| ConfigError::invalid(key, format!("{:?}", ch.map), format!("cannot be read: {e}")))?;
    let map = HeightMap::from_npy(&bytes, ch.map_origin_m, ch.map_pixel_m)
        .map_err(|e| ConfigError::invalid(key, format!("{:?}", ch.map), e.to_string()))?;
    let a = &c.area;
    if !map.covers(a.x_min, a.y_min, a.x_max, a.y_max) {
        let far = map.far_corner_m();
        return Err(ConfigError::invalid(
            key,
            format!("{:?}", ch.map),
            format!(
                "covers [{}, {}] x [{}, {}] m, not the area [{}, {}] x [{}, {}] m",
                map.origin_m[0], far[0], map.origin_m[1], far[1], a.x_min, a.x_max, a.y_min, a.y_max
            ),
        ));
    }
    Ok(map)
}

/// `[channel] map_losses`: the excess losses (with `eta_los`, `eta_nlos`)
/// or a TR 36.777 model's pair, whose heights must hold for every ABS level
/// and the GBS (and whose links take no eta: those keys keep their defaults).
fn map_losses(c: &Config) -> Result<LinkLosses, ConfigError> {
    let ch = &c.channel;
    let Some(env) = ch.map_losses.deployment() else {
        excess_losses(ch)?;
        return Ok(LinkLosses::Excess(AlHourani::from(ch)));
    };
    let default = ChannelConfig::default();
    for (key, value, default) in [("eta_los", ch.eta_los, default.eta_los), ("eta_nlos", ch.eta_nlos, default.eta_nlos)]
    {
        if value != default {
            return Err(ConfigError::invalid(
                format!("[channel] {key}"),
                value,
                format!(
                    "is a loss of map_losses = \"excess\", not of the chosen \"{}\" (remove it or keep its default)",
                    ch.map_losses.name()
                ),
            ));
        }
    }
    heights_hold(c, env, &format!("map_losses = \"{}\"", ch.map_losses.name()))?;
    Ok(LinkLosses::Aerial(Aerial::new(env, ch.carrier_hz)))
}
