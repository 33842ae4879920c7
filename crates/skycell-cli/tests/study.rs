//! The command line end to end, on tiny configs: `skycell study --suite`:
//! layouts, learners and the held-out part.

mod common;

use common::*;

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

/// `skycell study` of the suite file `suite` in `dir` on its tiny.toml, 2
/// seeds, into `out`.
fn study(dir: &std::path::Path, suite: &str, out: &std::path::Path) {
    skycell()
        .args(["study", "--quiet", "--samples", "8", "--seeds", "1,2", "--config"])
        .arg(dir.join("tiny.toml"))
        .arg("--suite")
        .arg(dir.join(suite))
        .arg("--out")
        .arg(out)
        .assert()
        .success();
}

#[test]
fn a_layout_suite_reports_each_layout_and_the_held_out_part() {
    let dir = tmp("suite");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    std::fs::write(dir.join("model.toml"), MODEL_LEARNER).unwrap();
    std::fs::write(dir.join("suite.toml"), SUITE).unwrap();
    let out = dir.join("out");
    study(&dir, "suite.toml", &out);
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
    assert!(s["layouts"][0]["selfish"].as_f64().is_some_and(|v| v > 0.0), "the selfish equilibrium by default");
    // `selfish = false`: no selfish equilibrium, the rest as before.
    let lean = format!("selfish = false\n{SUITE}");
    std::fs::write(dir.join("lean.toml"), lean).unwrap();
    let lean_out = dir.join("lean");
    study(&dir, "lean.toml", &lean_out);
    let l = read_json(&lean_out.join("suite.json"));
    for (a, b) in l["layouts"].as_array().unwrap().iter().zip(s["layouts"].as_array().unwrap()) {
        assert!(a["selfish"].is_null(), "{}", a["name"]);
        assert_eq!(a["optimum"], b["optimum"]);
    }
    for (a, b) in l["rows"].as_array().unwrap().iter().zip(rows) {
        assert_eq!(a["avg_sum_rate"], b["avg_sum_rate"], "the learners' runs as before");
        assert!(a["selfish_pct"].is_null());
    }
    // A layout that does not validate is refused with its name.
    std::fs::write(dir.join("bad.toml"), "[[layouts]]\nname = \"oops\"\nset = { \"area.grid\" = 0 }\n").unwrap();
    let bad = skycell().args(["study", "--suite"]).arg(dir.join("bad.toml")).arg("--out").arg(&out).assert().code(2);
    assert!(String::from_utf8_lossy(&bad.get_output().stderr).contains("layout `oops`"));
}
