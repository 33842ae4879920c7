//! `skycell channel`: the link budget of the configured (or `--model`)
//! path-loss model as CSV: P_LoS, the mean, LoS and NLoS path losses and
//! the shadowing deviations over horizontal distance.

use anyhow::anyhow;
use skycell::channel::fit::{binned, fit_al_hourani};
use skycell::channel::{HeightMap, budget, elevation_deg, horizontal_m};
use skycell::scenario::Scenario;

use crate::cli::ChannelArgs;
use crate::setup::load_scenario;
use crate::{Failure, input};

pub fn channel(a: ChannelArgs) -> Result<(), Failure> {
    let model: Vec<String> = a.model.iter().map(|m| format!("channel.model={m:?}")).collect();
    let (cfg, sc, _) = load_scenario(&a.config, &model)?;
    let h = a.altitude_m.unwrap_or(sc.grid().heights_m[0]);
    if !(h.is_finite() && h > 0.0) {
        return Err(input(anyhow!("`--altitude-m` is {h}; must be finite and > 0")));
    }
    if let Some((lo, hi)) = sc.channel().heights_m()
        && !(h > lo && h <= hi)
    {
        return Err(input(anyhow!("`--altitude-m` is {h}; {} holds for heights in ({lo}, {hi}] m", cfg.channel.model)));
    }
    if !(a.max_distance_m.is_finite() && a.max_distance_m >= 0.0 && a.max_distance_m <= 1e7) {
        return Err(input(anyhow!("`--max-distance-m` is {}; must be in 0..=1e7", a.max_distance_m)));
    }
    if !(a.step_m.is_finite() && a.step_m > 0.0) || a.max_distance_m / a.step_m > 1e7 {
        return Err(input(anyhow!("`--step-m` is {}; must be > 0 and give at most 1e7 rows", a.step_m)));
    }
    if let Some(png) = &a.coverage {
        return coverage(&sc, a.at.as_deref(), h, png);
    }
    if let Some(file) = &a.los_pairs {
        return los_pairs(&sc, file);
    }
    let rows = (a.max_distance_m / a.step_m + 1e-9).floor() as usize;
    if a.fit {
        let heights = match a.altitude_m {
            Some(h) => vec![h],
            None => sc.grid().heights_m.clone(),
        };
        return fit(&sc, &heights, rows, a.step_m);
    }
    let mut w = csv::Writer::from_writer(std::io::stdout().lock());
    let Some(model) = sc.channel().statistical() else {
        return Err(input(anyhow!(
            "model \"{}\": a link's loss depends on where it is, not on its distance alone; use `--fit` (its LoS share over elevation) or `--coverage FILE.png`",
            cfg.channel.model
        )));
    };
    for i in 0..=rows {
        w.serialize(budget(model, h, i as f64 * a.step_m))?;
    }
    w.flush()?;
    Ok(())
}

/// `--coverage`: a map's line of sight to an ABS at `at` ("x,y"; the area's
/// centre without it) and `h`, as PNG and SVG.
fn coverage(sc: &Scenario, at: Option<&str>, h: f64, png: &std::path::Path) -> Result<(), Failure> {
    let area = &sc.config().area;
    let at = match at {
        None => [(area.x_min + area.x_max) / 2.0, (area.y_min + area.y_max) / 2.0],
        Some(text) => {
            let bad = || input(anyhow!("`--at` is {text:?}; must be \"x,y\" in metres"));
            let v: Vec<f64> =
                text.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| bad())?;
            match v[..] {
                [x, y] if x.is_finite() && y.is_finite() => [x, y],
                _ => return Err(bad()),
            }
        }
    };
    let fig = skycell::report::figures::coverage(sc, at, h).map_err(|e| input(anyhow!(e)))?;
    std::fs::write(png, &fig.png)?;
    std::fs::write(png.with_extension("svg"), &fig.svg)?;
    println!("wrote {} and {}", png.display(), png.with_extension("svg").display());
    Ok(())
}

/// `--fit`: the Al-Hourani (a, b) closest to the model's LoS probability at
/// `heights` over `rows + 1` distances `step_m` apart, or to a map's LoS
/// shares over elevation.
fn fit(sc: &Scenario, heights: &[f64], rows: usize, step_m: f64) -> Result<(), Failure> {
    let samples = match (sc.channel().map(), sc.channel().statistical()) {
        // A map: every (cell centre at each height, user) link, LoS or not.
        (Some(m), _) => binned(&map_decisions(sc, &m.map, heights)),
        (None, Some(m)) => heights
            .iter()
            .flat_map(|&h| (0..=rows).map(move |i| (h, i as f64 * step_m)))
            .map(|(h, d)| (elevation_deg(h, d), m.p_los(h, d), 1.0))
            .collect(),
        (None, None) => {
            return Err(input(anyhow!(
                "model \"{}\" has neither a LoS probability over distance nor a map: nothing to fit",
                sc.config().channel.model
            )));
        }
    };
    let f = fit_al_hourani(&samples).expect("at least one distance");
    let mut w = csv::Writer::from_writer(std::io::stdout().lock());
    w.write_record(["model", "los_a", "los_b", "rmse", "max_error", "samples"])?;
    w.write_record([
        sc.config().channel.model.clone(),
        f.a.to_string(),
        f.b.to_string(),
        f.rmse.to_string(),
        f.max_error.to_string(),
        f.samples.to_string(),
    ])?;
    w.flush()?;
    Ok(())
}

/// (elevation, LoS) of every link from a cell centre at each height to each
/// user of the scenario.
fn map_decisions(sc: &Scenario, map: &HeightMap, heights: &[f64]) -> Vec<(f64, bool)> {
    let mut out = Vec::with_capacity(heights.len() * sc.grid().cells() * sc.users().len());
    for &h in heights {
        for cell in 0..sc.grid().cells() {
            let c = sc.grid().centre(cell);
            for &u in sc.users() {
                out.push((elevation_deg(h, horizontal_m(c, u)), map.sees(c, h, u)));
            }
        }
    }
    out
}

/// `--los-pairs`: each row's link decided by the map.
fn los_pairs(sc: &Scenario, file: &std::path::Path) -> Result<(), Failure> {
    let Some(m) = sc.channel().map() else {
        return Err(input(anyhow!("`--los-pairs` needs [channel] model = \"map\"")));
    };
    let mut r = csv::Reader::from_path(file).map_err(|e| input(anyhow!("{}: {e}", file.display())))?;
    let want = ["x_m", "y_m", "h_m", "user_x_m", "user_y_m"];
    let header = r.headers().map_err(|e| input(anyhow!("{}: {e}", file.display())))?.clone();
    if header.iter().collect::<Vec<_>>() != want {
        return Err(input(anyhow!("{}: the columns must be {}", file.display(), want.join(","))));
    }
    let mut w = csv::Writer::from_writer(std::io::stdout().lock());
    w.write_record(want.iter().copied().chain(["los"]))?;
    for (i, row) in r.records().enumerate() {
        let row = row.map_err(|e| input(anyhow!("{}: {e}", file.display())))?;
        let v: Vec<f64> = row
            .iter()
            .map(|x| x.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| input(anyhow!("{}: row {}: five finite numbers expected", file.display(), i + 2)))?;
        let los = m.map.sees([v[0], v[1]], v[2], [v[3], v[4]]);
        w.write_record(row.iter().chain([if los { "1" } else { "0" }]))?;
    }
    w.flush()?;
    Ok(())
}
