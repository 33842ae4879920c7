//! `stale`: the optimum planned once on the users' positions at t = 0 as if
//! they stood still, then flown among users who move: what a planner that
//! assumes a static topology achieves. With static users it is the
//! optimum's plan.

use super::optimum::optimum;
use super::{Context, Planned, Planner, Role};

/// The `stale` method of `skycell compare`.
#[derive(Debug, Clone, Copy, Default)]
pub struct StalePlanner;

impl Planner for StalePlanner {
    fn name(&self) -> &'static str {
        "stale"
    }

    fn about(&self) -> &'static str {
        "the optimum planned on the users' positions at t = 0 as if they stood still"
    }

    fn role(&self) -> Role {
        Role::MovingBaseline
    }

    /// The optimum's DP, on the positions at t = 0.
    fn memory(&self, c: &crate::config::Config) -> crate::memory::Estimate {
        crate::memory::optimum(c)
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let start = std::time::Instant::now();
        // The planners' oracle is frozen at t = 0, whatever the mobility.
        let opt = optimum(ctx.sc, ctx.samples);
        Planned {
            policy: Box::new(opt.plan),
            wall_s: Some(start.elapsed().as_secs_f64()),
            optimum: None,
            flown: None,
            sca: None,
        }
    }
}
