//! `skycell compare`: every method through one evaluator; tables and
//! figures.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, anyhow};
use skycell::agent::QTable;
use skycell::experiments::compare::Comparison;
use skycell::planning::optimum::KnownOptimum;
use skycell::planning::{self, Planner};
use skycell::report::figures::{self, PathSet};
use skycell::scenario::Scenario;
use skycell::training;

use crate::cache::OptimumCache;
use crate::cli::CompareArgs;
use crate::output::{json_bytes, write_atomic, write_figure};
use crate::progress::Progress;
use crate::setup::{load, memory_gate};
use crate::{Failure, input};

/// Peak resident memory of this process, MiB (Linux; 0 elsewhere).
fn peak_memory_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

pub fn compare(a: CompareArgs) -> Result<(), Failure> {
    let extra: Vec<String> = a.flights.map(|f| format!("eval.flights={f}")).into_iter().collect();
    let (cfg, name) = load(&a.config, &extra)?;
    let mut est = skycell::memory::Estimate::default();
    if a.methods.iter().any(|m| m == "qlearning") && a.policy.is_none() {
        est = est.with(skycell::memory::training(&cfg));
    }
    if a.methods.iter().any(|m| m == "optimum") {
        est = est.with(skycell::memory::optimum(&cfg));
    }
    if memory_gate(est, &a.memory)? {
        return Ok(());
    }
    let sc = cfg.validate().map_err(input)?;
    check_samples(a.samples)?;
    // The registry's order, whatever the order given (clap checked the names).
    let cache = OptimumCache::new(a.no_cache);
    let wants_optimum = a.methods.iter().any(|m| m == "optimum");
    let cached = wants_optimum.then(|| cached_optimum(&cache, &sc, a.samples)).flatten();
    let planners: Vec<&dyn Planner> = planning::PLANNERS
        .iter()
        .copied()
        .filter(|p| a.methods.iter().any(|m| m == p.name()))
        .map(|p| with_cached(p, cached.as_ref()))
        .collect();
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&name).join("compare"));
    let learned = if a.methods.iter().any(|m| m == "qlearning") { Some(learned(&a, &sc)?) } else { None };
    let mut cmp = skycell::experiments::compare::compare(
        &sc,
        &planners,
        sc.config.eval.flights,
        a.samples,
        learned.as_ref().map(|(t, wall)| (t.as_slice(), *wall)),
    );
    if let Some(o) = &mut cmp.optimum {
        o.peak_memory_mb = peak_memory_mb();
        if !o.from_cache {
            cache.store(&sc, a.samples, o);
        }
    }
    write_outputs(&sc, &cmp, &out)?;
    if !a.no_replay {
        let r = super::replay::of_comparison(&sc, &cmp, 0)?;
        crate::output::write_replay(&sc, &r, &out, 400)?;
    }
    if !a.quiet {
        print!("{}", skycell::experiments::compare::markdown(&cmp));
        if let Some(o) = &cmp.optimum {
            println!(
                "optimum: {} ({:.1} s{}, peak memory {:.0} MiB, {} samples per expected rate)",
                if o.proven { "proven" } else { "best-response fixed point, not proven" },
                o.wall_s,
                if o.from_cache { ", from the optimum cache" } else { "" },
                o.peak_memory_mb,
                o.samples
            );
            println!(
                "optimum's own value {:.3} bit/s/Hz, certified upper bound {:.3} (gap at most {:.2}%)",
                o.expected_avg_sum_rate, o.upper_bound, o.certified_gap_pct
            );
        }
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The cached optimum of `sc`, as a planner that replaces the DP.
pub fn cached_optimum(cache: &OptimumCache, sc: &Scenario, samples: usize) -> Option<KnownOptimum> {
    cache.load(sc, samples).map(KnownOptimum)
}

/// `planner`, or the cached optimum in place of the DP.
pub fn with_cached<'p>(planner: &'p dyn Planner, cached: Option<&'p KnownOptimum>) -> &'p dyn Planner {
    match cached {
        Some(known) if planner.name() == known.name() => known,
        _ => planner,
    }
}

/// `--samples` within its range.
pub fn check_samples(samples: usize) -> Result<(), Failure> {
    if samples == 0 || samples > 100_000 {
        return Err(input(anyhow!("`--samples` is {samples}; must be in 1..=100000")));
    }
    Ok(())
}

/// The learner's tables: the saved policy (`--policy`), or a training with
/// the config's budget and a progress bar; with the training's wall time.
fn learned(a: &CompareArgs, sc: &Arc<Scenario>) -> Result<(Vec<QTable>, f64), Failure> {
    match &a.policy {
        Some(p) => {
            let file = crate::run::load_policy(p)?;
            Ok((file.tables_for(sc).map_err(input)?, 0.0))
        }
        None => {
            let mut progress = Progress::new(sc.config.learning.episodes, 0, a.quiet);
            let run = training::train(sc, &mut progress);
            progress.finish();
            Ok((run.agents, run.wall_s))
        }
    }
}

/// compare.json, .csv, .md, config.toml and the two figures.
fn write_outputs(sc: &Arc<Scenario>, cmp: &Comparison, out: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("compare.json"), &json_bytes(cmp))?;
    write_atomic(&out.join("compare.csv"), &skycell::experiments::compare::csv(cmp))?;
    write_atomic(&out.join("compare.md"), skycell::experiments::compare::markdown(cmp).as_bytes())?;
    write_atomic(&out.join("config.toml"), sc.config.to_annotated_toml().as_bytes())?;
    let panels: Vec<PathSet> = cmp
        .methods
        .iter()
        .map(|r| PathSet {
            title: format!("{} ({:.1} bit/s/Hz)", r.name, r.avg_sum_rate.mean),
            paths: r.trajectories.clone(),
        })
        .collect();
    let map = figures::trajectory_map(sc, &panels).map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "trajectories", &map)?;
    let labels: Vec<String> = cmp.methods.iter().map(|r| r.name.clone()).collect();
    let means: Vec<f64> = cmp.methods.iter().map(|r| r.avg_sum_rate.mean).collect();
    let halves: Vec<f64> = cmp.methods.iter().map(|r| r.avg_sum_rate.ci95).collect();
    let bars = figures::bars(
        &labels,
        &means,
        &halves,
        &format!("Average sum-rate over {} flights (95% CI)", cmp.flights),
        "average sum-rate (bit/s/Hz)",
    )
    .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "compare", &bars)?;
    Ok(())
}
