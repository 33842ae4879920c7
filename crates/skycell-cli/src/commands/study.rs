//! `skycell study`: learner variants over seeds and budgets, as % of the
//! optimum.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use skycell::planning::greedy::GreedyPlanner;
use skycell::planning::optimum::OptimumPlanner;
use skycell::planning::{self, Planner, Role};
use skycell::report::figures::{self, Reference};

use super::compare::{check_samples, compare_cached};
use crate::cache::OptimumCache;

use crate::cli::StudyArgs;
use crate::output::{json_bytes, write_atomic, write_figure};
use crate::setup::{load_scenario, memory_gate};
use crate::{Failure, input};

pub fn study(a: StudyArgs) -> Result<(), Failure> {
    if let Some(suite) = &a.suite {
        return super::suite::suite(&a, suite);
    }
    let (cfg, sc, name) = load_scenario(&a.config, &[])?;
    let budgets_max = a.budgets.iter().copied().max().unwrap_or(20000);
    let mut biggest = cfg.clone();
    biggest.learning.episodes = budgets_max as usize;
    // Every variant with the largest budget (double-q: the largest tables),
    // as many at once as there are threads, beside the optimum.
    biggest.learning.update = "double-q".into();
    biggest.learning.state = skycell::config::StateKind::CellTime;
    let est = skycell::memory::training(&biggest).times(rayon::current_num_threads()).with(if a.optimum.is_none() {
        skycell::memory::optimum(&cfg)
    } else {
        Default::default()
    });
    if memory_gate(est, &a.memory)? {
        return Ok(());
    }
    let seeds = &a.seeds.0;
    let budgets: Vec<usize> =
        if a.budgets.is_empty() { vec![2000, 5000, 20000] } else { a.budgets.iter().map(|&b| b as usize).collect() };
    check_samples(a.samples)?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&name).join("study"));
    let (optimum, greedy, proven) = match &a.optimum {
        Some(p) => references_from(p)?,
        None => {
            let planners = [&GreedyPlanner as &dyn Planner, &OptimumPlanner];
            let c = compare_cached(&OptimumCache::new(a.no_cache), &sc, &planners, a.samples, None);
            let proven = c.optimum.as_ref().is_some_and(|o| o.proven);
            (c.methods[1].avg_sum_rate.mean, c.methods[0].avg_sum_rate.mean, proven)
        }
    };
    let variants = skycell::experiments::study::default_variants();
    let rows = skycell::experiments::study::run(&cfg, &variants, &budgets, seeds, optimum).map_err(input)?;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("study.csv"), &skycell::experiments::study::csv(&rows))?;
    let md = skycell::experiments::study::markdown(&rows, optimum, greedy, proven);
    write_atomic(&out.join("study.md"), md.as_bytes())?;
    write_atomic(&out.join("study.json"), &json_bytes(&rows))?;
    let series: Vec<figures::Series> = variants
        .iter()
        .map(|v| figures::Series {
            label: v.name.clone(),
            points: rows
                .iter()
                .filter(|r| r.variant == v.name)
                .map(|r| (r.episodes as f64, r.pct_of_optimum.mean, r.pct_of_optimum.ci95))
                .collect(),
        })
        .collect();
    let refs = [Reference { label: "one-step greedy planner".into(), value: 100.0 * greedy / optimum }];
    let fig = figures::lines(
        &series,
        &refs,
        &format!(
            "Learners over {} seeds: % of the {} (95% CI)",
            seeds.len(),
            if proven { "optimum row" } else { "best flight found (not proven)" }
        ),
        "training episodes",
        "% of the reference's avg sum-rate",
        true,
    )
    .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(&out, "study", &fig)?;
    if !a.quiet {
        print!("{md}");
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The optimum's and the greedy planner's evaluated sum-rates from a
/// `compare.json` of the same scenario, and whether its optimum is proven.
fn references_from(p: &Path) -> Result<(f64, f64, bool), Failure> {
    let bytes = std::fs::read(p).with_context(|| format!("cannot read {}", p.display())).map_err(input)?;
    let c: skycell::experiments::compare::Comparison =
        serde_json::from_slice(&bytes).map_err(|e| input(anyhow!("{}: not a compare.json: {e}", p.display())))?;
    let get = |m: &str| c.methods.iter().find(|r| r.name == m).map(|r| r.avg_sum_rate.mean);
    let proven = c.optimum.as_ref().is_some_and(|o| o.proven);
    match (get(planning::name_of(Role::Reference)), get(GreedyPlanner.name())) {
        (Some(o), Some(g)) => Ok((o, g, proven)),
        _ => Err(input(anyhow!("{}: needs the methods `optimum` and `greedy`", p.display()))),
    }
}
