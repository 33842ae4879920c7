//! Golden values under fixed seeds: the random streams and one flight of the
//! paper scenario. A change here changes every published number: do it on
//! purpose, state it, and update the README's numbers.

use skycell::channel::fading::FadingRng;
use skycell::policy::Direct;
use skycell::rng::{Stream, derive_seed};
use skycell::scenario::Scenario;
use skycell::training::fly;

#[test]
fn stream_seeds_are_stable() {
    assert_eq!(derive_seed(1, Stream::TrainFading, &[0]), GOLDEN_SEED);
}

#[test]
fn fading_draws_are_stable() {
    let mut r = FadingRng::new(1);
    let mut v = [0.0; 6];
    r.fill_exp1(&mut v);
    let bits: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
    assert_eq!(bits, GOLDEN_DRAWS.to_vec(), "draws {v:?}");
}

#[test]
fn the_direct_flight_of_the_paper_scenario_is_stable() {
    let sc = Scenario::paper();
    let f = fly(&sc, &Direct { grid: sc.grid(), end: sc.end() }, 0);
    assert_eq!(f.avg_sum_rate.to_bits(), GOLDEN_DIRECT.to_bits(), "avg sum-rate {:.17}", f.avg_sum_rate);
}

const GOLDEN_SEED: u64 = 5916134999949839706;
const GOLDEN_DRAWS: [u64; 6] = [
    4603374606589383883,
    4614068703127053433,
    4603393897027793206,
    4602830471071237201,
    4600312898436547233,
    4611271968905318543,
];
/// 45.63583121753239880 bit/s/Hz.
const GOLDEN_DIRECT: f64 = f64::from_bits(4631619489574062572);
