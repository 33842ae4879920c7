//! The optimum cache: the optimum of a scenario (its report and plan) kept
//! under a key of everything it depends on ([`skycell::planning::optimum::cache_key`]:
//! the scenario's keys, the samples, the seed, the DP's version), so
//! `compare` and `study` compute it once per scenario. One JSON file per key
//! in `$SKYCELL_CACHE_DIR`, else `$XDG_CACHE_HOME/skycell/optimum`, else
//! `~/.cache/skycell/optimum`; `--no-cache` neither reads nor writes it.
//! A file holds its full key, so a hash collision is a miss, not a wrong
//! optimum; a damaged file is a miss too, and so is an entry that does not
//! verify ([`skycell::planning::optimum::verify`]: its plan re-flown on its
//! samples gives its value, its bound recomputes).

use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use skycell::planning::optimum::{OptimumInfo, cache_key};
use skycell::report::policy::Fnv1a;
use skycell::scenario::Scenario;

use crate::output::{json_bytes, write_atomic};

/// One cached optimum.
#[derive(Serialize, Deserialize)]
struct Entry {
    /// The full key (canonical JSON).
    key: String,
    /// The optimum's report, plan included.
    optimum: OptimumInfo,
}

/// Where optima are kept (or nowhere).
pub struct OptimumCache {
    dir: Option<PathBuf>,
}

impl OptimumCache {
    /// The cache of this environment; none with `no_cache`.
    pub fn new(no_cache: bool) -> Self {
        let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
        let dir = env("SKYCELL_CACHE_DIR")
            .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("skycell").join("optimum")))
            .or_else(|| env("HOME").map(|h| h.join(".cache").join("skycell").join("optimum")));
        Self { dir: if no_cache { None } else { dir } }
    }

    /// The file of a key: FNV-1a of the key, in hex.
    fn file(&self, key: &str) -> Option<PathBuf> {
        let mut h = Fnv1a::default();
        h.write(key.as_bytes());
        self.dir.as_ref().map(|d| d.join(format!("{}.json", h.hex())))
    }

    /// The optimum of `sc` with `samples` samples, if cached.
    pub fn load(&self, sc: &Arc<Scenario>, samples: usize) -> Option<OptimumInfo> {
        let key = cache_key(sc, samples);
        let bytes = std::fs::read(self.file(&key)?).ok()?;
        let entry: Entry = serde_json::from_slice(&bytes).ok()?;
        if entry.key != key {
            return None;
        }
        // Verified before it is reported: an entry whose plan, value or
        // bound do not re-compute is a miss.
        match skycell::planning::optimum::verify(sc, &entry.optimum) {
            Ok(()) => Some(entry.optimum),
            Err(why) => {
                eprintln!("warning: optimum cache entry ignored (it does not verify: {why}); recomputing");
                None
            }
        }
    }

    /// Keeps a freshly computed optimum. A cache that cannot be written is
    /// only a warning: the results are written elsewhere.
    pub fn store(&self, sc: &Scenario, samples: usize, optimum: &OptimumInfo) {
        let key = cache_key(sc, samples);
        let Some(file) = self.file(&key) else { return };
        let entry = Entry { key, optimum: OptimumInfo { from_cache: false, ..optimum.clone() } };
        let written = file
            .parent()
            .map_or(Ok(()), std::fs::create_dir_all)
            .map_err(anyhow::Error::from)
            .and_then(|_| write_atomic(&file, &json_bytes(&entry)));
        if let Err(e) = written {
            eprintln!("warning: optimum cache not written ({}): {e:#}", file.display());
        }
    }
}
