//! The battery mask never lets a flight run dry: over random grids, levels,
//! start and end places, windows and batteries (from just enough for the
//! shortest landing flight to three times that), random flights that take
//! any allowed move land by the deadline with the battery never overdrawn.

use proptest::prelude::*;
use skycell::channel::fading::FadingRng;
use skycell::config::{Arrival, Config};
use skycell::energy::BATTERY_SLACK;
use skycell::environment::Environment;
use skycell::rng::{Stream, below, stream_rng};

/// A cell (ix, iy) and a level index.
type Place = (usize, usize, usize);

/// A small scenario of `grid` cells a side over 100 m cells, the given
/// levels, one ABS per (start, end) pair, T steps and a battery of `share`
/// times the shortest landing flight's energy of the hungriest ABS.
fn scenario(
    grid: usize,
    levels: &[f64],
    places: &[(Place, Place)],
    steps: usize,
    share: f64,
    arrival: Arrival,
) -> Option<std::sync::Arc<skycell::scenario::Scenario>> {
    let mut c = Config::default();
    c.area.grid = grid;
    c.area.x_max = 100.0 * grid as f64;
    c.area.y_max = 100.0 * grid as f64;
    c.abs.altitudes_m = levels.to_vec();
    let centre = |x: usize, y: usize| [x as f64 * 100.0 + 50.0, y as f64 * 100.0 + 50.0];
    c.abs.start = places.iter().map(|p| centre(p.0.0, p.0.1)).collect();
    c.abs.end = places.iter().map(|p| centre(p.1.0, p.1.1)).collect();
    c.abs.start_height_m = places.iter().map(|p| levels[p.0.2]).collect();
    c.abs.end_height_m = places.iter().map(|p| levels[p.1.2]).collect();
    c.flight.steps = steps;
    c.flight.arrival = arrival;
    c.users.positions = vec![[60.0, 70.0], [100.0 * grid as f64 - 30.0, 40.0]];
    c.gbs.position = [50.0 * grid as f64, 50.0 * grid as f64];
    let sc = c.clone().validate().ok()?;
    let need =
        (0..sc.num_abs()).map(|j| sc.energy().to_land(sc.grid(), sc.start()[j], sc.end()[j])).fold(0.0, f64::max);
    c.abs.battery_j = need * share;
    c.validate().ok()
}

fn place() -> impl Strategy<Value = Place> {
    (0usize..4, 0usize..4, 0usize..3)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_flights_never_run_dry_and_always_land(
        pairs in prop::collection::vec((place(), place()), 1..4),
        levels in prop_oneof![Just(vec![100.0]), Just(vec![50.0, 100.0]), Just(vec![50.0, 120.0, 200.0])],
        steps in 6usize..30,
        share in 1.0f64..3.0,
        free in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let levels_n = levels.len();
        let pairs: Vec<_> = pairs
            .into_iter()
            .map(|(a, b)| ((a.0, a.1, a.2 % levels_n), (b.0, b.1, b.2 % levels_n)))
            .collect();
        let arrival = if free { Arrival::Free } else { Arrival::Deadline };
        let Some(sc) = scenario(4, &levels, &pairs, steps, share, arrival) else {
            // Start equal to end, or too far for the window: refused, not flown.
            return Ok(());
        };
        let battery = sc.energy().battery_j.expect("a battery");
        let mut env = Environment::new(&sc);
        let mut rng = stream_rng(seed, Stream::EvalAgent, &[0]);
        let mut fading = FadingRng::for_stream(seed, Stream::EvalFading, &[0]);
        let mut actions = vec![0; sc.num_abs()];
        loop {
            for (j, a) in actions.iter_mut().enumerate() {
                if !env.landed()[j] {
                    let mask = env.mask(j);
                    prop_assert!(!mask.is_empty(), "ABS {j} has no move at step {}", env.t() + 1);
                    *a = mask.nth(below(&mut rng, mask.count()) as usize);
                }
            }
            let out = env.step(&actions, &mut fading).clone();
            for j in 0..sc.num_abs() {
                prop_assert!(out.spent_j[j] <= battery * (1.0 + BATTERY_SLACK), "ABS {j} spent {} of {battery}", out.spent_j[j]);
            }
            if out.done {
                break;
            }
        }
        // Under the deadline every ABS landed; without it, one still in the
        // air at T can still reach its end on what is left.
        for j in 0..sc.num_abs() {
            if free {
                let left = battery * (1.0 + BATTERY_SLACK) - env.last_outcome().spent_j[j];
                prop_assert!(env.landed()[j] || sc.energy().to_land(sc.grid(), env.cells()[j], sc.end()[j]) <= left);
            } else {
                prop_assert!(env.landed()[j], "ABS {j} landed (t = {})", env.t());
            }
        }
    }
}
