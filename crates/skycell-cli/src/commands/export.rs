//! `skycell export`: one evaluation flight of a run's actions.csv (or, for
//! a method that flew off the grid, its positions.csv) in a format another
//! tool reads.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use skycell::export::{Flight, Format, parse_utc};

use crate::cli::ExportArgs;
use crate::output::write_atomic;
use crate::setup::read_text;
use crate::{Failure, input};

pub fn export(a: ExportArgs) -> Result<(), Failure> {
    let format = skycell::export::format(&a.format).ok_or_else(|| input(anyhow!("unknown format `{}`", a.format)))?;
    let takeoff = parse_utc(&a.takeoff_utc).map_err(|e| input(anyhow!("`--takeoff-utc`: {e}")))?;
    let (config, paths) = (a.from.join("config.toml"), a.from.join("actions.csv"));
    for f in [&config, &paths] {
        if !f.is_file() {
            return Err(input(anyhow!(
                "{} has no {}: `--from` takes a folder that `skycell train` or `skycell compare` wrote",
                a.from.display(),
                f.file_name().and_then(|n| n.to_str()).unwrap_or("")
            )));
        }
    }
    let cfg = skycell::config::Config::from_file_with_overrides(&config, &[]).map_err(input)?;
    let sc = cfg.validate().map_err(input)?;
    let (mut methods, mut rows) =
        places(&sc, read_text(&paths)?.as_bytes()).map_err(|e| input(anyhow!("{}: {e}", paths.display())))?;
    // The methods that flew off the grid (compare's positions.csv).
    let positions = a.from.join("positions.csv");
    if positions.is_file() {
        let (m, r) = off_grid(&sc, read_text(&positions)?.as_bytes())
            .map_err(|e| input(anyhow!("{}: {e}", positions.display())))?;
        methods.extend(m);
        rows.extend(r);
    }
    let method = match &a.method {
        Some(m) => m.clone(),
        None => only_method(&methods, &paths)?,
    };
    let flight = Flight::from_rows(&sc, &rows, &method, a.flight, takeoff).map_err(input)?;
    format.check(&flight).map_err(|e| input(anyhow!("`--format {}`: {e}", format.name())))?;
    let files = targets(format, &a.out, a.abs, sc.num_abs())?;
    if !a.quiet && cfg.area.origin_lat_deg == 0.0 && cfg.area.origin_lon_deg == 0.0 && format.name() != "ns2" {
        eprintln!(
            "note: `[area] origin_lat_deg` and `origin_lon_deg` are 0, 0 (the default): set them to place the area on the map"
        );
    }
    for (abs, file) in &files {
        if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        write_atomic(file, &format.write(&flight, *abs))?;
        if !a.quiet {
            println!("wrote {}", file.display());
        }
    }
    Ok(())
}

/// The methods of an actions.csv, in its order, and their flights as places.
type Places = (Vec<String>, Vec<skycell::report::paths::PathRow>);

fn places(sc: &skycell::scenario::Scenario, bytes: &[u8]) -> Result<Places, String> {
    let flights = sc.config().eval.flights;
    let by_method = skycell::experiments::score::read_csv_methods(bytes, sc, flights).map_err(|e| e.to_string())?;
    let rows = by_method.iter().flat_map(|(m, paths)| skycell::report::paths::rows(sc, m, paths)).collect();
    Ok((by_method.into_iter().map(|(m, _)| m).collect(), rows))
}

/// The methods of a positions.csv and their flights' points (each
/// position at its step's time).
fn off_grid(sc: &skycell::scenario::Scenario, bytes: &[u8]) -> Result<Places, String> {
    let flights = sc.config().eval.flights;
    let by_method = skycell::trajectory::read_csv(bytes, sc, flights).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for (method, trs) in &by_method {
        for (flight, tr) in trs.iter().enumerate() {
            for (abs, pos) in tr.abs.iter().enumerate() {
                for (step, p) in pos.iter().enumerate() {
                    let (x_m, y_m, h_m) = (p[0], p[1], p[2]);
                    let t_s = step as f64 * sc.step_s();
                    rows.push(skycell::report::paths::PathRow {
                        method: method.clone(),
                        flight,
                        step,
                        t_s,
                        abs,
                        x_m,
                        y_m,
                        h_m,
                    });
                }
            }
        }
    }
    Ok((by_method.into_iter().map(|(m, _)| m).collect(), rows))
}

/// The one method of an actions.csv, else bad input naming them.
fn only_method(methods: &[String], paths: &Path) -> Result<String, Failure> {
    match methods {
        [one] => Ok(one.clone()),
        _ => Err(input(anyhow!(
            "{} holds the methods {}: name one with `--method`",
            paths.display(),
            methods.join(", ")
        ))),
    }
}

/// The files to write, with the ABS each holds.
fn targets(
    format: &dyn Format,
    out: &Path,
    abs: Option<usize>,
    num_abs: usize,
) -> Result<Vec<(usize, PathBuf)>, Failure> {
    if let Some(j) = abs {
        if !format.per_abs() {
            return Err(input(anyhow!(
                "`--abs` goes with a mission format (qgc-plan, wpl); `{}` holds every ABS",
                format.name()
            )));
        }
        if j >= num_abs {
            return Err(input(anyhow!("`--abs` = {j}: the scenario has ABSs 0..={}", num_abs - 1)));
        }
        return Ok(vec![(j, out.to_path_buf())]);
    }
    if !format.per_abs() || num_abs == 1 {
        return Ok(vec![(0, out.to_path_buf())]);
    }
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("flight");
    let ext = out.extension().and_then(|s| s.to_str()).unwrap_or(format.extension());
    Ok((0..num_abs).map(|j| (j, out.with_file_name(format!("{stem}-abs{j}.{ext}")))).collect())
}
