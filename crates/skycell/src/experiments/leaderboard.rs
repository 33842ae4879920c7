//! The leaderboard: every method of the committed suites on each suite's
//! tuning and held-out parts, as a share of each layout's reference (the
//! proven optimum with static users, the clairvoyant flight with users who
//! move), learners and baselines in one ranking (docs/leaderboard.md).

use std::collections::BTreeMap;

use super::suite::{Split, SuiteStudy};

/// One method on one part of one suite.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The suite (its folder's name).
    pub benchmark: String,
    /// "tune" or "held-out".
    pub part: &'static str,
    /// The method: a learner of the suite, or a baseline planner.
    pub method: String,
    /// "learner" (trained per layout) or "planner" (no training).
    pub kind: &'static str,
    /// Layouts in the part.
    pub layouts: usize,
    /// Mean over the layouts of the method's share of the reference, %.
    pub mean_pct: f64,
    /// Its worst layout's share, %.
    pub min_pct: f64,
    /// A learner's training: episodes per run and one run's wall time, s.
    pub training: Option<(usize, f64)>,
}

/// The entries of `suite`, named `benchmark`: its learners (from its
/// summary) and its baselines (their evaluated sum-rates over the layouts'
/// references), each part ranked by mean share.
pub fn entries(benchmark: &str, suite: &SuiteStudy) -> Vec<Entry> {
    let mut out = Vec::new();
    for split in [Split::Tune, Split::HeldOut] {
        let part = split.name();
        let mut rows: Vec<Entry> = suite
            .summary
            .iter()
            .filter(|r| r.part == part)
            .map(|r| Entry {
                benchmark: benchmark.into(),
                part,
                method: r.learner.clone(),
                kind: "learner",
                layouts: r.layouts,
                mean_pct: r.mean_pct,
                min_pct: r.min_pct,
                training: Some((r.episodes, r.train_wall_s)),
            })
            .collect();
        let mut shares: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
        for l in suite.layouts.iter().filter(|l| l.split == split) {
            for (name, &v) in &l.baselines {
                shares.entry(name.as_str()).or_default().push(100.0 * v / l.optimum);
            }
        }
        rows.extend(shares.into_iter().map(|(name, s)| Entry {
            benchmark: benchmark.into(),
            part,
            method: name.into(),
            kind: "planner",
            layouts: s.len(),
            mean_pct: s.iter().sum::<f64>() / s.len() as f64,
            min_pct: s.iter().copied().fold(f64::INFINITY, f64::min),
            training: None,
        }));
        rows.sort_by(|a, b| b.mean_pct.total_cmp(&a.mean_pct));
        out.extend(rows);
    }
    out
}

/// The leaderboard of several suites as a Markdown table, with the
/// reference and the machine of each.
pub fn markdown(suites: &[(String, SuiteStudy)]) -> String {
    let mut s = String::from(
        "| benchmark | part | method | kind | layouts | mean % of reference | worst layout % | training: episodes, s per run |\n|---|---|---|---|---:|---:|---:|---:|\n",
    );
    let mut notes = Vec::new();
    for (name, suite) in suites {
        for e in entries(name, suite) {
            let training = e.training.map_or("none".to_string(), |(ep, w)| format!("{ep}, {w:.2}"));
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {training} |\n",
                e.benchmark, e.part, e.method, e.kind, e.layouts, e.mean_pct, e.min_pct
            ));
        }
        let reference = suite
            .layouts
            .first()
            .map_or(crate::planning::name_of(crate::planning::Role::Reference), |l| l.reference.as_str());
        let cpu = if suite.cpu.is_empty() { "an unrecorded CPU" } else { suite.cpu.as_str() };
        notes.push(format!(
            "`{name}`: {} seeds per learner and layout, against each layout's `{reference}`; runs timed {} at once on {cpu}",
            suite.seeds.len(),
            suite.threads
        ));
    }
    s.push('\n');
    s.push_str(&notes.join(". "));
    s.push_str(".\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn baselines_are_ranked_with_the_learners_by_their_mean_share() {
        let text = include_str!("../../../../docs/suite/suite.json");
        let suite: SuiteStudy = serde_json::from_str(text).unwrap();
        let e = entries("suite", &suite);
        let tune: Vec<&Entry> = e.iter().filter(|x| x.part == "tune").collect();
        assert!(tune.windows(2).all(|w| w[0].mean_pct >= w[1].mean_pct));
        // The summary's learner rows, unchanged.
        let learner = tune.iter().find(|x| x.method == "skycell-learner").unwrap();
        let row = suite.summary.iter().find(|r| r.part == "tune" && r.learner == "skycell-learner").unwrap();
        assert_eq!((learner.mean_pct, learner.min_pct, learner.layouts), (row.mean_pct, row.min_pct, row.layouts));
        // A baseline's share by hand: greedy on the tuning layouts.
        let by_hand: Vec<f64> = suite
            .layouts
            .iter()
            .filter(|l| l.split == Split::Tune)
            .map(|l| 100.0 * l.baselines["greedy"] / l.optimum)
            .collect();
        let greedy = tune.iter().find(|x| x.method == "greedy").unwrap();
        assert!((greedy.mean_pct - by_hand.iter().sum::<f64>() / by_hand.len() as f64).abs() < 1e-12);
        assert_eq!(greedy.kind, "planner");
        assert!(markdown(&[("suite".into(), suite)]).contains("| suite | tune | skycell-learner | learner | 16 |"));
    }
}
