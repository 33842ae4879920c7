//! The command line end to end, on tiny configs: `skycell compare` (and `study`
//! on a tiny scenario): baselines, the optimum and its cache, seeds, moving
//! users.

mod common;

use assert_cmd::Command;

use common::*;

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

/// Number of built-in study variants.
fn skycell_variants() -> usize {
    9
}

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
    // The baselines and the learner, then the moving users' baselines and
    // reference (the library's test checks the whole list against the roles).
    assert_eq!(names[..5], ["direct", "hover", "greedy", "random", "qlearning"]);
    for (name, runs) in
        [("stale", true), ("mpc-joint", true), ("clairvoyant", true), ("optimum", false), ("mpc-perfect", false)]
    {
        assert_eq!(names.contains(&name), runs, "{name} in {names:?}");
    }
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
fn compare_under_the_energy_efficiency_objective_ranks_by_it() {
    let dir = tmp("compare-ee");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny3d.toml");
    let levels = "altitudes_m = [50.0, 100.0, 200.0]\nstart_height_m = [100.0, 100.0]\nend_height_m = [100.0, 100.0]\n";
    std::fs::write(&cfg, TINY.replace("[abs]\n", &format!("[abs]\n{levels}"))).unwrap();
    let out = dir.join("out");
    skycell()
        .args(["compare", "--quiet", "--samples", "4", "--methods", "direct,greedy,optimum", "--config"])
        .arg(&cfg)
        .args(["--set", "eval.objective=\"energy-efficiency\"", "--out"])
        .arg(&out)
        .assert()
        .success();
    let c = read_json(&out.join("compare.json"));
    assert_eq!(c["objective"]["name"], "energy-efficiency");
    assert_eq!(c["objective"]["unit"], "bit/Hz per kJ");
    let o = &c["optimum"];
    assert_eq!(o["proven"], true);
    let (value, bound) = (o["objective"]["value"].as_f64().unwrap(), o["objective"]["bound"].as_f64().unwrap());
    assert!(value > 0.0 && bound >= value && bound <= value * (1.0 + 1e-6), "{value} {bound}");
    for m in c["methods"].as_array().unwrap() {
        // The ratio of the means: the bits per Hz over the flight per kJ.
        let steps = 14.0; // TINY's window
        let step_s = 10.0; // 100 m cells at 10 m/s
        let want =
            m["avg_sum_rate"]["mean"].as_f64().unwrap() * steps * step_s / m["energy_kj"]["mean"].as_f64().unwrap();
        let ee = m["objective_value"].as_f64().unwrap();
        assert!((ee - want).abs() <= 1e-9 * want, "{}: {ee} vs {want}", m["name"]);
    }
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("| energy efficiency (bit/Hz per kJ) |") && md.contains("Dinkelbach"), "{md}");
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    assert!(csv.lines().next().unwrap().contains("objective_value"), "{csv}");
}

#[test]
fn compare_in_three_dimensions_on_a_battery_reports_energy_heights_and_its_reference() {
    let dir = tmp("compare-3d");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny3d.toml");
    let levels = "altitudes_m = [50.0, 100.0, 200.0]\nstart_height_m = [100.0, 100.0]\nend_height_m = [100.0, 100.0]\n";
    std::fs::write(&cfg, TINY.replace("[abs]\n", &format!("[abs]\n{levels}"))).unwrap();
    let run = |extra: &[&str], out: &std::path::Path| {
        skycell()
            .args(["compare", "--quiet", "--samples", "4", "--set", "learning.episodes=100", "--config"])
            .arg(&cfg)
            .args(extra)
            .arg("--out")
            .arg(out)
            .assert()
            .success();
        read_json(&out.join("compare.json"))
    };
    let free = run(&[], &dir.join("free"));
    assert_eq!(free["optimum"]["proven"], true);
    for m in free["methods"].as_array().unwrap() {
        let e = m["energy_kj"]["mean"].as_f64().unwrap();
        // Two ABSs, at least the 10 moves each of their shortest flights of 1,260 J.
        assert!(e >= 2.0 * 10.0 * 1.26 - 1e-9, "{}: {e} kJ", m["name"]);
        assert_eq!(m["heights_m"].as_array().unwrap().len(), 2, "{}", m["name"]);
    }
    let md = std::fs::read_to_string(dir.join("free/compare.md")).unwrap();
    assert!(md.contains("| energy per flight (kJ) |"), "{md}");
    // A battery just above the shortest flight's: every method still lands, within it.
    let battery = run(&["--set", "abs.battery_j=16000"], &dir.join("battery"));
    for m in battery["methods"].as_array().unwrap() {
        assert_eq!(m["arrival_rate"], 1.0, "{}", m["name"]);
        let per_abs = m["energy_kj"]["mean"].as_f64().unwrap() / 2.0;
        assert!(per_abs <= 16.0 * (1.0 + 1e-9), "{}: {per_abs} kJ per ABS", m["name"]);
    }
    assert!(
        battery["optimum"]["upper_bound"].as_f64().unwrap()
            >= battery["optimum"]["expected_avg_sum_rate"].as_f64().unwrap()
    );
}

#[test]
fn paper_style_figures_come_with_a_pdf_and_a_300_dpi_png() {
    let dir = tmp("paper-style");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let out = dir.join("cmp");
    skycell()
        .args([
            "compare",
            "--quiet",
            "--no-replay",
            "--samples",
            "2",
            "--methods",
            "direct,optimum",
            "--style",
            "paper",
        ])
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    for stem in ["compare", "trajectories"] {
        let pdf = std::fs::read(out.join(format!("{stem}.pdf"))).unwrap();
        assert!(pdf.starts_with(b"%PDF-"), "{stem}.pdf");
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("font-family=\"serif\"") && !svg.contains("Average sum-rate over"), "{stem}.svg");
        // The PNG says 300 dpi (11811 px per metre) in its pHYs chunk.
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        let at = png.windows(4).position(|w| w == b"pHYs").expect("a pHYs chunk");
        assert_eq!(u32::from_be_bytes(png[at + 4..at + 8].try_into().unwrap()), 11811, "{stem}.png");
    }
    // The PDF is 7 in wide (two panels): 504 pt.
    let pdf = String::from_utf8_lossy(&std::fs::read(out.join("compare.pdf")).unwrap()).to_string();
    assert!(pdf.contains("/MediaBox [0 0 504 "), "{}", &pdf[..pdf.len().min(400)]);
}

#[test]
fn an_exact_optimum_of_three_abss_above_the_memory_limit_is_refused_before_it_runs() {
    // configs/three-abs.toml asks for the exact DP: its estimate names the
    // subsets' states and positions; under --max-memory 100M it is
    // refused, exit 2, nothing written.
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/three-abs.toml");
    let dry =
        Command::cargo_bin("skycell").unwrap().args(["compare", "--dry-run", "--config", config]).assert().success();
    let text = String::from_utf8_lossy(&dry.get_output().stdout).to_string();
    assert!(text.contains("optimum (exact DP, J = 3): the 22697512 states of every subset still flying"), "{text}");
    let out = tmp("three-abs-refused");
    let r = Command::cargo_bin("skycell")
        .unwrap()
        .args(["compare", "--max-memory", "100M", "--config", config, "--out"])
        .arg(&out)
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&r.get_output().stderr).to_string();
    assert!(err.contains("refused before running") && err.contains("optimum (exact DP, J = 3)"), "{err}");
    assert!(!out.exists());
}

/// With the `deep` feature `compare` trains IPPO and MAPPO on a tiny
/// scenario and flies them beside the optimum: every flight lands, a row
/// of its own in every output, and a second run repeats them exactly.
#[cfg(feature = "deep")]
#[test]
fn the_deep_learners_train_and_fly_beside_the_optimum_and_repeat() {
    let config = format!("{TINY}ppo_env_steps = 8192\nppo_envs = 8\nppo_rollout = 32\nppo_hidden = 16\n");
    let run = |name: &str| {
        let (_, out) = compare_tiny(name, &config, "8", "direct,optimum,ippo,mappo");
        (read_json(&out.join("compare.json")), std::fs::read_to_string(out.join("actions.csv")).unwrap())
    };
    let (a, actions) = run("compare-deep-a");
    let methods = a["methods"].as_array().unwrap();
    for m in ["ippo", "mappo"] {
        let row = methods.iter().find(|r| r["name"] == m).unwrap_or_else(|| panic!("{m} row"));
        assert_eq!(row["arrival_rate"], 1.0, "{m} lands every flight");
        assert!(row["avg_sum_rate"]["mean"].as_f64().unwrap() > 0.0, "{m}");
        assert!(actions.lines().any(|l| l.starts_with(&format!("{m},"))), "{m} in actions.csv");
    }
    let (b, _) = run("compare-deep-b");
    let rows = |c: &serde_json::Value| -> Vec<serde_json::Value> {
        c["methods"].as_array().unwrap().iter().map(|r| r["avg_sum_rate"].clone()).collect()
    };
    assert_eq!(rows(&a), rows(&b), "a run repeats from its seed");
}
