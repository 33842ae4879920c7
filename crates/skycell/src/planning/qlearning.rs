//! `qlearning`: the configured learner (`[learning]`, the paper's by
//! default), trained with the config's budget unless the caller brings
//! trained tables, then flown greedily.

use super::{Context, Planned, Planner, Role};
use crate::agent::{QTable, Seen, StateSpace};
use crate::geometry::ActionMask;
use crate::policy::{Greedy, Policy};
use crate::rng::SimRng;
use crate::training::{self, Silent};

/// The `qlearning` method.
#[derive(Debug, Clone, Copy, Default)]
pub struct QLearningPlanner;

/// The greedy policy of tables the planner trained itself.
struct Trained {
    tables: Vec<QTable>,
    states: StateSpace,
}

impl Policy for Trained {
    fn act(&self, j: usize, cell: usize, t: usize, seen: &Seen, mask: ActionMask, rng: &mut SimRng) -> usize {
        Greedy { tables: &self.tables, states: self.states }.act(j, cell, t, seen, mask, rng)
    }
}

impl Planner for QLearningPlanner {
    fn name(&self) -> &'static str {
        "qlearning"
    }

    fn about(&self) -> &'static str {
        "the configured [learning] learner (the paper's by default), trained, then flown greedily"
    }

    fn role(&self) -> Role {
        Role::Learner
    }

    /// The training's tables (a learner that trains itself).
    fn memory(&self, c: &crate::config::Config) -> crate::memory::Estimate {
        crate::memory::training(c)
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let states = ctx.sc.states();
        match ctx.learned {
            Some((tables, wall_s)) => Planned { wall_s: Some(wall_s), ..Planned::policy(Greedy { tables, states }) },
            None => {
                let run = training::train(ctx.sc, &mut Silent);
                Planned { wall_s: Some(run.wall_s), ..Planned::policy(Trained { tables: run.agents, states }) }
            }
        }
    }
}
