//! `selfish`: the ABSs' selfish equilibrium. From the fly-hover-fly plan
//! (and, when the comparison planned the optimum first, from the optimum's
//! flights too), each ABS in turn takes the flight that maximises its
//! **own** users' expected sum-rate against the others' flights, until none
//! changes: a joint flight that no ABS can improve for its own users alone.
//! Of the equilibria reached the one with the higher total is kept. Learners
//! that each maximise their own reward (the paper's F1 is the ABS's own
//! users' rate) can settle at such a point, so its total, as a share of the
//! optimum, is what the game itself costs, whatever the learner: a ceiling
//! for them where it is the only equilibrium they reach.

use super::hover::hover_plan;
use super::optimum::selfish_equilibrium;
use super::{Context, Planned, Planner, Role};

/// The `selfish` method of `skycell compare`.
#[derive(Debug, Clone, Copy, Default)]
pub struct SelfishPlanner;

impl Planner for SelfishPlanner {
    fn name(&self) -> &'static str {
        "selfish"
    }

    fn about(&self) -> &'static str {
        "a selfish equilibrium found by best response: each ABS in turn takes the best flight for its own users, until none changes (from fly-hover-fly and the optimum; one equilibrium, not a ceiling)"
    }

    fn role(&self) -> Role {
        Role::Analysis
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let start = std::time::Instant::now();
        let (from, _) = hover_plan(ctx.sc, ctx.oracle);
        let mut eq = selfish_equilibrium(ctx.sc, ctx.samples, from);
        if let Some(opt) = ctx.known_optimum.take() {
            let other = selfish_equilibrium(ctx.sc, ctx.samples, opt);
            if other.value > eq.value {
                eq = other;
            }
        }
        Planned {
            policy: Box::new(eq.plan),
            wall_s: Some(start.elapsed().as_secs_f64()),
            optimum: None,
            flown: None,
            sca: None,
        }
    }
}
