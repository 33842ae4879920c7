//! Planners: the methods of `skycell compare`, each one file and one line
//! in [`PLANNERS`].
//!
//! A [`Planner`] turns a scenario into a [`Policy`] (and may report on
//! itself); [`crate::experiments::compare`] flies every planner's policy through one
//! evaluator on the same fading draws. The name a planner gives is the one
//! `compare --methods`, `compare.json`, the CLI help and the Python package
//! show; they all read it from [`PLANNERS`].
//!
//! All model-based planners see the channel through one [`Oracle`]: the
//! expected achieved rate of each ABS's users with the ABSs held at given
//! cells, by Monte Carlo over `samples` fading draws (common random numbers:
//! the same draws for every position), each allocated with the configured
//! method and best-response coupling within the step. The planners' fading
//! stream is their own (seed, Planner), so no planner sees the evaluation's
//! draws.
//!
//! **Adding a planner**: write `planning/NAME.rs` with a unit struct that
//! implements [`Planner`] (its [`Role`] says whether `compare` runs it by
//! default and what it is judged as; its `plan` returns a [`Planned`] whose
//! policy is any [`Policy`], often a fixed [`Plan`]), declare the module
//! below and add one line to [`PLANNERS`]. A planner written outside the
//! library is added by one call of [`register`];
//! `crates/skycell/examples/custom_planner.rs` registers one and compares
//! it beside these.

pub mod clairvoyant;
pub mod direct;
pub mod greedy;
pub mod hover;
pub mod mpc;
pub mod optimum;
pub mod ppo;
pub mod qlearning;
pub mod random;
pub mod sca;
pub mod selfish;
pub mod stale;

use std::sync::Arc;

pub use optimum::{Optimum, OptimumInfo, optimum};

use crate::agent::{QTable, Seen};
use crate::channel::fading::FadingRng;
use crate::config::{Arrival, Fading};
use crate::environment::{Environment, FadingSamples, mask};
use crate::geometry::ActionMask;
use crate::policy::Policy;
use crate::registry::{Component, RegisterError, Registry};
use crate::rng::{SimRng, Stream};
use crate::scenario::Scenario;

/// Every planner: the built-in ones in the order of the comparison table,
/// then those [`register`]ed.
pub static PLANNERS: Registry<dyn Planner> = Registry::new(
    "a planner",
    "eval",
    &[
        &direct::DirectPlanner,
        &hover::HoverPlanner,
        &greedy::GreedyPlanner,
        &random::RandomPlanner,
        &qlearning::QLearningPlanner,
        &optimum::OptimumPlanner,
        &stale::StalePlanner,
        &mpc::HOLD,
        &mpc::VELOCITY,
        &mpc::JOINT,
        &clairvoyant::ClairvoyantPlanner,
        &mpc::PERFECT,
        &mpc::JOINT_PERFECT,
        &selfish::SelfishPlanner,
        &sca::ScaPlanner,
        &ppo::IPPO,
        &ppo::MAPPO,
    ],
);

/// A planner is a component: its name, its line, no keys of its own.
impl Component for dyn Planner {
    fn name(&self) -> &'static str {
        Planner::name(self)
    }
    fn about(&self) -> &'static str {
        Planner::about(self)
    }
    fn keys(&self) -> &[(&'static str, &'static str)] {
        &[]
    }
    fn values(&self, _given: &toml::Table) -> Result<Vec<(&'static str, toml::Value)>, crate::error::ConfigError> {
        Ok(Vec::new())
    }
}

/// Registers the planner `planner` written outside the library: from then
/// on [`find`] and [`names`] know it, `compare` runs it by default where
/// its role says so, and the memory estimate counts it. Registering the
/// same planner again is a no-op; another one of the same name is
/// refused, and so is a second planner of a role only one may have
/// ([`Role::single`]).
pub fn register(planner: impl Planner + 'static) -> Result<(), RegisterError> {
    if let Some(part) = planner.role().single() {
        let owner = names_of(planner.role()).find(|&n| n != planner.name());
        if let Some(owner) = owner {
            return Err(RegisterError::Part { component: planner.name(), part, owner });
        }
    }
    PLANNERS.register(move || Box::new(planner), &[])
}

/// The methods `compare` runs when none are named, from their roles
/// ([`Role::by_default`]): the baselines and the learner, and with static
/// users the optimum, with users who move `stale` and `clairvoyant` (whose
/// report holds the upper bound).
pub fn default_names(c: &crate::config::Config) -> Vec<&'static str> {
    let moving = !c.users.stand_still();
    PLANNERS.all().into_iter().filter(|p| p.role().by_default(moving)).map(|p| p.name()).collect()
}

/// The planners of the reference row: with users who move the clairvoyant
/// flight's, else the optimum's (what `skycell score` puts beside a
/// scored method).
pub fn reference_planners(sc: &crate::scenario::Scenario) -> Vec<&'static dyn Planner> {
    let role = if sc.motion.moves() { Role::MovingReference } else { Role::Reference };
    PLANNERS.all().into_iter().filter(|p| p.role() == role).collect()
}

/// The name of the one planner of `role`: the configured learner
/// ([`Role::Learner`]), the reference of static users ([`Role::Reference`])
/// or of users who move ([`Role::MovingReference`]).
///
/// # Panics
/// For a role several planners share (a baseline, an analysis).
pub fn name_of(role: Role) -> &'static str {
    let mut of = names_of(role);
    match (of.next(), of.next()) {
        (Some(name), None) => name,
        _ => panic!("no single planner has the role {role:?}"),
    }
}

/// The names of the planners of `role`, in table order.
pub fn names_of(role: Role) -> impl Iterator<Item = &'static str> {
    PLANNERS.all().into_iter().filter(move |p| p.role() == role).map(|p| p.name())
}

/// What a planner is in a comparison: where it runs by default and what it
/// is judged as. Each planner declares its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A baseline (the suite's "best baseline" is the best of these): run
    /// by default.
    Baseline,
    /// A baseline for users who move: run by default when they move.
    MovingBaseline,
    /// The configured learner: run by default.
    Learner,
    /// The reference of static users, the row the gaps are taken against
    /// (its report is `compare.json`'s `optimum`): run by default with
    /// static users.
    Reference,
    /// The reference of users who move (its report is `compare.json`'s
    /// `clairvoyant`): run by default when they move.
    MovingReference,
    /// An analysis that runs only when named.
    Analysis,
}

impl Role {
    /// Whether a planner of this role runs when `compare` names no methods.
    pub fn by_default(self, moving_users: bool) -> bool {
        match self {
            Role::Baseline | Role::Learner => true,
            Role::Reference => !moving_users,
            Role::MovingBaseline | Role::MovingReference => moving_users,
            Role::Analysis => false,
        }
    }

    /// For a role exactly one planner has ([`name_of`]), what it is.
    pub fn single(self) -> Option<&'static str> {
        match self {
            Role::Learner => Some("the configured learner"),
            Role::Reference => Some("the reference of static users"),
            Role::MovingReference => Some("the reference of users who move"),
            Role::Baseline | Role::MovingBaseline | Role::Analysis => None,
        }
    }
}

/// The names of the planners, in table order.
pub fn names() -> impl Iterator<Item = &'static str> {
    PLANNERS.names().into_iter()
}

/// The planner called `name`.
pub fn find(name: &str) -> Option<&'static dyn Planner> {
    PLANNERS.find(name)
}

/// A method of `skycell compare`: builds the policy to fly.
pub trait Planner: Sync + Send {
    /// The method's name (`compare --methods`, `compare.json`).
    fn name(&self) -> &'static str;
    /// One line on what it does, for the CLI help and the docs.
    fn about(&self) -> &'static str;
    /// What it is in a comparison ([`Role`]).
    fn role(&self) -> Role;
    /// What it needs in memory at its peak, known from the config alone
    /// (what `skycell compare` checks before anything runs); nothing by
    /// default. Planners that build the same tables give the same items,
    /// counted once ([`crate::memory::Estimate::union`]).
    fn memory(&self, c: &crate::config::Config) -> crate::memory::Estimate {
        let _ = c;
        crate::memory::Estimate::default()
    }
    /// Whether the planner applies to the scenario, else why not (checked
    /// by `skycell compare` before anything runs; `plan` may assume it).
    fn applies(&self, sc: &Scenario) -> Result<(), String> {
        let _ = sc;
        Ok(())
    }
    /// Plans for `ctx.sc`. The returned policy may borrow the scenario and
    /// the context's learned tables.
    fn plan<'a>(&self, ctx: &mut Context<'a>) -> Planned<'a>;
}

/// What a planner gets.
pub struct Context<'a> {
    /// The scenario.
    pub sc: &'a Arc<Scenario>,
    /// Expected rates at fixed positions, shared by the planners of one
    /// comparison.
    pub oracle: &'a mut Oracle,
    /// Fading samples per expected rate (`--samples`).
    pub samples: usize,
    /// Trained Q-tables the caller already has (a saved policy, or a
    /// training it ran with a progress bar), with the training's wall time;
    /// `None`: a learner trains itself.
    pub learned: Option<(&'a [QTable], f64)>,
    /// The optimum's flights, when the comparison planned it before this
    /// planner (`selfish` starts from them too).
    pub known_optimum: Option<Plan>,
}

/// A planned method, ready to fly.
pub struct Planned<'a> {
    /// The policy the evaluator flies.
    pub policy: Box<dyn Policy + 'a>,
    /// Time to plan or train, seconds; `None`: the comparison times `plan`.
    pub wall_s: Option<f64>,
    /// The optimum's report on itself (only the optimum gives one).
    pub optimum: Option<OptimumInfo>,
    /// A method that flies off the grid: its positions, flown on every
    /// evaluation flight instead of `policy`.
    pub flown: Option<crate::trajectory::Trajectory>,
    /// The `sca` planner's report on its iterations.
    pub sca: Option<sca::ScaReport>,
}

impl<'a> Planned<'a> {
    /// A policy with nothing more to report.
    pub fn policy(policy: impl Policy + 'a) -> Self {
        Self { policy: Box::new(policy), wall_s: None, optimum: None, flown: None, sca: None }
    }
}

/// Expected rates at fixed positions (see the module docs).
#[derive(Debug, Clone)]
pub struct Oracle {
    env: Environment,
    fades: FadingSamples,
    /// Fading samples per expectation.
    pub samples: usize,
    out: Vec<f64>,
    /// Best-response rounds that hit their cap.
    pub capped: usize,
}

impl Oracle {
    /// An oracle with `samples` fading samples (one if fading is off).
    pub fn new(sc: &Arc<Scenario>, samples: usize) -> Self {
        Self::with_env(sc, samples, Environment::frozen(sc))
    }

    /// An oracle that knows flight `which`'s user paths: its rates at step
    /// t ([`Oracle::sum_rate_at`]) are those of the users' positions then
    /// (the clairvoyant planner's).
    pub fn knowing(sc: &Arc<Scenario>, samples: usize, which: crate::mobility::FlightOf) -> Self {
        let mut env = Environment::for_flight(sc, which);
        env.keep_place_gains();
        Self::with_env(sc, samples, env)
    }

    /// The paths the oracle's rates come from (users who move), to be
    /// replaced by [`Oracle::set_user_paths`].
    pub fn user_paths(&self) -> Option<&crate::mobility::UserPaths> {
        self.env.user_paths()
    }

    /// Replaces the users' paths the rates come from ([`Environment::set_user_paths`]).
    pub fn set_user_paths(&mut self, paths: &crate::mobility::UserPaths) {
        self.env.set_user_paths(paths);
    }

    fn with_env(sc: &Arc<Scenario>, samples: usize, env: Environment) -> Self {
        let len = env.draws_per_step();
        // One arm per fading model: a new model must say here how the
        // planners sample it (no silent all-ones draws).
        let fades = match sc.fading {
            Fading::None => vec![1.0; len],
            Fading::Rayleigh => {
                let mut fades = vec![1.0; len * samples.max(1)];
                FadingRng::for_stream(sc.config.seed, Stream::Planner, &[]).fill_exp1(&mut fades);
                fades
            }
        };
        let samples = fades.len() / len.max(1);
        let fades = env.fading_samples(fades);
        Self { env, fades, samples, out: vec![0.0; sc.num_abs], capped: 0 }
    }

    /// Expected rate of each ABS's users (bits/s/Hz) at `cells`, with the
    /// `landed` ABSs silent.
    pub fn rates(&mut self, cells: &[usize], landed: &[bool]) -> &[f64] {
        self.rates_at(cells, landed, 1)
    }

    /// [`Oracle::rates`] after step `t` (the users where they are then;
    /// static users: the same at every t).
    pub fn rates_at(&mut self, cells: &[usize], landed: &[bool], t: usize) -> &[f64] {
        self.capped += self.env.expected_rates(cells, landed, t, &self.fades, &mut self.out);
        &self.out
    }

    /// Expected total sum-rate with the ABSs at positions `at` off the grid
    /// ([x, y, h] m; [`Environment::expected_rates_at`]) after step `t`.
    pub fn sum_rate_at_positions(&mut self, at: &[[f64; 3]], landed: &[bool], t: usize) -> f64 {
        self.capped += self.env.expected_rates_at(at, landed, t, &self.fades, &mut self.out);
        self.out.iter().sum()
    }

    /// Expected total sum-rate at `cells`.
    pub fn sum_rate(&mut self, cells: &[usize], landed: &[bool]) -> f64 {
        self.rates(cells, landed).iter().sum()
    }

    /// Expected total sum-rate at `cells` after step `t`.
    pub fn sum_rate_at(&mut self, cells: &[usize], landed: &[bool], t: usize) -> f64 {
        self.rates_at(cells, landed, t).iter().sum()
    }
}

/// A fixed joint plan: ABS j visits `paths[j][t]` after step t (from its
/// start at index 0 to its landing).
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Per ABS, the cells from start to landing.
    pub paths: Vec<Vec<usize>>,
    /// The grid side (to turn cells into moves).
    pub grid: crate::geometry::Grid,
}

impl Policy for Plan {
    fn act(&self, j: usize, cell: usize, t: usize, _seen: &Seen, mask: ActionMask, _rng: &mut SimRng) -> usize {
        let path = &self.paths[j];
        match path.get(t).and_then(|&next| self.grid.action_between(cell, next)) {
            Some(a) if mask.contains(a) => a,
            // Off the plan (cannot happen for a plan built on this scenario).
            _ => mask.nth(0),
        }
    }
}

/// One plan per evaluation flight (flight f flies `0[f]`; a flight past
/// the last flies the first plan).
pub(crate) struct PerFlight(pub Vec<Plan>);

impl Policy for PerFlight {
    fn act(&self, j: usize, cell: usize, t: usize, seen: &Seen, mask: ActionMask, rng: &mut SimRng) -> usize {
        self.0[0].act(j, cell, t, seen, mask, rng)
    }

    fn for_flight(&self, f: u64) -> Option<&dyn Policy> {
        self.0.get(f as usize).map(|p| p as &dyn Policy)
    }
}

/// The moves of ABS j from `place` at step t (1..=T) that still land by T
/// (whatever the arrival mode: every planner lands by T), having spent
/// `spent_j` joules (read only with a battery and several levels).
pub(crate) fn landing_mask(sc: &Scenario, j: usize, place: usize, t: usize, spent_j: f64) -> ActionMask {
    mask::allowed(sc, j, place, t, Arrival::Deadline, spent_j)
}

/// Places a flight of ABS j can visit: reachable from its start and able to
/// land by T (and, with one level, by the step its battery pays for).
pub fn feasible_cell(sc: &Scenario, j: usize, place: usize) -> bool {
    if let Some(r) = sc.reach(j) {
        let last = mask::deadline(sc);
        return (0..=last).any(|t| r.at(place, t) && r.to_end(place) <= last - t);
    }
    sc.grid.manhattan(sc.start[j], place) + sc.grid.manhattan(place, sc.end[j]) <= mask::deadline(sc)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_single_planner_of_a_role_is_named_by_it() {
        assert_eq!(name_of(Role::Learner), qlearning::QLearningPlanner.name());
        assert_eq!(name_of(Role::Reference), optimum::OptimumPlanner.name());
        assert_eq!(name_of(Role::MovingReference), clairvoyant::ClairvoyantPlanner.name());
        assert!(std::panic::catch_unwind(|| name_of(Role::Baseline)).is_err());
    }

    #[test]
    fn planners_declare_their_memory_and_the_same_tables_count_once() {
        use crate::memory::{self, Estimate};
        let c = crate::config::Config::default();
        let est = PLANNERS.all().into_iter().fold(Estimate::default(), |e, p| e.union(p.memory(&c)));
        let deep = memory::ppo(&c, "ippo", false).union(memory::ppo(&c, "mappo", true));
        assert_eq!(est, memory::training(&c).union(memory::optimum(&c)).union(deep));
        assert_eq!(find("optimum").unwrap().memory(&c), memory::optimum(&c));
        assert_eq!(find("stale").unwrap().memory(&c), find("clairvoyant").unwrap().memory(&c));
        assert_eq!(find("greedy").unwrap().memory(&c), Estimate::default());
    }

    use super::*;

    #[test]
    fn every_planner_has_one_unique_name_and_is_found_by_it() {
        let all: Vec<&str> = names().collect();
        assert_eq!(
            all,
            [
                "direct",
                "hover",
                "greedy",
                "random",
                "qlearning",
                "optimum",
                "stale",
                "mpc-hold",
                "mpc-velocity",
                "mpc-joint",
                "clairvoyant",
                "mpc-perfect",
                "mpc-joint-perfect",
                "selfish",
                "sca",
                "ippo",
                "mappo"
            ]
        );
        for p in PLANNERS.all() {
            assert_eq!(find(p.name()).unwrap().name(), p.name());
            assert!(!p.about().is_empty());
        }
        assert!(find("nope").is_none());
        // The defaults follow from the roles.
        let mut c = crate::config::Config::default();
        assert_eq!(default_names(&c), ["direct", "hover", "greedy", "random", "qlearning", "optimum"]);
        c.users.mobility = "random-waypoint".into();
        assert_eq!(
            default_names(&c),
            [
                "direct",
                "hover",
                "greedy",
                "random",
                "qlearning",
                "stale",
                "mpc-hold",
                "mpc-velocity",
                "mpc-joint",
                "clairvoyant"
            ]
        );
        assert_eq!(names_of(Role::Baseline).collect::<Vec<_>>(), ["direct", "hover", "greedy", "random"]);
    }
}
