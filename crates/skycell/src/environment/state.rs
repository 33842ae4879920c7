//! The step's state: an [`Environment`](super::Environment)'s positions,
//! powers and buffers, and the stages of its step on them (moves, mean
//! gains and fading, allocation under the coupling, achieved rates,
//! collisions and rewards).

use crate::allocation::{NO_USER, Problem, Scratch, width};
use crate::channel::fading::FadingRng;
use crate::config::{Fading, RateOf};
use crate::mobility::UserPaths;
use crate::scenario::Scenario;

use super::gains::{self, GainSource};
use super::reward::RewardWeights;
use super::signals::{Signals, interference_row};
use super::simd::Kernels;
#[cfg(target_arch = "x86_64")]
use super::simd::{PairKernels, batch8, kernel8, kernel8_avx2, pair_step};
use super::{FIXED_WIDTH, StepOutcome};

/// The one width dispatch: calls `$self.$method::<FIXED_WIDTH>(..)` when
/// `$fixed`, else the generic `::<0>` instantiation (see [`width`]).
macro_rules! by_width {
    ($fixed:expr, $self:ident . $method:ident ( $($arg:expr),* )) => {
        if $fixed { $self.$method::<FIXED_WIDTH>($($arg),*) } else { $self.$method::<0>($($arg),*) }
    };
}

/// The mutable state and buffers of an [`super::Environment`], apart from the
/// scenario so the step can read the one while it writes the other.
#[derive(Debug, Clone)]
pub(super) struct State {
    pub(super) weights: RewardWeights,
    /// Steps done so far (0 after reset).
    pub(super) t: usize,
    pub(super) cell: Vec<usize>,
    /// Each ABS's place before this step's move and the move (read only
    /// with several speeds: collisions during a move).
    came_from: Vec<usize>,
    moved: Vec<usize>,
    /// Whether this flight flies positions ([`super::Environment::step_to`])
    /// instead of moves: then `at` is where each ABS is, `came_at` where it
    /// was before the step, and `cell` the place nearest `at`.
    pub(super) off_grid: bool,
    pub(super) at: Vec<[f64; 3]>,
    came_at: Vec<[f64; 3]>,
    pub(super) landed: Vec<bool>,
    /// Propulsion energy each ABS has spent in this flight, J.
    pub(super) spent_j: Vec<f64>,
    /// Power of ABS j on sub-channel n in this step: `power[j * N + n]`.
    pub(super) power: Vec<f64>,
    /// Powers of the previous step (equal split before the first).
    pub(super) prev_power: Vec<f64>,
    /// Served user (global index) of ABS j on sub-channel n, or NO_USER.
    pub(super) user: Vec<u32>,
    /// Fading draws, then gains: `gain[(tx * K + k) * N + n]`, tx = J for the GBS.
    pub(super) gain: Vec<f64>,
    /// Mean gain of each (transmitter, user) row of `gain` for this step.
    pub(super) row_scale: Vec<f64>,
    /// Normalised gains of one ABS's users, `h[u * N + n]`.
    pub(super) h: Vec<f64>,
    /// One ABS's local assignment (user index within its own list).
    pub(super) local_user: Vec<u32>,
    /// One ABS's candidate powers (best response).
    pub(super) trial_power: Vec<f64>,
    pub(super) scratch: Scratch,
    /// SINRs of one ABS's served sub-channels.
    pub(super) sinr: Vec<f64>,
    /// Scratch for their logarithms.
    pub(super) ln_buf: Vec<f64>,
    /// With `rate_of = "difference"`: the rate each ABS's interference took
    /// from the other ABSs' users in the step (bits/s/Hz).
    pub(super) harm: Vec<f64>,
    pub(super) out: StepOutcome,
    /// The loops and vector kernels the step runs (N, the CPU), chosen
    /// once here.
    pub(super) kernels: Kernels,
    /// Moving users: this flight's positions at every step (then the mean
    /// gains come from them, not from the gain source).
    pub(super) paths: Option<UserPaths>,
    /// Whether `paths` holds a flight's paths yet.
    pub(super) paths_drawn: bool,
    /// With [`super::Environment::keep_place_gains`]: the moving users' gains of
    /// each place at the last step asked.
    pub(super) place_gains: Option<gains::PlaceGains>,
    /// The users of each ABS (the scenario's, re-assigned at every step
    /// with association = "nearest"; capacity K each).
    pub(super) users_of: Vec<Vec<usize>>,
    /// Allocation solver calls since construction.
    pub(super) alloc_calls: u64,
    /// ABS moves since construction (one per flying ABS per step).
    pub(super) abs_steps: u64,
    /// Their buffers, made at the first call.
    #[cfg(target_arch = "x86_64")]
    pub(super) batch: Option<batch8::Batch8>,
    /// The pair kernels' winners of this step, and whether the pair
    /// allocation took them (`pair_valid`): the achieved rates then read
    /// their rows.
    #[cfg(target_arch = "x86_64")]
    pub(super) pair: kernel8::PairWinners,
    #[cfg(target_arch = "x86_64")]
    pub(super) pair_valid: bool,
}

impl State {
    /// Buffers sized for the scenario; with `moving` (and users who move)
    /// a buffer for a flight's user paths.
    pub(super) fn new(sc: &Scenario, moving: bool) -> Self {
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
            came_from: sc.start.clone(),
            moved: vec![0; j],
            off_grid: false,
            at: sc.start.iter().map(|&p| sc.grid.position(p)).collect(),
            came_at: sc.start.iter().map(|&p| sc.grid.position(p)).collect(),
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
            kernels: Kernels::detect(n),
            paths: (moving && sc.motion.moves()).then(|| UserPaths::new(k, sc.steps)),
            paths_drawn: false,
            place_gains: None,
            users_of,
            alloc_calls: 0,
            abs_steps: 0,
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
    pub(super) fn mean_gains(&mut self, sc: &Scenario, gains: &dyn GainSource, t: usize) {
        let rows = sc.transmitter_rows();
        if self.off_grid {
            let users = positions(&self.paths, sc, t);
            gains::fill_at(sc, users, self.paths.is_some(), &self.at, &mut self.row_scale[..rows]);
        } else {
            match &self.paths {
                Some(p) => match &mut self.place_gains {
                    Some(kept) => kept.fill(sc, p.at(t), t, &self.cell, &mut self.row_scale[..rows]),
                    None => gains::fill_moving(sc, p.at(t), &self.cell, &mut self.row_scale[..rows]),
                },
                None => gains.fill(sc, &self.cell, t, &mut self.row_scale[..rows]),
            }
        }
        if sc.nearest_each_step && !self.landed.iter().all(|&l| l) {
            let pos = positions(&self.paths, sc, t);
            self.users_of.iter_mut().for_each(Vec::clear);
            for (k, &u) in pos.iter().enumerate() {
                let nearest = if self.off_grid {
                    crate::mobility::nearest_flying(u, self.at.iter().map(|a| [a[0], a[1]]), &self.landed)
                } else {
                    crate::mobility::nearest_flying(u, self.cell.iter().map(|&c| sc.grid.centre(c)), &self.landed)
                };
                if let Some(j) = nearest {
                    self.users_of[j].push(k);
                }
            }
        }
    }

    /// Whether ABS j flies in this step (it has not landed): it acts and
    /// counts as an ABS move; a landed one spends nothing.
    #[inline(always)]
    fn flies(&mut self, j: usize) -> bool {
        self.out.acted[j] = !self.landed[j];
        if self.landed[j] {
            self.out.energy_j[j] = 0.0;
            return false;
        }
        self.abs_steps += 1;
        true
    }

    /// ABS j spends `e` J in this step.
    #[inline(always)]
    fn spend(&mut self, j: usize, e: f64) {
        self.out.energy_j[j] = e;
        self.spent_j[j] += e;
        self.out.spent_j[j] = self.spent_j[j];
    }

    /// Every flying ABS makes its move; one that reaches its final cell
    /// lands at once.
    #[inline]
    pub(super) fn make_moves(&mut self, sc: &Scenario, actions: &[usize]) {
        self.off_grid = false;
        for j in 0..sc.num_abs {
            if !self.flies(j) {
                continue;
            }
            let next = sc.grid.step(self.cell[j], actions[j]).unwrap_or(self.cell[j]);
            self.spend(j, sc.energy.of_move(&sc.grid, self.cell[j], actions[j]));
            self.came_from[j] = self.cell[j];
            self.moved[j] = actions[j];
            self.cell[j] = next;
            if next == sc.end[j] {
                self.landed[j] = true;
            }
        }
    }

    /// Every flying ABS flies straight to its position in `at` ([x, y, h]
    /// m); one that reaches its final place's centre (within
    /// [`LAND_M`]) lands there. The energy is
    /// [`crate::energy::of_segment`]'s; the ABS's place is the nearest one.
    #[inline]
    pub(super) fn fly_to(&mut self, sc: &Scenario, at: &[[f64; 3]]) {
        if !self.off_grid {
            // From where the moves so far left each ABS.
            for j in 0..sc.num_abs {
                self.at[j] = sc.grid.position(self.cell[j]);
            }
        }
        self.off_grid = true;
        for j in 0..sc.num_abs {
            if !self.flies(j) {
                continue;
            }
            self.spend(j, crate::energy::of_segment(&*sc.propulsion, self.at[j], at[j], sc.step_s));
            self.came_at[j] = self.at[j];
            self.at[j] = at[j];
            self.cell[j] = sc.grid.nearest_place(at[j]);
            let end = sc.grid.position(sc.end[j]);
            if super::landed_at(at[j], end) {
                self.at[j] = end;
                self.cell[j] = sc.end[j];
                self.landed[j] = true;
            }
        }
    }

    /// Fills `gain` with fading x mean gain (`row_scale`) for every
    /// transmitter.
    #[inline]
    pub(super) fn draw_gains(&mut self, sc: &Scenario, rng: &mut FadingRng) {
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
    pub(super) fn scaled_draws(&mut self, sc: &Scenario, draws: &[f64]) {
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
    pub(super) fn scale_rows(&mut self, sc: &Scenario) {
        let n = sc.subchannels;
        let rows = sc.transmitter_rows();
        for (chunk, &m) in self.gain[..rows * n].chunks_exact_mut(n).zip(&self.row_scale[..rows]) {
            chunk.iter_mut().for_each(|g| *g *= m);
        }
    }

    /// Achieved rates (F1), collisions (F3) and rewards of every ABS.
    #[inline]
    pub(super) fn score(&mut self, sc: &Scenario) {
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
                let d2 = if self.off_grid {
                    sc.distance2_to(self.at[j], sc.end[j])
                } else {
                    sc.distance2(self.cell[j], sc.end[j])
                };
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
    pub(super) fn harms(&mut self, sc: &Scenario) {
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
    pub(super) fn carry_powers(&mut self, sc: &Scenario) {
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
    pub(super) fn allocate(&mut self, sc: &Scenario, j: usize, against_previous: bool) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if self.kernels == Kernels::Avx512 {
            // SAFETY: the CPU has AVX-512F and AVX2 (Kernels::detect).
            return unsafe { self.allocate_avx512(sc, j, against_previous) };
        }
        by_width!(self.kernels.fixed_width(), self.allocate_w(sc, j, against_previous))
    }

    /// [`State::allocate_w`] for N = [`FIXED_WIDTH`] compiled with AVX-512F:
    /// a row of 8 sub-channels is one register. The same operations in the
    /// same order (no fused multiply-add: Rust never contracts), so the
    /// same bits as the portable build.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2")]
    pub(super) fn allocate_avx512(&mut self, sc: &Scenario, j: usize, against_previous: bool) -> f64 {
        if !matches!(sc.solver, crate::allocation::Solver::Exact) {
            return self.allocate_w::<FIXED_WIDTH>(sc, j, against_previous);
        }
        let power = if against_previous { &self.prev_power } else { &self.power };
        let st = Signals::new(sc, &self.gain, power, &self.landed);
        let mine = &self.users_of[j];
        let best = &mut self.scratch.best;
        best.resize(FIXED_WIDTH, 0.0);
        // SAFETY: AVX-512F and AVX2 were detected (Kernels::detect); the users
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
    pub(super) fn allocate_each(&mut self, sc: &Scenario) {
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
    pub(super) fn pair_kernels(&self, sc: &Scenario) -> Option<PairKernels> {
        let pair = sc.num_abs == 2
            && !self.landed[0]
            && !self.landed[1]
            && matches!(sc.solver, crate::allocation::Solver::Exact);
        if pair { self.kernels.pair() } else { None }
    }

    /// [`State::allocate_each`] for two flying ABSs with the N = 8 kernels:
    /// one loop for both best-user searches, then the two water-fillings
    /// side by side (same bits: each is [`State::allocate_avx512`]'s).
    ///
    /// # Safety
    /// [`State::pair_kernels`] holds.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx2")]
    pub(super) unsafe fn allocate_pair_avx512(&mut self, sc: &Scenario) {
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
    pub(super) unsafe fn allocate_pair_avx2(&mut self, sc: &Scenario) {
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
    pub(super) fn allocate_w<const W: usize>(&mut self, sc: &Scenario, j: usize, against_previous: bool) -> f64 {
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
            if W == 8 && self.kernels == Kernels::Avx512 {
                // SAFETY: AVX-512F was detected (Kernels::detect); both rows hold 8 values.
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
        let fast = W == 8 && self.kernels == Kernels::Avx512 && matches!(sc.solver, crate::allocation::Solver::Exact);
        #[cfg(not(target_arch = "x86_64"))]
        let fast = false;
        if fast {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: AVX-512F was detected (Kernels::detect) and N = 8.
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
    pub(super) fn best_response(&mut self, sc: &Scenario) {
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
    pub(super) fn best_response_rounds(&mut self, sc: &Scenario, rounds: usize) {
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
    pub(super) fn achieved_rate(&mut self, sc: &Scenario, j: usize) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if self.kernels == Kernels::Avx512 {
            // SAFETY: the CPU has AVX-512F and AVX2 (Kernels::detect).
            return unsafe { self.achieved_rate_avx512(sc, j) };
        }
        by_width!(self.kernels.fixed_width(), self.achieved_rate_w(sc, j))
    }

    /// [`State::achieved_rate_w`] for N = [`FIXED_WIDTH`] compiled with
    /// AVX-512F (same bits, see [`State::allocate_avx512`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2")]
    pub(super) fn achieved_rate_avx512(&mut self, sc: &Scenario, j: usize) -> f64 {
        // SAFETY: AVX-512F and AVX2 were detected (Kernels::detect); the served
        // users are users of the scenario.
        unsafe { kernel8::achieved_rate8(Signals::new(sc, &self.gain, &self.power, &self.landed), j, &self.user) }
    }

    /// [`State::achieved_rate`] with N fixed at compile time when `W > 0`
    /// (see [`width`]).
    #[inline(always)]
    pub(super) fn achieved_rate_w<const W: usize>(&mut self, sc: &Scenario, j: usize) -> f64 {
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

    /// F3 of ABS j: another flying ABS closer than d_min after the move,
    /// or, with several speeds, another that moved this step holding the
    /// same place at a sub-instant of the step ([`crate::geometry::Grid::cross`]).
    /// Off the grid: another ABS that flew in this step came closer than
    /// d_min at some instant of it, both flying straight at constant speed.
    #[inline]
    pub(super) fn collides(&self, sc: &Scenario, j: usize) -> bool {
        if self.off_grid {
            return (0..sc.num_abs).any(|o| {
                o != j
                    && self.out.acted[o]
                    && closest2(self.came_at[j], self.at[j], self.came_at[o], self.at[o]) < sc.d_min2_m2
            });
        }
        (0..sc.num_abs).any(|o| {
            o != j
                && ((!self.landed[o] && sc.grid.distance2_m(self.cell[j], self.cell[o]) < sc.d_min2_m2)
                    || (self.out.acted[o]
                        && sc.grid.cross(self.came_from[j], self.moved[j], self.came_from[o], self.moved[o])))
        })
    }
}

/// How near its final place's centre a position off the grid lands, m.
pub const LAND_M: f64 = 1e-3;

/// The squared distance between two positions, m^2.
#[inline]
pub(crate) fn distance2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// The least squared distance, m^2, between two ABSs flying straight at
/// constant speed over one step, one from `a0` to `a1`, the other from `b0`
/// to `b1` (their difference w(s) = w0 + s dw, s in [0, 1]).
#[inline]
pub(crate) fn closest2(a0: [f64; 3], a1: [f64; 3], b0: [f64; 3], b1: [f64; 3]) -> f64 {
    let w0: [f64; 3] = std::array::from_fn(|i| a0[i] - b0[i]);
    let dw: [f64; 3] = std::array::from_fn(|i| (a1[i] - a0[i]) - (b1[i] - b0[i]));
    let s = closest_instant(w0, dw).unwrap_or(0.0);
    (0..3).map(|i| (w0[i] + s * dw[i]).powi(2)).sum()
}

/// The instant s in [0, 1] where w0 + s dw is shortest (the difference of
/// two straight flights over one step, in D coordinates); `None` where it
/// does not change.
#[inline]
pub(crate) fn closest_instant<const D: usize>(w0: [f64; D], dw: [f64; D]) -> Option<f64> {
    let dd = dw.iter().map(|v| v * v).sum::<f64>();
    (dd > 0.0).then(|| (-(0..D).map(|i| w0[i] * dw[i]).sum::<f64>() / dd).clamp(0.0, 1.0))
}

/// The users' positions after step `t`: this flight's paths when they
/// move, else the scenario's.
#[inline]
pub(super) fn positions<'a>(paths: &'a Option<UserPaths>, sc: &'a Scenario, t: usize) -> &'a [[f64; 2]] {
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
