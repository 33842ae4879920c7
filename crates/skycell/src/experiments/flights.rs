//! Every evaluation flight of a comparison, one by one: its values
//! (`per_flight.csv`) and its moves (`actions.csv`), so that a method's gap
//! to the reference carries a paired interval (the per-flight differences,
//! on the same fading draws) and an outside method can be scored on the
//! same flights.

use serde::{Deserialize, Serialize};

use crate::report::csv::{records, shortest};
use crate::scenario::Scenario;
use crate::stats::MeanCi;
use crate::training::Flight;

/// One evaluation flight of one method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlightValues {
    /// The flight's average sum-rate, (1/T) sum_t sum_j F1_j(t), bit/s/Hz.
    pub sum_rate: f64,
    /// Propulsion energy of all ABSs, kJ.
    pub energy_kj: f64,
    /// The RL reward summed over ABSs and steps.
    pub reward: f64,
    /// ABSs landed by step T.
    pub arrived: usize,
    /// Collision events.
    pub collisions: u32,
}

impl FlightValues {
    /// The values of a flown flight.
    pub fn of(f: &Flight) -> Self {
        Self {
            sum_rate: f.avg_sum_rate,
            energy_kj: f.abs.iter().map(|a| a.energy_j).sum::<f64>() * 1e-3,
            reward: f.abs.iter().map(|a| a.ret).sum(),
            arrived: f.abs.iter().filter(|a| a.arrived).count(),
            collisions: f.abs.iter().map(|a| a.collisions).sum(),
        }
    }
}

/// The half-width of the paired 95% CI of the gap of `method` to
/// `reference`, percent of the reference's mean: the CI of the per-flight
/// differences of their sum-rates (the same flights, the same draws).
/// `None` when the flights do not pair (counts differ, none).
pub fn paired_gap_ci95_pct(method: &[FlightValues], reference: &[FlightValues]) -> Option<f64> {
    if method.len() != reference.len() || method.is_empty() {
        return None;
    }
    let diffs: Vec<f64> = reference.iter().zip(method).map(|(r, m)| r.sum_rate - m.sum_rate).collect();
    let mean_ref = reference.iter().map(|r| r.sum_rate).sum::<f64>() / reference.len() as f64;
    Some(100.0 * MeanCi::of(&diffs).ci95 / mean_ref)
}

/// `per_flight.csv`: `method,flight,sum_rate,energy_kj,reward,arrived,collisions`.
pub fn per_flight_csv<'a>(methods: impl IntoIterator<Item = (&'a str, &'a [FlightValues])>) -> Vec<u8> {
    #[derive(Serialize)]
    struct Row<'a> {
        method: &'a str,
        flight: usize,
        #[serde(serialize_with = "shortest")]
        sum_rate: f64,
        #[serde(serialize_with = "shortest")]
        energy_kj: f64,
        #[serde(serialize_with = "shortest")]
        reward: f64,
        arrived: usize,
        collisions: u32,
    }
    records(methods.into_iter().flat_map(|(method, values)| {
        values.iter().enumerate().map(move |(flight, v)| Row {
            method,
            flight,
            sum_rate: v.sum_rate,
            energy_kj: v.energy_kj,
            reward: v.reward,
            arrived: v.arrived,
            collisions: v.collisions,
        })
    }))
}

/// One move of one ABS: from its place at `step` to its place at
/// `step + 1`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ActionRow {
    /// The method (optional in a file to score: one method per file).
    #[serde(default)]
    pub method: String,
    /// The evaluation flight.
    pub flight: usize,
    /// The step the move starts at, 0-based.
    pub step: usize,
    /// The ABS, 0-based.
    pub abs: usize,
    /// The action index (docs/model.md 2: 0 +x, 1 -x, 2 +y, 3 -y, 4 up, 5 down).
    pub action: usize,
}

/// The moves of `paths[f][j]` (each ABS's cells from its start to its
/// landing), as `actions.csv` rows.
pub fn action_rows<'a>(
    sc: &'a Scenario,
    method: &'a str,
    paths: &'a [Vec<Vec<usize>>],
) -> impl Iterator<Item = ActionRow> + 'a {
    paths.iter().enumerate().flat_map(move |(flight, abs)| {
        abs.iter().enumerate().flat_map(move |(j, cells)| {
            cells.windows(2).enumerate().map(move |(step, w)| ActionRow {
                method: method.to_string(),
                flight,
                step,
                abs: j,
                action: sc.grid.action_between(w[0], w[1]).expect("a flown path moves one place a step"),
            })
        })
    })
}

/// `actions.csv` of several methods: `method,flight,step,abs,action`.
pub fn actions_csv<'a>(
    sc: &'a Scenario,
    methods: impl IntoIterator<Item = (&'a str, &'a [Vec<Vec<usize>>])>,
) -> Vec<u8> {
    records(methods.into_iter().flat_map(|(m, p)| action_rows(sc, m, p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(rates: &[f64]) -> Vec<FlightValues> {
        rates
            .iter()
            .map(|&sum_rate| FlightValues { sum_rate, energy_kj: 0.0, reward: 0.0, arrived: 2, collisions: 0 })
            .collect()
    }

    #[test]
    fn the_paired_interval_is_that_of_the_differences_and_narrower_than_the_rows_when_flights_covary() {
        // Flights that vary together: the difference is constant.
        let reference = values(&[100.0, 120.0, 80.0, 110.0]);
        let method = values(&[99.0, 119.0, 79.0, 109.0]);
        assert_eq!(paired_gap_ci95_pct(&method, &reference), Some(0.0));
        // Differences 1, 3: mean 2, sd sqrt(2), t(0.975, 1) = 12.706.
        let (r, m) = (values(&[100.0, 100.0]), values(&[99.0, 97.0]));
        let ci = paired_gap_ci95_pct(&m, &r).unwrap();
        assert!((ci - 12.706).abs() < 1e-3, "{ci}");
        assert_eq!(paired_gap_ci95_pct(&m[..1], &r), None);
    }

    #[test]
    fn actions_are_the_moves_between_the_places_of_a_path() {
        let sc = crate::config::tiny().validate().unwrap();
        // Cell 0 -> 1 (+x) -> 7 (+y) -> 6 (-x) -> 0 (-y) on the 6 x 6 grid.
        let paths = vec![vec![vec![0, 1, 7, 6, 0], vec![5]]];
        let rows: Vec<ActionRow> = action_rows(&sc, "m", &paths).collect();
        let acts: Vec<usize> = rows.iter().map(|r| r.action).collect();
        assert_eq!(acts, [0, 2, 1, 3]);
        assert!(rows.iter().all(|r| r.abs == 0 && r.flight == 0));
        let text = String::from_utf8(actions_csv(&sc, [("m", paths.as_slice())])).unwrap();
        assert!(text.starts_with("method,flight,step,abs,action\nm,0,0,0,0\nm,0,1,0,2\n"), "{text}");
    }
}
