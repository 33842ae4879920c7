//! What every subcommand starts with: the config (file, `--set`, extra
//! overrides) and the thread pool.

use anyhow::{Context, anyhow};
use skycell::config::Config;

use crate::cli::ConfigArgs;
use crate::{Failure, input};

/// Loads the config file (or the defaults), applies `--set` and the extra
/// overrides; returns it with its name (file stem, or "paper").
pub(crate) fn load(args: &ConfigArgs, extra: &[String]) -> Result<(Config, String), Failure> {
    let (text, name) = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read config {}", path.display()))
                .map_err(input)?;
            let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("config").to_string();
            (text, name)
        }
        None => (String::new(), "paper".to_string()),
    };
    let mut sets = args.set.clone();
    sets.extend_from_slice(extra);
    let cfg = Config::from_toml_with_overrides(&text, &sets).map_err(|e| match &args.config {
        Some(p) => input(anyhow!("{}: {e}", p.display())),
        None => input(e),
    })?;
    Ok((cfg, name))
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
