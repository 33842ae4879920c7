//! `clairvoyant`: a planner that knows every user's path in the flight
//! (users who move): the best-response DP over
//! (cell, t) of the optimum, each ABS in turn optimal against the others'
//! paths, on time-indexed expected rates (the users where they are at each
//! step). Its report carries the upper bound with time-indexed rates
//! (every ABS alone in the sky), so a comparison shows how far any method
//! is from what knowing the topology allows.
//!
//! With `[users] redraw = "episode"` every evaluation flight has paths of
//! its own: the planner plans each of the `[eval] flights` flights on its
//! paths (one DP per flight: set `--samples` and `--flights` with that in
//! mind), flies flight f's plan in flight f, and reports the means over the
//! flights of the plans' own values and of the per-flight bounds (a mean of
//! bounds bounds the mean).

use super::optimum::best_response::best_response_dp_with;
use super::optimum::{OptimumInfo, upper_bound_timed};
use super::{Context, Oracle, PerFlight, Planned, Planner, Role};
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
        "knows every user's path: best-response DP over (cell, t) on time-indexed rates (one per flight with redraw = \"episode\")"
    }

    fn role(&self) -> Role {
        Role::MovingReference
    }

    /// Its tables are smaller than the joint DP's: that estimate bounds them.
    fn memory(&self, c: &crate::config::Config) -> crate::memory::Estimate {
        crate::memory::optimum(c)
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        let sc = ctx.sc;
        let start = std::time::Instant::now();
        let samples = ctx.samples;
        let flights: Vec<u64> = if sc.config.users.redraw == Redraw::Never {
            vec![0]
        } else {
            (0..sc.config.eval.flights as u64).collect()
        };
        // Each flight's plan; the last flight's DP also gives the report's
        // other figures (samples, rounds, states).
        let mut plans = Vec::with_capacity(flights.len());
        let (mut value, mut bound) = (0.0, 0.0);
        let mut last = None;
        for &f in &flights {
            let make = || Oracle::knowing(sc, samples, FlightOf::Eval(f));
            let mut opt = best_response_dp_with(sc, &make);
            opt.upper_bound = upper_bound_timed(sc, &make);
            value += opt.value / flights.len() as f64;
            bound += opt.upper_bound / flights.len() as f64;
            if let Some(prev) = last.replace(opt) {
                plans.push(prev.plan);
            }
        }
        let mut opt: super::Optimum = last.expect("at least one flight");
        (opt.value, opt.upper_bound) = (value, bound);
        let wall_s = start.elapsed().as_secs_f64();
        let mut info = OptimumInfo::of(sc, &opt, wall_s);
        info.note = if flights.len() == 1 {
            format!(
                "clairvoyant best-response DP over (cell, t) on the users' known paths, {} fading samples; upper bound: every ABS alone in the sky with time-indexed rates",
                opt.samples
            )
        } else {
            format!(
                "clairvoyant best-response DP over (cell, t), one per evaluation flight on its own users' paths ({} flights, {} fading samples); value and upper bound are means over the flights",
                flights.len(),
                opt.samples
            )
        };
        if flights.len() == 1 {
            return Planned {
                policy: Box::new(opt.plan),
                wall_s: Some(wall_s),
                optimum: Some(info),
                flown: None,
                sca: None,
            };
        }
        plans.push(opt.plan);
        info.paths = Vec::new();
        Planned {
            policy: Box::new(PerFlight(plans)),
            wall_s: Some(wall_s),
            optimum: Some(info),
            flown: None,
            sca: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn with_new_paths_every_flight_each_flight_flies_its_own_plan() {
        let mut c = crate::config::tiny();
        c.users.mobility = "random-waypoint".into();
        c.users.speed_min_mps = 4.0;
        c.users.speed_max_mps = 8.0;
        c.users.redraw = Redraw::Episode;
        c.eval.flights = 3;
        let sc = c.validate().unwrap();
        let mut oracle = Oracle::new(&sc, 2);
        let mut ctx = Context { sc: &sc, oracle: &mut oracle, samples: 2, learned: None, known_optimum: None };
        let planned = ClairvoyantPlanner.plan(&mut ctx);
        let info = planned.optimum.unwrap();
        assert!(info.expected_avg_sum_rate <= info.upper_bound.unwrap() * (1.0 + 1e-12));
        let paths: Vec<_> = (0..3).map(|f| crate::training::fly(&sc, planned.policy.as_ref(), f).path).collect();
        for (f, p) in paths.iter().enumerate() {
            assert!(planned.policy.for_flight(f as u64).is_some(), "a plan per flight");
            // Every flight lands by T on its own plan.
            assert!(p.iter().zip(&sc.end).all(|(path, e)| path.last() == Some(e)));
        }
        // The users move differently in each flight, and so do the plans.
        assert!(paths[0] != paths[1] || paths[1] != paths[2], "{paths:?}");
        assert!(planned.policy.for_flight(3).is_none());
    }
}
