//! Benchmarks of the hot loop: `cargo bench`.
//!
//! - the fading draws of one step of the paper scenario ((J+1) K N = 480
//!   Exp(1) draws), with skycell's sampler and with `rand_distr::Exp1`;
//! - the exact allocation (K = 10, N = 8);
//! - one environment step of the paper scenario (all ABSs);
//! - the optimum's expected rate of one joint position (64 fading samples,
//!   best-response coupling), the unit of the exact DP's table;
//! - one Q-update;
//! - one whole training episode.

mod common;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::RngExt;
use skycell::agent::{QTable, Transition};
use skycell::allocation::{NO_USER, Problem, Scratch, exact};
use skycell::channel::fading::fill_exp1;
use skycell::geometry::ActionMask;
use skycell::rng::{Stream, stream_rng};
use skycell::scenario::Scenario;
use skycell::training::Trainer;

fn fading(c: &mut Criterion) {
    let mut draws = common::PaperDraws::new();
    let mut rng = stream_rng(1, Stream::TrainFading, &[0]);
    let mut buf = vec![0.0; 480];
    c.bench_function("fading_480_draws_skycell", |b| b.iter(|| draws.run()));
    c.bench_function("fading_480_draws_one_stream_then_ln", |b| {
        b.iter(|| {
            fill_exp1(&mut rng, &mut buf);
            black_box(&buf);
        })
    });
    c.bench_function("uniform_480_draws", |b| {
        b.iter(|| {
            for v in buf.iter_mut() {
                *v = ((rand::Rng::next_u64(&mut rng) >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64);
            }
            black_box(&buf);
        })
    });
    c.bench_function("ln_480", |b| {
        b.iter(|| {
            skycell::math::simd::neg_ln_in_place(&mut buf);
            buf.iter_mut().for_each(|v| *v = 1.0 / (1.0 + *v));
            black_box(&buf);
        })
    });
    c.bench_function("fading_480_draws_rand_distr_exp1", |b| {
        b.iter(|| {
            for v in buf.iter_mut() {
                *v = rng.sample(rand_distr::Exp1);
            }
            black_box(&buf);
        })
    });
}

fn allocation(c: &mut Criterion) {
    let (k, n) = (10, 8);
    let mut rng = stream_rng(2, Stream::Planner, &[]);
    let mut h = vec![0.0; k * n];
    fill_exp1(&mut rng, &mut h);
    h.iter_mut().for_each(|x| *x *= 1e13);
    let mut p = vec![0.0; n];
    let mut u = vec![NO_USER; n];
    let mut s = Scratch::new(n);
    let mut order = Vec::with_capacity(n);
    let g8: Vec<f64> = h[..n].to_vec();
    c.bench_function("water_fill_n8", |b| {
        b.iter(|| skycell::allocation::water_fill_powers(black_box(&g8), 0.2, &mut p, &mut order))
    });
    c.bench_function("exact_powers_k10_n8", |b| {
        b.iter(|| {
            skycell::allocation::exact_powers(Problem { h: black_box(&h), k, n, p_max: 0.2 }, &mut p, &mut u, &mut s)
        })
    });
    c.bench_function("exact_allocation_k10_n8", |b| {
        b.iter(|| black_box(exact(Problem { h: black_box(&h), k, n, p_max: 0.2 }, &mut p, &mut u, &mut s)))
    });
}

fn step(c: &mut Criterion) {
    let mut step = common::PaperStep::new();
    c.bench_function("env_step_paper", |b| b.iter(|| step.run()));
}

fn oracle(c: &mut Criterion) {
    let sc = Scenario::paper();
    let mut o = skycell::planning::Oracle::new(&sc, 64);
    // Two cells in the middle of the area, both flying.
    let m = sc.grid().m;
    let cells = [(m / 2) * m + m / 2 - 3, (m / 2) * m + m / 2 + 3];
    c.bench_function("oracle_pair_64_samples", |b| {
        b.iter(|| black_box(o.sum_rate(black_box(&cells), &[false, false])))
    });
}

fn q_update(c: &mut Criterion) {
    let mut q = QTable::new(900, 0.0);
    let mut i = 0usize;
    c.bench_function("q_update", |b| {
        b.iter(|| {
            i = (i + 37) % 900;
            let tr = Transition {
                state: i,
                action: i % 4,
                reward: 3.0,
                next_state: (i + 1) % 900,
                next_mask: ActionMask(0b1111),
                terminated: false,
            };
            black_box(q.update(black_box(&tr), 0.1, 0.9))
        })
    });
}

fn episode(c: &mut Criterion) {
    let sc = Scenario::paper();
    let mut t = Trainer::new(&sc);
    c.bench_function("training_episode_paper", |b| b.iter(|| black_box(t.run_episode().avg_sum_rate)));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = fading, allocation, step, oracle, q_update, episode
}
criterion_main!(benches);
