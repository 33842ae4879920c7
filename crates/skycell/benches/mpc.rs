//! The receding-horizon planners' cost: `cargo bench -p skycell --bench mpc`
//! (with `SKYCELL_BENCH_MD=FILE`, the table is also written there:
//! docs/performance/mpc.md).
//!
//! One 100-step flight of the paper's scenario among pedestrians
//! (configs/pedestrians.toml: J = 2, the 30 x 30 grid, 8 fading samples),
//! re-planned at every step by `mpc-hold`, `mpc-velocity` and `mpc-joint`,
//! with the default far field (one place per 2 x 2 block beyond 4 moves) and
//! with `[eval] mpc_far_moves = 8` (one per 4 x 4 block beyond 8 moves), with
//! one oracle (one core) and with two (each table's places shared by both
//! cores): the median wall time of 7 flights after one unmeasured, the two
//! settings alternating flight by flight, and their ratio.

use std::time::Instant;

use skycell::config::Config;
use skycell::experiments::suite::quantile;
use skycell::mobility::FlightOf;
use skycell::planning::Oracle;
use skycell::planning::mpc::{HOLD, JOINT, VELOCITY, closed_loop};

fn main() {
    let cfg = Config::from_toml_str(include_str!("../../../configs/pedestrians.toml")).expect("the preset parses");
    let mut md = String::from(
        "| receding-horizon flight (pedestrians, J = 2, 30 x 30, 100 re-plans, 8 samples) | mpc_far_moves | cores | s per flight (median of 7) | ms per re-plan | vs mpc_far_moves = 0 | CPU |\n|---|---:|---:|---:|---:|---:|---|\n",
    );
    let scenario = |far: usize| {
        let mut c = cfg.clone();
        c.eval.mpc_far_moves = far;
        c.validate().expect("the preset validates")
    };
    let (near, far) = (scenario(0), scenario(8));
    for (name, p) in [("mpc-hold", HOLD), ("mpc-velocity", VELOCITY), ("mpc-joint", JOINT)] {
        for cores in [1, 2] {
            // The two settings alternate, so that a change of the machine's
            // speed during the run reaches both alike.
            let mut times = [Vec::new(), Vec::new()];
            let mut oracles: Vec<Vec<Oracle>> = [&near, &far]
                .iter()
                .map(|sc| (0..cores).map(|_| Oracle::knowing(sc, 8, FlightOf::Eval(0))).collect())
                .collect();
            for round in 0..8 {
                for (k, sc) in [&near, &far].into_iter().enumerate() {
                    let start = Instant::now();
                    std::hint::black_box(closed_loop(sc, p, 0, &mut oracles[k]));
                    if round > 0 {
                        times[k].push(start.elapsed().as_secs_f64());
                    }
                }
            }
            let m = times.map(|t| quantile(&t, 0.5));
            for (k, moves) in [0, 8].into_iter().enumerate() {
                let ratio = if k == 0 { "1".to_string() } else { format!("{:.2}", m[1] / m[0]) };
                let line = format!(
                    "| `{name}` | {moves} | {cores} | {:.3} | {:.2} | {ratio} | {} |\n",
                    m[k],
                    m[k] * 1e3 / near.steps() as f64,
                    skycell::memory::cpu_model()
                );
                print!("{line}");
                md += &line;
            }
        }
    }
    if let Some(path) = std::env::var_os("SKYCELL_BENCH_MD") {
        std::fs::write(path, md).expect("SKYCELL_BENCH_MD is writable");
    }
}
