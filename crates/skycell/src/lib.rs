//! skycell: trajectory design for aerial base stations (ABSs) by distributed
//! Q-learning, with joint power and sub-channel allocation at every step, as
//! in Khamidehi & Sousa, "Reinforcement Learning-Based Trajectory Design for
//! the Aerial Base Stations" (arXiv 1906.09550).
//!
//! The model is specified in MODEL.md (every equation, default and fill-in);
//! the modules mirror it:
//! [`config`] (the keys and defaults) -> [`scenario`] (validated, pre-computed)
//! -> [`channel`] (path loss, eqs. 4-8) -> [`allocation`] (eqs. 15-21) ->
//! [`environment`] (one step: moves, fading, interference, reward) ->
//! [`agent`] (Q-tables) -> [`training`] (episodes, evaluation) -> [`report`]
//! (records, CSV/JSON, figures).
//!
//! ```
//! use skycell::{config::Config, training};
//! let mut cfg = Config::default();
//! cfg.learning.episodes = 20;
//! cfg.eval.flights = 4;
//! let sc = cfg.validate().unwrap();
//! let run = training::train(&sc, &mut training::Silent);
//! assert_eq!(run.records.len(), 20);
//! let (eval, _) = training::evaluate_greedy(&sc, &run.agents, 4);
//! assert_eq!(eval.arrival_rate, 1.0); // deadline mode: every ABS lands by T
//! ```

#![warn(missing_docs)]

pub mod agent;
pub mod allocation;
pub mod channel;
pub mod compare;
pub mod config;
pub mod environment;
pub mod error;
pub mod geometry;
pub mod math;
pub mod planning;
pub mod policy;
pub mod report;
pub mod rng;
pub mod scenario;
pub mod stats;
pub mod study;
pub mod training;

/// The version of this library (written into every summary).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
