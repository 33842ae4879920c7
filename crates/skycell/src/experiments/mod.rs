//! The experiments: [`compare`] (every planner through one evaluator, on
//! the same fading draws) and [`study`] (learner variants over seeds and
//! budgets, as a percentage of the optimum) and [`suite`] (learners over a
//! suite of layouts, each against its own optimum and baselines).

pub mod compare;
pub mod flights;
pub mod leaderboard;
pub mod score;
pub mod study;
pub mod suite;
