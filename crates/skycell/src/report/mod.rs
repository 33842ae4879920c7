//! Records and writers: flat `Serialize` structs and the bytes of the files
//! a run writes (CSV, JSON, SVG, PNG). Writers only format: the binary owns
//! the files. Everything written out uses ordered containers, so the same
//! run gives the same bytes.

pub mod capabilities;
pub mod csv;
pub mod docs;
#[cfg(feature = "figures")]
pub mod figures;
pub mod npy;
pub mod paths;
pub mod policy;
pub mod raster;
pub mod replay;
pub mod tally;

use serde::{Deserialize, Serialize};

use crate::scenario::{Scenario, Size};
use crate::stats::MeanCi;
use crate::training::{EpisodeRecord, Evaluation};

/// `summary.json` of a training run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// skycell version.
    pub version: String,
    /// Name of the config (file stem, or "paper" for the built-in defaults).
    pub config_name: String,
    /// The run's seed.
    pub seed: u64,
    /// J, K, N, M.
    pub scenario: Size,
    /// Evaluation of the greedy policy.
    pub eval: Evaluation,
    /// The training.
    pub train: TrainSummary,
    /// Baselines evaluated on the same fading draws.
    pub baselines: Baselines,
    /// Per ABS, the first greedy evaluation flight as `[x_m, y_m]` cell
    /// centres from start to landing.
    pub trajectories: Vec<Vec<[f64; 2]>>,
    /// With several altitude levels: the height of each point of
    /// `trajectories`, m (empty with one level).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub heights_m: Vec<Vec<f64>>,
    /// Every evaluation flight's cells, per ABS (`actions.csv`; not in
    /// summary.json).
    #[serde(skip)]
    pub flight_paths: Vec<Vec<Vec<usize>>>,
}

/// The training part of a summary.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainSummary {
    /// Episodes trained.
    pub episodes: usize,
    /// Wall time of the training loop, seconds (not reproducible).
    pub wall_s: f64,
    /// Environment steps (one step = all ABSs moving once).
    pub env_steps: u64,
    /// Environment steps per second of wall time (not reproducible).
    pub env_steps_per_s: f64,
    /// Mean average sum-rate of the last 10% of episodes (exploring),
    /// bits/s/Hz.
    pub final_avg_sum_rate: MeanCi,
    /// Steps in which best-response coupling hit its round cap.
    pub best_response_capped: u64,
    /// The run's peak memory as estimated from its config before it ran
    /// (`skycell train --dry-run`), MiB.
    #[serde(default)]
    pub memory_estimate_mb: f64,
    /// The process's measured peak resident memory when the run's outputs
    /// were written, MiB (Linux; 0 where unknown; not reproducible).
    #[serde(default)]
    pub peak_memory_mb: f64,
}

/// Baselines beside the learned policy.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Baselines {
    /// Flying straight (staircase) to the final cell.
    pub direct: Evaluation,
}

impl Summary {
    /// Evaluates a finished training (greedy policy and direct flight on
    /// the same evaluation draws) and summarises it: what `summary.json`
    /// holds, for the CLI and the Python bindings alike.
    pub fn of_training(
        sc: &std::sync::Arc<Scenario>,
        config_name: &str,
        run: &crate::training::TrainOutcome,
    ) -> Summary {
        let tally = tally::TrainTally::of(&run.records);
        Self::of_tally(sc, config_name, &run.agents, &tally, run.wall_s, run.env_steps)
    }

    /// [`Summary::of_training`] from a tally fed while the run trained
    /// (the CLI's runs, which keep no records in memory); `wall_s` and
    /// `env_steps` are those of the training loop.
    pub fn of_tally(
        sc: &std::sync::Arc<Scenario>,
        config_name: &str,
        agents: &[crate::agent::QTable],
        tally: &tally::TrainTally,
        wall_s: f64,
        env_steps: u64,
    ) -> Summary {
        let flights = sc.config.eval.flights;
        let (eval, greedy_flights) = crate::training::evaluate_greedy(sc, agents, flights);
        let direct_policy = crate::policy::Direct { grid: &sc.grid, end: &sc.end };
        let (direct, _) = crate::training::evaluate(sc, &direct_policy, flights);
        Summary {
            version: crate::VERSION.into(),
            config_name: config_name.into(),
            seed: sc.config.seed,
            scenario: sc.size(),
            train: TrainSummary {
                episodes: tally.episodes,
                wall_s,
                env_steps: tally.env_steps,
                env_steps_per_s: env_steps as f64 / wall_s.max(1e-12),
                final_avg_sum_rate: tally.final_avg_sum_rate(),
                best_response_capped: tally.best_response_capped,
                memory_estimate_mb: (crate::memory::training(&sc.config).total() + crate::memory::PROCESS_BASE) as f64
                    / (1u64 << 20) as f64,
                peak_memory_mb: 0.0,
            },
            trajectories: greedy_flights
                .first()
                .map(|f| f.path.iter().map(|p| path_m(sc, p)).collect())
                .unwrap_or_default(),
            heights_m: greedy_flights.first().map(|f| path_heights(sc, &f.path)).unwrap_or_default(),
            flight_paths: greedy_flights.into_iter().map(|f| f.path).collect(),
            eval,
            baselines: Baselines { direct },
        }
    }
}

/// Columns of each ABS in a row of `metrics.csv`.
const PER_ABS: usize = 5;

/// The header of `metrics.csv`: `episode,steps,avg_sum_rate`, then per ABS
/// j `rate_abs{j},return_abs{j},arrived_abs{j},collisions_abs{j},energy_j_abs{j}`
/// (the flight's propulsion energy, J).
pub fn metrics_header(num_abs: usize) -> Vec<String> {
    let mut header = vec!["episode".to_string(), "steps".into(), "avg_sum_rate".into()];
    for j in 0..num_abs {
        header.extend([
            format!("rate_abs{j}"),
            format!("return_abs{j}"),
            format!("arrived_abs{j}"),
            format!("collisions_abs{j}"),
            format!("energy_j_abs{j}"),
        ]);
    }
    header
}

/// One row of `metrics.csv`.
#[derive(Serialize)]
struct MetricsRow {
    episode: usize,
    steps: usize,
    #[serde(serialize_with = "csv::shortest")]
    avg_sum_rate: f64,
    abs: Vec<AbsColumns>,
}

/// The columns of one ABS in a row of `metrics.csv`.
#[derive(Serialize)]
struct AbsColumns(
    #[serde(serialize_with = "csv::shortest")] f64,
    #[serde(serialize_with = "csv::shortest")] f64,
    u8,
    u32,
    #[serde(serialize_with = "csv::shortest")] f64,
);

fn metrics_row(r: &EpisodeRecord) -> MetricsRow {
    MetricsRow {
        episode: r.episode,
        steps: r.steps,
        avg_sum_rate: r.avg_sum_rate,
        abs: r.abs.iter().map(|a| AbsColumns(a.rate, a.ret, u8::from(a.arrived), a.collisions, a.energy_j)).collect(),
    }
}

/// Writes `metrics.csv` to `W`: [`metrics_header`], then a row per
/// [`MetricsWriter::append`] (a run streams its episodes through one).
pub struct MetricsWriter<W: std::io::Write> {
    csv: ::csv::Writer<W>,
}

impl<W: std::io::Write> MetricsWriter<W> {
    /// The header for `num_abs` ABSs, written to `w`.
    pub fn new(w: W, num_abs: usize) -> std::io::Result<Self> {
        let mut m = Self::appending(w);
        m.csv.write_record(metrics_header(num_abs))?;
        Ok(m)
    }

    /// Rows only, appended to a `metrics.csv` that has its header.
    pub fn appending(w: W) -> Self {
        Self { csv: ::csv::WriterBuilder::new().has_headers(false).from_writer(w) }
    }

    /// One episode's row.
    pub fn append(&mut self, record: &EpisodeRecord) -> std::io::Result<()> {
        self.csv.serialize(metrics_row(record)).map_err(std::io::Error::other)
    }

    /// Everything written so far, passed on to `W` (then `W` may sync).
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.csv.flush()
    }

    /// `W`, after a flush.
    pub fn get_ref(&self) -> &W {
        self.csv.get_ref()
    }

    /// `W`, flushed.
    pub fn into_inner(self) -> std::io::Result<W> {
        self.csv.into_inner().map_err(|e| e.into_error())
    }
}

/// `metrics.csv`: [`metrics_header`], then one row per episode.
pub fn metrics_csv(num_abs: usize, records: &[EpisodeRecord]) -> Vec<u8> {
    let mut w = MetricsWriter::new(Vec::new(), num_abs).expect("write to memory");
    records.iter().for_each(|r| w.append(r).expect("write to memory"));
    w.into_inner().expect("flush to memory")
}

/// A `metrics.csv` that cannot be read back: the row (1-based, after the
/// header; none for the header) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("metrics.csv {}: {rule}", row.map_or("header".to_string(), |r| format!("row {r}")))]
pub struct MetricsError {
    /// The row at fault.
    pub row: Option<usize>,
    /// What is wrong.
    pub rule: String,
}

/// Parses `metrics.csv` back into records (for tools that read a run).
pub fn parse_metrics_csv(num_abs: usize, bytes: &[u8]) -> Result<Vec<EpisodeRecord>, MetricsError> {
    let mut out = Vec::new();
    read_metrics_rows(num_abs, bytes, usize::MAX, |r| out.push(r))?;
    Ok(out)
}

/// Streams the first `rows` records of a `metrics.csv` from `r` to `each`
/// (what follows, possibly a row cut short by a kill, is not read), one at
/// a time. Returns how many there were and the byte length of the header
/// and those rows.
pub fn read_metrics_rows(
    num_abs: usize,
    r: impl std::io::Read,
    rows: usize,
    mut each: impl FnMut(EpisodeRecord),
) -> Result<(usize, u64), MetricsError> {
    let mut r = ::csv::Reader::from_reader(r);
    r.headers().map_err(|e| MetricsError { row: None, rule: e.to_string() })?;
    let mut row = ::csv::StringRecord::new();
    let mut count = 0;
    while count < rows {
        let at = |rule: String| MetricsError { row: Some(count + 1), rule };
        if !r.read_record(&mut row).map_err(|e| at(e.to_string()))? {
            break;
        }
        if row.len() != 3 + PER_ABS * num_abs {
            return Err(at(format!("{} columns, expected {}", row.len(), 3 + PER_ABS * num_abs)));
        }
        let f = |k: usize| -> Result<f64, MetricsError> {
            row[k].parse::<f64>().map_err(|e| at(format!("column {k}: {e}")))
        };
        let abs = (0..num_abs)
            .map(|j| {
                let b = 3 + PER_ABS * j;
                Ok(crate::training::AbsRecord {
                    rate: f(b)?,
                    ret: f(b + 1)?,
                    arrived: f(b + 2)? != 0.0,
                    collisions: f(b + 3)? as u32,
                    energy_j: f(b + 4)?,
                })
            })
            .collect::<Result<Vec<_>, MetricsError>>()?;
        each(EpisodeRecord {
            episode: f(0)? as usize,
            steps: f(1)? as usize,
            avg_sum_rate: f(2)?,
            abs,
            best_response_capped: 0,
        });
        count += 1;
    }
    Ok((count, r.position().byte()))
}

/// Cell centres of a path of places.
pub fn path_m(sc: &Scenario, cells: &[usize]) -> Vec<[f64; 2]> {
    cells.iter().map(|&c| sc.grid.centre(c)).collect()
}

/// With several altitude levels, the heights of each path's places, m;
/// empty with one level (the 2D records stay as they were).
pub fn path_heights(sc: &Scenario, paths: &[Vec<usize>]) -> Vec<Vec<f64>> {
    if sc.grid.levels() == 1 {
        return Vec::new();
    }
    paths.iter().map(|p| p.iter().map(|&c| sc.grid.height_m(c)).collect()).collect()
}

/// The places of a recorded path: its points snapped to their cells, at the
/// level of `heights_m` (the lowest level where no height is recorded or it
/// is not a level).
pub fn places_of(sc: &Scenario, points: &[[f64; 2]], heights_m: Option<&Vec<f64>>) -> Vec<usize> {
    points
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let h = heights_m.and_then(|h| h.get(i));
            let level = h.and_then(|&h| sc.grid.level_at(h)).unwrap_or(0);
            sc.grid.place(sc.grid.snap(x), level)
        })
        .collect()
}

/// Trailing moving average with window `w` (shorter at the start).
pub fn moving_average(xs: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    let mut out = Vec::with_capacity(xs.len());
    let mut acc = 0.0;
    for i in 0..xs.len() {
        acc += xs[i];
        if i >= w {
            acc -= xs[i - w];
        }
        out.push(acc / (i + 1).min(w) as f64);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::training::AbsRecord;

    #[test]
    fn metrics_round_trip_and_header() {
        let recs = vec![EpisodeRecord {
            episode: 0,
            steps: 58,
            avg_sum_rate: 12.5,
            abs: vec![AbsRecord { rate: 6.25, ret: -3.5, arrived: true, collisions: 0, energy_j: 73_080.5 }; 2],
            best_response_capped: 0,
        }];
        let bytes = metrics_csv(2, &recs);
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.starts_with(
            "episode,steps,avg_sum_rate,rate_abs0,return_abs0,arrived_abs0,collisions_abs0,energy_j_abs0,rate_abs1,return_abs1,arrived_abs1,collisions_abs1,energy_j_abs1\n0,58,12.5,6.25,-3.5,1,0,73080.5,"
        ));
        assert_eq!(parse_metrics_csv(2, &bytes).unwrap(), recs);
    }

    #[test]
    fn moving_average_by_hand() {
        assert_eq!(moving_average(&[1.0, 3.0, 5.0, 7.0], 2), vec![1.0, 2.0, 4.0, 6.0]);
    }
}
