//! The experiments: [`compare`] (every planner through one evaluator, on
//! the same fading draws) and [`study`] (learner variants over seeds and
//! budgets, as a percentage of the optimum).

pub mod compare;
pub mod study;
