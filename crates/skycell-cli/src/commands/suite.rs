//! `skycell study --suite FILE`: learners over a suite of layouts, each
//! against its own exact optimum (from the optimum cache when it has it) and
//! its own baselines.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use skycell::config::Config;
use skycell::experiments::suite::{self, LayoutEntry, SuiteFile, SuiteLayout, SuiteLearner, SuiteStudy, set_strings};
use skycell::planning::selfish::SelfishPlanner;
use skycell::planning::{self, Planner, Role};
use skycell::report::figures::{self, Series};

use super::compare::{check_samples, compare_cached};
use crate::cache::OptimumCache;
use crate::cli::StudyArgs;
use crate::output::{json_bytes, write_atomic, write_figure};
use crate::setup::{config_file, read_text};
use crate::{Failure, input};

pub fn suite(a: &StudyArgs, path: &Path) -> Result<(), Failure> {
    check_samples(a.samples)?;
    let file = SuiteFile::parse(&read_text(path)?).map_err(|e| input(anyhow!("{}: {e}", path.display())))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let base = a.config.config.as_deref();
    let learners = learners(&file, dir, &a.config.set)?;
    // The base config alone first: a bad key of its own is named without a
    // layout's.
    config_file(base, &a.config.set).map_err(input)?.validate().map_err(input)?;
    // Every layout, and every learner on it, checked before any work: a
    // layout whose keys do not fit (starts and ends of another J, an
    // association of another user count) is refused by key and value,
    // nothing computed and nothing written. The memory estimate: the
    // largest learner on the largest layout, as many runs at once as there
    // are threads, beside the largest layout's optimum DP.
    let mut configs = Vec::with_capacity(file.layouts.len());
    let mut largest = skycell::memory::Estimate::default();
    for entry in &file.layouts {
        let at = |e: anyhow::Error| input(anyhow!("{}: layout `{}`: {e}", path.display(), entry.name));
        let mut sets = set_strings(&entry.set);
        sets.extend_from_slice(&a.config.set);
        let cfg = config_file(base, &sets).map_err(|e| at(e.into()))?;
        cfg.validate().map_err(|e| at(e.into()))?;
        for l in &learners {
            let mut c = cfg.clone();
            (c.learning, c.reward) = (l.learning.clone(), l.reward.clone());
            c.validate().map_err(|e| at(anyhow!("learner `{}`: {e}", l.name)))?;
            let e = skycell::memory::training(&c);
            if e.total() >= largest.total() {
                largest = e;
            }
        }
        configs.push(cfg);
    }
    let optimum = configs.iter().map(skycell::memory::optimum).max_by_key(|e| e.total()).unwrap_or_default();
    let est = largest.times(rayon::current_num_threads()).with(optimum);
    if crate::setup::memory_gate(est, &a.memory)? {
        return Ok(());
    }
    let cache = OptimumCache::new(a.no_cache);
    let mut layouts = Vec::new();
    for (i, (entry, cfg)) in file.layouts.iter().zip(configs).enumerate() {
        let lay = references(&cache, entry, cfg, a.samples, file.selfish).map_err(|e| match e {
            Failure::Input(e) => input(e.context(format!("{}: layout `{}`", path.display(), entry.name))),
            other => other,
        })?;
        if !a.quiet {
            let (bn, bv) = lay.best_baseline();
            eprintln!(
                "layout {}/{} {}: {} {:.3} bit/s/Hz, best baseline {bn} {:.2}%",
                i + 1,
                file.layouts.len(),
                entry.name,
                lay.reference,
                lay.optimum,
                100.0 * bv / lay.optimum
            );
        }
        layouts.push(lay);
    }
    let budgets: Vec<usize> = a.budgets.iter().map(|&b| b as usize).collect();
    let study = suite::run(layouts, learners, &budgets, &a.seeds.0).map_err(input)?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("suite");
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(stem));
    write_outputs(&study, &out)?;
    if !a.quiet {
        print!("{}", suite::markdown(&study));
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The suite's learners: each config file's `[learning]` and `[reward]`
/// after its own `set` and the command line's `--set`; the paper's learner
/// if the suite names none.
fn learners(file: &SuiteFile, dir: &Path, cli_set: &[String]) -> Result<Vec<SuiteLearner>, Failure> {
    if file.learners.is_empty() {
        let c = Config::from_toml_with_overrides("", cli_set).map_err(input)?;
        return Ok(vec![SuiteLearner { name: "paper".into(), learning: c.learning, reward: c.reward }]);
    }
    file.learners
        .iter()
        .map(|l| {
            let mut sets = set_strings(&l.set);
            sets.extend_from_slice(cli_set);
            let c = config_file(l.config.as_ref().map(|p| dir.join(p)).as_deref(), &sets)
                .map_err(|e| input(anyhow!("learner `{}`: {e}", l.name)))?;
            Ok(SuiteLearner { name: l.name.clone(), learning: c.learning, reward: c.reward })
        })
        .collect()
}

/// A layout's references, on the config's own seed and `[eval] flights`:
/// with static users the baselines ([`Role::Baseline`]), the optimum and
/// the selfish equilibrium; with users who move the baselines of both kinds
/// (the receding-horizon planners among them) and the clairvoyant planner,
/// the reference. The selfish equilibrium only with `selfish`.
fn references(
    cache: &OptimumCache,
    entry: &LayoutEntry,
    cfg: Config,
    samples: usize,
    selfish: bool,
) -> Result<SuiteLayout, Failure> {
    let sc = cfg.validate().map_err(input)?;
    let moving = sc.motion().moves();
    let (reference, baseline) =
        if moving { (Role::MovingReference, Role::MovingBaseline) } else { (Role::Reference, Role::Baseline) };
    let planners: Vec<&dyn Planner> = planning::PLANNERS
        .all()
        .into_iter()
        .filter(|p| {
            let r = p.role();
            r == Role::Baseline
                || r == baseline
                || r == reference
                || (selfish && !moving && p.name() == SelfishPlanner.name())
        })
        .collect();
    let c = compare_cached(cache, &sc, &planners, samples, None);
    let rate = |name: &str| c.methods.iter().find(|m| m.name == name).map(|m| m.avg_sum_rate.mean);
    let reference_name = suite::reference_of(moving);
    let optimum = rate(reference_name).ok_or_else(|| input(anyhow!("no {reference_name} row")))?;
    let baselines: BTreeMap<String, f64> = planning::names_of(Role::Baseline)
        .chain(planning::names_of(baseline))
        .filter_map(|n| rate(n).map(|v| (n.to_string(), v)))
        .collect();
    let selfish = rate(SelfishPlanner.name());
    Ok(SuiteLayout {
        name: entry.name.clone(),
        split: entry.split,
        config: Some(cfg),
        optimum,
        reference: reference_name.to_string(),
        baselines,
        selfish,
        proven: (!moving).then(|| c.optimum.as_ref().is_some_and(|o| o.proven)),
    })
}

fn write_outputs(s: &SuiteStudy, out: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("suite.csv"), &suite::layouts_csv(s))?;
    write_atomic(&out.join("suite-summary.csv"), &suite::summary_csv(s))?;
    write_atomic(&out.join("suite.md"), suite::markdown(s).as_bytes())?;
    write_atomic(&out.join("suite.json"), &json_bytes(s))?;
    // One point per layout (x: its number in the suite) and learner, at the
    // learner's largest budget.
    let series: Vec<Series> = s
        .learners
        .iter()
        .map(|l| {
            let top = s.rows.iter().filter(|r| r.learner == l.name).map(|r| r.episodes).max().unwrap_or(0);
            Series {
                label: format!("{} ({top} episodes)", l.name),
                points: s
                    .layouts
                    .iter()
                    .enumerate()
                    .filter_map(|(i, lay)| {
                        s.rows
                            .iter()
                            .find(|r| r.learner == l.name && r.layout == lay.name && r.episodes == top)
                            .map(|r| ((i + 1) as f64, r.pct_of_optimum.mean, r.pct_of_optimum.ci95))
                    })
                    .collect(),
            }
        })
        .collect();
    let held = s.layouts.iter().position(|l| l.split == suite::Split::HeldOut).map_or(0, |i| i + 1);
    let r = s.layouts.first().map_or(planning::name_of(Role::Reference), |l| l.reference.as_str());
    let title = if held > 0 {
        format!("% of each layout's {r} ({} seeds; layouts {held}.. held out)", s.seeds.len())
    } else {
        format!("% of each layout's {r} ({} seeds)", s.seeds.len())
    };
    let fig = figures::points(&series, &[], &title, "layout (suite order)", &format!("% of the layout's {r}"))
        .map_err(|e| anyhow!("figure: {e}"))?;
    write_figure(out, "suite", &fig)?;
    Ok(())
}
