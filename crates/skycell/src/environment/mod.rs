//! One step of the multi-ABS system (docs/model.md 1-3, 5, 7).
//!
//! All ABSs act at once: each flying ABS makes its move, an ABS that reaches
//! its final cell lands at once (terminal: it does not transmit, interferes
//! with no one, is out of the collision test and earns 0), the fading of the
//! step is drawn, every flying ABS allocates its power and sub-channels
//! under the configured interference coupling, and each earns the reward of
//! its users' achieved sum-rate.
//!
//! Fading: one Exp(1) draw per (transmitter, user, sub-channel) and step, for
//! every transmitter (all J ABSs and the GBS) whether it flies or not, laid
//! out `[transmitter][user][subchannel]`. So the draws of step t of a flight
//! are the same whatever the policy (common random numbers across methods).
//!
//! Every buffer is allocated in [`Environment::new`]; [`Environment::step`]
//! allocates nothing.
//!
//! Files by job: this one is the public API ([`Environment`], what a step
//! returns, the planners' expected rates); `state` is the step's state and
//! its stages; `signals` the interference sums; `simd/` every vector kernel,
//! behind one choice of which run (`simd::Kernels`, made when the state is
//! built); [`gains`], [`mask`] and [`reward`] the mean gains, the deadline
//! mask and the reward.

pub mod gains;
pub mod mask;
pub mod reward;
mod signals;
mod simd;
mod state;

use std::sync::Arc;

use crate::agent::Seen;
use crate::allocation::NO_USER;
use crate::channel::fading::FadingRng;
use crate::config::Interference;
use crate::geometry::ActionMask;
use crate::mobility::{FlightOf, UserPaths};
use crate::scenario::Scenario;
pub use gains::{GainSource, StaticUsers};
pub use reward::RewardWeights;
use signals::Signals;
#[cfg(target_arch = "x86_64")]
use simd::{PairKernels, batch8, kernel8};
use state::{State, positions};

pub use state::LAND_M;
pub(crate) use state::{closest_instant, closest2};

/// Whether an ABS at `pos` off the grid is at its final place's centre
/// `end` (both [x, y, h] m), within [`LAND_M`]: there it lands.
#[inline]
pub fn landed_at(pos: [f64; 3], end: [f64; 3]) -> bool {
    state::distance2(pos, end) <= LAND_M * LAND_M
}

/// The sub-channel count the step's loops are also compiled for (the
/// paper's N = 8: one AVX-512 register of f64): loops unroll and bounds
/// checks go. Any other N runs the same body with the width at run time.
pub const FIXED_WIDTH: usize = 8;

/// What one step produced, per ABS (indices 0..J).
#[derive(Debug, Clone, Default)]
pub struct StepOutcome {
    /// The step just made, 1..=T.
    pub t: usize,
    /// Achieved sum-rate of each ABS's users (F1), bits/s/Hz; 0 if landed.
    pub rate: Vec<f64>,
    /// Reward of each ABS; 0 if landed (in this step or before).
    pub reward: Vec<f64>,
    /// Whether each ABS collided in this step (F3).
    pub collided: Vec<bool>,
    /// Whether each ABS moved in this step (it was flying before it).
    pub acted: Vec<bool>,
    /// Whether each ABS has landed (in this step or before): terminal.
    pub landed: Vec<bool>,
    /// The place (cell at its level) of each ABS after the step.
    pub cell: Vec<usize>,
    /// Propulsion energy each ABS spent in the step, J (0 if it did not
    /// move: landed before the step).
    pub energy_j: Vec<f64>,
    /// Propulsion energy each ABS has spent in the flight so far, J.
    pub spent_j: Vec<f64>,
    /// The episode is over: every ABS landed or t = T.
    pub done: bool,
    /// Best-response rounds hit their cap in this step.
    pub best_response_capped: bool,
}

/// The simulator of one flight. Holds its buffers and a shared handle on
/// the scenario (so environments can be built, cloned and moved freely,
/// for example by the Python bindings, without copying the gain table).
#[derive(Debug, Clone)]
pub struct Environment {
    sc: Arc<Scenario>,
    /// Where the step's mean gains come from.
    gains: Arc<dyn GainSource>,
    s: State,
}

/// The fading samples of [`Environment::expected_rates`]: consecutive
/// blocks of [`Environment::draws_per_step`] Exp(1) draws, and, where the
/// environment runs eight samples at once, the first 8 x floor(S / 8)
/// samples again in the lanes' order.
#[derive(Debug, Clone)]
pub struct FadingSamples {
    draws: Vec<f64>,
    lanes: Vec<f64>,
}

impl FadingSamples {
    /// The draws as they are, for the sample-by-sample path only.
    pub fn sample_by_sample(draws: Vec<f64>) -> Self {
        Self { draws, lanes: Vec::new() }
    }
}

impl Environment {
    /// A new environment at the start of a flight, with the scenario's
    /// static users ([`StaticUsers`]).
    pub fn new(sc: &Arc<Scenario>) -> Self {
        Self::with_gains(sc, Arc::new(StaticUsers))
    }

    /// A new environment whose mean gains come from `gains` (with moving
    /// users, from their positions: those of evaluation flight 0 until
    /// [`Environment::begin_flight`]).
    pub fn with_gains(sc: &Arc<Scenario>, gains: Arc<dyn GainSource>) -> Self {
        let mut env = Self { sc: Arc::clone(sc), gains, s: State::new(sc, true) };
        env.begin_flight(FlightOf::Eval(0));
        env
    }

    /// A new environment at the start of flight `which` (with moving users,
    /// that flight's paths, drawn once).
    pub fn for_flight(sc: &Arc<Scenario>, which: FlightOf) -> Self {
        let mut env = Self { sc: Arc::clone(sc), gains: Arc::new(StaticUsers), s: State::new(sc, true) };
        env.begin_flight(which);
        env
    }

    /// A new environment in which the users stand still at their positions
    /// at t = 0 whatever `[users] mobility` says (what a planner that
    /// assumes a static topology sees).
    pub fn frozen(sc: &Arc<Scenario>) -> Self {
        let mut env = Self { sc: Arc::clone(sc), gains: Arc::new(StaticUsers), s: State::new(sc, false) };
        env.reset();
        env
    }

    /// Back to the start of a flight: every ABS at its start cell, the
    /// previous powers an equal split P_max / N.
    pub fn reset(&mut self) {
        let (sc, s) = (&*self.sc, &mut self.s);
        s.t = 0;
        if sc.nearest_each_step {
            s.users_of.clone_from(&sc.users_of);
        }
        s.cell.copy_from_slice(&sc.start);
        s.off_grid = false;
        s.landed.fill(false);
        s.spent_j.fill(0.0);
        s.out.spent_j.fill(0.0);
        s.out.energy_j.fill(0.0);
        let split = sc.p_max_w / sc.subchannels as f64;
        s.prev_power.fill(split);
        s.power.fill(0.0);
        s.user.fill(NO_USER);
        s.out.done = false;
    }

    /// Back to the start of flight `which`: [`Environment::reset`], and
    /// with moving users, that flight's paths (`[users] mobility`, drawn
    /// into the environment's own buffer).
    pub fn begin_flight(&mut self, which: FlightOf) {
        let (sc, s) = (&*self.sc, &mut self.s);
        if let Some(p) = &mut s.paths {
            // With redraw = "never" every flight has the same paths: drawn once.
            if !(s.paths_drawn && sc.motion.redraw == crate::config::Redraw::Never) {
                sc.motion.fill(which, &sc.users, p);
                s.paths_drawn = true;
                if let Some(kept) = &mut s.place_gains {
                    kept.clear();
                }
            }
        }
        self.reset();
    }

    /// The users' positions after step `t` of this flight (the scenario's
    /// with static users).
    pub fn user_positions(&self, t: usize) -> &[[f64; 2]] {
        positions(&self.s.paths, &self.sc, t)
    }

    /// This flight's user paths (`None`: static users).
    pub fn user_paths(&self) -> Option<&UserPaths> {
        self.s.paths.as_ref()
    }

    /// Replaces this flight's user paths with `paths` (users who move: a
    /// predicted future, say); the mean gains of every later step and
    /// expected rate come from them. Allocates nothing.
    ///
    /// # Panics
    /// With static users, or `paths` of another size.
    pub fn set_user_paths(&mut self, paths: &UserPaths) {
        let p = self.s.paths.as_mut().expect("users who move");
        assert_eq!((p.users, p.steps), (paths.users, paths.steps), "paths of this scenario's size");
        p.xy.copy_from_slice(&paths.xy);
        self.s.paths_drawn = true;
        if let Some(kept) = &mut self.s.place_gains {
            kept.clear();
        }
    }

    /// Keeps the moving users' gains of every place asked at a step until
    /// the next step is asked (for many expected rates at one step, as a
    /// planner's table needs; the same bits). Nothing changes with static
    /// users, whose gains are a table already.
    pub fn keep_place_gains(&mut self) {
        if self.s.paths.is_some() {
            self.s.place_gains = Some(gains::PlaceGains::new(&self.sc));
        }
    }

    /// The users of ABS j in the last step.
    pub fn users_of(&self, j: usize) -> &[usize] {
        &self.s.users_of[j]
    }

    /// What ABS j observes now: its cell's centre, the users' positions
    /// after the steps done, and the users it served in the last step (at
    /// t = 0, the scenario's association). Allocates nothing.
    pub fn seen(&self, j: usize) -> Seen<'_> {
        let g = &self.sc.grid;
        Seen {
            at: g.centre(self.s.cell[j]),
            half: [0.5 * g.dx, 0.5 * g.dy],
            users: self.user_positions(self.s.t),
            served: &self.s.users_of[j],
        }
    }

    /// The scenario.
    pub fn scenario(&self) -> &Arc<Scenario> {
        &self.sc
    }

    /// Steps done so far.
    pub fn t(&self) -> usize {
        self.s.t
    }

    /// Current cell of each ABS.
    pub fn cells(&self) -> &[usize] {
        &self.s.cell
    }

    /// Whether each ABS has landed.
    pub fn landed(&self) -> &[bool] {
        &self.s.landed
    }

    /// Powers of the last step, `[j * N + n]`, watts.
    pub fn powers(&self) -> &[f64] {
        &self.s.power
    }

    /// Served users of the last step, `[j * N + n]` (global index or
    /// [`NO_USER`]).
    pub fn served_users(&self) -> &[u32] {
        &self.s.user
    }

    /// The SINR (linear) of each sub-channel of ABS j in the last step, at
    /// its served user with this step's gains and every flying ABS's powers;
    /// 0 where the sub-channel carries no power or the ABS has landed. The
    /// step's F1 of ABS j is the sum over them of log2(1 + SINR). For
    /// replays and inspection: off the hot path.
    pub fn sinrs(&self, j: usize) -> Vec<f64> {
        let (sc, s) = (&*self.sc, &self.s);
        let (n, kk) = (sc.subchannels, sc.users.len());
        (0..n)
            .map(|ch| {
                let (p, k) = (s.power[j * n + ch], s.user[j * n + ch]);
                if s.landed[j] || k == NO_USER || p <= 0.0 {
                    return 0.0;
                }
                let k = k as usize;
                p * s.gain[(j * kk + k) * n + ch]
                    / Signals::new(sc, &s.gain, &s.power, &s.landed).interference(j, k, ch)
            })
            .collect()
    }

    /// What the last step produced (that [`Environment::step`] returned).
    pub fn last_outcome(&self) -> &StepOutcome {
        &self.s.out
    }

    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        self.s.out.done
    }

    /// Allocation solver calls since construction.
    pub fn alloc_calls(&self) -> u64 {
        self.s.alloc_calls
    }

    /// ABS moves since construction (one per flying ABS per step).
    pub fn abs_steps(&self) -> u64 {
        self.s.abs_steps
    }

    /// Propulsion energy each ABS has spent in this flight so far, J (0
    /// after a reset).
    pub fn spent_j(&self) -> &[f64] {
        &self.s.spent_j
    }

    /// A(s, t) of ABS j for its next move (docs/model.md 2); empty once landed.
    #[inline]
    pub fn mask(&self, j: usize) -> ActionMask {
        if self.s.landed[j] {
            return ActionMask::NONE;
        }
        mask::allowed(&self.sc, j, self.s.cell[j], self.s.t + 1, self.sc.arrival, self.s.spent_j[j])
    }

    /// Makes one step. `actions[j]` is the action index of ABS j (ignored
    /// for landed ABSs); it must be in `mask(j)`. Allocates nothing.
    pub fn step(&mut self, actions: &[usize], fading_rng: &mut FadingRng) -> &StepOutcome {
        #[cfg(debug_assertions)]
        for j in 0..self.sc.num_abs {
            debug_assert!(
                self.s.landed[j] || self.mask(j).contains(actions[j]),
                "illegal action {} of ABS {j}",
                actions[j]
            );
        }
        // 1. Moves and landings.
        self.s.make_moves(&self.sc, actions);
        self.rest_of_step(fading_rng)
    }

    /// Makes one step off the grid: every flying ABS flies straight to its
    /// position `at[j]` = [x, y, h] m (ignored for landed ABSs), and lands
    /// if that is its final place's centre (within 1 mm); the gains come from
    /// the channel at those positions (the scenario's table where a
    /// position is a place's centre), the energy from the distance flown
    /// ([`crate::energy::of_segment`]), the collision test from the whole
    /// step's straight flights, the distance term from the position; the
    /// fading draws are the same as [`Environment::step`]'s. The caller
    /// keeps the speed limit ([`crate::trajectory`] checks files). Allocates
    /// nothing.
    pub fn step_to(&mut self, at: &[[f64; 3]], fading_rng: &mut FadingRng) -> &StepOutcome {
        self.s.fly_to(&self.sc, at);
        self.rest_of_step(fading_rng)
    }

    /// Each ABS's position, [x, y, h] m: off the grid where
    /// [`Environment::step_to`] flew it, else its place's centre.
    pub fn position(&self, j: usize) -> [f64; 3] {
        if self.s.off_grid { self.s.at[j] } else { self.sc.grid.position(self.s.cell[j]) }
    }

    /// The step after the moves: fading, allocation, rates and rewards.
    #[inline]
    fn rest_of_step(&mut self, fading_rng: &mut FadingRng) -> &StepOutcome {
        let (sc, s) = (&*self.sc, &mut self.s);
        s.t += 1;
        // 2. Fading and gains (and who serves whom).
        s.mean_gains(sc, &*self.gains, s.t);
        s.draw_gains(sc, fading_rng);
        // 3. Allocation under the interference coupling.
        s.out.best_response_capped = false;
        #[cfg(target_arch = "x86_64")]
        {
            s.pair_valid = false;
        }
        match sc.interference {
            Interference::Previous => {
                #[cfg(target_arch = "x86_64")]
                match s.pair_kernels(sc) {
                    // SAFETY: pair_kernels checked the CPU features and N = 8.
                    Some(PairKernels::Avx512) => unsafe { s.allocate_pair_avx512(sc) },
                    // SAFETY: as above.
                    Some(PairKernels::Avx2) => unsafe { s.allocate_pair_avx2(sc) },
                    None => s.allocate_each(sc),
                }
                #[cfg(not(target_arch = "x86_64"))]
                s.allocate_each(sc);
            }
            Interference::BestResponse => s.best_response(sc),
        }
        // 4. Achieved rates, collisions, rewards; 5. powers carried over.
        s.score(sc);
        s.carry_powers(sc);
        s.out.t = s.t;
        s.out.done = s.t >= sc.steps || s.landed.iter().all(|&l| l);
        &s.out
    }

    /// Number of fading draws of one step: (J + GBS) x K x N.
    pub fn draws_per_step(&self) -> usize {
        self.sc.transmitter_rows() * self.sc.subchannels
    }

    /// `draws` (consecutive samples of [`Environment::draws_per_step`]
    /// draws) as this environment's [`Environment::expected_rates`] reads
    /// them.
    pub fn fading_samples(&self, draws: Vec<f64>) -> FadingSamples {
        #[cfg(target_arch = "x86_64")]
        if self.s.kernels.batches(&self.sc) {
            let lanes = batch8::to_lanes(&draws, self.sc.transmitter_rows(), self.sc.users.len());
            return FadingSamples { draws, lanes };
        }
        FadingSamples::sample_by_sample(draws)
    }

    /// The expected achieved rate of each ABS's users (bits/s/Hz) with the
    /// ABSs held at `cells` (those with `landed[j]` silent), averaged over
    /// the fading samples `fades` (from [`Environment::fading_samples`]; with
    /// `fading = "none"` one block of ones). The mean gains are those of step
    /// `t`. Each sample is allocated with best-response coupling from an
    /// equal split. Writes `out[j]`; returns the samples whose rounds hit
    /// the cap. With N = 8, the exact solver and AVX-512, eight samples run
    /// at once (one per register lane, same bits); the environment's powers
    /// are then not those of the last sample.
    pub fn expected_rates(
        &mut self,
        cells: &[usize],
        landed: &[bool],
        t: usize,
        fades: &FadingSamples,
        out: &mut [f64],
    ) -> usize {
        self.s.off_grid = false;
        self.s.cell.copy_from_slice(cells);
        self.expected_rates_now(landed, t, fades, out)
    }

    /// [`Environment::expected_rates`] with the ABSs at the positions `at`
    /// ([x, y, h] m, off the grid; the mean gains as in
    /// [`Environment::step_to`]).
    pub fn expected_rates_at(
        &mut self,
        at: &[[f64; 3]],
        landed: &[bool],
        t: usize,
        fades: &FadingSamples,
        out: &mut [f64],
    ) -> usize {
        self.s.off_grid = true;
        self.s.at.copy_from_slice(at);
        self.expected_rates_now(landed, t, fades, out)
    }

    /// The expected rates with the ABSs where the state holds them.
    fn expected_rates_now(&mut self, landed: &[bool], t: usize, fades: &FadingSamples, out: &mut [f64]) -> usize {
        let len = self.draws_per_step();
        let (sc, s) = (&*self.sc, &mut self.s);
        s.landed.copy_from_slice(landed);
        s.mean_gains(sc, &*self.gains, t);
        out.fill(0.0);
        let mut capped = 0;
        let samples = fades.draws.len() / len.max(1);
        let mut done = 0;
        #[cfg(target_arch = "x86_64")]
        if s.kernels.batches(sc) && !fades.lanes.is_empty() && batch8::applies(sc, landed) {
            let mut b = s.batch.take().unwrap_or_else(|| batch8::Batch8::new(sc));
            let block = len * batch8::LANES;
            let mut lane_rate = [[0.0f64; batch8::LANES]; kernel8::MAX_OTHERS + 1];
            for draws in fades.lanes.chunks_exact(block) {
                let blk =
                    batch8::Block { sc, draws, row_scale: &s.row_scale, landed: &s.landed, users_of: &s.users_of };
                // SAFETY: batches run only with AVX-512F, AVX-512VL and AVX2
                // (Kernels::batches), `applies` holds, the buffers are this
                // scenario's.
                let lock = unsafe { batch8::converge8(&mut b, blk) };
                s.alloc_calls += lock.allocs;
                let flying = (0..sc.num_abs).filter(|&j| !landed[j]);
                for (r, j) in lane_rate.iter_mut().zip(flying) {
                    // SAFETY: as above.
                    *r = unsafe { batch8::achieved_rate(&b, sc, landed, j) };
                }
                // The lanes still iterating: sample by sample from where they are.
                let mut rest = lock.active;
                while rest != 0 {
                    let l = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    let sample = done + l;
                    s.scaled_draws(sc, &fades.draws[sample * len..(sample + 1) * len]);
                    for j in 0..sc.num_abs {
                        let row = j * sc.subchannels..(j + 1) * sc.subchannels;
                        batch8::lane_state(&b, j, l, &mut s.power[row.clone()], &mut s.user[row]);
                    }
                    s.best_response_rounds(sc, sc.br_max_rounds - lock.rounds);
                    capped += usize::from(s.out.best_response_capped);
                    let flying = (0..sc.num_abs).filter(|&j| !landed[j]);
                    for (r, j) in lane_rate.iter_mut().zip(flying) {
                        r[l] = s.achieved_rate(sc, j);
                    }
                }
                // The samples' rates in sample order.
                let flying = (0..sc.num_abs).filter(|&j| !landed[j]);
                for (r, j) in lane_rate.iter().zip(flying) {
                    for &v in r {
                        out[j] += v;
                    }
                }
                done += batch8::LANES;
            }
            s.batch = Some(b);
        }
        let split = sc.p_max_w / sc.subchannels as f64;
        for sample in fades.draws[done * len..].chunks_exact(len) {
            s.scaled_draws(sc, sample);
            s.prev_power.fill(split);
            s.best_response(sc);
            capped += usize::from(s.out.best_response_capped);
            for j in 0..sc.num_abs {
                if !s.landed[j] {
                    out[j] += s.achieved_rate(sc, j);
                }
            }
        }
        out.iter_mut().for_each(|r| *r /= samples.max(1) as f64);
        capped
    }
}

#[cfg(test)]
mod tests;
