//! The command line end to end, on tiny configs.

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

/// The binary, with an optimum cache of this test process's own (never the
/// user's).
fn skycell() -> Command {
    let mut c = Command::cargo_bin("skycell").unwrap();
    c.env("SKYCELL_CACHE_DIR", std::env::temp_dir().join(format!("skycell-test-{}-cache", std::process::id())));
    c
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("skycell-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn first_line(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).lines().next().unwrap_or("").to_string()
}

fn train_tiny(out: &Path, extra: &[&str]) {
    let mut cmd = skycell();
    cmd.args(["train", "--quiet", "--episodes", "40", "--set", "eval.flights=6", "--out"]).arg(out).args(extra);
    cmd.assert().success();
}

fn read_json(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

fn strip_wall(mut v: Value) -> Value {
    let t = v["train"].as_object_mut().unwrap();
    t.remove("wall_s");
    t.remove("env_steps_per_s");
    t.remove("peak_memory_mb");
    v
}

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
        "episode,steps,avg_sum_rate,rate_abs0,return_abs0,arrived_abs0,collisions_abs0,rate_abs1,return_abs1,arrived_abs1,collisions_abs1"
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
fn config_prints_the_commented_defaults() {
    let out = skycell().arg("config").assert().success().get_output().stdout.clone();
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("# Training episodes (fill-in).\nepisodes = 5000\n"));
    let paper = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/paper.toml")).unwrap();
    assert_eq!(text, paper);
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
fn channel_prints_the_link_budget() {
    let a = skycell()
        .args(["channel", "--altitude-m", "100", "--max-distance-m", "1000", "--step-m", "250"])
        .assert()
        .success();
    let text = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "distance_m,elevation_deg,p_los,path_loss_db");
    assert_eq!(lines.len(), 6);
    assert!(lines[1].starts_with("0.0,90.0,"));
    skycell().args(["channel", "--step-m", "0"]).assert().code(2);
}

#[test]
fn alloc_solves_and_rejects_bad_json() {
    let input = r#"{"gain": [[1e-12, 1e-12], [4e-12, 2e-12]], "interference_w": [[0, 0], [0, 0]], "noise_w": 1e-12, "p_max_w": 1.0, "method": "exact"}"#;
    let a = skycell().arg("alloc").write_stdin(input).assert().success();
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    assert_eq!(v["user"], serde_json::json!([1, 1]));
    let p: Vec<f64> = v["power_w"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((p[0] - 0.625).abs() < 1e-12 && (p[1] - 0.375).abs() < 1e-12);
    let r = v["sum_rate"].as_f64().unwrap();
    assert!((r - (3.5f64.log2() + 1.75f64.log2())).abs() < 1e-12);
    let dual = input.replace("exact", "dual");
    let a = skycell().arg("alloc").write_stdin(dual).assert().success();
    let d: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    assert!((d["sum_rate"].as_f64().unwrap() - r).abs() < 1e-8);
    for (bad, needle) in [
        ("{", "alloc input"),
        (r#"{"gain": [[1, 2], [3]], "noise_w": 1, "p_max_w": 1}"#, "gain[1]"),
        (r#"{"gain": [[1, -2]], "noise_w": 1, "p_max_w": 1}"#, "gain[0][1]"),
        (r#"{"gain": [[1, 2]], "noise_w": 0, "p_max_w": 1}"#, "noise_w"),
        (r#"{"gain": [[1, 2]], "noise_w": 1, "p_max_w": 1e999}"#, "alloc input"),
        (r#"{"gain": [], "noise_w": 1, "p_max_w": 1}"#, "gain"),
        (r#"{"gain": [[1]], "noise_w": 1, "p_max_w": 1, "extra": 3}"#, "extra"),
        (r#"{"gain": [[1]], "interference_w": [[1],[2]], "noise_w": 1, "p_max_w": 1}"#, "interference_w"),
    ] {
        let a = skycell().arg("alloc").write_stdin(bad).assert().code(2);
        let err = first_line(&a.get_output().stderr);
        assert!(err.contains(needle), "{bad}: {err}");
    }
}

#[test]
fn bench_prints_its_json() {
    let a = skycell().args(["bench", "--steps", "2000", "--threads", "2"]).assert().success();
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    for k in ["env_steps_per_s", "abs_steps_per_s", "alloc_calls_per_s"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }
    assert_eq!(v["threads"], 2);
    assert_eq!(v["scenario"], serde_json::json!({"J": 2, "K": 20, "N": 8, "M": 30, "step_s": 10.0}));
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

#[test]
fn compare_over_seeds_reports_both_spreads_and_its_first_seed_is_the_row() {
    let dir = tmp("compare-seeds");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let out = dir.join("out");
    skycell()
        .args(["compare", "--quiet", "--no-replay", "--methods", "direct,qlearning", "--seeds", "3,5,8", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let c = read_json(&out.join("compare.json"));
    let spread = &c["learner_seeds"];
    assert_eq!(spread["seeds"], serde_json::json!([3, 5, 8]));
    let row = c["methods"].as_array().unwrap().iter().find(|m| m["name"] == "qlearning").unwrap();
    assert_eq!(spread["per_seed"][0], row["avg_sum_rate"], "the table's row is the first seed's");
    let means: Vec<f64> = (0..3).map(|i| spread["per_seed"][i]["mean"].as_f64().unwrap()).collect();
    let mean = means.iter().sum::<f64>() / 3.0;
    assert!((spread["over_seeds"]["mean"].as_f64().unwrap() - mean).abs() < 1e-12 * mean.abs().max(1.0));
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(
        md.contains("`qlearning` over 3 training seeds (3, 5, 8)") && md.contains("95% CI over the seeds' means"),
        "{md}"
    );
    assert!(md.contains("covers the fading draws only") && md.contains("The table's row is seed 3."), "{md}");
    // --seeds and --policy exclude each other.
    skycell().args(["compare", "--seeds", "1,2", "--policy", "p.json"]).assert().code(2);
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

const TINY: &str = r#"
[area]
x_max = 600.0
y_max = 600.0
grid = 6
[abs]
start = [[50.0, 50.0], [550.0, 50.0]]
end = [[550.0, 550.0], [50.0, 550.0]]
[flight]
steps = 14
[users]
positions = [[100.0, 400.0], [500.0, 200.0], [300.0, 300.0], [50.0, 550.0]]
[gbs]
position = [300.0, 300.0]
[eval]
flights = 8
"#;

#[test]
fn compare_and_study_on_a_tiny_scenario() {
    let dir = tmp("tiny");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let cmp = dir.join("compare");
    skycell()
        .args(["compare", "--quiet", "--samples", "8", "--set", "learning.episodes=300", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&cmp)
        .assert()
        .success();
    let c = read_json(&cmp.join("compare.json"));
    let names: Vec<&str> = c["methods"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["direct", "hover", "greedy", "random", "qlearning", "optimum"]);
    assert_eq!(c["optimum"]["proven"], true);
    assert!(c["optimum"]["peak_memory_mb"].as_f64().unwrap() > 0.0);
    // The certified bound lies above the exact DP's own value.
    let (value, bound) =
        (c["optimum"]["expected_avg_sum_rate"].as_f64().unwrap(), c["optimum"]["upper_bound"].as_f64().unwrap());
    assert!(bound >= value, "bound {bound} < value {value}");
    let gap = c["optimum"]["certified_gap_pct"].as_f64().unwrap();
    assert!((gap - 100.0 * (bound - value) / bound).abs() < 1e-9 && gap >= 0.0);
    let opt = &c["methods"][5]["avg_sum_rate"];
    for m in c["methods"].as_array().unwrap() {
        assert_eq!(m["arrival_rate"], 1.0, "{}", m["name"]);
        let mean = m["avg_sum_rate"]["mean"].as_f64().unwrap();
        let ci = m["avg_sum_rate"]["ci95"].as_f64().unwrap();
        assert!(
            mean <= opt["mean"].as_f64().unwrap() + opt["ci95"].as_f64().unwrap() + ci,
            "{} beats the optimum",
            m["name"]
        );
        assert!(m["gap_to_optimum_pct"].is_number());
    }
    for f in ["compare.csv", "compare.md", "trajectories.png", "trajectories.svg", "compare.png", "compare.svg"] {
        assert!(cmp.join(f).is_file(), "{f}");
    }
    // The replay of evaluation flight 0: every method on one page, the
    // learner's GIF as flight.gif; its avg sum-rates are the evaluation's
    // first flights' (the paths compare.json recorded, flown again).
    for f in ["replay.html", "replay.json", "flight.gif", "flight-direct.gif", "flight-optimum.gif"] {
        assert!(cmp.join(f).is_file(), "{f}");
    }
    let r = read_json(&cmp.join("replay.json"));
    assert_eq!(r["schema"], 1);
    let runs = r["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    for run in runs {
        let frames = run["frames"].as_array().unwrap();
        assert_eq!(frames[0]["step"], 0);
        let sum: f64 = frames.iter().map(|f| f["sum_rate"].as_f64().unwrap()).sum();
        assert!((sum / 14.0 - run["avg_sum_rate"].as_f64().unwrap()).abs() < 1e-9);
    }
    let again = dir.join("replay");
    skycell().args(["replay", "--quiet", "--compare"]).arg(&cmp).arg("--out").arg(&again).assert().success();
    assert_eq!(read_json(&again.join("replay.json")), r, "replay --compare = compare's own replay");
    skycell().args(["replay", "--out"]).arg(&again).assert().code(2);
    let st = dir.join("study");
    skycell()
        .args(["study", "--quiet", "--budgets", "50,100", "--seeds", "1..3", "--config"])
        .arg(&cfg)
        .arg("--optimum")
        .arg(cmp.join("compare.json"))
        .arg("--out")
        .arg(&st)
        .assert()
        .success();
    let csv = std::fs::read_to_string(st.join("study.csv")).unwrap();
    assert!(csv.starts_with("variant,episodes,n_seeds,mean_avg_sum_rate"));
    assert_eq!(csv.lines().count(), 1 + skycell_variants() * 2);
    assert!(st.join("study.png").is_file());
    skycell().args(["compare", "--methods", "direct,teleport"]).assert().code(2);
}

#[test]
fn a_layout_suite_reports_each_layout_and_the_held_out_part() {
    let dir = tmp("suite");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    std::fs::write(dir.join("model.toml"), MODEL_LEARNER).unwrap();
    std::fs::write(dir.join("suite.toml"), SUITE).unwrap();
    let out = dir.join("out");
    skycell()
        .args(["study", "--quiet", "--samples", "8", "--seeds", "1,2", "--config"])
        .arg(dir.join("tiny.toml"))
        .arg("--suite")
        .arg(dir.join("suite.toml"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    for f in ["suite.csv", "suite-summary.csv", "suite.md", "suite.json", "suite.svg", "suite.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let s = read_json(&out.join("suite.json"));
    let names: Vec<&str> = s["layouts"].as_array().unwrap().iter().map(|l| l["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["four-users", "moved-users"]);
    assert_eq!(s["layouts"][1]["split"], "held-out");
    // 2 layouts x (paper at its own 40 episodes + model at 60) rows.
    let rows = s["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows.iter().filter(|r| r["learner"] == "model" && r["episodes"] == 60).count(), 2);
    for r in rows {
        let pct = r["pct_of_optimum"]["mean"].as_f64().unwrap();
        assert!(pct > 0.0 && pct < 101.0, "{pct}");
        assert_eq!(r["n_seeds"], 2);
    }
    let parts: Vec<&str> = s["summary"].as_array().unwrap().iter().map(|r| r["part"].as_str().unwrap()).collect();
    assert_eq!(parts, ["tune", "tune", "held-out", "held-out", "all", "all"]);
    let md = std::fs::read_to_string(out.join("suite.md")).unwrap();
    assert!(md.contains("moved-users") && md.contains("held-out"));
    // A layout that does not validate is refused with its name.
    std::fs::write(dir.join("bad.toml"), "[[layouts]]\nname = \"oops\"\nset = { \"area.grid\" = 0 }\n").unwrap();
    let bad = skycell().args(["study", "--suite"]).arg(dir.join("bad.toml")).arg("--out").arg(&out).assert().code(2);
    assert!(String::from_utf8_lossy(&bad.get_output().stderr).contains("layout `oops`"));
}

const MODEL_LEARNER: &str = r#"
[learning]
update = "model"
state = "cell-time"
epsilon = 0.0
episodes = 60
[reward]
beta_distance = 0.0
"#;

const SUITE: &str = r#"
[[learners]]
name = "paper"
set = { "learning.episodes" = 40 }
[[learners]]
name = "model"
config = "model.toml"
[[layouts]]
name = "four-users"
[[layouts]]
name = "moved-users"
split = "held-out"
set = { "users.positions" = [[500.0, 500.0], [100.0, 100.0], [300.0, 100.0], [100.0, 300.0]] }
"#;

const MANIFEST: &str = r#"
seeds = [1, 2, 3, 4]
[[runs]]
name = "pmax-200mW"
set = { "abs.p_max_w" = 0.2, "learning.episodes" = 30, "eval.flights" = 4 }
[[runs]]
name = "pmax-100mW"
set = { "abs.p_max_w" = 0.1, "learning.episodes" = 30, "eval.flights" = 4 }
"#;

#[test]
fn the_optimum_cache_returns_the_same_optimum_and_no_cache_recomputes() {
    let dir = tmp("cache");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let cache = dir.join("optima");
    let run = |out: &str, extra: &[&str]| {
        let out = dir.join(out);
        let samples: &[&str] = if extra.contains(&"4") { &[] } else { &["--samples", "8"] };
        Command::cargo_bin("skycell")
            .unwrap()
            .env("SKYCELL_CACHE_DIR", &cache)
            .args(["compare", "--quiet", "--methods", "direct,optimum"])
            .args(samples.iter())
            .arg("--config")
            .arg(&cfg)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .assert()
            .success();
        read_json(&out.join("compare.json"))
    };
    let first = run("a", &[]);
    assert_eq!(first["optimum"]["from_cache"], false);
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1, "one optimum stored");
    let second = run("b", &[]);
    assert_eq!(second["optimum"]["from_cache"], true);
    for k in ["expected_avg_sum_rate", "upper_bound", "paths", "wall_s"] {
        assert_eq!(first["optimum"][k], second["optimum"][k], "{k}");
    }
    assert_eq!(first["methods"], second["methods"], "the same evaluated flights");
    // The optimum does not read the RL reward: another reward is the same key.
    let other_reward = run("r", &["--set", "reward.beta_distance=0", "--set", "reward.rate_of=\"all\""]);
    assert_eq!(other_reward["optimum"]["from_cache"], true);
    // Another sample count is another key; --no-cache recomputes and stores nothing.
    assert_eq!(run("c", &["--samples", "4"])["optimum"]["from_cache"], false);
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 2);
    let fresh = run("d", &["--no-cache"]);
    assert_eq!(fresh["optimum"]["from_cache"], false);
    assert_eq!(fresh["optimum"]["expected_avg_sum_rate"], first["optimum"]["expected_avg_sum_rate"]);
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 2);
    // An entry edited into valid JSON with another value and bound is not
    // reported: it does not verify (its plan re-flown gives its real value),
    // so the optimum is recomputed.
    let mut tampered = 0;
    for f in std::fs::read_dir(&cache).unwrap() {
        let path = f.unwrap().path();
        let mut entry = read_json(&path);
        if entry["key"].as_str().unwrap().contains("\"samples\":8") {
            let v = entry["optimum"]["expected_avg_sum_rate"].as_f64().unwrap();
            let b = entry["optimum"]["upper_bound"].as_f64().unwrap();
            entry["optimum"]["expected_avg_sum_rate"] = serde_json::json!(v + 10.0);
            entry["optimum"]["upper_bound"] = serde_json::json!(b + 10.0);
            std::fs::write(&path, serde_json::to_vec(&entry).unwrap()).unwrap();
            tampered += 1;
        }
    }
    assert_eq!(tampered, 1);
    let recomputed = run("t", &[]);
    assert_eq!(recomputed["optimum"]["from_cache"], false);
    assert_eq!(recomputed["optimum"]["expected_avg_sum_rate"], first["optimum"]["expected_avg_sum_rate"]);
    assert_eq!(recomputed["optimum"]["upper_bound"], first["optimum"]["upper_bound"]);
    // A damaged file is a miss, not an error.
    for f in std::fs::read_dir(&cache).unwrap() {
        std::fs::write(f.unwrap().path(), "{").unwrap();
    }
    assert_eq!(run("e", &[])["optimum"]["from_cache"], false);
}

#[test]
fn sharded_sweep_aggregates_to_the_unsharded_one_bit_for_bit() {
    let dir = tmp("sweep");
    std::fs::create_dir_all(&dir).unwrap();
    let manifest = dir.join("manifest.toml");
    std::fs::write(&manifest, MANIFEST).unwrap();
    skycell()
        .args(["sweep", "--quiet", "--manifest"])
        .arg(&manifest)
        .arg("--out")
        .arg(dir.join("full"))
        .assert()
        .success();
    // Three shards into three folders, merged by aggregate.
    for i in 0..3 {
        let out = dir.join(format!("shard-{i}"));
        skycell()
            .args([
                "sweep",
                "--quiet",
                "--threads",
                "1",
                "--shard-count",
                "3",
                "--shard-index",
                &i.to_string(),
                "--manifest",
            ])
            .arg(&manifest)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
    }
    // Job 0 (run 0, seed 1) is in shard 0, job 5 (run 1, seed 2) in shard 2.
    assert!(dir.join("shard-0/pmax-200mW/seed-1/summary.json").is_file());
    assert!(dir.join("shard-2/pmax-100mW/seed-2/summary.json").is_file());
    assert!(!dir.join("shard-1/pmax-200mW/seed-1").exists());
    skycell()
        .args(["aggregate", "--quiet"])
        .arg(dir.join("full"))
        .arg("--out")
        .arg(dir.join("agg-full"))
        .assert()
        .success();
    skycell()
        .args(["aggregate", "--quiet"])
        .args((0..3).map(|i| dir.join(format!("shard-{i}"))))
        .arg("--out")
        .arg(dir.join("agg-shards"))
        .assert()
        .success();
    for f in ["aggregate.csv", "aggregate-curves.csv", "aggregate.json"] {
        let a = std::fs::read(dir.join("agg-full").join(f)).unwrap();
        let b = std::fs::read(dir.join("agg-shards").join(f)).unwrap();
        assert_eq!(a, b, "{f} differs");
    }
    let csv = std::fs::read_to_string(dir.join("agg-full/aggregate.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "run,n_seeds,mean_avg_sum_rate,ci95_avg_sum_rate");
    assert!(lines[1].starts_with("pmax-200mW,4,") && lines[2].starts_with("pmax-100mW,4,"), "{csv}");
    // The aggregate is the mean of the seeds' greedy evaluations.
    let evals: Vec<f64> = (1..=4)
        .map(|s| {
            read_json(&dir.join(format!("full/pmax-100mW/seed-{s}/summary.json")))["eval"]["avg_sum_rate"]["mean"]
                .as_f64()
                .unwrap()
        })
        .collect();
    let mean: f64 = lines[2].split(',').nth(2).unwrap().parse().unwrap();
    assert!((mean - evals.iter().sum::<f64>() / 4.0).abs() < 1e-12);
    assert!(dir.join("agg-full/aggregate.png").is_file());
    // A rerun of a finished shard trains nothing and changes nothing.
    let before = std::fs::read(dir.join("shard-1/pmax-200mW/seed-2/summary.json")).unwrap();
    let o = skycell()
        .args(["sweep", "--shard-count", "3", "--shard-index", "1", "--manifest"])
        .arg(&manifest)
        .arg("--out")
        .arg(dir.join("shard-1"))
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("0 trained, 3 already done"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(before, std::fs::read(dir.join("shard-1/pmax-200mW/seed-2/summary.json")).unwrap());
}

#[test]
fn bad_manifests_are_rejected_before_anything_runs() {
    let dir = tmp("bad-manifest");
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        ("seeds = [1]\n[[runs]]\nname = \"a\"\nset = { \"abs.p_max_w\" = -1.0 }\n", "p_max_w"),
        ("seeds = [1]\n[[runs]]\nname = \"a/b\"\n", "run name"),
        ("seeds = [1, 1]\n[[runs]]\nname = \"a\"\n", "repeats"),
        ("seeds = [1]\n[[runs]]\nname = \"a\"\n[[runs]]\nname = \"a\"\n", "twice"),
        ("seeds = [1]\nrunz = 3\n", "runz"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let m = dir.join(format!("m{i}.toml"));
        std::fs::write(&m, text).unwrap();
        let out = dir.join(format!("out{i}"));
        let o = skycell().args(["sweep", "--manifest"]).arg(&m).arg("--out").arg(&out).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "case {i}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "case {i}: {err}");
        assert!(!out.exists(), "case {i} wrote output");
    }
    let m = dir.join("m0.toml");
    let o = skycell()
        .args(["sweep", "--shard-index", "3", "--shard-count", "3", "--manifest"])
        .arg(&m)
        .arg("--out")
        .arg(dir.join("x"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// Number of built-in study variants.
fn skycell_variants() -> usize {
    9
}

#[test]
fn a_manifest_can_name_its_base_config_relative_to_itself() {
    let dir = tmp("sweep-base");
    std::fs::create_dir_all(dir.join("m")).unwrap();
    std::fs::write(dir.join("m/base.toml"), "[learning]\nepisodes = 12\n[eval]\nflights = 3\n").unwrap();
    std::fs::write(dir.join("m/sweep.toml"), "seeds = [5]\nconfig = \"base.toml\"\n[[runs]]\nname = \"base\"\n")
        .unwrap();
    skycell()
        .args(["sweep", "--quiet", "--manifest"])
        .arg(dir.join("m/sweep.toml"))
        .arg("--out")
        .arg(dir.join("out"))
        .assert()
        .success();
    let s = read_json(&dir.join("out/base/seed-5/summary.json"));
    assert_eq!(
        (s["train"]["episodes"].as_u64(), s["eval"]["flights"].as_u64(), s["seed"].as_u64()),
        (Some(12), Some(3), Some(5))
    );
    // Naming a config twice is refused.
    let o = skycell()
        .args(["sweep", "--config"])
        .arg(dir.join("m/base.toml"))
        .arg("--manifest")
        .arg(dir.join("m/sweep.toml"))
        .arg("--out")
        .arg(dir.join("out2"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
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
}

#[test]
fn the_memory_estimate_is_within_25_percent_of_the_measured_peak() {
    // Tables that the run touches in full (q_init != 0), with one and with
    // three tables per ABS.
    for (grid, steps, extra) in [(100, 200, "learning.update=\"q\""), (80, 200, "learning.update=\"double-q\"")] {
        let out = tmp(&format!("mem-{grid}-{steps}"));
        skycell()
            .args(["train", "--quiet", "--no-replay", "--set", "learning.q_init=5000", "--set", extra, "--out"])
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

/// TINY with pedestrians fast enough to cross cells during the flight.
fn tiny_moving(dir: &Path) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let cfg = dir.join("moving.toml");
    let text = TINY.replace(
        "[gbs]",
        "mobility = \"random-waypoint\"\nspeed_min_mps = 2.0\nspeed_max_mps = 6.0\nredraw = \"never\"\n[gbs]",
    );
    std::fs::write(&cfg, text).unwrap();
    cfg
}

#[test]
fn a_generated_trace_replays_the_same_flights() {
    let dir = tmp("trace");
    let cfg = tiny_moving(&dir);
    let csv = dir.join("paths.csv");
    skycell().args(["trace", "--flights", "2", "--config"]).arg(&cfg).arg("--out").arg(&csv).assert().success();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("flight,step,t_s,user,x_m,y_m\n"));
    // 2 flights x 15 positions x 4 users.
    assert_eq!(text.lines().count(), 1 + 2 * 15 * 4);
    let train = |out: &Path, sets: &[String]| {
        let mut c = skycell();
        c.args(["train", "--quiet", "--no-replay", "--episodes", "200", "--config"]).arg(&cfg);
        for s in sets {
            c.args(["--set", s]);
        }
        c.arg("--out").arg(out).assert().success();
    };
    let (a, b) = (dir.join("generated"), dir.join("traced"));
    train(&a, &[]);
    train(&b, &["users.mobility=\"trace\"".into(), format!("users.trace={:?}", csv.display().to_string())]);
    assert_eq!(std::fs::read(a.join("metrics.csv")).unwrap(), std::fs::read(b.join("metrics.csv")).unwrap());
    let (sa, sb) = (read_json(&a.join("summary.json")), read_json(&b.join("summary.json")));
    assert_eq!(sa["eval"], sb["eval"]);
    // A trace named in a config file is found beside that file.
    let beside = dir.join("beside.toml");
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("mobility = \"random-waypoint\"", "mobility = \"trace\"\ntrace = \"paths.csv\"");
    std::fs::write(&beside, text).unwrap();
    let d = dir.join("beside");
    skycell()
        .args(["train", "--quiet", "--no-replay", "--episodes", "200", "--config"])
        .arg(&beside)
        .arg("--out")
        .arg(&d)
        .assert()
        .success();
    assert_eq!(std::fs::read(a.join("metrics.csv")).unwrap(), std::fs::read(d.join("metrics.csv")).unwrap());
    // The users moved: the flights differ from static users'.
    let c = dir.join("static");
    train(&c, &["users.mobility=\"static\"".into()]);
    assert_ne!(std::fs::read(a.join("metrics.csv")).unwrap(), std::fs::read(c.join("metrics.csv")).unwrap());
    // A broken trace is refused with its row and rule.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "flight,step,t_s,user,x_m,y_m\n0,0,0,0,10,10\n0,1,10,0,9000,10\n").unwrap();
    let bad_run = skycell()
        .args(["train", "--quiet", "--config"])
        .arg(&cfg)
        .args(["--set", "users.mobility=\"trace\"", "--set", &format!("users.trace={:?}", bad.display().to_string())])
        .arg("--out")
        .arg(dir.join("bad"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&bad_run.get_output().stderr).to_string();
    assert!(err.contains("[users] trace") && err.contains("row 2") && err.contains("leaves the area"), "{err}");
}

#[test]
fn compare_with_moving_users_has_stale_clairvoyant_and_the_bound() {
    let dir = tmp("moving-compare");
    let cfg = tiny_moving(&dir);
    let out = dir.join("compare");
    skycell()
        .args(["compare", "--quiet", "--no-replay", "--samples", "4", "--set", "learning.episodes=200", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let cmp = read_json(&out.join("compare.json"));
    let names: Vec<&str> = cmp["methods"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["direct", "hover", "greedy", "random", "qlearning", "stale", "clairvoyant"]);
    let rate = |n: &str| {
        cmp["methods"].as_array().unwrap().iter().find(|m| m["name"] == n).unwrap()["avg_sum_rate"]["mean"]
            .as_f64()
            .unwrap()
    };
    let bound = cmp["clairvoyant"]["upper_bound"].as_f64().unwrap();
    let own = cmp["clairvoyant"]["expected_avg_sum_rate"].as_f64().unwrap();
    assert!(own <= bound * (1.0 + 1e-12), "clairvoyant's own value {own} above the bound {bound}");
    // Knowing the paths is worth something against planning on t = 0.
    assert!(rate("clairvoyant") >= rate("stale") * 0.99, "{} vs {}", rate("clairvoyant"), rate("stale"));
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("gap to clairvoyant") && md.contains("upper bound"), "{md}");
    // With new paths every flight it plans each evaluation flight on its own.
    let per = dir.join("per-flight");
    skycell()
        .args(["compare", "--quiet", "--no-replay", "--samples", "2", "--methods", "stale,clairvoyant"])
        .args(["--set", "users.redraw=\"episode\"", "--set", "eval.flights=3", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&per)
        .assert()
        .success();
    let c = read_json(&per.join("compare.json"));
    assert!(c["clairvoyant"]["note"].as_str().unwrap().contains("one per evaluation flight"));
    let own = c["clairvoyant"]["expected_avg_sum_rate"].as_f64().unwrap();
    assert!(own <= c["clairvoyant"]["upper_bound"].as_f64().unwrap() * (1.0 + 1e-12));
    let trails = &c["methods"][1]["trajectories"];
    assert!(trails.as_array().unwrap().len() == 2);
}

#[test]
fn every_preset_validates_and_trains() {
    for p in ["pedestrians", "vehicles", "dense-urban", "hotspots", "four-abs"] {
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

/// Copies `src` into `dst` recursively.
fn copy_tree(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let to = dst.join(p.file_name().unwrap());
        if p.is_dir() { copy_tree(&p, &to) } else { std::fs::copy(&p, &to).map(|_| ()).unwrap() }
    }
}

#[test]
fn every_number_of_the_pages_agrees_with_its_artefact_and_an_edit_is_caught() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let a = skycell().args(["docs", "--check", "--root"]).arg(&root).assert().success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(out.contains("generated blocks agree"), "{out}");
    // A copy of the README, docs/ and configs/, then one number of the README edited by hand.
    let dir = tmp("docs");
    copy_tree(&root.join("docs"), &dir.join("docs"));
    copy_tree(&root.join("configs"), &dir.join("configs"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    std::fs::write(dir.join("README.md"), &readme).unwrap();
    skycell().args(["docs", "--check", "--root"]).arg(&dir).assert().success();
    let line = readme.lines().find(|l| l.starts_with("| qlearning |")).expect("the README quotes the learner");
    std::fs::write(
        dir.join("README.md"),
        readme.replacen(line, &line.replacen("| qlearning | 1", "| qlearning | 2", 1), 1),
    )
    .unwrap();
    let a = skycell().args(["docs", "--check", "--root"]).arg(&dir).assert().code(1);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("README.md: line") && err.contains("differs"), "{err}");
    // `skycell docs` mends it; an artefact's own table edited is caught too.
    skycell().args(["docs", "--root"]).arg(&dir).assert().success();
    assert_eq!(std::fs::read_to_string(dir.join("README.md")).unwrap(), readme);
    let md = dir.join("docs/compare/compare.md");
    let text = std::fs::read_to_string(&md).unwrap();
    std::fs::write(&md, text.replacen("| direct | ", "| direct | 1", 1)).unwrap();
    let a = skycell().args(["docs", "--check", "--root"]).arg(&dir).assert().code(1);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("compare.md: differs from what compare.json gives"), "{err}");
    // A stale artefact: written by another version of skycell.
    skycell().args(["docs", "--root"]).arg(&dir).assert().success();
    let json = dir.join("docs/compare-learner/compare.json");
    let text = std::fs::read_to_string(&json).unwrap();
    let version = format!("\"version\": \"{}\"", env!("CARGO_PKG_VERSION"));
    assert!(text.contains(&version), "compare.json records its version");
    std::fs::write(&json, text.replacen(&version, "\"version\": \"0.0.1\"", 1)).unwrap();
    let a = skycell().args(["docs", "--check", "--root"]).arg(&dir).assert().code(1);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("written by skycell 0.0.1"), "{err}");
}
