//! The command line end to end, on tiny configs: `skycell train` and `eval`:
//! outputs, seeds, checkpoints and resume, memory, presets, bad input.

mod common;

use std::path::Path;

use serde_json::Value;

use common::*;

#[test]
fn train_writes_every_output_and_lands() {
    let out = tmp("train");
    train_tiny(&out, &[]);
    for f in [
        "config.toml",
        "metrics.csv",
        "summary.json",
        "policy.json",
        "trajectory.svg",
        "trajectory.png",
        "convergence.svg",
        "convergence.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "episode,steps,avg_sum_rate,rate_abs0,return_abs0,arrived_abs0,collisions_abs0,energy_j_abs0,rate_abs1,return_abs1,arrived_abs1,collisions_abs1,energy_j_abs1"
    );
    assert_eq!(lines.count(), 40);
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["eval"]["flights"], 6);
    assert_eq!(s["eval"]["arrival_rate"], 1.0);
    assert_eq!(s["train"]["episodes"], 40);
    // 100 m cells at the default 10 m/s: a step lasts 10 s.
    assert_eq!(s["scenario"]["step_s"], 10.0);
    assert!(s["eval"]["avg_sum_rate"]["mean"].as_f64().unwrap() > 0.0);
    assert!(s["eval"]["avg_sum_rate"]["ci95"].as_f64().unwrap() >= 0.0);
    assert!(s["train"]["env_steps_per_s"].as_f64().unwrap() > 0.0);
    assert!(s["version"].is_string());
    // Each greedy trajectory runs from the start cell centre to the end cell centre.
    let t = s["trajectories"].as_array().unwrap();
    assert_eq!(t.len(), 2);
    assert_eq!(t[0][0], serde_json::json!([50.0, 50.0]));
    assert_eq!(t[0].as_array().unwrap().last().unwrap(), &serde_json::json!([2950.0, 2950.0]));
    assert_eq!(t[1].as_array().unwrap().last().unwrap(), &serde_json::json!([50.0, 2950.0]));
    // The written config is the one used and loads back.
    let used = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(used.contains("episodes = 40"));
    let again = tmp("train-again");
    skycell()
        .args(["train", "--quiet", "--config"])
        .arg(out.join("config.toml"))
        .arg("--out")
        .arg(&again)
        .assert()
        .success();
    assert_eq!(std::fs::read(out.join("metrics.csv")).unwrap(), std::fs::read(again.join("metrics.csv")).unwrap());
    let png = std::fs::read(out.join("trajectory.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn same_seed_same_numbers_other_seed_other_numbers() {
    let a = tmp("seed-a");
    let b = tmp("seed-b");
    let c = tmp("seed-c");
    train_tiny(&a, &[]);
    train_tiny(&b, &["--threads", "1"]);
    train_tiny(&c, &["--seed", "2"]);
    assert_eq!(std::fs::read(a.join("metrics.csv")).unwrap(), std::fs::read(b.join("metrics.csv")).unwrap());
    assert_eq!(strip_wall(read_json(&a.join("summary.json"))), strip_wall(read_json(&b.join("summary.json"))));
    assert_ne!(std::fs::read(a.join("metrics.csv")).unwrap(), std::fs::read(c.join("metrics.csv")).unwrap());
}

#[test]
fn deadline_flights_land_for_any_seed() {
    for seed in 3..7 {
        let out = tmp(&format!("land-{seed}"));
        train_tiny(&out, &["--seed", &seed.to_string(), "--set", "flight.steps=70"]);
        let s = read_json(&out.join("summary.json"));
        assert_eq!(s["eval"]["arrival_rate"], 1.0, "seed {seed}");
    }
}

#[test]
fn bad_config_is_rejected_with_exit_2_and_nothing_written() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "[abs]\np_maxw = 0.1\n").unwrap();
    let out = dir.join("out");
    let a = skycell().args(["train", "--quiet", "--config"]).arg(&cfg).arg("--out").arg(&out).assert().code(2);
    let err = first_line(&a.get_output().stderr);
    assert!(err.contains("p_maxw"), "{err}");
    assert!(!out.exists());
    let cases: &[(&[&str], &str)] = &[
        (&["--set", "abs.p_max_w=-1"], "p_max_w"),
        (&["--set", "learning.epsilon=2"], "epsilon"),
        (&["--set", "flight.steps=10"], "start[0]"),
        (&["--set", "nosuch.key=1"], "nosuch"),
        (&["--set", "abs.p_max_w"], "section.key=value"),
        (&["--set", "channel.fading=\"rician\""], "rician"),
        (&["--episodes", "0"], "episodes"),
        (&["--seeds", "5..2"], "--seeds"),
        (&["--threads", "0"], "--threads"),
        (&["--episodes", "-5"], "`-5` is negative: expected a whole number >= 1"),
        (&["--episodes", "2.5"], "`2.5` is not a whole number"),
        (
            &["--set", "learning.episodes=-5"],
            "`--set learning.episodes=-5`: invalid value: integer `-5`, expected a whole number >= 0",
        ),
        (&["--set", "users.cuont=3"], "did you mean `count`?"),
        (&["--set", "learnign.episodes=3"], "did you mean `learning`?"),
    ];
    for (args, needle) in cases {
        let a = skycell().args(["train", "--quiet", "--out"]).arg(&out).args(*args).assert().code(2);
        let err = first_line(&a.get_output().stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote output");
    }
    skycell().args(["train", "--no-such-flag"]).assert().code(2);
}

#[test]
fn eval_reads_a_saved_policy_and_refuses_another_grid() {
    let out = tmp("policy");
    train_tiny(&out, &[]);
    let ev = tmp("policy-eval");
    skycell()
        .args(["eval", "--policy"])
        .arg(out.join("policy.json"))
        .args(["--flights", "6", "--out"])
        .arg(&ev)
        .assert()
        .success();
    let a = read_json(&out.join("summary.json"));
    let b = read_json(&ev.join("summary.json"));
    assert_eq!(a["eval"], b["eval"], "same policy, same seed, same flights");
    let ev2 = tmp("policy-eval-2");
    skycell()
        .args(["eval", "--policy"])
        .arg(out.join("policy.json"))
        .args(["--flights", "6", "--seed", "9", "--out"])
        .arg(&ev2)
        .assert()
        .success();
    assert_ne!(read_json(&ev2.join("summary.json"))["eval"], a["eval"]);
    let ev3 = tmp("policy-eval-3");
    let r = skycell()
        .args(["eval", "--policy"])
        .arg(out.join("policy.json"))
        .args(["--set", "area.grid=20", "--out"])
        .arg(&ev3)
        .assert()
        .code(2);
    assert!(first_line(&r.get_output().stderr).contains("grid"));
    assert!(!ev3.exists());
}

#[test]
fn many_seeds_in_parallel_match_single_runs() {
    let out = tmp("seeds");
    skycell()
        .args([
            "train",
            "--quiet",
            "--episodes",
            "30",
            "--set",
            "eval.flights=4",
            "--seeds",
            "1..3",
            "--threads",
            "2",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let agg = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert!(agg.starts_with("episode,mean_avg_sum_rate,ci95_avg_sum_rate,n_seeds\n0,"));
    assert_eq!(agg.lines().count(), 31);
    assert!(out.join("convergence.png").is_file() && out.join("convergence.svg").is_file());
    let single = tmp("seeds-single");
    skycell()
        .args([
            "train",
            "--quiet",
            "--episodes",
            "30",
            "--set",
            "eval.flights=4",
            "--seed",
            "2",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&single)
        .assert()
        .success();
    assert_eq!(
        std::fs::read(out.join("seed-2/metrics.csv")).unwrap(),
        std::fs::read(single.join("metrics.csv")).unwrap()
    );
    // The aggregate: each seed's evaluation as its own summary.json says,
    // and the mean and CI over seeds computed here by hand.
    let agg = read_json(&out.join("seeds.json"));
    let means: Vec<f64> = (1..=3)
        .map(|s| {
            read_json(&out.join(format!("seed-{s}/summary.json")))["eval"]["avg_sum_rate"]["mean"].as_f64().unwrap()
        })
        .collect();
    for (i, m) in means.iter().enumerate() {
        assert_eq!(agg["per_seed"][i]["seed"], i as u64 + 1);
        assert_eq!(agg["per_seed"][i]["greedy_mean"].as_f64().unwrap(), *m);
    }
    let mean = means.iter().sum::<f64>() / 3.0;
    let sd = (means.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    let half = 4.302652729911275 * sd / 3f64.sqrt(); // t(0.975, 2 df)
    let over = &agg["greedy_over_seeds"];
    assert!((over["mean"].as_f64().unwrap() - mean).abs() < 1e-12 * mean);
    // skycell's t quantiles are tabulated to three decimals (4.303 here).
    assert!((over["ci95"].as_f64().unwrap() - half).abs() < 2e-4 * half.max(1e-9), "{over} vs {half}");
    let csv = std::fs::read_to_string(out.join("seeds.csv")).unwrap();
    assert!(csv.starts_with("seed,greedy_mean,greedy_ci95,arrival_rate,collisions,direct_mean\n1,"), "{csv}");
}

/// Starts a training, waits for its first checkpoint, sends `signal`, and
/// returns the exit status.
fn interrupt_run(out: &Path, signal: &str, extra: &[&str]) -> std::process::ExitStatus {
    let bin = assert_cmd::cargo::cargo_bin("skycell");
    let mut child = std::process::Command::new(bin)
        .args([
            "train",
            "--quiet",
            "--episodes",
            "4000",
            "--checkpoint-every",
            "100",
            "--set",
            "eval.flights=4",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .spawn()
        .unwrap();
    let ck = out.join("checkpoint.json");
    let t0 = std::time::Instant::now();
    while !ck.exists() {
        assert!(t0.elapsed().as_secs() < 120, "no checkpoint");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(150));
    std::process::Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    child.wait().unwrap()
}

#[test]
fn interrupted_and_resumed_runs_equal_an_uninterrupted_one() {
    let full = tmp("full");
    skycell()
        .args(["train", "--quiet", "--episodes", "4000", "--set", "eval.flights=4", "--out"])
        .arg(&full)
        .assert()
        .success();
    let npy: &[&str] = &["--policy-format", "npy"];
    for (signal, extra) in [("-INT", &[][..]), ("-KILL", &[][..]), ("-TERM", npy)] {
        let out = tmp(&format!("cut{signal}"));
        let status = interrupt_run(&out, signal, extra);
        if signal == "-INT" {
            assert_eq!(status.code(), Some(130), "SIGINT exits with 130 after a checkpoint");
        }
        let ck: Value = read_json(&out.join("checkpoint.json"));
        let done = ck["policy"]["episodes_trained"].as_u64().unwrap();
        // The checkpoint counts the rows of metrics.csv instead of holding them.
        assert!(ck.get("records").is_none());
        assert_eq!(ck["metrics_rows"].as_u64(), Some(done));
        if done >= 4000 {
            continue; // the run finished before the signal: nothing to resume
        }
        if !extra.is_empty() {
            // The Q values are in the .npy file the checkpoint names.
            let name = ck["policy"]["q_npy"].as_str().unwrap().to_string();
            assert_eq!(name, format!("checkpoint-{done}.npy"));
            assert!(out.join(&name).exists() && ck["policy"]["q"].as_array().unwrap().is_empty());
        }
        skycell().args(["train", "--quiet"]).args(extra).arg("--resume").arg(&out).assert().success();
        let left: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.starts_with("checkpoint"))
            .collect();
        assert!(left.is_empty(), "a finished run leaves no checkpoint: {left:?}");
        assert_eq!(
            std::fs::read(full.join("metrics.csv")).unwrap(),
            std::fs::read(out.join("metrics.csv")).unwrap(),
            "{signal}: metrics differ after resume from episode {done}"
        );
        let mut a = strip_wall(read_json(&full.join("summary.json")));
        let mut b = strip_wall(read_json(&out.join("summary.json")));
        a["train"].as_object_mut().unwrap().remove("env_steps");
        b["train"].as_object_mut().unwrap().remove("env_steps");
        assert_eq!(a, b, "{signal}");
        if extra.is_empty() {
            assert_eq!(
                std::fs::read(full.join("policy.json")).unwrap(),
                std::fs::read(out.join("policy.json")).unwrap()
            );
        }
        // No temporary file is left behind by a clean stop (a SIGKILL during
        // a write may leave one beside the intact previous file).
        for e in std::fs::read_dir(&out).unwrap().filter(|_| signal == "-INT") {
            let n = e.unwrap().file_name().into_string().unwrap();
            assert!(!n.contains(".tmp-"), "left {n}");
        }
    }
}

/// Big cell-time tables: a grid of `grid`, T = `steps`, corner to corner.
fn big(grid: usize, steps: usize) -> Vec<String> {
    [
        format!("area.grid={grid}"),
        format!("flight.steps={steps}"),
        "learning.state=\"cell-time\"".into(),
        "abs.start=[[50,50],[2950,50]]".into(),
        "abs.end=[[2950,2950],[50,2950]]".into(),
        "eval.flights=2".into(),
        "learning.episodes=8".into(),
    ]
    .into_iter()
    .flat_map(|s| ["--set".to_string(), s])
    .collect()
}

#[test]
fn memory_is_known_before_the_run_and_a_run_above_the_limit_is_refused() {
    // --dry-run prints the estimate and what drives it, and writes nothing.
    let out = tmp("dry-run");
    let dry = skycell().args(["train", "--dry-run", "--out"]).arg(&out).args(big(300, 800)).assert().success();
    let text = String::from_utf8_lossy(&dry.get_output().stdout).to_string();
    assert!(text.contains("estimated peak memory 4.3"), "{text}");
    assert!(text.lines().nth(1).unwrap().contains("Q-tables: J = 2 x 72090000 states (cell-time)"), "{text}");
    assert!(!out.exists());
    // Above --max-memory: refused with the estimate, exit 2, nothing written.
    let r = skycell().args(["train", "--max-memory", "1G", "--out"]).arg(&out).args(big(300, 800)).assert().code(2);
    let err = String::from_utf8_lossy(&r.get_output().stderr).to_string();
    assert!(
        err.contains("refused before running") && err.contains("exceed 1.00 GiB") && err.contains("Q-tables"),
        "{err}"
    );
    assert!(!out.exists());
    skycell().args(["compare", "--dry-run"]).args(big(40, 100)).assert().success();
    skycell().args(["train", "--max-memory", "lots"]).assert().code(2);
    // A config the run would refuse is refused by --dry-run too, by key.
    for command in ["train", "compare", "study"] {
        let r = skycell().args([command, "--dry-run", "--set", "abs.end=[[2950.0, 2950.0]]"]).assert().code(2);
        let err = String::from_utf8_lossy(&r.get_output().stderr).to_string();
        assert!(err.contains("`[abs] end` = 1 entries"), "{command}: {err}");
    }
    // And a suite's base config.
    let bad = tmp("bad-base");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(bad.join("base.toml"), "[abs]\nend = [[2950.0, 2950.0]]\n").unwrap();
    let suite = format!("{}/../../configs/suite-three.toml", env!("CARGO_MANIFEST_DIR"));
    let r = skycell()
        .args(["study", "--dry-run", "--suite", &suite, "--config"])
        .arg(bad.join("base.toml"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&r.get_output().stderr).to_string();
    assert!(err.contains("`[abs] end` = 1 entries"), "suite: {err}");
    // And each layout, before any layout's references are computed: the
    // last layout's starts are of another J, its association of another
    // user count.
    for (key, bad_set, want) in [
        ("starts", "\"abs.start\" = [[50.0, 50.0], [50.0, 450.0]]", "`[abs] end` = 3 entries"),
        ("association", "\"users.association\" = [0, 1, 2]", "`[users] association` = 3 entries"),
    ] {
        let dir = tmp(&format!("bad-layout-{key}"));
        std::fs::create_dir_all(&dir).unwrap();
        let text = format!(
            "[[layouts]]\nname = \"fine\"\nset = {{ \"users.seed\" = 1 }}\n\n\
             [[layouts]]\nname = \"wrong\"\nset = {{ {bad_set} }}\n"
        );
        std::fs::write(dir.join("suite.toml"), text).unwrap();
        let three = format!("{}/../../configs/three-abs-small.toml", env!("CARGO_MANIFEST_DIR"));
        let out = dir.join("out");
        let r = skycell()
            .args(["study", "--suite"])
            .arg(dir.join("suite.toml"))
            .args(["--config", &three, "--seeds", "1", "--out"])
            .arg(&out)
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&r.get_output().stderr).to_string();
        assert!(err.contains("layout `wrong`") && err.contains(want), "{key}: {err}");
        assert!(!err.contains("layout 1/2"), "{key}: refused before the first layout's references: {err}");
        assert!(!out.exists(), "{key}");
    }
}

#[test]
fn every_shipped_suite_checks_on_the_base_its_header_names() {
    // Each configs/suite-*.toml names its command line in its header; with
    // --dry-run the study checks every layout and every learner on it.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut suites: Vec<_> = std::fs::read_dir(root.join("configs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_str().unwrap().starts_with("suite-"))
        .collect();
    suites.sort();
    assert!(suites.len() >= 16, "{suites:?}");
    for suite in suites {
        let text = std::fs::read_to_string(&suite).unwrap();
        let line = text
            .lines()
            .find(|l| l.starts_with("#   skycell study --suite"))
            .unwrap_or_else(|| panic!("{}: no command line in the header", suite.display()));
        let words: Vec<&str> = line.trim_start_matches('#').split_whitespace().collect();
        let after = |flag: &str| words.iter().position(|w| *w == flag).map(|i| words[i + 1]);
        assert_eq!(root.join(after("--suite").unwrap()), suite, "{line}");
        let mut cmd = skycell();
        cmd.current_dir(&root).args(["study", "--dry-run", "--suite", after("--suite").unwrap()]);
        if let Some(base) = after("--config") {
            cmd.args(["--config", base]);
        }
        let r = cmd.assert();
        let out = r.get_output();
        assert!(out.status.success(), "{line}: {}", String::from_utf8_lossy(&out.stderr));
    }
}

#[test]
fn the_memory_estimate_is_within_25_percent_of_the_measured_peak() {
    // Tables that the run touches in full (q_init != 0), with one and with
    // three tables per ABS, and a checkpoint every 4 of the 8 episodes (it
    // streams the tables and the learners' states: no copy of them).
    for (grid, steps, extra) in [(100, 200, "learning.update=\"q\""), (80, 200, "learning.update=\"double-q\"")] {
        let out = tmp(&format!("mem-{grid}-{steps}"));
        skycell()
            .args(["train", "--quiet", "--no-replay", "--checkpoint-every", "4"])
            .args(["--set", "learning.q_init=5000", "--set", extra, "--out"])
            .arg(&out)
            .args(big(grid, steps))
            .assert()
            .success();
        let t = &read_json(&out.join("summary.json"))["train"];
        let (est, peak) = (t["memory_estimate_mb"].as_f64().unwrap(), t["peak_memory_mb"].as_f64().unwrap());
        assert!(peak > 100.0, "{peak}");
        assert!((est - peak).abs() <= 0.25 * peak, "{extra}: estimate {est} MiB, peak {peak} MiB");
    }
}

#[test]
fn every_preset_validates_and_trains() {
    for p in [
        "pedestrians",
        "vehicles",
        "dense-urban",
        "hotspots",
        "four-abs",
        "six-abs-large",
        "3d",
        "battery",
        "3d-battery",
        "energy-efficiency",
    ] {
        let out = tmp(&format!("preset-{p}"));
        skycell()
            .args(["train", "--quiet", "--no-replay", "--episodes", "20", "--set", "eval.flights=2", "--config"])
            .arg(format!("{}/../../configs/{p}.toml", env!("CARGO_MANIFEST_DIR")))
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        assert!(out.join("summary.json").exists(), "{p}");
    }
}
