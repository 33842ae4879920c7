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
//! cores): the median wall time of 7 flights after one unmeasured.

use std::time::Instant;

use skycell::config::Config;
use skycell::mobility::FlightOf;
use skycell::planning::Oracle;
use skycell::planning::mpc::{HOLD, JOINT, VELOCITY, closed_loop};

fn main() {
    let cfg = Config::from_toml_str(include_str!("../../../configs/pedestrians.toml")).expect("the preset parses");
    let mut md = String::from(
        "| receding-horizon flight (pedestrians, J = 2, 30 x 30, 100 re-plans, 8 samples) | mpc_far_moves | cores | s per flight (median of 7) | ms per re-plan | CPU |\n|---|---:|---:|---:|---:|---|\n",
    );
    for (name, p) in [("mpc-hold", HOLD), ("mpc-velocity", VELOCITY), ("mpc-joint", JOINT)] {
        for (far, cores) in [(0, 1), (0, 2), (8, 1), (8, 2)] {
            let mut c = cfg.clone();
            c.eval.mpc_far_moves = far;
            let sc = c.validate().expect("the preset validates");
            let mut oracles: Vec<Oracle> = (0..cores).map(|_| Oracle::knowing(&sc, 8, FlightOf::Eval(0))).collect();
            std::hint::black_box(closed_loop(&sc, p, 0, &mut oracles));
            let mut times: Vec<f64> = (0..7)
                .map(|_| {
                    let start = Instant::now();
                    std::hint::black_box(closed_loop(&sc, p, 0, &mut oracles));
                    start.elapsed().as_secs_f64()
                })
                .collect();
            times.sort_by(f64::total_cmp);
            let median = times[times.len() / 2];
            let line = format!(
                "| `{name}` | {far} | {cores} | {median:.3} | {:.2} | {} |\n",
                median * 1e3 / sc.steps as f64,
                skycell::memory::cpu_model()
            );
            print!("{line}");
            md += &line;
        }
    }
    if let Some(path) = std::env::var_os("SKYCELL_BENCH_MD") {
        std::fs::write(path, md).expect("SKYCELL_BENCH_MD is writable");
    }
}
