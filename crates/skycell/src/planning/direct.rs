//! `direct`: fly a shortest staircase path to the final cell and land.

use super::{Context, Planned, Planner, Role};
use crate::policy::Direct;

/// The `direct` method: [`Direct`] for every ABS.
#[derive(Debug, Clone, Copy, Default)]
pub struct DirectPlanner;

impl Planner for DirectPlanner {
    fn name(&self) -> &'static str {
        "direct"
    }

    fn about(&self) -> &'static str {
        "a shortest staircase path to the final cell"
    }

    fn role(&self) -> Role {
        Role::Baseline
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let sc: &'a crate::scenario::Scenario = ctx.sc;
        Planned { wall_s: Some(0.0), ..Planned::policy(Direct { grid: &sc.grid, end: &sc.end }) }
    }
}
