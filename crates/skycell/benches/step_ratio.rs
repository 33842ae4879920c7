//! The environment step against its own fading draws, interleaved:
//! `cargo bench -p skycell --bench step_ratio`.
//!
//! Criterion's `env_step_paper` and `fading_480_draws_skycell` run one after
//! the other, seconds apart; on a shared machine whose speed drifts by tens
//! of per cent within a minute their ratio then drifts too. Here the two
//! alternate in short blocks (each block times 20,000 calls of one), so both
//! see the same machine; the median over the blocks of each, and the median
//! of the per-round ratios, are printed. The workloads are the criterion
//! benchmarks' own (`common`): a step of the paper scenario with both ABSs
//! flying, and its 480 Exp(1) draws. Two more steps alternate with them:
//! the paper scenario under 3GPP UMa-AV and under a building map (an open
//! 30 x 30 map of the paper's area, `tests/data/maps/open.npy`), each
//! against the paper step of its round: the channel model only fills the
//! mean-gain table, so these ratios should be 1. And two with `[abs]
//! speeds_mps = [0, 10, 20]` (hover, one and two cells a step), against the
//! paper step of their round: the paper's flights, and flights of two-cell
//! moves back and forth (right x2 and left x2, ABS 1 mirrored), whose
//! collisions are checked at the step's two sub-instants.

mod common;

use std::time::Instant;

const CALLS: u32 = 20_000;
const ROUNDS: usize = 101;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The paper scenario under another `[channel] model`.
fn paper_under(model: &str) -> common::PaperStep {
    let mut c = skycell::config::Config::default();
    c.channel.model = model.into();
    if model == skycell::channel::map::MODEL_NAME {
        c.channel.map = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/maps/open.npy").into();
        c.channel.map_pixel_m = 100.0;
    }
    common::PaperStep::of(&c.validate().expect("the paper scenario under another channel"))
}

/// The paper scenario with hover and speeds of one and two cells a step.
fn paper_with_speeds() -> std::sync::Arc<skycell::scenario::Scenario> {
    let mut c = skycell::config::Config::default();
    c.abs.speeds_mps = vec![0.0, 10.0, 20.0];
    c.validate().expect("the paper scenario with speeds")
}

fn main() {
    let mut paper_step = common::PaperStep::new();
    let speeds = paper_with_speeds();
    let mut speeds_step = common::PaperStep::of(&speeds);
    let mut fast_step = common::PaperStep::of(&speeds).with_moves([4, 5], true);
    let mut uma_step = paper_under("3gpp-uma-av");
    let mut map_step = paper_under(skycell::channel::map::MODEL_NAME);
    let mut paper_draws = common::PaperDraws::new();
    let mut step = || paper_step.run();
    let mut draws = || paper_draws.run();
    let mut uma = || uma_step.run();
    let mut map = || map_step.run();
    let mut same = || speeds_step.run();
    let mut fast = || fast_step.run();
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
        time(&mut uma);
        time(&mut map);
        time(&mut same);
        time(&mut fast);
    }
    let (mut ds, mut ss, mut rs) = (Vec::new(), Vec::new(), Vec::new());
    let (mut us, mut ms, mut vs, mut fs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        let d = time(&mut draws);
        let s = time(&mut step);
        us.push(time(&mut uma) / s);
        ms.push(time(&mut map) / s);
        vs.push(time(&mut same) / s);
        fs.push(time(&mut fast) / s);
        ds.push(d);
        ss.push(s);
        rs.push(s / d);
    }
    let (u, m, v, f) = (median(&mut us), median(&mut ms), median(&mut vs), median(&mut fs));
    let (d, s, r) = (median(&mut ds), median(&mut ss), median(&mut rs));
    let (lo, hi) = (rs[ROUNDS / 10], rs[ROUNDS - 1 - ROUNDS / 10]);
    println!("fading_480_draws_skycell  {d:8.1} ns (median of {ROUNDS} blocks)");
    println!("env_step_paper            {s:8.1} ns");
    println!("step / draws              {r:8.3} (median of the rounds' ratios; 10%-90%: {lo:.3}-{hi:.3})");
    println!("step 3gpp-uma-av / paper  {u:8.3} (median of the rounds' ratios)");
    println!("step map / paper          {m:8.3} (median of the rounds' ratios)");
    println!("step speeds / paper       {v:8.3} (the paper's flights; median of the rounds' ratios)");
    println!("step speeds x2 / paper    {f:8.3} (two-cell moves; median of the rounds' ratios)");
    // The artefact of docs/performance.md: SKYCELL_BENCH_JSON=FILE.
    if let Some(path) = std::env::var_os("SKYCELL_BENCH_JSON") {
        let json = serde_json::json!({
            "bench": "step_ratio",
            "version": skycell::VERSION,
            "cpu": skycell::memory::cpu_model(),
            "simd": common::simd_path(),
            "rounds": ROUNDS,
            "calls_per_block": CALLS,
            "draws_ns": d,
            "step_ns": s,
            "ratio": r,
            "ratio_p10": lo,
            "ratio_p90": hi,
            "uma_over_paper": u,
            "map_over_paper": m,
            "speeds_over_paper": v,
            "speeds_two_cells_over_paper": f,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&json).expect("JSON") + "\n")
            .expect("SKYCELL_BENCH_JSON is writable");
    }
}
