//! The command line end to end, on tiny configs: The small tools (`config`,
//! `channel`, `alloc`, `bench`, `trace`) and `skycell docs`.

mod common;

use std::path::Path;

use serde_json::Value;

use common::*;

#[test]
fn config_prints_the_commented_defaults() {
    let out = skycell().arg("config").assert().success().get_output().stdout.clone();
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("# Training episodes (fill-in).\nepisodes = 5000\n"));
    let paper = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/paper.toml")).unwrap();
    assert_eq!(text, paper);
}

#[test]
fn channel_prints_the_link_budget() {
    let a = skycell()
        .args(["channel", "--altitude-m", "100", "--max-distance-m", "1000", "--step-m", "250"])
        .assert()
        .success();
    let text = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "distance_m,elevation_deg,p_los,path_loss_db,path_loss_los_db,path_loss_nlos_db,sigma_los_db,sigma_nlos_db"
    );
    assert_eq!(lines.len(), 6);
    assert!(lines[1].starts_with("0.0,90.0,"));
    skycell().args(["channel", "--step-m", "0"]).assert().code(2);
}

/// `skycell channel --model` prints TR 36.777's values: UMa-AV at 100 m,
/// 1 km, 2 GHz, against the report's Table B-2 evaluated here.
#[test]
fn channel_prints_a_3gpp_model_and_refuses_heights_outside_it() {
    let a = skycell()
        .args([
            "channel",
            "--model",
            "3gpp-uma-av",
            "--altitude-m",
            "100",
            "--max-distance-m",
            "1000",
            "--step-m",
            "500",
        ])
        .assert()
        .success();
    let text = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    let last: Vec<f64> = text.lines().nth(3).unwrap().split(',').map(|x| x.parse().unwrap()).collect();
    let d3 = 1000f64.hypot(100.0);
    let los = 28.0 + 22.0 * d3.log10() + 20.0 * 2f64.log10();
    let nlos = -17.5 + (46.0 - 7.0 * 2.0) * d3.log10() + 20.0 * (40.0 * std::f64::consts::PI * 2.0 / 3.0).log10();
    assert_eq!(last[0], 1000.0);
    assert!((last[4] - los).abs() < 1e-9 && (last[5] - nlos).abs() < 1e-9, "{last:?}");
    // p1 = 4300 log 100 - 3800 = 4800, d1 = 460 log 100 - 700 = 220.
    let p = 220.0 / 1000.0 + (-1000f64 / 4800.0).exp() * (1.0 - 220.0 / 1000.0);
    assert!((last[2] - p).abs() < 1e-12);
    let out = skycell().args(["channel", "--model", "3gpp-uma-av", "--altitude-m", "20"]).assert().code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("(22.5, 300] m"), "{err}");
    skycell().args(["channel", "--model", "3gpp-xx"]).assert().code(2);
}

/// `skycell channel --fit`: the paper's own model fits back to its (a, b);
/// UMa-AV at the paper's 100 m gets a fit with its error.
#[test]
fn channel_fit_recovers_the_papers_parameters_and_fits_a_3gpp_model() {
    let fit = |args: &[&str]| -> Vec<String> {
        let a = skycell().args(["channel", "--fit"]).args(args).assert().success();
        let text = String::from_utf8(a.get_output().stdout.clone()).unwrap();
        assert!(text.starts_with("model,los_a,los_b,rmse,max_error,samples\n"), "{text}");
        text.lines().nth(1).unwrap().split(',').map(str::to_string).collect()
    };
    let paper = fit(&[]);
    let num = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(paper[0], "al-hourani");
    assert!((num(&paper[1]) - 5.0).abs() < 1e-6 && (num(&paper[2]) - 0.5).abs() < 1e-6, "{paper:?}");
    assert_eq!(paper[5], "31");
    let uma = fit(&["--model", "3gpp-uma-av"]);
    assert!(num(&uma[3]) > 0.0 && num(&uma[3]) < 0.05 && num(&uma[4]) < 0.1, "{uma:?}");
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

/// A floating-car file in SUMO's format: `cars` vehicles on the tiny area,
/// each driving east at 5 m/s on street i mod 9, one sample every 5 s over
/// `until` seconds, vehicle i entering at 5 i s and leaving past x = 580 m.
fn fcd(cars: usize, until: usize) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fcd-export>\n");
    for t in (0..=until).step_by(5) {
        s += &format!("    <timestep time=\"{t}.00\">\n");
        for i in (0..cars).filter(|i| 5 * i <= t) {
            let x = 20.0 + 5.0 * (t - 5 * i) as f64;
            if x <= 580.0 {
                let y = 60.0 + 60.0 * (i % 9) as f64;
                s += &format!(
                    "        <vehicle id=\"car{i}\" x=\"{x:.2}\" y=\"{y:.2}\" angle=\"90.00\" type=\"DEFAULT_VEHTYPE\" speed=\"5.00\"/>\n"
                );
            }
        }
        s += "    </timestep>\n";
    }
    s + "</fcd-export>\n"
}

#[test]
fn sumo_vehicles_become_a_trace_that_trains_and_broken_files_write_nothing() {
    let dir = tmp("sumo");
    let cfg = dir.join("tiny.toml");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&cfg, TINY).unwrap();
    let xml = dir.join("fcd.xml");
    // Steps of 10 s, 14 a flight: two flights need 280 s from 20 s.
    std::fs::write(&xml, fcd(64, 320)).unwrap();
    let csv = dir.join("cars.csv");
    let convert = |xml: &Path, csv: &Path, extra: &[&str]| {
        let mut c = skycell();
        c.args(["trace", "--flights", "2", "--sumo-begin", "20", "--config"]).arg(&cfg).arg("--from-sumo").arg(xml);
        c.args(extra).arg("--out").arg(csv).assert()
    };
    convert(&xml, &csv, &[]).success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> =
        text.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    // 2 flights x 15 positions x 4 users (the config's).
    assert_eq!(rows.len(), 2 * 15 * 4);
    // Flight 0, step 0 (20 s): cars 0..3 are seated (entered first), car i
    // at x = 20 + 5 (20 - 5 i) on its street.
    for (k, r) in rows[..4].iter().enumerate() {
        assert_eq!(r[..4], [0.0, 0.0, 0.0, k as f64]);
        assert_eq!(r[4..], [20.0 + 5.0 * (20.0 - 5.0 * k as f64), 60.0 + 60.0 * k as f64], "user {k}");
    }
    // Car 0 leaves the area after x = 580 (t = 112 s): at step 10 (120 s)
    // its seat is car 4's, at x = 20 + 5 (120 - 20).
    let at = |f: usize, s: usize, k: usize| &rows[(f * 15 + s) * 4 + k][4..];
    assert_eq!(at(0, 10, 0), [520.0, 300.0]);
    // Train on it: the users are the trace's.
    skycell()
        .args(["train", "--quiet", "--no-replay", "--episodes", "50", "--config"])
        .arg(&cfg)
        .args(["--set", "users.mobility=\"trace\"", "--set", &format!("users.trace={:?}", csv.display().to_string())])
        .arg("--out")
        .arg(dir.join("trained"))
        .assert()
        .success();
    let summary = read_json(&dir.join("trained/summary.json"));
    assert!(summary["eval"]["avg_sum_rate"]["mean"].as_f64().unwrap() > 0.0, "{summary}");
    // Refused, exit 2, nothing written: outside the area, too few cars,
    // too short, non-monotone time, a missing attribute, empty.
    let bad = [
        (fcd(64, 320).replace("x=\"20.00\"", "x=\"620.00\""), &[][..], "line 4: vehicle \"car0\" at SUMO (620, 60)"),
        (fcd(64, 320), &["--users", "9"][..], "at 20 s (flight 0, step 0) only 5 vehicles"),
        (fcd(64, 200), &[][..], "the file covers 0..200 s"),
        (
            fcd(64, 320).replacen("time=\"10.00\"", "time=\"0.00\"", 1),
            &[][..],
            "line 10: timestep time = 0 is not after",
        ),
        (fcd(64, 320).replacen(" y=\"60.00\"", "", 1), &[][..], "line 4: <vehicle> without the attribute `y`"),
        ("<fcd-export/>".to_string(), &[][..], "empty"),
    ];
    for (i, (text, extra, want)) in bad.iter().enumerate() {
        let (xml, out) = (dir.join(format!("bad{i}.xml")), dir.join(format!("bad{i}.csv")));
        std::fs::write(&xml, text).unwrap();
        let run = convert(&xml, &out, extra).code(2);
        let err = String::from_utf8_lossy(&run.get_output().stderr).to_string();
        assert!(err.contains(want), "case {i}: {err:?} should say {want:?}");
        assert!(!out.exists(), "case {i}: nothing written");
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
    // A copy of the README, docs/, configs/ and data/, then one number of the README edited by hand.
    let dir = tmp("docs");
    copy_tree(&root.join("docs"), &dir.join("docs"));
    copy_tree(&root.join("configs"), &dir.join("configs"));
    copy_tree(&root.join("data"), &dir.join("data"));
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
