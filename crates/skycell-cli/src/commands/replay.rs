//! `skycell replay`: one evaluation flight, step by step, as a page, a JSON
//! record and a GIF.

use std::sync::Arc;

use anyhow::anyhow;
use skycell::config::Config;
use skycell::experiments::compare::Comparison;
use skycell::planning::{self, Plan, Role};
use skycell::policy::Greedy;
use skycell::report::replay::{self, Replay};
use skycell::scenario::Scenario;

use crate::cli::ReplayArgs;
use crate::output::write_replay;
use crate::setup::{load, read_text};
use crate::{Failure, input};

/// The config: `--config` (with `--set`), else `base` (the policy's own, or
/// the compare folder's config.toml) with `--set`.
fn config(a: &ReplayArgs, base: Option<String>) -> Result<Config, Failure> {
    match (&a.config.config, base) {
        (None, Some(text)) => Config::from_toml_with_overrides(&text, &a.config.set).map_err(input),
        _ => Ok(load(&a.config, &[])?.0),
    }
}

pub fn replay(a: ReplayArgs) -> Result<(), Failure> {
    let (sc, replay) = if let Some(p) = &a.policy {
        let file = crate::run::load_policy(p)?;
        let sc = config(&a, Some(file.config.to_toml_string()))?.validate().map_err(input)?;
        let tables = file.tables_for(&sc).map_err(|e| input(anyhow!("{}: {e}", p.display())))?;
        let mut r = Replay::new(&sc, a.flight);
        r.runs.push(replay::record(
            &sc,
            planning::name_of(Role::Learner),
            &Greedy { tables: &tables, states: sc.states() },
            a.flight,
        ));
        (sc, r)
    } else {
        let dir = a.compare.as_ref().expect("clap requires --policy or --compare");
        let cmp: Comparison = serde_json::from_str(&read_text(&dir.join("compare.json"))?)
            .map_err(|e| input(anyhow!("{}: not a compare.json: {e}", dir.join("compare.json").display())))?;
        let base = std::fs::read_to_string(dir.join("config.toml")).ok();
        let sc = config(&a, base)?.validate().map_err(input)?;
        (Arc::clone(&sc), of_comparison(&sc, &cmp, a.flight)?)
    };
    write_replay(&sc, &replay, &a.out, a.gif_side)?;
    if !a.quiet {
        for r in &replay.runs {
            println!("{}: avg sum-rate {:.3} bit/s/Hz over {} steps", r.method, r.avg_sum_rate, r.frames.len() - 1);
        }
        println!("wrote {} (open replay.html in a browser)", a.out.display());
    }
    Ok(())
}

/// Every method of a comparison, flying its recorded path (flight 0's) on
/// flight `flight`'s fading draws.
pub(crate) fn of_comparison(sc: &Arc<Scenario>, cmp: &Comparison, flight: u64) -> Result<Replay, Failure> {
    let mut r = Replay::new(sc, flight);
    for m in &cmp.methods {
        if m.trajectories.len() != sc.num_abs() {
            return Err(input(anyhow!(
                "compare.json: method `{}` has {} paths, the config {} ABSs (replay with the compare run's config)",
                m.name,
                m.trajectories.len(),
                sc.num_abs()
            )));
        }
        // A method off the grid: its positions (in-process), else flight
        // 0's points when they are not a grid flight (from compare.json).
        let off = m.off_grid.get(flight as usize).cloned().or_else(|| {
            let tr = skycell::trajectory::Trajectory {
                abs: m
                    .trajectories
                    .iter()
                    .enumerate()
                    .map(|(j, p)| {
                        let h = |t: usize| m.heights_m.get(j).and_then(|h| h.get(t)).copied();
                        let level0 = sc.grid().heights_m[0];
                        p.iter().enumerate().map(|(t, q)| [q[0], q[1], h(t).unwrap_or(level0)]).collect()
                    })
                    .collect(),
            };
            let on_grid = tr.abs.iter().all(|p| p.iter().all(|&q| sc.grid().place_at(q).is_some()));
            (!on_grid && tr.check(sc, 0).is_ok()).then_some(tr)
        });
        if let Some(tr) = off {
            r.runs.push(replay::record_along(sc, &m.name, &tr, flight));
            continue;
        }
        let paths: Vec<Vec<usize>> = m
            .trajectories
            .iter()
            .enumerate()
            .map(|(j, p)| skycell::report::places_of(sc, p, m.heights_m.get(j)))
            .collect();
        for (j, p) in paths.iter().enumerate() {
            if p.first() != Some(&sc.start()[j]) || p.windows(2).any(|w| sc.grid().action_between(w[0], w[1]).is_none())
            {
                return Err(input(anyhow!(
                    "compare.json: method `{}`, ABS {j}: its path does not start at the config's start or makes a move the grid does not have",
                    m.name
                )));
            }
        }
        r.runs.push(replay::record(sc, &m.name, &Plan { paths, grid: sc.grid().clone() }, flight));
    }
    Ok(r)
}
