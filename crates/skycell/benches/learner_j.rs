//! What the recommended learners cost as J grows:
//! `cargo bench -p skycell --bench learner_j` (with `SKYCELL_BENCH_MD=FILE`,
//! the table is also written there: docs/performance/learner-j.md).
//!
//! The paper's grid (30 x 30 over 3 km, T = 100) with J = 2, 3, 4, 6 and 8
//! ABSs from the southern edge to the northern one (evenly spaced, each to
//! the mirror of its start, so that they cross), 40 uniform users served by
//! index. For each J, configs/skycell-learner.toml and
//! configs/skycell-learner-steps.toml train in alternating blocks of
//! episodes on one core, so both see the same machine; the median time per
//! episode over the rounds is printed with the ratio of the two, and each
//! run's memory estimate (`skycell train --dry-run`'s, without the process).

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use skycell::config::Config;
use skycell::scenario::Scenario;
use skycell::training::Trainer;

const EPISODES: usize = 10;
const ROUNDS: usize = 21;
const JS: [usize; 5] = [2, 3, 4, 6, 8];

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The learner file `name` (configs/) on the J-ABS layout.
fn config(name: &str, j: usize) -> Config {
    let x = |i: usize| 50.0 + 100.0 * ((29 * i) / (j - 1)) as f64;
    let points = |y: f64, rev: bool| {
        let xs: Vec<String> = (0..j).map(|i| format!("[{:.1}, {y:.1}]", x(if rev { j - 1 - i } else { i }))).collect();
        format!("[{}]", xs.join(", "))
    };
    let set = vec![
        format!("abs.start={}", points(50.0, false)),
        format!("abs.end={}", points(2950.0, true)),
        "users.layout=\"uniform\"".to_string(),
        "users.count=40".to_string(),
    ];
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs").join(name);
    Config::from_file_with_overrides(&path, &set).expect("a valid config")
}

fn main() {
    // Cargo passes `--bench`; nothing else is read.
    let cpu = skycell::memory::cpu_model();
    let files = ["skycell-learner.toml", "skycell-learner-steps.toml"];
    let mut md = String::from(
        "| J | ms per episode, skycell-learner | ms per episode, skycell-learner-steps | steps / recommended | \
         memory, skycell-learner | memory, skycell-learner-steps | CPU |\n|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for j in JS {
        let configs = files.map(|f| config(f, j));
        let scenarios: Vec<Arc<Scenario>> = configs.iter().map(|c| c.validate().expect("valid")).collect();
        let mut trainers: Vec<Trainer> = scenarios.iter().map(Trainer::new).collect();
        let mut times = [vec![], vec![]];
        for round in 0..ROUNDS + 1 {
            for (k, t) in trainers.iter_mut().enumerate() {
                let start = Instant::now();
                for _ in 0..EPISODES {
                    std::hint::black_box(t.run_episode());
                }
                // The first round warms up.
                if round > 0 {
                    times[k].push(start.elapsed().as_secs_f64() * 1e3 / EPISODES as f64);
                }
            }
        }
        let [a, b] = times.map(|mut v| median(&mut v));
        let [ma, mb] = configs.map(|c| skycell::memory::human(skycell::memory::training(&c).total()));
        println!("J = {j}: {a:.2} ms and {b:.2} ms per episode ({:.2} x), {ma} and {mb}", b / a);
        md.push_str(&format!("| {j} | {a:.2} | {b:.2} | {:.2} | {ma} | {mb} | {cpu} |\n", b / a));
    }
    print!("{md}");
    if let Some(path) = std::env::var_os("SKYCELL_BENCH_MD") {
        std::fs::write(path, md).expect("SKYCELL_BENCH_MD is writable");
    }
}
