//! The workloads that `hot_loop` (criterion) and `step_ratio` (interleaved)
//! both time, defined once so that the two benchmarks measure the same
//! thing.

use std::hint::black_box;

use skycell::channel::fading::FadingRng;
use skycell::environment::Environment;
use skycell::geometry::Action;
use skycell::rng::Stream;
use skycell::scenario::Scenario;

/// `env_step_paper`: one step of the paper scenario, both ABSs taking
/// Forward and Right in turn and back at their starts every 40 steps, so
/// that two ABSs always fly.
pub struct PaperStep {
    env: Environment,
    rng: FadingRng,
    flip: bool,
    /// The two actions taken in turn by ABS 0 (ABS 1 the other way round
    /// when `mirror`).
    pair: [usize; 2],
    mirror: bool,
}

impl PaperStep {
    pub fn new() -> Self {
        Self::of(&Scenario::paper())
    }

    /// The same flights in another scenario (the paper's under another
    /// channel model, for the step's speed side by side).
    #[allow(dead_code)]
    pub fn of(sc: &std::sync::Arc<Scenario>) -> Self {
        let pair = [Action::Forward as usize, Action::Right as usize];
        let rng = FadingRng::for_stream(3, Stream::TrainFading, &[0]);
        Self { env: Environment::new(sc), rng, flip: false, pair, mirror: false }
    }

    /// Flights of `pair` taken in turn, ABS 1 the other way round when
    /// `mirror` (the moves of two cells with several speeds).
    #[allow(dead_code)]
    pub fn with_moves(mut self, pair: [usize; 2], mirror: bool) -> Self {
        (self.pair, self.mirror) = (pair, mirror);
        self
    }

    /// One step (a reset first every 40).
    #[inline]
    pub fn run(&mut self) {
        if self.env.t() >= 40 {
            self.env.reset();
        }
        self.flip = !self.flip;
        let (a, b) = if self.flip { (self.pair[0], self.pair[1]) } else { (self.pair[1], self.pair[0]) };
        let other = if self.mirror { b } else { a };
        black_box(self.env.step(&[a, other], &mut self.rng).rate[0]);
    }
}

/// `fading_480_draws_skycell`: the 480 Exp(1) draws of one paper step
/// ((J + 1) K N), skycell's sampler.
pub struct PaperDraws {
    rng: FadingRng,
    buf: Vec<f64>,
}

impl PaperDraws {
    pub fn new() -> Self {
        Self { rng: FadingRng::for_stream(1, Stream::TrainFading, &[0]), buf: vec![0.0; 480] }
    }

    #[inline]
    pub fn run(&mut self) {
        self.rng.fill_exp1(&mut self.buf);
        black_box(&self.buf);
    }
}

/// The widest vector path the step takes on this CPU (the environment picks
/// it at run time by the same tests).
#[allow(dead_code)]
pub fn simd_path() -> &'static str {
    if skycell::cpu::has_avx512() {
        "avx512"
    } else if skycell::cpu::has_avx2() {
        "avx2"
    } else {
        "portable"
    }
}
