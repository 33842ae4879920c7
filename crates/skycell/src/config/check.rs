//! Checks of one value, named by its key: what every section and every
//! component ([`crate::registry`]) uses, so that an error reads the same
//! wherever the key lives (`[channel] eta_los -1: must be > 0`).

use crate::error::ConfigError;

/// A finite number.
pub fn finite(key: &str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() { Ok(v) } else { Err(ConfigError::invalid(key, v, "must be a finite number")) }
}

/// A finite number > 0.
pub fn positive(key: &str, v: f64) -> Result<f64, ConfigError> {
    finite(key, v)?;
    if v > 0.0 { Ok(v) } else { Err(ConfigError::invalid(key, v, "must be > 0")) }
}

/// A finite number >= 0.
pub fn non_negative(key: &str, v: f64) -> Result<f64, ConfigError> {
    finite(key, v)?;
    if v >= 0.0 { Ok(v) } else { Err(ConfigError::invalid(key, v, "must be >= 0")) }
}

/// A number in [0, 1], or (0, 1] when `open_low`.
pub fn in_unit(key: &str, v: f64, open_low: bool) -> Result<f64, ConfigError> {
    finite(key, v)?;
    let ok = if open_low { v > 0.0 && v <= 1.0 } else { (0.0..=1.0).contains(&v) };
    let rule = if open_low { "must be in (0, 1]" } else { "must be in [0, 1]" };
    if ok { Ok(v) } else { Err(ConfigError::invalid(key, v, rule)) }
}

/// A finite value in [lo, hi] (keeps every SINR inside f64's range).
pub fn in_range(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, ConfigError> {
    finite(key, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(ConfigError::invalid(key, v, format!("must be in [{lo}, {hi}] {unit}")))
    }
}

/// A position as a config file writes it.
pub fn fmt_pos(p: [f64; 2]) -> String {
    format!("[{}, {}]", p[0], p[1])
}
