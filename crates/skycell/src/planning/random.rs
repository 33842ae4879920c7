//! `random`: uniformly random allowed moves (a floor for every method).

use super::{Context, Planned, Planner, Role};
use crate::agent::Seen;
use crate::geometry::ActionMask;
use crate::policy::Policy;
use crate::rng::{SimRng, below};

/// Uniformly random allowed moves, from the ABS's own stream.
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomMoves;

impl Policy for RandomMoves {
    fn act(&self, _j: usize, _cell: usize, _t: usize, _seen: &Seen, mask: ActionMask, rng: &mut SimRng) -> usize {
        mask.nth(below(rng, mask.count()) as usize)
    }
}

/// The `random` method.
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomPlanner;

impl Planner for RandomPlanner {
    fn name(&self) -> &'static str {
        "random"
    }

    fn about(&self) -> &'static str {
        "uniformly random allowed moves"
    }

    fn role(&self) -> Role {
        Role::Baseline
    }

    fn plan<'a>(&self, _ctx: &mut Context<'a>) -> Planned<'a> {
        Planned { wall_s: Some(0.0), ..Planned::policy(RandomMoves) }
    }
}
