//! `skycell bench`: the training loop's speed, as JSON.

use std::time::Instant;

use anyhow::anyhow;
use rayon::prelude::*;
use serde::Serialize;
use skycell::training::Trainer;

use crate::cli::BenchArgs;
use crate::setup::load_scenario;
use crate::{Failure, input};

/// `skycell bench` output.
#[derive(Serialize)]
struct Bench {
    env_steps_per_s: f64,
    abs_steps_per_s: f64,
    alloc_calls_per_s: f64,
    threads: usize,
    scenario: skycell::scenario::Size,
    env_steps: u64,
    wall_s: f64,
    version: &'static str,
    /// The processor (its model name), to name the machine.
    cpu: String,
    /// With a building map: line-of-sight queries per second over the
    /// scenario's links (every place to every user), on `threads` threads.
    #[serde(skip_serializing_if = "Option::is_none")]
    map_los_per_s: Option<f64>,
}

/// LoS queries a second over every (place, user) link of a map scenario,
/// repeated for at least half a second, the places split over the pool.
fn map_speed(sc: &skycell::scenario::Scenario, pool: &rayon::ThreadPool) -> Option<f64> {
    let m = sc.channel().map()?;
    let links = (sc.grid().places() * sc.users().len()) as f64;
    let start = Instant::now();
    let mut rounds = 0u64;
    while start.elapsed().as_secs_f64() < 0.5 {
        let seen: usize = pool.install(|| {
            (0..sc.grid().places())
                .into_par_iter()
                .map(|place| {
                    let (c, h) = (sc.grid().centre(place), sc.grid().height_m(place));
                    sc.users().iter().filter(|&&u| m.sees(c, h, u)).count()
                })
                .sum()
        });
        std::hint::black_box(seen);
        rounds += 1;
    }
    Some(rounds as f64 * links / start.elapsed().as_secs_f64())
}

pub fn bench(a: BenchArgs) -> Result<(), Failure> {
    let (_, sc, _) = load_scenario(&a.config, &[])?;
    if a.threads == 0 || a.steps == 0 {
        return Err(input(anyhow!("`--threads` and `--steps` must be >= 1")));
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.threads).build().map_err(|e| anyhow!("{e}"))?;
    let start = Instant::now();
    let counts: Vec<(u64, u64, u64)> = pool.install(|| {
        (0..a.threads)
            .into_par_iter()
            .map(|i| {
                let mut c = sc.config().clone();
                c.seed = c.seed.wrapping_add(i as u64);
                let sc = c.validate().expect("validated above with another seed");
                let mut t = Trainer::new(&sc);
                let mut steps = 0;
                while steps < a.steps {
                    steps += t.run_episode().steps as u64;
                }
                (steps, t.env.abs_steps(), t.env.alloc_calls())
            })
            .collect()
    });
    let wall = start.elapsed().as_secs_f64();
    let total = |f: fn(&(u64, u64, u64)) -> u64| counts.iter().map(f).sum::<u64>() as f64 / wall;
    let out = Bench {
        env_steps_per_s: total(|c| c.0),
        abs_steps_per_s: total(|c| c.1),
        alloc_calls_per_s: total(|c| c.2),
        threads: a.threads,
        scenario: sc.size(),
        env_steps: counts.iter().map(|c| c.0).sum(),
        wall_s: wall,
        version: skycell::VERSION,
        cpu: skycell::memory::cpu_model(),
        map_los_per_s: map_speed(&sc, &pool),
    };
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
