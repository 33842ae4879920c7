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

#[cfg(target_arch = "x86_64")]
mod batch8;
pub mod gains;
#[cfg(target_arch = "x86_64")]
mod kernel8;
#[cfg(target_arch = "x86_64")]
mod kernel8_avx2;
pub mod mask;
pub mod reward;

use std::sync::Arc;

use crate::allocation::{NO_USER, Problem, Scratch, width};
use crate::channel::fading::FadingRng;
use crate::config::{Fading, Interference, RateOf};
use crate::geometry::{Action, ActionMask};
use crate::mobility::{FlightOf, UserPaths};
use crate::scenario::Scenario;
pub use gains::{GainSource, StaticUsers};
pub use reward::RewardWeights;

/// The sub-channel count the step's loops are also compiled for (the
/// paper's N = 8: one AVX-512 register of f64): loops unroll and bounds
/// checks go. Any other N runs the same body with the width at run time.
pub const FIXED_WIDTH: usize = 8;

/// The one width dispatch: calls `$self.$method::<FIXED_WIDTH>(..)` when
/// `$fixed`, else the generic `::<0>` instantiation (see [`width`]).
macro_rules! by_width {
    ($fixed:expr, $self:ident . $method:ident ( $($arg:expr),* )) => {
        if $fixed { $self.$method::<FIXED_WIDTH>($($arg),*) } else { $self.$method::<0>($($arg),*) }
    };
}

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

/// The mutable state and buffers of an [`Environment`], apart from the
/// scenario so the step can read the one while it writes the other.
#[derive(Debug, Clone)]
struct State {
    weights: RewardWeights,
    /// Steps done so far (0 after reset).
    t: usize,
    cell: Vec<usize>,
    landed: Vec<bool>,
    /// Propulsion energy each ABS has spent in this flight, J.
    spent_j: Vec<f64>,
    /// Power of ABS j on sub-channel n in this step: `power[j * N + n]`.
    power: Vec<f64>,
    /// Powers of the previous step (equal split before the first).
    prev_power: Vec<f64>,
    /// Served user (global index) of ABS j on sub-channel n, or NO_USER.
    user: Vec<u32>,
    /// Fading draws, then gains: `gain[(tx * K + k) * N + n]`, tx = J for the GBS.
    gain: Vec<f64>,
    /// Mean gain of each (transmitter, user) row of `gain` for this step.
    row_scale: Vec<f64>,
    /// Normalised gains of one ABS's users, `h[u * N + n]`.
    h: Vec<f64>,
    /// One ABS's local assignment (user index within its own list).
    local_user: Vec<u32>,
    /// One ABS's candidate powers (best response).
    trial_power: Vec<f64>,
    scratch: Scratch,
    /// SINRs of one ABS's served sub-channels.
    sinr: Vec<f64>,
    /// Scratch for their logarithms.
    ln_buf: Vec<f64>,
    /// With `rate_of = "difference"`: the rate each ABS's interference took
    /// from the other ABSs' users in the step (bits/s/Hz).
    harm: Vec<f64>,
    out: StepOutcome,
    /// Whether N = [`FIXED_WIDTH`]: the step runs the loops compiled for it.
    fixed_width: bool,
    /// Whether the CPU has AVX-512F and AVX2: the fixed-width loops then
    /// run in functions compiled for them.
    avx512: bool,
    /// Whether the CPU has AVX2: without AVX-512, the two-ABS step then
    /// runs the AVX2 pair kernels.
    avx2: bool,
    /// Moving users: this flight's positions at every step (then the mean
    /// gains come from them, not from the gain source).
    paths: Option<UserPaths>,
    /// Whether `paths` holds a flight's paths yet.
    paths_drawn: bool,
    /// With [`Environment::keep_place_gains`]: the moving users' gains of
    /// each place at the last step asked.
    place_gains: Option<gains::PlaceGains>,
    /// The users of each ABS (the scenario's, re-assigned at every step
    /// with association = "nearest"; capacity K each).
    users_of: Vec<Vec<usize>>,
    /// Allocation solver calls since construction.
    alloc_calls: u64,
    /// ABS moves since construction (one per flying ABS per step).
    abs_steps: u64,
    /// Whether [`Environment::expected_rates`] can run eight samples at
    /// once (N = 8, the exact solver, AVX-512).
    batches: bool,
    /// Their buffers, made at the first call.
    #[cfg(target_arch = "x86_64")]
    batch: Option<batch8::Batch8>,
    /// The pair kernels' winners of this step, and whether the pair
    /// allocation took them (`pair_valid`): the achieved rates then read
    /// their rows.
    #[cfg(target_arch = "x86_64")]
    pair: kernel8::PairWinners,
    #[cfg(target_arch = "x86_64")]
    pair_valid: bool,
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
        let (sc, s) = (&*self.sc, &mut self.s);
        // 1. Moves and landings.
        s.make_moves(sc, actions);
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
        if self.s.batches {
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
        let len = self.draws_per_step();
        let (sc, s) = (&*self.sc, &mut self.s);
        s.cell.copy_from_slice(cells);
        s.landed.copy_from_slice(landed);
        s.mean_gains(sc, &*self.gains, t);
        out.fill(0.0);
        let mut capped = 0;
        let samples = fades.draws.len() / len.max(1);
        let mut done = 0;
        #[cfg(target_arch = "x86_64")]
        if s.batches && !fades.lanes.is_empty() && batch8::applies(sc, landed) {
            let mut b = s.batch.take().unwrap_or_else(|| batch8::Batch8::new(sc));
            let block = len * batch8::LANES;
            let mut lane_rate = [[0.0f64; batch8::LANES]; kernel8::MAX_OTHERS + 1];
            for draws in fades.lanes.chunks_exact(block) {
                let blk =
                    batch8::Block { sc, draws, row_scale: &s.row_scale, landed: &s.landed, users_of: &s.users_of };
                // SAFETY: batches run only with AVX-512F, AVX-512VL and AVX2
                // (State::new), `applies` holds, the buffers are this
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

impl State {
    /// Buffers sized for the scenario; with `moving` (and users who move)
    /// a buffer for a flight's user paths.
    fn new(sc: &Scenario, moving: bool) -> Self {
        let j = sc.num_abs;
        let k = sc.users.len();
        let n = sc.subchannels;
        let kmax = if sc.nearest_each_step { k } else { sc.users_of.iter().map(Vec::len).max().unwrap_or(0) };
        let mut users_of = sc.users_of.clone();
        users_of.iter_mut().for_each(|u| u.reserve(k - u.len()));
        Self {
            weights: RewardWeights::from(&sc.config.reward),
            t: 0,
            cell: sc.start.clone(),
            landed: vec![false; j],
            spent_j: vec![0.0; j],
            power: vec![0.0; j * n],
            prev_power: vec![0.0; j * n],
            user: vec![NO_USER; j * n],
            gain: vec![0.0; (j + 1) * k * n],
            row_scale: vec![0.0; (j + 1) * k],
            h: vec![0.0; kmax * n],
            local_user: vec![NO_USER; n],
            trial_power: vec![0.0; n],
            scratch: Scratch::new(n),
            sinr: vec![0.0; n],
            ln_buf: vec![0.0; n],
            harm: vec![0.0; j],
            out: StepOutcome {
                t: 0,
                rate: vec![0.0; j],
                reward: vec![0.0; j],
                collided: vec![false; j],
                acted: vec![false; j],
                landed: vec![false; j],
                cell: sc.start.clone(),
                energy_j: vec![0.0; j],
                spent_j: vec![0.0; j],
                done: false,
                best_response_capped: false,
            },
            fixed_width: n == FIXED_WIDTH,
            avx512: has_avx512(),
            avx2: has_avx2(),
            paths: (moving && sc.motion.moves()).then(|| UserPaths::new(k, sc.steps)),
            paths_drawn: false,
            place_gains: None,
            users_of,
            alloc_calls: 0,
            abs_steps: 0,
            batches: cfg!(target_arch = "x86_64")
                && n == FIXED_WIDTH
                && has_avx512()
                && matches!(sc.solver, crate::allocation::Solver::Exact),
            #[cfg(target_arch = "x86_64")]
            batch: None,
            #[cfg(target_arch = "x86_64")]
            pair: Default::default(),
            #[cfg(target_arch = "x86_64")]
            pair_valid: false,
        }
    }

    /// The mean gain of every (transmitter, user) row for step `t` into
    /// `row_scale`: from this flight's user positions when users move, else
    /// from `gains`; then, with association = "nearest", each user to the
    /// nearest flying ABS.
    #[inline]
    fn mean_gains(&mut self, sc: &Scenario, gains: &dyn GainSource, t: usize) {
        let rows = sc.transmitter_rows();
        match &self.paths {
            Some(p) => match &mut self.place_gains {
                Some(kept) => kept.fill(sc, p.at(t), t, &self.cell, &mut self.row_scale[..rows]),
                None => gains::fill_moving(sc, p.at(t), &self.cell, &mut self.row_scale[..rows]),
            },
            None => gains.fill(sc, &self.cell, t, &mut self.row_scale[..rows]),
        }
        if sc.nearest_each_step && !self.landed.iter().all(|&l| l) {
            let pos = positions(&self.paths, sc, t);
            self.users_of.iter_mut().for_each(Vec::clear);
            for (k, &u) in pos.iter().enumerate() {
                let centres = self.cell.iter().map(|&c| sc.grid.centre(c));
                let nearest = crate::mobility::nearest_flying(u, centres, &self.landed);
                if let Some(j) = nearest {
                    self.users_of[j].push(k);
                }
            }
        }
    }

    /// Every flying ABS makes its move; one that reaches its final cell
    /// lands at once.
    #[inline]
    fn make_moves(&mut self, sc: &Scenario, actions: &[usize]) {
        for j in 0..sc.num_abs {
            self.out.acted[j] = !self.landed[j];
            if self.landed[j] {
                self.out.energy_j[j] = 0.0;
                continue;
            }
            self.abs_steps += 1;
            let next = sc.grid.step(self.cell[j], Action::from_index(actions[j])).unwrap_or(self.cell[j]);
            let e = sc.energy.of_move(&sc.grid, self.cell[j], actions[j]);
            self.out.energy_j[j] = e;
            self.spent_j[j] += e;
            self.out.spent_j[j] = self.spent_j[j];
            self.cell[j] = next;
            if next == sc.end[j] {
                self.landed[j] = true;
            }
        }
    }

    /// Fills `gain` with fading x mean gain (`row_scale`) for every
    /// transmitter.
    #[inline]
    fn draw_gains(&mut self, sc: &Scenario, rng: &mut FadingRng) {
        let rows = sc.transmitter_rows();
        let len = rows * sc.subchannels;
        match sc.fading {
            // The mean gains multiplied in as the draws are made.
            Fading::Rayleigh => rng.fill_exp1_scaled(&mut self.gain[..len], sc.subchannels, &self.row_scale[..rows]),
            Fading::None => {
                self.gain[..len].fill(1.0);
                self.scale_rows(sc);
            }
        }
    }

    /// `gain` <- the fading draws `draws` times each row's mean gain (the
    /// products of [`State::scale_rows`] in one pass).
    #[inline]
    fn scaled_draws(&mut self, sc: &Scenario, draws: &[f64]) {
        let n = sc.subchannels;
        let rows = sc.transmitter_rows();
        let gain = self.gain[..rows * n].chunks_exact_mut(n);
        for ((dst, src), &m) in gain.zip(draws.chunks_exact(n)).zip(&self.row_scale[..rows]) {
            for (g, &d) in dst.iter_mut().zip(src) {
                *g = d * m;
            }
        }
    }

    /// Multiplies each row of N fading draws in `gain` by its mean gain.
    #[inline]
    fn scale_rows(&mut self, sc: &Scenario) {
        let n = sc.subchannels;
        let rows = sc.transmitter_rows();
        for (chunk, &m) in self.gain[..rows * n].chunks_exact_mut(n).zip(&self.row_scale[..rows]) {
            chunk.iter_mut().for_each(|g| *g *= m);
        }
    }

    /// Achieved rates (F1), collisions (F3) and rewards of every ABS.
    #[inline]
    fn score(&mut self, sc: &Scenario) {
        // AVX2's rates need this step's rows (the pair allocation's).
        #[cfg(target_arch = "x86_64")]
        let pair = self.pair_kernels(sc).filter(|&k| k == PairKernels::Avx512 || self.pair_valid);
        #[cfg(not(target_arch = "x86_64"))]
        let pair: Option<()> = None;
        #[cfg(target_arch = "x86_64")]
        if let Some(kernels) = pair {
            let st = Signals::new(sc, &self.gain, &self.power, &self.landed);
            // SAFETY: pair_kernels checked the CPU features and N = 8; the
            // rows are this step's (pair_valid).
            let [r0, r1] = unsafe {
                match kernels {
                    PairKernels::Avx512 if self.pair_valid => {
                        kernel8::achieved_rates8_rows(st, &self.pair.rows, &self.user)
                    }
                    PairKernels::Avx512 => kernel8::achieved_rates8_pair(st, &self.user),
                    PairKernels::Avx2 => kernel8_avx2::achieved_rates8_rows(st, &self.pair, &self.user),
                }
            };
            self.out.rate[0] = r0;
            self.out.rate[1] = r1;
        }
        let pair = pair.is_some();
        for j in 0..sc.num_abs {
            let flying = !self.landed[j];
            if !pair {
                self.out.rate[j] = if flying { self.achieved_rate(sc, j) } else { 0.0 };
            }
            self.out.collided[j] = flying && self.collides(sc, j);
        }
        let harm = if self.weights.rate_of == RateOf::Difference {
            self.harms(sc);
            Some(&self.harm[..])
        } else {
            None
        };
        for j in 0..sc.num_abs {
            self.out.reward[j] = if self.landed[j] {
                0.0
            } else {
                let d2 = sc.distance2(self.cell[j], sc.end[j]);
                self.weights.reward(self.weights.f1(&self.out.rate, harm, j), d2, self.out.collided[j])
                    - self.weights.beta_energy * self.out.energy_j[j] * 1e-3
            };
            self.out.landed[j] = self.landed[j];
            self.out.cell[j] = self.cell[j];
        }
    }

    /// `harm[j]`: the rate ABS j's interference took from the other flying
    /// ABSs' users in the step, sum over o of (o's achieved rate with j
    /// silent and o's powers and users as they are) - (its achieved rate);
    /// 0 for a landed ABS. Needs `out.rate`. The achieved-rate kernels
    /// leave landed ABSs out of every interference, so j is marked landed
    /// for those calls (and only for them).
    fn harms(&mut self, sc: &Scenario) {
        for j in 0..sc.num_abs {
            self.harm[j] = 0.0;
            if self.landed[j] {
                continue;
            }
            self.landed[j] = true;
            for o in 0..sc.num_abs {
                if !self.landed[o] {
                    self.harm[j] += self.achieved_rate(sc, o) - self.out.rate[o];
                }
            }
            self.landed[j] = false;
        }
    }

    /// This step's powers become the previous ones (a landed ABS's are 0).
    #[inline]
    fn carry_powers(&mut self, sc: &Scenario) {
        let n = sc.subchannels;
        for j in 0..sc.num_abs {
            let row = j * n..(j + 1) * n;
            if self.landed[j] {
                self.power[row.clone()].fill(0.0);
                self.user[row.clone()].fill(NO_USER);
            }
            self.prev_power[row.clone()].copy_from_slice(&self.power[row]);
        }
    }

    /// Allocates ABS j against the other ABSs' previous powers
    /// (`against_previous`) or current ones; writes `power` and `user` of j.
    /// Returns the largest change of j's powers.
    fn allocate(&mut self, sc: &Scenario, j: usize, against_previous: bool) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if self.fixed_width && self.avx512 {
            // SAFETY: the CPU has AVX-512F and AVX2 (detected in State::new).
            return unsafe { self.allocate_avx512(sc, j, against_previous) };
        }
        by_width!(self.fixed_width, self.allocate_w(sc, j, against_previous))
    }

    /// [`State::allocate_w`] for N = [`FIXED_WIDTH`] compiled with AVX-512F:
    /// a row of 8 sub-channels is one register. The same operations in the
    /// same order (no fused multiply-add: Rust never contracts), so the
    /// same bits as the portable build.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2")]
    fn allocate_avx512(&mut self, sc: &Scenario, j: usize, against_previous: bool) -> f64 {
        if !matches!(sc.solver, crate::allocation::Solver::Exact) {
            return self.allocate_w::<FIXED_WIDTH>(sc, j, against_previous);
        }
        let power = if against_previous { &self.prev_power } else { &self.power };
        let st = Signals::new(sc, &self.gain, power, &self.landed);
        let mine = &self.users_of[j];
        let best = &mut self.scratch.best;
        best.resize(FIXED_WIDTH, 0.0);
        // SAFETY: AVX-512F and AVX2 were detected (State::new); the users
        // of j are users of the scenario; `gain` and `power` are sized for it.
        if !unsafe { kernel8::best_users8(st, j, mine, best, &mut self.local_user) } {
            // A near-tie (or values out of the certified range): every row divided.
            return self.allocate_w::<FIXED_WIDTH>(sc, j, against_previous);
        }
        self.alloc_calls += 1;
        let row = j * FIXED_WIDTH..(j + 1) * FIXED_WIDTH;
        // SAFETY: as above; N = 8 and the local users index `mine`.
        unsafe {
            crate::allocation::exact::fill_best8_avx512(best, sc.p_max_w, &mut self.trial_power, &mut self.local_user);
            kernel8::take_trial8(
                &self.trial_power,
                &self.local_user,
                mine,
                &mut self.power[row.clone()],
                &mut self.user[row],
            )
        }
    }

    /// Each flying ABS allocates against the others' previous powers.
    fn allocate_each(&mut self, sc: &Scenario) {
        for j in 0..sc.num_abs {
            if !self.landed[j] {
                self.allocate(sc, j, true);
            }
        }
    }

    /// Which pair kernels the step's two ABSs (both flying, N = 8, the
    /// exact solver) run, if any: two independent allocations, and two
    /// achieved rates, in one instruction stream the CPU can overlap;
    /// AVX-512's where the CPU has it, else AVX2's.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    fn pair_kernels(&self, sc: &Scenario) -> Option<PairKernels> {
        let pair = self.fixed_width
            && sc.num_abs == 2
            && !self.landed[0]
            && !self.landed[1]
            && matches!(sc.solver, crate::allocation::Solver::Exact);
        if !pair {
            None
        } else if self.avx512 {
            Some(PairKernels::Avx512)
        } else {
            self.avx2.then_some(PairKernels::Avx2)
        }
    }

    /// [`State::allocate_each`] for two flying ABSs with the N = 8 kernels:
    /// one loop for both best-user searches, then the two water-fillings
    /// side by side (same bits: each is [`State::allocate_avx512`]'s).
    ///
    /// # Safety
    /// [`State::pair_kernels`] holds.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx2")]
    unsafe fn allocate_pair_avx512(&mut self, sc: &Scenario) {
        let st = pair_step(sc, &self.users_of, &self.prev_power);
        // SAFETY (all kernel calls): the features hold (the caller's
        // contract), N = 8, the users are the scenario's.
        if !unsafe { kernel8::search_pair(&self.gain, &st, &mut self.pair) } {
            // A near-tie in either: one after the other, as before.
            return self.allocate_each(sc);
        }
        self.pair_valid = true;
        self.alloc_calls += 2;
        let kernel8::PairWinners { best: [best0, best1], who: [mut who0, mut who1], .. } = self.pair;
        let (mut p0, mut p1) = ([0.0f64; 8], [0.0f64; 8]);
        unsafe {
            crate::allocation::exact::fill_best8_avx512(&best0, sc.p_max_w, &mut p0, &mut who0);
            crate::allocation::exact::fill_best8_avx512(&best1, sc.p_max_w, &mut p1, &mut who1);
            let (pw0, pw1) = self.power.split_at_mut(FIXED_WIDTH);
            let (u0, u1) = self.user.split_at_mut(FIXED_WIDTH);
            kernel8::take_trial8(&p0, &who0, &self.users_of[0], pw0, u0);
            kernel8::take_trial8(&p1, &who1, &self.users_of[1], pw1, u1);
        }
    }

    /// [`State::allocate_pair_avx512`] with the AVX2 kernels: one loop for
    /// both best-user searches (exact quotients: no near-tie to refuse),
    /// then the two water-fillings; the portable step's bits.
    ///
    /// # Safety
    /// [`State::pair_kernels`] holds and the CPU has AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn allocate_pair_avx2(&mut self, sc: &Scenario) {
        let st = pair_step(sc, &self.users_of, &self.prev_power);
        // SAFETY (all kernel calls): the CPU has AVX2 (the caller's
        // contract), N = 8, the users are the scenario's.
        unsafe { kernel8_avx2::search_pair(&self.gain, &st, &mut self.pair) };
        self.pair_valid = true;
        self.alloc_calls += 2;
        for j in 0..2 {
            let (mut p, mut who) = ([0.0f64; 8], self.pair.who[j]);
            unsafe { crate::allocation::exact::fill_best8_avx2(&self.pair.best[j], sc.p_max_w, &mut p, &mut who) };
            let row = j * FIXED_WIDTH..(j + 1) * FIXED_WIDTH;
            self.power[row.clone()].copy_from_slice(&p);
            let mine = &self.users_of[j];
            for (u, &lu) in self.user[row].iter_mut().zip(&who) {
                *u = global_user(lu, mine);
            }
        }
    }

    /// [`State::allocate`] with N fixed at compile time when `W > 0` (see
    /// [`width`]).
    #[inline(always)]
    fn allocate_w<const W: usize>(&mut self, sc: &Scenario, j: usize, against_previous: bool) -> f64 {
        let n = width::<W>(sc.subchannels);
        let kk = sc.users.len();
        let mine = &self.users_of[j];
        let powers: &[f64] = if against_previous { &self.prev_power } else { &self.power };
        for (u, &k) in mine.iter().enumerate() {
            let row = &mut self.h[u * n..(u + 1) * n];
            interference_row::<W>(sc, &self.landed, &self.gain, j, k, powers, row);
            let own = &self.gain[(j * kk + k) * n..(j * kk + k + 1) * n];
            // own / (interference + noise), a register at a time where the
            // CPU has AVX-512 (IEEE division: the same quotients as one by one).
            #[cfg(target_arch = "x86_64")]
            if W == 8 && self.avx512 {
                // SAFETY: AVX-512F was detected (State::new); both rows hold 8 values.
                unsafe { crate::math::simd::div8_avx512(own, row) };
                continue;
            }
            for (r, &o) in row.iter_mut().zip(own) {
                *r = o / *r;
            }
        }
        self.alloc_calls += 1;
        let h = &self.h[..mine.len() * n];
        let problem = Problem { h, k: mine.len(), n, p_max: sc.p_max_w };
        #[cfg(target_arch = "x86_64")]
        let fast = W == 8 && self.avx512 && matches!(sc.solver, crate::allocation::Solver::Exact);
        #[cfg(not(target_arch = "x86_64"))]
        let fast = false;
        if fast {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: AVX-512F was detected (State::new) and N = 8.
            unsafe {
                crate::allocation::exact::exact_powers8_avx512(
                    problem,
                    &mut self.trial_power,
                    &mut self.local_user,
                    &mut self.scratch,
                )
            };
        } else {
            sc.solver.solve_powers_w::<W>(problem, &mut self.trial_power, &mut self.local_user, &mut self.scratch);
        }
        let mut delta = 0.0f64;
        for s in 0..n {
            let p = self.trial_power[s];
            delta = delta.max((p - self.power[j * n + s]).abs());
            self.power[j * n + s] = p;
            self.user[j * n + s] = global_user(self.local_user[s], mine);
        }
        delta
    }

    /// Best-response coupling: start from the previous powers and let the
    /// flying ABSs re-allocate in turns until no power moves by more than the
    /// tolerance, or the round cap.
    fn best_response(&mut self, sc: &Scenario) {
        let n = sc.subchannels;
        for j in 0..sc.num_abs {
            let row = j * n..(j + 1) * n;
            if self.landed[j] {
                self.power[row].fill(0.0);
            } else {
                let (dst, src) = (&mut self.power[row.clone()], &self.prev_power[row]);
                dst.copy_from_slice(src);
            }
        }
        self.best_response_rounds(sc, sc.br_max_rounds);
    }

    /// At most `rounds` best-response rounds from the current powers.
    fn best_response_rounds(&mut self, sc: &Scenario, rounds: usize) {
        let mut converged = false;
        for _ in 0..rounds {
            let mut delta = 0.0f64;
            for j in 0..sc.num_abs {
                if !self.landed[j] {
                    delta = delta.max(self.allocate(sc, j, false));
                }
            }
            if delta <= sc.br_tolerance_w {
                converged = true;
                break;
            }
        }
        self.out.best_response_capped = !converged;
    }

    /// F1 of ABS j: the achieved sum-rate of its users with this step's
    /// powers of every flying ABS, bits/s/Hz.
    #[inline]
    fn achieved_rate(&mut self, sc: &Scenario, j: usize) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if self.fixed_width && self.avx512 {
            // SAFETY: the CPU has AVX-512F and AVX2 (detected in State::new).
            return unsafe { self.achieved_rate_avx512(sc, j) };
        }
        by_width!(self.fixed_width, self.achieved_rate_w(sc, j))
    }

    /// [`State::achieved_rate_w`] for N = [`FIXED_WIDTH`] compiled with
    /// AVX-512F (same bits, see [`State::allocate_avx512`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2")]
    fn achieved_rate_avx512(&mut self, sc: &Scenario, j: usize) -> f64 {
        // SAFETY: AVX-512F and AVX2 were detected (State::new); the served
        // users are users of the scenario.
        unsafe { kernel8::achieved_rate8(Signals::new(sc, &self.gain, &self.power, &self.landed), j, &self.user) }
    }

    /// [`State::achieved_rate`] with N fixed at compile time when `W > 0`
    /// (see [`width`]).
    #[inline(always)]
    fn achieved_rate_w<const W: usize>(&mut self, sc: &Scenario, j: usize) -> f64 {
        let n = width::<W>(sc.subchannels);
        let kk = sc.users.len();
        // SINRs of the served sub-channels first, then all logarithms at once.
        let sinr = &mut self.sinr;
        let mut m = 0;
        for s in 0..n {
            let p = self.power[j * n + s];
            let k = self.user[j * n + s];
            if k == NO_USER || p <= 0.0 {
                continue;
            }
            let k = k as usize;
            let signal = p * self.gain[(j * kk + k) * n + s];
            sinr[m] = signal / Signals::new(sc, &self.gain, &self.power, &self.landed).interference(j, k, s);
            m += 1;
        }
        crate::math::sum_ln1p(&mut sinr[..m], &mut self.ln_buf[..m]) * std::f64::consts::LOG2_E
    }

    /// F3 of ABS j: another flying ABS closer than d_min.
    #[inline]
    fn collides(&self, sc: &Scenario, j: usize) -> bool {
        (0..sc.num_abs)
            .any(|o| o != j && !self.landed[o] && sc.grid.distance2_m(self.cell[j], self.cell[o]) < sc.d_min2_m2)
    }
}

/// The users' positions after step `t`: this flight's paths when they
/// move, else the scenario's.
#[inline]
fn positions<'a>(paths: &'a Option<UserPaths>, sc: &'a Scenario, t: usize) -> &'a [[f64; 2]] {
    match paths {
        Some(p) => p.at(t),
        None => &sc.users,
    }
}

/// The scenario's index of an ABS's local user `lu` (its index in `mine`);
/// NO_USER stays NO_USER.
#[inline(always)]
fn global_user(lu: u32, mine: &[usize]) -> u32 {
    if lu == NO_USER { NO_USER } else { mine[lu as usize] as u32 }
}

/// What the pair kernels' search reads of a two-ABS step: the users of
/// each ABS and the powers it allocates against.
#[cfg(target_arch = "x86_64")]
#[inline]
fn pair_step<'a>(sc: &Scenario, users_of: &'a [Vec<usize>], power: &'a [f64]) -> kernel8::PairStep<'a> {
    kernel8::PairStep {
        users: sc.users.len(),
        mine: [&users_of[0], &users_of[1]],
        power,
        noise_w: sc.noise_w,
        gbs_power_w: sc.gbs.as_ref().map(|g| g.power_w),
    }
}

/// The two-ABS step's kernels (see [`State::pair_kernels`]).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PairKernels {
    Avx512,
    Avx2,
}

/// Whether the CPU has AVX2.
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the CPU has AVX-512F and AVX2.
fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// What a step's interference reads: the gains `gain[(tx * K + k) * N + s]`
/// (tx = J for the GBS), the powers `power[j * N + s]`, who has landed, the
/// noise and the GBS's power (if there is a GBS).
#[derive(Clone, Copy)]
struct Signals<'a> {
    gain: &'a [f64],
    power: &'a [f64],
    landed: &'a [bool],
    /// K, all users.
    users: usize,
    /// N, sub-channels.
    n: usize,
    noise_w: f64,
    gbs_power_w: Option<f64>,
}

impl<'a> Signals<'a> {
    /// The step of `sc` with these gains, powers and landings.
    fn new(sc: &Scenario, gain: &'a [f64], power: &'a [f64], landed: &'a [bool]) -> Self {
        Signals {
            gain,
            power,
            landed,
            users: sc.users.len(),
            n: sc.subchannels,
            noise_w: sc.noise_w,
            gbs_power_w: sc.gbs.as_ref().map(|g| g.power_w),
        }
    }

    /// Interference plus noise (watts) at user k on sub-channel s: the
    /// noise, then every flying ABS other than `me` in index order, then
    /// the GBS (the order every path keeps).
    #[inline(always)]
    fn interference(&self, me: usize, k: usize, s: usize) -> f64 {
        let (kk, n, n_abs) = (self.users, self.n, self.landed.len());
        let mut i = self.noise_w;
        for j in 0..n_abs {
            if j != me && !self.landed[j] {
                i += self.power[j * n + s] * self.gain[(j * kk + k) * n + s];
            }
        }
        if let Some(pw) = self.gbs_power_w {
            i += pw * self.gain[(n_abs * kk + k) * n + s];
        }
        i
    }
}

/// [`Signals::interference`] for user k on every sub-channel at once, into `out`
/// (same terms, same order of additions).
#[inline(always)]
fn interference_row<const W: usize>(
    sc: &Scenario,
    landed: &[bool],
    gain: &[f64],
    me: usize,
    k: usize,
    powers: &[f64],
    out: &mut [f64],
) {
    let kk = sc.users.len();
    let n = width::<W>(sc.subchannels);
    let out = &mut out[..n];
    out.fill(sc.noise_w);
    for j in 0..sc.num_abs {
        if j != me && !landed[j] {
            let p = &powers[j * n..(j + 1) * n];
            let g = &gain[(j * kk + k) * n..(j * kk + k + 1) * n];
            for s in 0..n {
                out[s] += p[s] * g[s];
            }
        }
    }
    if let Some(gbs) = &sc.gbs {
        let g = &gain[(sc.num_abs * kk + k) * n..(sc.num_abs * kk + k + 1) * n];
        for s in 0..n {
            out[s] += gbs.power_w * g[s];
        }
    }
}

#[cfg(test)]
mod tests;
