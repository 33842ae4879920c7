//! What a building map costs the step when users move:
//! `cargo bench -p skycell --bench moving_map` (with `SKYCELL_BENCH_MD=FILE`,
//! the table is also written there: docs/munich/moving-map.md).
//!
//! With users who stand still, a map's line-of-sight decisions are made once
//! per (place, user) link when the scenario is built, and the step reads the
//! gain table (the `step_ratio` bench: the same speed as the paper's step).
//! Users who move re-decide every link of the step: (J + 1) x K marches
//! through the raster, one per transmitter and user. Three steps of the
//! Munich scenario (configs/munich.toml: J = 2, K = 20, the 563 x 445 map of
//! 2.5 m pixels) alternate in short blocks, so all three see the same
//! machine: users standing still on the map; users moving (random waypoint)
//! under the paper's statistical channel over the same area; the same moving
//! users on the map. The medians of the per-round ratios are printed.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

use skycell::channel::fading::FadingRng;
use skycell::config::{ChannelConfig, Config};
use skycell::environment::Environment;
use skycell::rng::Stream;
use skycell::scenario::Scenario;

const CALLS: u32 = 500;
const ROUNDS: usize = 31;

/// Steps of one scenario: each flying ABS takes the first allowed move in a
/// rotating order (a new flight whenever the last one is over).
struct Steps {
    env: Environment,
    rng: FadingRng,
    turn: usize,
    actions: Vec<usize>,
}

impl Steps {
    fn of(sc: &Arc<Scenario>) -> Self {
        let rng = FadingRng::for_stream(3, Stream::TrainFading, &[0]);
        Self { env: Environment::new(sc), rng, turn: 0, actions: vec![0; sc.num_abs()] }
    }

    #[inline]
    fn run(&mut self) {
        if self.env.done() {
            self.env.reset();
        }
        self.turn += 1;
        for j in 0..self.actions.len() {
            let mask = self.env.mask(j);
            self.actions[j] = (0..4).map(|a| (a + self.turn) % 4).find(|&a| mask.contains(a)).unwrap_or(0);
        }
        black_box(self.env.step(&self.actions, &mut self.rng).rate[0]);
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut munich = Config::from_toml_str(include_str!("../../../configs/munich.toml")).expect("the preset parses");
    munich.channel.map = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/munich/munich.npy").into();
    let mut moving = munich.clone();
    moving.users.mobility = "random-waypoint".into();
    let mut statistical = moving.clone();
    statistical.channel = ChannelConfig::default();
    let build = |c: &Config| Steps::of(&c.validate().expect("the Munich scenario validates"));
    let (mut still, mut free, mut map) = (build(&munich), build(&statistical), build(&moving));
    let time = |s: &mut Steps| {
        let t0 = Instant::now();
        for _ in 0..CALLS {
            s.run();
        }
        t0.elapsed().as_secs_f64() * 1e9 / f64::from(CALLS)
    };
    for _ in 0..3 {
        time(&mut still);
        time(&mut free);
        time(&mut map);
    }
    let (mut ns, mut moving_over_still, mut map_over_free) = ([vec![], vec![], vec![]], vec![], vec![]);
    for _ in 0..ROUNDS {
        let (s, f, m) = (time(&mut still), time(&mut free), time(&mut map));
        ns[0].push(s);
        ns[1].push(f);
        ns[2].push(m);
        moving_over_still.push(f / s);
        map_over_free.push(m / f);
    }
    let [s, f, m] = ns.map(|mut v| median(&mut v));
    let (r_free, r_map) = (median(&mut moving_over_still), median(&mut map_over_free));
    let sc = moving.validate().expect("validated above");
    let marches = (sc.num_abs() + usize::from(sc.gbs().is_some())) * sc.users().len();
    let cpu = skycell::memory::cpu_model();
    let md = format!(
        "| step of the Munich scenario (J = 2, K = 20) | ns per step (median of {ROUNDS} blocks of {CALLS}) | ratio (median of the rounds') | CPU |\n\
         |---|---:|---:|---|\n\
         | users standing still, map (decided once per link) | {s:.0} | 1 | {cpu} |\n\
         | users moving, statistical channel (al-hourani) | {f:.0} | {r_free:.2} x the still step | {cpu} |\n\
         | users moving, map ({marches} marches per step) | {m:.0} | {r_map:.1} x the statistical moving step | {cpu} |\n"
    );
    print!("{md}");
    if let Some(path) = std::env::var_os("SKYCELL_BENCH_MD") {
        std::fs::write(path, md).expect("SKYCELL_BENCH_MD is writable");
    }
}
