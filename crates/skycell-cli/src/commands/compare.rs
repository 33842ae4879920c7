//! `skycell compare`: every method through one evaluator; tables and
//! figures.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, anyhow};
use skycell::agent::QTable;
use skycell::experiments::compare::{Comparison, SeedSpread};
use skycell::planning::optimum::{KnownOptimum, OptimumPlanner};
use skycell::planning::{self, Planner, Role};
use skycell::report::figures::{self, PathSet};
use skycell::scenario::Scenario;
use skycell::stats::MeanCi;
use skycell::training;

use crate::cache::OptimumCache;
use crate::cli::CompareArgs;
use crate::output::{json_bytes, write_atomic, write_figure};
use crate::progress::Progress;
use crate::setup::{load_scenario, memory_gate};
use crate::{Failure, input};

pub fn compare(mut a: CompareArgs) -> Result<(), Failure> {
    let extra: Vec<String> = a.flights.map(|f| format!("eval.flights={f}")).into_iter().collect();
    let (cfg, sc, name) = load_scenario(&a.config, &extra)?;
    if a.methods.is_empty() {
        a.methods = planning::default_names(&cfg).into_iter().map(String::from).collect();
    }
    // The registry's order, whatever the order given (clap checked the names).
    let planners: Vec<&dyn Planner> =
        planning::PLANNERS.all().into_iter().filter(|p| a.methods.iter().any(|m| m == p.name())).collect();
    let learner = planners.iter().find(|p| p.role() == Role::Learner).map(|p| p.name());
    for p in &planners {
        p.applies(&sc).map_err(|why| input(anyhow!("`--methods {}`: {why}", p.name())))?;
    }
    // What each planner declares; a learner given its `--policy` trains nothing.
    let est = planners
        .iter()
        .filter(|p| !(p.role() == Role::Learner && a.policy.is_some()))
        .fold(skycell::memory::Estimate::default(), |e, p| e.union(p.memory(&cfg)));
    if memory_gate(est, &a.memory)? {
        return Ok(());
    }
    check_samples(a.samples)?;
    // Outside methods, scored on the same flights before anything trains
    // or plans (a bad file stops the run at once).
    let added = added(&a, &sc)?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&name).join("compare"));
    let first_seed = a.seeds.as_ref().map(|s| s.0[0]);
    let learned = if learner.is_some() { Some(learned(&a, &sc, first_seed)?) } else { None };
    let cache = OptimumCache::new(a.no_cache);
    let learned = learned.as_ref().map(|(t, wall)| (t.as_slice(), *wall));
    let mut cmp = compare_cached(&cache, &sc, &planners, a.samples, learned);
    let first_row = cmp.methods.iter().find(|r| Some(r.name.as_str()) == learner).map(|r| r.avg_sum_rate);
    if let (Some(seeds), Some(first)) = (&a.seeds, first_row) {
        cmp.learner_seeds = Some(learner_over_seeds(&sc, &seeds.0, first)?);
    }
    cmp.methods.extend(added);
    skycell::experiments::compare::set_gaps(&mut cmp);
    write_outputs(&sc, &cmp, &out, a.style.into())?;
    if !a.no_replay {
        let r = super::replay::of_comparison(&sc, &cmp, 0)?;
        crate::output::write_replay(&sc, &r, &out, 400)?;
    }
    if !a.quiet {
        print!("{}", skycell::experiments::compare::markdown(&cmp));
        if let Some(o) = &cmp.optimum {
            println!(
                "optimum: {} ({:.1} s{}, peak memory {:.0} MiB, {} samples per expected rate)",
                if o.proven {
                    "proven".to_string()
                } else {
                    format!("best flight found ({}), not proven", skycell::experiments::compare::found_by(o))
                },
                o.wall_s,
                if o.from_cache { ", from the optimum cache" } else { "" },
                o.peak_memory_mb,
                o.samples
            );
        }
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// `planners` through the one evaluator of `compare` on `[eval] flights`,
/// with the optimum cache: the cached optimum of `sc` flies in place of the
/// DP when the cache has it, and a newly computed one is stored. The
/// optimum's `peak_memory_mb` is this process's peak so far.
pub fn compare_cached(
    cache: &OptimumCache,
    sc: &Arc<Scenario>,
    planners: &[&dyn Planner],
    samples: usize,
    learned: Option<(&[QTable], f64)>,
) -> Comparison {
    let wants_optimum = planners.iter().any(|p| p.name() == OptimumPlanner.name());
    let cached = wants_optimum.then(|| cache.load(sc, samples).map(KnownOptimum)).flatten();
    let planners: Vec<&dyn Planner> = planners
        .iter()
        .map(|&p| match &cached {
            Some(known) if p.name() == known.name() => known as &dyn Planner,
            _ => p,
        })
        .collect();
    let mut cmp = skycell::experiments::compare::compare(sc, &planners, sc.config().eval.flights, samples, learned);
    if let Some(o) = &mut cmp.optimum {
        o.peak_memory_mb = skycell::memory::peak_rss().unwrap_or(0) as f64 / (1u64 << 20) as f64;
        if !o.from_cache {
            cache.store(sc, samples, o);
        }
    }
    cmp
}

/// The rows of `--add NAME=FILE`: each method's moves scored on `sc`'s
/// evaluation flights; a name of the table's methods or given twice is
/// refused.
fn added(a: &CompareArgs, sc: &Arc<Scenario>) -> Result<Vec<skycell::experiments::compare::MethodRow>, Failure> {
    let mut rows: Vec<skycell::experiments::compare::MethodRow> = Vec::new();
    for add in &a.add {
        let (name, file) = add
            .split_once('=')
            .map(|(n, f)| (n.trim(), f.trim()))
            .filter(|(n, f)| !n.is_empty() && !f.is_empty())
            .ok_or_else(|| input(anyhow!("`--add {add}`: expected NAME=FILE")))?;
        if a.methods.iter().any(|m| m == name) || rows.iter().any(|r| r.name == name) {
            return Err(input(anyhow!("`--add {add}`: a method `{name}` is in the table already")));
        }
        rows.push(super::score::scored(sc, name, Path::new(file), None)?);
    }
    Ok(rows)
}

/// `--samples` within its range.
pub fn check_samples(samples: usize) -> Result<(), Failure> {
    if samples == 0 || samples > 100_000 {
        return Err(input(anyhow!("`--samples` is {samples}; must be in 1..=100000")));
    }
    Ok(())
}

/// The learner's tables: the saved policy (`--policy`), or a training with
/// the config's budget (and `seed`, else the config's) and a progress bar;
/// with the training's wall time.
fn learned(a: &CompareArgs, sc: &Arc<Scenario>, seed: Option<u64>) -> Result<(Vec<QTable>, f64), Failure> {
    match &a.policy {
        Some(p) => {
            let file = crate::run::load_policy(p)?;
            Ok((file.tables_for(sc).map_err(input)?, 0.0))
        }
        None => {
            let trained = match seed {
                Some(s) => with_seed(sc, s)?,
                None => sc.clone(),
            };
            let mut progress = Progress::new(sc.config().learning.episodes, 0, a.quiet);
            let run = training::train(&trained, &mut progress);
            progress.finish();
            Ok((run.agents, run.wall_s))
        }
    }
}

/// The scenario with another training seed.
fn with_seed(sc: &Scenario, seed: u64) -> Result<Arc<Scenario>, Failure> {
    let mut c = sc.config().clone();
    c.seed = seed;
    c.validate().map_err(input)
}

/// The learner over `seeds`: the first seed's is the table's row (`first`,
/// trained already), the others trained here (in parallel), each flown
/// greedily on the evaluation flights of `sc` (the other methods' flights).
fn learner_over_seeds(sc: &Arc<Scenario>, seeds: &[u64], first: MeanCi) -> Result<SeedSpread, Failure> {
    use rayon::prelude::*;
    let trained = seeds[1..].iter().map(|&s| with_seed(sc, s)).collect::<Result<Vec<_>, _>>()?;
    let rest: Vec<MeanCi> = trained
        .par_iter()
        .map(|t| {
            let run = training::train(t, &mut training::Silent);
            training::evaluate_greedy(sc, &run.agents, sc.config().eval.flights).0.avg_sum_rate
        })
        .collect();
    Ok(SeedSpread::of(seeds.to_vec(), std::iter::once(first).chain(rest).collect()))
}

/// compare.json, .csv, .md, per_flight.csv, actions.csv (positions.csv
/// for methods that fly off the grid), config.toml and the figures.
pub fn write_outputs(sc: &Arc<Scenario>, cmp: &Comparison, out: &Path, st: figures::Style) -> Result<(), Failure> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("compare.json"), &json_bytes(cmp))?;
    write_atomic(&out.join("compare.csv"), &skycell::experiments::compare::csv(cmp))?;
    write_atomic(&out.join("compare.md"), skycell::experiments::compare::markdown(cmp).as_bytes())?;
    use skycell::experiments::flights;
    let values = cmp.methods.iter().map(|r| (r.name.as_str(), r.per_flight.as_slice()));
    write_atomic(&out.join("per_flight.csv"), &flights::per_flight_csv(values))?;
    let moves = cmp.methods.iter().map(|r| (r.name.as_str(), r.flight_paths.as_slice()));
    write_atomic(&out.join("actions.csv"), &flights::actions_csv(sc, moves))?;
    // The flights of methods that fly off the grid.
    let off: Vec<_> = cmp.methods.iter().filter(|r| !r.off_grid.is_empty()).collect();
    if !off.is_empty() {
        let flown = off.iter().map(|r| (r.name.as_str(), r.off_grid.as_slice()));
        write_atomic(&out.join("positions.csv"), &skycell::trajectory::positions_csv(flown))?;
    }
    write_atomic(&out.join("config.toml"), crate::setup::written_config(sc.config(), out).as_bytes())?;
    write_figures(sc, cmp, out, st)
}

/// The comparison's figures: every method's flight on the map, the bars
/// of their average sum-rates beside their gaps to the reference, and with
/// levels or a battery the flights' profiles (also redrawn by `skycell
/// docs` from a committed compare.json and config.toml).
pub fn write_figures(sc: &Arc<Scenario>, cmp: &Comparison, out: &Path, st: figures::Style) -> Result<(), Failure> {
    use skycell::experiments::compare::{figure_label, reference};
    let name = |r: &skycell::experiments::compare::MethodRow| figure_label(cmp, &sc.config().learning, &r.name);
    let panels: Vec<PathSet> = cmp
        .methods
        .iter()
        .map(|r| PathSet {
            title: format!("{} ({:.1} bit/s/Hz)", name(r), r.avg_sum_rate.mean),
            paths: r.trajectories.clone(),
        })
        .collect();
    let map = figures::trajectory_map(sc, &panels, st).map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "trajectories", &map)?;
    if figures::has_profiles(sc) {
        let profiles: Vec<figures::Profile> = cmp
            .methods
            .iter()
            .zip(&panels)
            .map(|(r, p)| figures::Profile::of_points(sc, p.title.clone(), &r.trajectories, &r.heights_m))
            .collect();
        let fig = figures::flight_profiles(sc, &profiles, st).map_err(|e| anyhow!("figure: {e}"))?;
        write_figure(out, "profiles", &fig)?;
    }
    // The gaps' half-widths: their paired 95% CI where the comparison has
    // per-flight values, else each method's own 95% CI over the flights
    // relative to the reference's mean (sum-rate gaps only).
    let ref_row = reference(cmp).and_then(|(n, _)| cmp.methods.iter().find(|r| r.name == n));
    let by_rate = cmp.objective.is_sum_rate();
    let bars: Vec<figures::Bar> = cmp
        .methods
        .iter()
        .map(|r| figures::Bar {
            label: name(r),
            mean: r.avg_sum_rate.mean,
            ci95: r.avg_sum_rate.ci95,
            gap_pct: r.gap_to_optimum_pct,
            gap_ci_pct: match (r.gap_ci95_pct, ref_row) {
                (Some(ci), _) => ci,
                (None, Some(o)) if by_rate => 100.0 * r.avg_sum_rate.ci95 / o.avg_sum_rate.mean,
                _ => 0.0,
            },
        })
        .collect();
    // The bound is on the sum-rate: drawn only where the bars are the objective.
    let bound =
        reference(cmp).and_then(|(_, o)| o.upper_bound).filter(|b| by_rate && ref_row.is_some() && b.is_finite());
    let what = if by_rate { "sum-rate" } else { "energy efficiency" };
    let desc = match reference(cmp) {
        Some((n, _)) => format!("gap to {} in {what} (%)", figure_label(cmp, &sc.config().learning, n)),
        None => String::new(),
    };
    let fig = figures::comparison(&bars, bound, cmp.flights, &desc, st).map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "compare", &fig)?;
    Ok(())
}
