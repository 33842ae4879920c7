//! The environment step against its own fading draws, interleaved:
//! `cargo bench -p skycell --bench step_ratio`.
//!
//! Criterion's `env_step_paper` and `fading_480_draws_skycell` run one after
//! the other, seconds apart; on a shared machine whose speed drifts by tens
//! of per cent within a minute their ratio then drifts too. Here the two
//! alternate in short blocks (each block times 20,000 calls of one), so both
//! see the same machine; the median over the blocks of each, and the median
//! of the per-round ratios, are printed. Same workloads as the criterion
//! benchmarks: the paper scenario, two ABSs hovering between two cells in
//! the middle of the flight, 480 Exp(1) draws.

use std::hint::black_box;
use std::time::Instant;

use skycell::channel::fading::FadingRng;
use skycell::environment::Environment;
use skycell::geometry::Action;
use skycell::rng::Stream;
use skycell::scenario::Scenario;

const CALLS: u32 = 20_000;
const ROUNDS: usize = 101;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let sc = Scenario::paper();
    let mut env = Environment::new(&sc);
    let mut rng = FadingRng::for_stream(3, Stream::TrainFading, &[0]);
    let mut frng = FadingRng::for_stream(1, Stream::TrainFading, &[0]);
    let mut buf = vec![0.0; env.draws_per_step()];
    let mut flip = false;
    let mut step = || {
        if env.t() >= 40 {
            env.reset();
        }
        flip = !flip;
        let a = if flip { Action::Forward } else { Action::Right } as usize;
        black_box(env.step(&[a, a], &mut rng).rate[0]);
    };
    let mut draws = || {
        frng.fill_exp1(&mut buf);
        black_box(&buf);
    };
    let time = |f: &mut dyn FnMut()| {
        let t0 = Instant::now();
        for _ in 0..CALLS {
            f();
        }
        t0.elapsed().as_secs_f64() * 1e9 / f64::from(CALLS)
    };
    // Warm-up.
    for _ in 0..5 {
        time(&mut step);
        time(&mut draws);
    }
    let (mut ds, mut ss, mut rs) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        let d = time(&mut draws);
        let s = time(&mut step);
        ds.push(d);
        ss.push(s);
        rs.push(s / d);
    }
    let (d, s, r) = (median(&mut ds), median(&mut ss), median(&mut rs));
    let (lo, hi) = (rs[ROUNDS / 10], rs[ROUNDS - 1 - ROUNDS / 10]);
    println!("fading_480_draws_skycell  {d:8.1} ns (median of {ROUNDS} blocks)");
    println!("env_step_paper            {s:8.1} ns");
    println!("step / draws              {r:8.3} (median of the rounds' ratios; 10%-90%: {lo:.3}-{hi:.3})");
}
