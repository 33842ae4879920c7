//! Configs that layer (`extends`), the config a run writes re-run from
//! another folder, and one rule for older key names in files and `--set`.

mod common;

use std::path::{Path, PathBuf};

use common::*;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn ones_own_scenario_with_the_recommended_learner_is_six_lines() {
    let dir = tmp("own-scenario");
    std::fs::create_dir_all(&dir).unwrap();
    let learner = repo().join("configs/skycell-learner.toml").canonicalize().unwrap();
    let own = format!(
        "extends = {:?}\n[users]\nlayout = \"clustered\"\ncount = 12\n[learning]\nepisodes = 30\n",
        learner.display().to_string()
    );
    assert!(own.lines().count() <= 6, "{own}");
    let cfg = dir.join("mine.toml");
    std::fs::write(&cfg, &own).unwrap();
    let out = dir.join("run");
    skycell()
        .args(["train", "--quiet", "--set", "eval.flights=4", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let used =
        skycell::config::Config::from_toml_str(&std::fs::read_to_string(out.join("config.toml")).unwrap()).unwrap();
    // The learner's keys from the preset, the scenario's from the file.
    assert_eq!((used.learning.update.as_str(), used.learning.episodes), ("model", 30));
    assert_eq!(used.reward.rate_of, skycell::config::RateOf::Difference);
    assert_eq!((used.users.layout, used.users.count), (skycell::config::Layout::Clustered, 12));
    // And what the preset gives over the paper's defaults is exactly what it says.
    let preset = skycell::config::Config::from_file_with_overrides(&learner, &[]).unwrap();
    let mut expect = preset.clone();
    expect.users.layout = skycell::config::Layout::Clustered;
    expect.users.count = 12;
    expect.learning.episodes = 30;
    expect.eval.flights = 4;
    assert_eq!(used, expect);
}

#[test]
fn the_config_a_run_writes_re_runs_from_any_folder() {
    let dir = tmp("rerun");
    let moving = tiny_moving(&dir.join("scenario"));
    let trace = dir.join("scenario/paths.csv");
    skycell().args(["trace", "--flights", "1", "--config"]).arg(&moving).arg("--out").arg(&trace).assert().success();
    let text = std::fs::read_to_string(&moving)
        .unwrap()
        .replace("mobility = \"random-waypoint\"", "mobility = \"trace\"\ntrace = \"paths.csv\"");
    let cfg = dir.join("scenario/traced.toml");
    std::fs::write(&cfg, text).unwrap();
    // Named relative to the working directory, the trace is written
    // relative to the written config; named absolute, it stays absolute.
    let first = dir.join("runs/first");
    skycell()
        .current_dir(&dir)
        .args(["train", "--quiet", "--episodes", "20", "--config", "scenario/traced.toml", "--out", "runs/first"])
        .assert()
        .success();
    let written = std::fs::read_to_string(first.join("config.toml")).unwrap();
    assert!(written.contains("trace = \"../../scenario/paths.csv\""), "{written}");
    let absolute = dir.join("runs/absolute");
    skycell()
        .args(["train", "--quiet", "--episodes", "20", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&absolute)
        .assert()
        .success();
    let written = std::fs::read_to_string(absolute.join("config.toml")).unwrap();
    assert!(written.contains(&format!("trace = {:?}", trace.display().to_string())), "{written}");
    // From another working directory, the written config as it is.
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    skycell()
        .current_dir(&elsewhere)
        .args(["train", "--quiet", "--config", "../runs/first/config.toml", "--out", "again"])
        .assert()
        .success();
    let metrics = |d: &Path| std::fs::read(d.join("metrics.csv")).unwrap();
    assert_eq!(metrics(&first), metrics(&elsewhere.join("again")));
    // A compare's config, too (dry run and a real one).
    skycell()
        .current_dir(&elsewhere)
        .args(["compare", "--quiet", "--no-replay", "--samples", "2", "--methods", "direct,stale"])
        .args(["--config", "../runs/first/config.toml", "--out", "cmp"])
        .assert()
        .success();
}

#[test]
fn an_older_key_name_is_read_in_set_as_in_files() {
    let dir = tmp("alias-set");
    skycell()
        .args(["train", "--quiet", "--episodes", "5", "--set", "eval.flights=2", "--set", "abs.altitude_m=200.0"])
        .arg("--out")
        .arg(&dir)
        .assert()
        .success();
    let used = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(used.contains("altitudes_m = [200.0]"), "{used}");
}

#[test]
fn a_broken_extends_is_refused_by_name_and_writes_nothing() {
    let dir = tmp("bad-extends");
    std::fs::create_dir_all(dir.join("folder")).unwrap();
    let cases = [
        ("missing.toml", "extends = \"nowhere.toml\"\n", "`extends` = \"nowhere.toml\": cannot read"),
        ("folder.toml", "extends = \"folder\"\n", "is a folder"),
        ("cycle.toml", "extends = \"cycle.toml\"\n", "a cycle"),
    ];
    for (name, text, says) in cases {
        let cfg = dir.join(name);
        std::fs::write(&cfg, text).unwrap();
        let out = dir.join(format!("out-{name}"));
        let r = skycell().args(["train", "--quiet", "--config"]).arg(&cfg).arg("--out").arg(&out).assert().code(2);
        let err = first_line(&r.get_output().stderr);
        assert!(err.contains(name) && err.contains(says), "{err}");
        assert!(!out.exists(), "{name}: wrote {}", out.display());
    }
}
