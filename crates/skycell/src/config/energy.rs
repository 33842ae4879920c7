//! `[energy]`: the energy model (one of [`crate::energy::MODELS`]) and the
//! keys of the built-in one, the rotary-wing propulsion power of Zeng, Xu
//! and Zhang, "Energy minimization for wireless communication with
//! rotary-wing UAV", IEEE TWC 18(4), 2019, eq. (12), with that paper's
//! Table I values (docs/model.md 12).

use serde::{Deserialize, Serialize};

section! {
    /// Propulsion energy: the energy model, and the rotary-wing power of Zeng, Xu and Zhang 2019 eq. (12) and Table I (docs/model.md 12).
    EnergyConfig {
        /// The energy model: "rotary-wing" (Zeng, Xu and Zhang 2019, eq. (12), with the keys below).
        model: String = "rotary-wing".to_string(),
        /// Aircraft weight W, N.
        weight_n: f64 = 20.0,
        /// Air density rho, kg/m^3.
        air_density_kg_m3: f64 = 1.225,
        /// Rotor radius R, m.
        rotor_radius_m: f64 = 0.4,
        /// Rotor disc area A, m^2.
        rotor_area_m2: f64 = 0.503,
        /// Blade angular velocity Omega, rad/s.
        blade_speed_rad_s: f64 = 300.0,
        /// Tip speed of the rotor blade U_tip, m/s.
        tip_speed_mps: f64 = 120.0,
        /// Rotor solidity s.
        rotor_solidity: f64 = 0.05,
        /// Fuselage drag ratio d0.
        fuselage_drag_ratio: f64 = 0.6,
        /// Incremental correction factor to induced power k.
        induced_correction: f64 = 0.1,
        /// Profile drag coefficient delta.
        profile_drag: f64 = 0.012,
    }
    rest
    /// The own keys of the energy models registered from outside the library.
    models: ModelKeys
}

/// The own `[energy]` keys of the energy models registered from outside
/// the library, as given (each model reads its own, with its defaults).
pub type ModelKeys = crate::registry::OwnKeys<crate::energy::Models>;

impl EnergyConfig {
    /// Sets a registered model's key `key`, as `[energy] key = value`
    /// would.
    pub fn set(&mut self, key: &str, value: impl Into<toml::Value>) {
        self.models.0.insert(key.to_string(), value.into());
    }
}
