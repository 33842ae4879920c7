//! `skycell score`: an outside method's moves flown on compare's
//! evaluation flights, beside the reference.

use std::path::Path;
use std::sync::Arc;

use anyhow::anyhow;
use skycell::experiments::compare::MethodRow;
use skycell::planning;
use skycell::scenario::Scenario;

use super::compare::{check_samples, compare_cached, write_outputs};
use crate::cache::OptimumCache;
use crate::cli::ScoreArgs;
use crate::setup::load_scenario;
use crate::{Failure, input};

pub fn score(a: ScoreArgs) -> Result<(), Failure> {
    check_samples(a.samples)?;
    let (_, sc, _) = load_scenario(&a.config, &[])?;
    let name = a.name.clone().or_else(|| a.method.clone()).unwrap_or_else(|| stem(&a.actions));
    let row = scored(&sc, &name, &a.actions, a.method.as_deref())?;
    // The reference of the scenario (none with --no-reference), on the same
    // flights, from the optimum cache where it has it.
    let planners = if a.no_reference { Vec::new() } else { planning::reference_planners(&sc) };
    let mut cmp = compare_cached(&OptimumCache::new(a.no_cache), &sc, &planners, a.samples, None);
    cmp.methods.insert(0, row);
    skycell::experiments::compare::set_gaps(&mut cmp);
    write_outputs(&sc, &cmp, &a.out, skycell::report::figures::Style::Screen)?;
    if !a.quiet {
        print!("{}", skycell::experiments::compare::markdown(&cmp));
        println!("wrote {}", a.out.display());
    }
    Ok(())
}

/// The row of the moves in `file` (CSV or `.npy`), or of the positions
/// in it (a CSV with the columns of positions.csv: flights off the grid),
/// flown on `sc`'s evaluation flights; bad input names the flight, step and
/// ABS.
pub fn scored(sc: &Arc<Scenario>, name: &str, file: &Path, method: Option<&str>) -> Result<MethodRow, Failure> {
    use skycell::experiments::score;
    let bytes = std::fs::read(file).map_err(|e| input(anyhow!("cannot read {}: {e}", file.display())))?;
    let flights = sc.config().eval.flights;
    if skycell::trajectory::is_positions_csv(&bytes) {
        let methods = skycell::trajectory::read_csv(&bytes, sc, flights)
            .map_err(|e| input(anyhow!("{}: {e}", file.display())))?;
        let names = || methods.iter().map(|(m, _)| m.as_str()).collect::<Vec<_>>().join(", ");
        let pick = match method {
            Some(m) => methods.iter().position(|(n, _)| n == m),
            None if methods.len() == 1 => Some(0),
            None => {
                return Err(input(anyhow!(
                    "{}: several methods ({}): name one with --method",
                    file.display(),
                    names()
                )));
            }
        };
        let Some(i) = pick else {
            return Err(input(anyhow!(
                "{}: no method {:?} (it has: {})",
                file.display(),
                method.unwrap_or(""),
                names()
            )));
        };
        let trs = methods.into_iter().nth(i).expect("picked").1;
        return Ok(skycell::experiments::compare::row_along(sc, name, trs, 0.0));
    }
    let at = |e: score::ScoreError| input(anyhow!("{}: {e}", file.display()));
    let paths = match file.extension().and_then(|e| e.to_str()) {
        Some("npy") => score::read_npy(&bytes, sc, flights).map_err(at)?,
        _ => score::read_csv(&bytes, sc, flights, method).map_err(at)?,
    };
    score::score(sc, name, paths).map_err(at)
}

fn stem(p: &Path) -> String {
    p.file_stem().and_then(|s| s.to_str()).unwrap_or("scored").to_string()
}
