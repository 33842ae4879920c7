//! Policies as files: the Q-tables of a training run, with the config that
//! produced them and a checksum.
//!
//! Format `skycell-policy` version 1, a JSON object:
//! `{"format": "skycell-policy", "format_version": 1, "skycell_version",
//! "episodes_trained", "grid": M, "num_abs": J, "config": {...the full
//! config...}, "checksum": "<16 hex digits>", "q": [[Q(cell, action) for
//! cell in 0..M^2 for action in right, left, forward, backward] per ABS]}`.
//! Numbers round-trip exactly (shortest representation). The checksum is
//! FNV-1a 64 over the bit patterns of every Q value, in order, then J and M.

use serde::{Deserialize, Serialize};

use crate::agent::QTable;
use crate::config::Config;
use crate::error::PolicyError;
use crate::scenario::Scenario;

/// The format name.
pub const FORMAT: &str = "skycell-policy";
/// The format version this library writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// A saved policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// Always "skycell-policy".
    pub format: String,
    /// Format version.
    pub format_version: u32,
    /// The skycell version that wrote it.
    pub skycell_version: String,
    /// Training episodes behind the Q-tables.
    pub episodes_trained: usize,
    /// Grid side M.
    pub grid: usize,
    /// Number of ABSs J.
    pub num_abs: usize,
    /// The config of the training.
    pub config: Config,
    /// FNV-1a 64 of the Q values, hex.
    pub checksum: String,
    /// Q values per ABS, `cell * 4 + action` (empty when `q_npy` names
    /// the file that holds them).
    pub q: Vec<Vec<f64>>,
    /// The `.npy` file beside this one that holds the Q values (format
    /// `npy`: float64, shape (J, states, 4)), if not inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_npy: Option<String>,
}

/// FNV-1a, 64 bits: a small hash defined by this code (so its values never
/// change), for the policy checksum and the optimum cache's file names.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Hashes `bytes` in.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash as 16 hex digits.
    pub fn hex(self) -> String {
        format!("{:016x}", self.0)
    }
}

fn checksum<'a>(q: impl ExactSizeIterator<Item = &'a [f64]>, grid: usize) -> String {
    let mut h = Fnv1a::default();
    let tables = q.len();
    for t in q {
        for v in t {
            h.write(&v.to_bits().to_le_bytes());
        }
    }
    h.write(&(tables as u64).to_le_bytes());
    h.write(&(grid as u64).to_le_bytes());
    h.hex()
}

/// A policy file written straight from the live Q-tables (no copy of the
/// tables, no JSON text in memory): the same bytes as
/// [`PolicyFile::to_json`] of the same tables.
#[derive(Debug, Serialize)]
pub struct PolicyView<'a> {
    format: &'static str,
    format_version: u32,
    skycell_version: &'static str,
    episodes_trained: usize,
    grid: usize,
    num_abs: usize,
    config: &'a Config,
    checksum: String,
    q: Tables<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    q_npy: Option<&'a str>,
}

/// The Q values of every ABS, serialised as a list of lists (empty when
/// they go to a `.npy` file).
#[derive(Debug)]
struct Tables<'a>(&'a [QTable], bool);

impl Serialize for Tables<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let tables = if self.1 { &self.0[..0] } else { self.0 };
        s.collect_seq(tables.iter().map(|t| t.q.as_slice()))
    }
}

impl<'a> PolicyView<'a> {
    /// The view of trained Q-tables.
    pub fn new(sc: &'a Scenario, agents: &'a [QTable], episodes_trained: usize) -> Self {
        Self {
            format: FORMAT,
            format_version: FORMAT_VERSION,
            skycell_version: crate::VERSION,
            episodes_trained,
            grid: sc.grid.m,
            num_abs: sc.num_abs,
            config: &sc.config,
            checksum: checksum(agents.iter().map(|a| a.q.as_slice()), sc.grid.m),
            q: Tables(agents, false),
            q_npy: None,
        }
    }

    /// The same with the Q values in the `.npy` file `npy_name` (beside the
    /// JSON) instead of inline.
    pub fn with_npy(mut self, npy_name: &'a str) -> Self {
        self.q.1 = true;
        self.q_npy = Some(npy_name);
        self
    }

    /// Writes the JSON into `w` (buffer it).
    pub fn write_json(&self, w: impl std::io::Write) -> std::io::Result<()> {
        serde_json::to_writer(w, self).map_err(std::io::Error::other)
    }

    /// Writes the Q values as `.npy` into `w`: float64, shape (J, states, 4).
    pub fn write_npy(&self, w: impl std::io::Write) -> std::io::Result<()> {
        let states = self.q.0.first().map_or(0, |t| t.states);
        super::npy::write_f64(w, &[self.q.0.len(), states, 4], self.q.0.iter().map(|t| t.q.as_slice()))
    }
}

impl PolicyFile {
    /// The file of trained Q-tables.
    pub fn new(sc: &Scenario, agents: &[QTable], episodes_trained: usize) -> Self {
        let q: Vec<Vec<f64>> = agents.iter().map(|a| a.q.clone()).collect();
        Self {
            format: FORMAT.into(),
            format_version: FORMAT_VERSION,
            skycell_version: crate::VERSION.into(),
            episodes_trained,
            grid: sc.grid.m,
            num_abs: sc.num_abs,
            config: sc.config.clone(),
            checksum: checksum(q.iter().map(Vec::as_slice), sc.grid.m),
            q,
            q_npy: None,
        }
    }

    /// The JSON bytes.
    pub fn to_json(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("a policy serialises")
    }

    /// Reads and checks a policy file whose Q values are inline.
    pub fn from_json(bytes: &[u8]) -> Result<Self, PolicyError> {
        Self::from_json_with(bytes, |name| {
            Err(PolicyError::Format(format!(
                "its Q values are in `{name}`: load it with the file beside it (policy.npy)"
            )))
        })
    }

    /// Reads and checks a policy file; `npy(name)` gives the bytes of the
    /// `.npy` file it names when its Q values are not inline.
    pub fn from_json_with(
        bytes: &[u8],
        npy: impl FnOnce(&str) -> Result<Vec<u8>, PolicyError>,
    ) -> Result<Self, PolicyError> {
        let p: PolicyFile = serde_json::from_slice(bytes)
            .map_err(|e| PolicyError::Format(format!("not a skycell policy file: {e}")))?;
        p.checked_with(npy)
    }

    /// A parsed policy with its Q values read from the `.npy` file it may
    /// name (`npy(name)` gives its bytes) and checked: format, shape,
    /// finite values, checksum.
    fn checked_with(mut self, npy: impl FnOnce(&str) -> Result<Vec<u8>, PolicyError>) -> Result<Self, PolicyError> {
        let p = &mut self;
        if let Some(name) = p.q_npy.clone() {
            let raw = npy(&name)?;
            let (shape, values) =
                super::npy::read_f64(&raw).map_err(|e| PolicyError::Format(format!("{name}: {e}")))?;
            if shape.len() != 3 || shape[2] != 4 || shape[0] != p.num_abs {
                return Err(PolicyError::Format(format!(
                    "{name}: shape {shape:?}, expected (J = {}, states, 4)",
                    p.num_abs
                )));
            }
            // One table of states x 4 values per ABS (the shape check below
            // refuses a table of the wrong size).
            let per = shape[1] * 4;
            p.q = (0..p.num_abs).map(|j| values[j * per..(j + 1) * per].to_vec()).collect();
        }
        if p.format != FORMAT {
            return Err(PolicyError::Format(format!("`format` is {:?}, expected {FORMAT:?}", p.format)));
        }
        if p.format_version != FORMAT_VERSION {
            return Err(PolicyError::Format(format!(
                "`format_version` is {}, this skycell reads {FORMAT_VERSION}",
                p.format_version
            )));
        }
        if p.grid != p.config.area.grid {
            return Err(PolicyError::Format(format!(
                "`grid` is {} but its config's `[area] grid` is {}",
                p.grid, p.config.area.grid
            )));
        }
        // The shape from the config's keys alone: the caller validates the
        // config (and builds its gain table) once, when it needs a scenario.
        let states = p.config.state_space().count();
        if p.q.len() != p.num_abs || p.q.iter().any(|t| t.len() != states * 4) {
            return Err(PolicyError::Format(format!(
                "the Q-tables do not have J = {} tables of {states} states x 4 values",
                p.num_abs
            )));
        }
        if p.q.iter().flatten().any(|v| !v.is_finite()) {
            return Err(PolicyError::Format("a Q value is not finite".into()));
        }
        let sum = checksum(p.q.iter().map(Vec::as_slice), p.grid);
        if sum != p.checksum {
            return Err(PolicyError::Format(format!(
                "checksum mismatch: file says {}, content gives {sum} (damaged file?)",
                p.checksum
            )));
        }
        Ok(self)
    }

    /// The Q-tables, checked against a scenario's grid and ABS count.
    pub fn tables_for(&self, sc: &Scenario) -> Result<Vec<QTable>, PolicyError> {
        if self.grid != sc.grid.m {
            return Err(PolicyError::Mismatch(format!(
                "trained on a {0} x {0} grid, but the scenario's `[area] grid` = {1}",
                self.grid, sc.grid.m
            )));
        }
        if self.num_abs != sc.num_abs {
            return Err(PolicyError::Mismatch(format!(
                "trained for {} ABSs, but the scenario has {} (`[abs] start`)",
                self.num_abs, sc.num_abs
            )));
        }
        let states = sc.states().count();
        if self.q.iter().any(|t| t.len() != states * 4) {
            return Err(PolicyError::Mismatch(format!(
                "its Q-tables have {} states, the scenario's `[learning] state` and `[flight] steps` give {states}",
                self.q.first().map_or(0, |t| t.len() / 4)
            )));
        }
        Ok(self.q.iter().map(|q| QTable { states, actions: q.len() / states.max(1), q: q.clone() }).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_damage_detection() {
        let sc = Scenario::paper();
        let mut agents = vec![QTable::new(900, 0.0); 2];
        agents[1].q[17] = 0.1 + 0.2; // a value with a long decimal form
        let p = PolicyFile::new(&sc, &agents, 12);
        let bytes = p.to_json();
        let back = PolicyFile::from_json(&bytes).unwrap();
        assert_eq!(back, p);
        assert_eq!(back.tables_for(&sc).unwrap(), agents);
        let text = String::from_utf8(bytes).unwrap().replacen("0.30000000000000004", "0.3", 1);
        let e = PolicyFile::from_json(text.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("checksum"), "{e}");
        let mut c = sc.config.clone();
        c.area.grid = 20;
        let e = back.tables_for(&c.validate().unwrap()).unwrap_err().to_string();
        assert!(e.contains("30 x 30") && e.contains("20"), "{e}");
    }

    #[test]
    fn a_policy_with_its_values_in_npy_reads_back_the_same() {
        let sc = Scenario::paper();
        let mut agents = vec![QTable::new(900, 1.0); 2];
        agents[1].q[17] = 0.1 + 0.2;
        let view = PolicyView::new(&sc, &agents, 12).with_npy("policy.npy");
        let (mut json, mut npy) = (Vec::new(), Vec::new());
        view.write_json(&mut json).unwrap();
        view.write_npy(&mut npy).unwrap();
        assert!(json.len() < 8000, "the values stay out of the JSON");
        let back = PolicyFile::from_json_with(&json, |name| {
            assert_eq!(name, "policy.npy");
            Ok(npy.clone())
        })
        .unwrap();
        assert_eq!(back.tables_for(&sc).unwrap(), agents);
        assert_eq!(back.checksum, PolicyFile::new(&sc, &agents, 12).checksum);
        // Without the .npy file, or with a damaged one, it is refused.
        assert!(PolicyFile::from_json(&json).unwrap_err().to_string().contains("policy.npy"));
        let mut bad = npy.clone();
        let n = bad.len();
        bad[n - 1] ^= 1;
        let e = PolicyFile::from_json_with(&json, |_| Ok(bad)).unwrap_err().to_string();
        assert!(e.contains("checksum"), "{e}");
    }

    #[test]
    fn the_streamed_files_are_the_same_bytes() {
        let mut c = crate::config::Config::default();
        c.area.grid = 6;
        c.abs.start = vec![[50.0, 50.0], [2950.0, 50.0]];
        c.abs.end = vec![[2950.0, 2950.0], [50.0, 2950.0]];
        c.learning.episodes = 5;
        c.learning.update = "double-q".into();
        let sc = c.validate().unwrap();
        let mut t = crate::training::Trainer::new(&sc);
        let mut tally = crate::report::tally::TrainTally::new(5);
        for _ in 0..3 {
            tally.push(&t.run_episode());
        }
        let mut streamed = Vec::new();
        PolicyView::new(&sc, &t.agents, t.episode).write_json(&mut streamed).unwrap();
        assert_eq!(streamed, PolicyFile::new(&sc, &t.agents, t.episode).to_json());
        let mut streamed = Vec::new();
        CheckpointView::new(&sc, &t, &tally, "tiny").write_json(&mut streamed).unwrap();
        assert_eq!(streamed, Checkpoint::new(&sc, &t, &tally, "tiny").to_json());
    }
}

/// A training checkpoint (`checkpoint.json`, written atomically): the
/// policy so far, each ABS's learner state, and how many rows of the run's
/// `metrics.csv` (which the run appends to as its episodes end) belong to
/// it. Its size does not grow with the episodes. Randomness needs no state:
/// episode e's streams derive from (seed, e), so resuming from a checkpoint
/// continues bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The Q-tables after `policy.episodes_trained` episodes, with the config.
    pub policy: PolicyFile,
    /// Name of the config (for the summary).
    pub config_name: String,
    /// Rows of `metrics.csv` that belong to this checkpoint, one per episode
    /// done; rows after them were written later and are cut on resume.
    #[serde(default)]
    pub metrics_rows: usize,
    /// Steps of those episodes whose best-response coupling hit its round
    /// cap (the one figure `metrics.csv` does not hold).
    #[serde(default)]
    pub best_response_capped: u64,
    /// The capped episodes one by one, in checkpoints of earlier versions;
    /// empty now.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub capped: Vec<(usize, u32)>,
    /// Every episode's record, in checkpoints of earlier versions (which did
    /// not stream `metrics.csv`); empty now.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub records: Vec<crate::training::EpisodeRecord>,
    /// Each ABS's learner state beyond its table (double-Q tables, visit
    /// counts); empty in checkpoints of older versions.
    #[serde(default)]
    pub learners: Vec<crate::agent::learner::Learner>,
}

/// A checkpoint written straight from the live trainer (no copy of its
/// tables or learner state): the same bytes as [`Checkpoint::to_json`] of
/// [`Checkpoint::new`] (or, [`CheckpointView::with_npy`], its Q values in a
/// `.npy` file beside it).
#[derive(Debug, Serialize)]
pub struct CheckpointView<'a> {
    policy: PolicyView<'a>,
    config_name: &'a str,
    metrics_rows: usize,
    best_response_capped: u64,
    learners: &'a [crate::agent::learner::Learner],
}

impl<'a> CheckpointView<'a> {
    /// The view of a trainer whose episodes so far are in `tally`.
    pub fn new(
        sc: &'a Scenario,
        trainer: &'a crate::training::Trainer,
        tally: &super::tally::TrainTally,
        config_name: &'a str,
    ) -> Self {
        CheckpointView {
            policy: PolicyView::new(sc, &trainer.agents, trainer.episode),
            config_name,
            metrics_rows: tally.episodes,
            best_response_capped: tally.best_response_capped,
            learners: &trainer.learners,
        }
    }

    /// The Q values go to the `.npy` file `npy_name` beside the checkpoint
    /// ([`CheckpointView::write_npy`]); the JSON names it.
    pub fn with_npy(mut self, npy_name: &'a str) -> Self {
        self.policy = self.policy.with_npy(npy_name);
        self
    }

    /// Writes the JSON into `w` (buffer it).
    pub fn write_json(&self, w: impl std::io::Write) -> std::io::Result<()> {
        serde_json::to_writer(w, self).map_err(std::io::Error::other)
    }

    /// Writes the Q values as `.npy` into `w` (float64, shape (J, states, 4)).
    pub fn write_npy(&self, w: impl std::io::Write) -> std::io::Result<()> {
        self.policy.write_npy(w)
    }
}

impl Checkpoint {
    /// The JSON bytes.
    pub fn to_json(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("a checkpoint serialises")
    }

    /// Reads and checks a checkpoint whose Q values are inline.
    pub fn from_json(bytes: &[u8]) -> Result<Self, PolicyError> {
        Self::from_json_with(bytes, |name| {
            Err(PolicyError::Format(format!("its Q values are in `{name}`: load it with the file beside it")))
        })
    }

    /// Reads and checks a checkpoint; `npy(name)` gives the bytes of the
    /// `.npy` file it names when its Q values are not inline.
    pub fn from_json_with(
        bytes: &[u8],
        npy: impl FnOnce(&str) -> Result<Vec<u8>, PolicyError>,
    ) -> Result<Self, PolicyError> {
        let mut c: Checkpoint =
            serde_json::from_slice(bytes).map_err(|e| PolicyError::Format(format!("not a skycell checkpoint: {e}")))?;
        // Check the embedded policy (format, shape, checksum), with its
        // values read from the .npy file it may name.
        c.policy = c.policy.checked_with(npy)?;
        let rows = if c.records.is_empty() { c.metrics_rows } else { c.records.len() };
        if rows != c.policy.episodes_trained {
            return Err(PolicyError::Format(format!(
                "{rows} episode records for {} episodes trained",
                c.policy.episodes_trained
            )));
        }
        Ok(c)
    }

    /// The checkpoint of a trainer whose episodes so far are in `tally`.
    pub fn new(
        sc: &Scenario,
        trainer: &crate::training::Trainer,
        tally: &super::tally::TrainTally,
        config_name: &str,
    ) -> Self {
        Checkpoint {
            policy: PolicyFile::new(sc, &trainer.agents, trainer.episode),
            config_name: config_name.into(),
            metrics_rows: tally.episodes,
            best_response_capped: tally.best_response_capped,
            capped: Vec::new(),
            records: Vec::new(),
            learners: trainer.learners.clone(),
        }
    }

    /// Steps whose best-response coupling hit its cap, over the episodes
    /// done (from either version's field).
    pub fn capped_steps(&self) -> u64 {
        self.best_response_capped
            + self.capped.iter().map(|&(_, c)| u64::from(c)).sum::<u64>()
            + self.records.iter().map(|r| u64::from(r.best_response_capped)).sum::<u64>()
    }

    /// The tally of the episodes done, streamed from the run's
    /// `metrics.csv` (its first `metrics_rows` rows; what follows was
    /// written after the checkpoint), without keeping the rows. Returns
    /// the tally and the byte length of the header and those rows (where
    /// a resumed run cuts the file). A checkpoint of an earlier version
    /// carries its records itself: `metrics.csv` is not read and the
    /// length is `None` (the run rewrites the file from them).
    pub fn tally_from(
        &self,
        metrics_csv: impl std::io::Read,
    ) -> Result<(super::tally::TrainTally, Option<u64>), PolicyError> {
        let total = self.policy.config.learning.episodes;
        let mut tally = super::tally::TrainTally::new(total);
        if !self.records.is_empty() {
            self.records.iter().for_each(|r| tally.push(r));
            return Ok((tally, None));
        }
        let (rows, end) =
            crate::report::read_metrics_rows(self.policy.num_abs, metrics_csv, self.metrics_rows, |r| tally.push(&r))
                .map_err(|e| PolicyError::Format(e.to_string()))?;
        if rows != self.metrics_rows {
            return Err(PolicyError::Format(format!(
                "metrics.csv holds {rows} rows, the checkpoint {}",
                self.metrics_rows
            )));
        }
        tally.best_response_capped = self.capped_steps();
        Ok((tally, Some(end)))
    }
}

#[cfg(test)]
mod checkpoint_tests {
    use super::*;
    use crate::config::Config;
    use crate::training::Trainer;

    #[test]
    fn a_checkpoint_does_not_grow_with_the_episodes_and_reads_its_tally_back() {
        let mut c = Config::default();
        c.area.grid = 8;
        c.flight.steps = 20;
        c.learning.episodes = 400;
        c.abs.start = vec![[50.0, 50.0], [2950.0, 50.0]];
        c.abs.end = vec![[2950.0, 2950.0], [50.0, 2950.0]];
        let sc = c.validate().unwrap();
        let mut t = Trainer::new(&sc);
        let records: Vec<_> = (0..400).map(|_| t.run_episode()).collect();
        let tally = |n: usize| {
            let mut tl = crate::report::tally::TrainTally::new(400);
            records[..n].iter().for_each(|r| tl.push(r));
            tl
        };
        let few = Checkpoint::new(&sc, &t, &tally(4), "x").to_json();
        let many = Checkpoint::new(&sc, &t, &tally(400), "x").to_json();
        // Only the row count's digits differ: 4 vs 400.
        assert_eq!(many.len(), few.len() + 2);
        // The tally comes back from metrics.csv, rows after the checkpoint cut.
        let ck = Checkpoint::new(&sc, &t, &tally(300), "x");
        let csv = crate::report::metrics_csv(sc.num_abs, &records);
        let (back, end) = ck.tally_from(csv.as_slice()).unwrap();
        assert_eq!(back, tally(300));
        let end = end.unwrap() as usize;
        assert_eq!(&csv[..end], &crate::report::metrics_csv(sc.num_abs, &records[..300])[..]);
        let short = crate::report::metrics_csv(sc.num_abs, &records[..200]);
        assert!(ck.tally_from(short.as_slice()).unwrap_err().to_string().contains("200 rows"));
    }

    #[test]
    fn a_checkpoint_s_q_values_may_live_in_a_npy_file() {
        let mut c = Config::default();
        c.area.grid = 6;
        c.abs.start = vec![[50.0, 50.0], [2950.0, 50.0]];
        c.abs.end = vec![[2950.0, 2950.0], [50.0, 2950.0]];
        let sc = c.validate().unwrap();
        let mut t = Trainer::new(&sc);
        let mut tl = crate::report::tally::TrainTally::new(10);
        for _ in 0..3 {
            tl.push(&t.run_episode());
        }
        let view = CheckpointView::new(&sc, &t, &tl, "x").with_npy("checkpoint.npy");
        let (mut json, mut npy) = (Vec::new(), Vec::new());
        view.write_json(&mut json).unwrap();
        view.write_npy(&mut npy).unwrap();
        let back = Checkpoint::from_json_with(&json, |name| {
            assert_eq!(name, "checkpoint.npy");
            Ok(npy.clone())
        })
        .unwrap();
        assert_eq!(back.policy.tables_for(&sc).unwrap(), t.agents);
        assert!(Checkpoint::from_json(&json).unwrap_err().to_string().contains("checkpoint.npy"));
    }
}
