//! `clairvoyant`: a planner that knows every user's path in the flight
//! (users who move, `[users] redraw = "never"`): the best-response DP over
//! (cell, t) of the optimum, each ABS in turn optimal against the others'
//! paths, on time-indexed expected rates (the users where they are at each
//! step). Its report carries the upper bound with time-indexed rates
//! (every ABS alone in the sky), so a comparison shows how far any method
//! is from what knowing the topology allows.

use super::optimum::best_response::best_response_dp_with;
use super::optimum::{OptimumInfo, upper_bound_timed};
use super::{Context, Oracle, Planned, Planner};
use crate::config::Redraw;
use crate::mobility::FlightOf;

/// The `clairvoyant` method of `skycell compare`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ClairvoyantPlanner;

impl Planner for ClairvoyantPlanner {
    fn name(&self) -> &'static str {
        "clairvoyant"
    }

    fn about(&self) -> &'static str {
        "knows every user's path (redraw = \"never\"): best-response DP over (cell, t) on time-indexed rates"
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let sc = ctx.sc;
        assert!(
            sc.config.users.redraw == Redraw::Never,
            "clairvoyant plans one flight's known paths: it needs [users] redraw = \"never\""
        );
        let start = std::time::Instant::now();
        let samples = ctx.samples;
        let make = || Oracle::knowing(sc, samples, FlightOf::Eval(0));
        let mut opt = best_response_dp_with(sc, &make);
        opt.upper_bound = upper_bound_timed(sc, &make);
        let wall_s = start.elapsed().as_secs_f64();
        let mut info = OptimumInfo::of(sc, &opt, wall_s);
        info.note = format!(
            "clairvoyant best-response DP over (cell, t) on the users' known paths, {} fading samples; upper bound: every ABS alone in the sky with time-indexed rates",
            opt.samples
        );
        Planned { policy: Box::new(opt.plan), wall_s: Some(wall_s), optimum: Some(info) }
    }
}
