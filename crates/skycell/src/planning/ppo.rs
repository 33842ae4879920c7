//! `ippo` and `mappo`: the deep multi-agent learners ([`crate::deep`]),
//! trained on the scenario with the `[eval] ppo_*` keys, then flown
//! greedily (each ABS's most likely legal move). Built with the `deep`
//! feature; without it they refuse by name.

use super::{Context, Planned, Planner, Role};
use crate::scenario::Scenario;

/// A PPO learner: IPPO (`centralised: false`) or MAPPO.
#[derive(Debug, Clone, Copy)]
pub struct PpoPlanner {
    centralised: bool,
}

/// `ippo`: each ABS's critic sees what its actor sees.
pub const IPPO: PpoPlanner = PpoPlanner { centralised: false };
/// `mappo`: a centralised critic.
pub const MAPPO: PpoPlanner = PpoPlanner { centralised: true };

impl Planner for PpoPlanner {
    fn name(&self) -> &'static str {
        if self.centralised { "mappo" } else { "ippo" }
    }

    fn about(&self) -> &'static str {
        if self.centralised {
            "MAPPO: one actor shared by the ABSs and a centralised critic, PPO on candle ([eval] ppo_*), flown greedily"
        } else {
            "IPPO: one actor shared by the ABSs, each critic on its ABS's own observation, PPO on candle ([eval] ppo_*), flown greedily"
        }
    }

    fn role(&self) -> Role {
        Role::Analysis
    }

    fn memory(&self, c: &crate::config::Config) -> crate::memory::Estimate {
        crate::memory::ppo(c, self.name(), self.centralised)
    }

    fn applies(&self, _sc: &Scenario) -> Result<(), String> {
        if !cfg!(feature = "deep") {
            return Err(format!(
                "skycell was built without the deep learners: build it with `--features deep` to run {}",
                self.name()
            ));
        }
        Ok(())
    }

    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a> {
        flown(self, ctx)
    }
}

#[cfg(feature = "deep")]
fn flown<'a>(p: &PpoPlanner, ctx: &mut Context<'a>) -> Planned<'a> {
    use crate::channel::fading::FadingRng;
    use crate::environment::Environment;
    use crate::mobility::FlightOf;
    use crate::rng::Stream;
    let sc = ctx.sc;
    let settings = crate::deep::ppo::Settings::of(sc, p.centralised);
    let (actor, trained) =
        crate::deep::ppo::train(sc, settings, &mut |_, _| {}).unwrap_or_else(|e| panic!("{}: {e}", p.name()));
    // Every evaluation flight in lockstep, with the evaluator's streams:
    // the plans flown again by the evaluator take the same moves.
    let flights = sc.config.eval.flights;
    let mut envs: Vec<Environment> =
        (0..flights).map(|f| Environment::for_flight(sc, FlightOf::Eval(f as u64))).collect();
    let mut fading: Vec<FadingRng> =
        (0..flights).map(|f| FadingRng::for_stream(sc.config.seed, Stream::EvalFading, &[f as u64])).collect();
    let mut paths: Vec<Vec<Vec<usize>>> = (0..flights).map(|_| sc.start.iter().map(|&c| vec![c]).collect()).collect();
    let mut actions = vec![vec![0usize; sc.num_abs]; flights];
    while envs.iter().any(|e| !e.done()) {
        let live: Vec<usize> = (0..flights).filter(|&f| !envs[f].done()).collect();
        let refs: Vec<&Environment> = live.iter().map(|&f| &envs[f]).collect();
        let mut acts: Vec<Vec<usize>> = live.iter().map(|&f| actions[f].clone()).collect();
        actor.act(&refs, &mut acts).unwrap_or_else(|e| panic!("{}: {e}", p.name()));
        for (k, &f) in live.iter().enumerate() {
            actions[f].clone_from(&acts[k]);
            let out = envs[f].step(&actions[f], &mut fading[f]);
            for j in 0..sc.num_abs {
                if out.acted[j] {
                    paths[f][j].push(out.cell[j]);
                }
            }
        }
    }
    let plans = paths.into_iter().map(|paths| super::Plan { paths, grid: sc.grid.clone() }).collect();
    Planned { wall_s: Some(trained.wall_s), ..Planned::policy(super::PerFlight(plans)) }
}

#[cfg(not(feature = "deep"))]
fn flown<'a>(p: &PpoPlanner, _ctx: &mut Context<'a>) -> Planned<'a> {
    unreachable!("{} applies only with the deep feature", p.name())
}

#[cfg(all(test, feature = "deep"))]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn small() -> Arc<Scenario> {
        let mut c = crate::config::tiny();
        c.eval.flights = 8;
        c.eval.ppo_env_steps = 40_960;
        c.eval.ppo_envs = 16;
        c.eval.ppo_rollout = 64;
        c.eval.ppo_hidden = 32;
        c.eval.ppo_lr = 1e-3;
        c.validate().unwrap()
    }

    fn row_of(sc: &Arc<Scenario>, p: &PpoPlanner) -> crate::experiments::compare::MethodRow {
        let mut oracle = crate::planning::Oracle::new(sc, 8);
        let mut ctx = Context { sc, oracle: &mut oracle, samples: 8, learned: None, known_optimum: None };
        let planned = p.plan(&mut ctx);
        crate::experiments::compare::row(sc, p.name(), planned.policy.as_ref(), sc.config.eval.flights, 0.0)
    }

    #[test]
    fn ippo_and_mappo_land_learn_and_repeat_from_their_seed() {
        let sc = small();
        let opt = crate::planning::optimum(&sc, 8);
        let best = crate::experiments::compare::row(&sc, "optimum", &opt.plan, 8, 0.0);
        let direct = crate::policy::Direct { grid: &sc.grid, end: &sc.end };
        let direct = crate::experiments::compare::row(&sc, "direct", &direct, 8, 0.0);
        for p in [IPPO, MAPPO] {
            let a = row_of(&sc, &p);
            assert_eq!(a.arrival_rate, 1.0, "{}", p.name());
            let share = a.avg_sum_rate.mean / best.avg_sum_rate.mean;
            assert!(a.avg_sum_rate.mean > direct.avg_sum_rate.mean && share > 0.9, "{}: {share}", p.name());
            let b = row_of(&sc, &p);
            assert_eq!(a.per_flight, b.per_flight, "{} repeats", p.name());
        }
    }
}
