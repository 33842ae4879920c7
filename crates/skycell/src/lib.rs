//! skycell: trajectory design for aerial base stations (ABSs) by distributed
//! Q-learning, with joint power and sub-channel allocation at every step, as
//! in Khamidehi & Sousa, "Reinforcement Learning-Based Trajectory Design for
//! the Aerial Base Stations" (arXiv 1906.09550).
//!
//! The model is specified in `docs/model.md` (every equation with the
//! paper's numbers, every default and fill-in); the modules mirror it:
//! [`config`] (the keys and defaults, one file per section) -> [`scenario`]
//! (validated, pre-computed) -> [`channel`] (path loss, eqs. 4-8) ->
//! [`allocation`] (eqs. 15-21) -> [`environment`] (one step: moves, the
//! mask A(s, t), gains, interference, reward) -> [`agent`] (Q-tables and
//! their update rules) -> [`training`] (episodes, evaluation) ->
//! [`planning`] (baselines and the optimum, one file each) ->
//! [`experiments`] (compare, study) -> [`report`] (records, CSV/JSON, figures).
//!
//! Build a scenario, train the paper's learner, fly its greedy policy and a
//! baseline on the same fading draws:
//!
//! ```
//! use skycell::{config::Config, policy::Direct, training};
//! let mut cfg = Config::default();
//! cfg.learning.episodes = 20;
//! let sc = cfg.validate().unwrap(); // every key checked once
//! let run = training::train(&sc, &mut training::Silent);
//! assert_eq!(run.records.len(), 20);
//! let (learned, _) = training::evaluate_greedy(&sc, &run.agents, 4);
//! let (direct, flights) = training::evaluate(&sc, &Direct { grid: sc.grid(), end: sc.end() }, 4);
//! assert_eq!(learned.arrival_rate, 1.0); // deadline mode: every ABS lands by T
//! assert_eq!(flights[0].path[0].last(), Some(&sc.end()[0]));
//! assert!(direct.avg_sum_rate.mean > 0.0);
//! ```

#![warn(missing_docs)]

pub mod agent;
pub mod allocation;
pub mod channel;
pub mod config;
pub mod cpu;
pub mod deep;
pub mod energy;
pub mod environment;
pub mod error;
pub mod experiments;
pub mod export;
pub mod geometry;
pub mod math;
pub mod memory;
pub mod mobility;
pub mod objective;
pub mod planning;
pub mod policy;
pub mod registry;
pub mod report;
pub mod rng;
pub mod scenario;
#[cfg(test)]
mod simd_test;
pub mod stats;
pub mod training;
pub mod trajectory;

/// The version of this library (written into every summary).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
