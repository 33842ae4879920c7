//! The receding-horizon planners' cost: `cargo bench -p skycell --bench mpc`.
//!
//! One 100-step flight of the paper's scenario among pedestrians
//! (configs/pedestrians.toml: J = 2, the 30 x 30 grid, 8 fading samples),
//! re-planned at every step by `mpc-hold` and by `mpc-velocity`, each with
//! one oracle (one core) and with two (the tables' places shared by both
//! cores).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use skycell::config::Config;
use skycell::mobility::FlightOf;
use skycell::planning::Oracle;
use skycell::planning::mpc::{Predictor, closed_loop};

fn mpc(c: &mut Criterion) {
    let cfg = Config::from_toml_str(include_str!("../../../configs/pedestrians.toml")).expect("the preset parses");
    let sc = cfg.validate().expect("the preset validates");
    for (name, p) in [("hold", Predictor::Hold), ("velocity", Predictor::Velocity)] {
        for workers in [1, 2] {
            let mut oracles: Vec<Oracle> = (0..workers).map(|_| Oracle::knowing(&sc, 8, FlightOf::Eval(0))).collect();
            c.bench_function(&format!("mpc_{name}_flight_pedestrians_{workers}_cores"), |b| {
                b.iter(|| black_box(closed_loop(&sc, p, 0, &mut oracles)))
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(8));
    targets = mpc
}
criterion_main!(benches);
