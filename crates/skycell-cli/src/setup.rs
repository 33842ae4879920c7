//! What every subcommand starts with: the config (file, `--set`, extra
//! overrides) and the thread pool.

use anyhow::{Context, anyhow};
use skycell::config::Config;

use crate::cli::{ConfigArgs, MemoryArgs};
use crate::{Failure, input};

/// The text of an input file (bad input if it cannot be read).
pub(crate) fn read_text(path: &std::path::Path) -> Result<String, Failure> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display())).map_err(input)
}

/// Loads the config file (with the files it `extends`; or the defaults),
/// applies `--set` and the extra overrides; returns it with its name (file
/// stem, or "paper"). A file a config file names (a trace, a building map)
/// is relative to that file; one given with `--set`, to the working
/// directory.
pub(crate) fn load(args: &ConfigArgs, extra: &[String]) -> Result<(Config, String), Failure> {
    let mut sets = args.set.clone();
    sets.extend_from_slice(extra);
    let name = match &args.config {
        Some(path) => path.file_stem().and_then(|s| s.to_str()).unwrap_or("config").to_string(),
        None => "paper".to_string(),
    };
    Ok((config_file(args.config.as_deref(), &sets).map_err(input)?, name))
}

/// [`load`], then the config's own checks: a bad key is refused by name
/// before anything is estimated or built from it.
pub(crate) fn load_scenario(
    args: &ConfigArgs,
    extra: &[String],
) -> Result<(Config, std::sync::Arc<skycell::scenario::Scenario>, String), Failure> {
    let (cfg, name) = load(args, extra)?;
    let sc = cfg.validate().map_err(input)?;
    Ok((cfg, sc, name))
}

/// A config file with the files it `extends` (or the defaults), with
/// `sets` applied.
pub(crate) fn config_file(
    path: Option<&std::path::Path>,
    sets: &[String],
) -> Result<Config, skycell::error::ConfigError> {
    match path {
        Some(path) => Config::from_file_with_overrides(path, sets),
        None => Config::from_toml_with_overrides("", sets),
    }
}

/// The `config.toml` a run writes into `out`: the files it names relative
/// to `out`, so that it re-runs as it is from any folder.
pub(crate) fn written_config(cfg: &Config, out: &std::path::Path) -> String {
    cfg.with_paths_relative_to(out).to_annotated_toml()
}

pub(crate) fn set_threads(threads: Option<usize>) -> Result<(), Failure> {
    if let Some(t) = threads {
        if t == 0 {
            return Err(input(anyhow!("`--threads` is 0; must be >= 1")));
        }
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global().ok();
    }
    Ok(())
}

/// The memory check of a command: with `--dry-run` prints the estimate and
/// returns `true` (stop); refuses (bad input, nothing written) a run whose
/// estimate exceeds `--max-memory` or, by default, the memory available.
pub(crate) fn memory_gate(est: skycell::memory::Estimate, m: &MemoryArgs) -> Result<bool, Failure> {
    use skycell::memory::{Item, PROCESS_BASE, available, human, parse_size};
    let mut est = est.sorted();
    est.items.push(Item { what: "the skycell process itself".into(), bytes: PROCESS_BASE });
    if m.dry_run {
        print!("{}", est.describe());
        return Ok(true);
    }
    let (limit, from) = match &m.max_memory {
        Some(s) => (parse_size(s).map_err(|e| input(anyhow!("`--max-memory`: {e}")))?, "--max-memory"),
        None => match available() {
            Some(a) => (a, "the memory available on this machine"),
            None => return Ok(false),
        },
    };
    if est.total() > limit {
        return Err(input(anyhow!(
            "refused before running: the estimated {} exceed {} ({}); reduce what drives it (first line) or \
             raise --max-memory\n{}",
            human(est.total()),
            human(limit),
            from,
            est.describe().trim_end()
        )));
    }
    Ok(false)
}
