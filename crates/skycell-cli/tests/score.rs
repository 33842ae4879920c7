//! `skycell score` and `compare --add` end to end on the tiny scenario:
//! compare's own moves scored give its rows bit for bit; bad moves are
//! refused by flight, step and ABS with nothing written.

mod common;

use std::path::{Path, PathBuf};

use serde_json::Value;

use common::*;

fn compared(name: &str) -> (PathBuf, PathBuf) {
    compare_tiny(name, TINY, "4", "direct,greedy,optimum")
}

fn row<'a>(c: &'a Value, name: &str) -> &'a Value {
    c["methods"].as_array().unwrap().iter().find(|m| m["name"] == name).unwrap()
}

fn score(cfg: &Path, args: &[&str], out: &Path) -> assert_cmd::assert::Assert {
    skycell()
        .args(["score", "--quiet", "--samples", "4", "--config"])
        .arg(cfg)
        .args(args)
        .arg("--out")
        .arg(out)
        .assert()
}

#[test]
fn compare_s_own_moves_scored_give_its_rows_bit_for_bit_with_a_paired_gap() {
    let (cfg, cmp) = compared("score-own");
    let c = read_json(&cmp.join("compare.json"));
    let actions = cmp.join("actions.csv").display().to_string();
    for method in ["optimum", "greedy"] {
        let out = cmp.join(format!("../scored-{method}"));
        score(&cfg, &["--actions", &actions, "--method", method, "--name", "outside"], &out).success();
        let s = read_json(&out.join("compare.json"));
        let (got, want) = (row(&s, "outside"), row(&c, method));
        for key in ["avg_sum_rate", "reward", "energy_kj", "arrival_rate", "collisions", "gap_to_optimum_pct"] {
            assert_eq!(got[key], want[key], "{method}: {key}");
        }
        // The reference beside it is compare's optimum, and the paired
        // interval of the optimum's own moves is zero.
        assert_eq!(row(&s, "optimum")["avg_sum_rate"], row(&c, "optimum")["avg_sum_rate"]);
        if method == "optimum" {
            assert_eq!(got["gap_ci95_pct"], 0.0);
        }
        let per_flight = std::fs::read_to_string(out.join("per_flight.csv")).unwrap();
        assert!(per_flight.starts_with("method,flight,sum_rate,energy_kj,reward,arrived,collisions\noutside,0,"));
    }
    // The paired interval is in compare's table and CSV.
    let md = std::fs::read_to_string(cmp.join("compare.md")).unwrap();
    assert!(md.lines().any(|l| l.starts_with("| greedy |") && l.contains("% ± ")), "{md}");
    assert!(std::fs::read_to_string(cmp.join("compare.csv")).unwrap().lines().next().unwrap().contains("gap_ci95_pct"));
    // compare --add puts the scored method in compare's own table.
    let greedy_moves = cmp.join("greedy.csv");
    let text = std::fs::read_to_string(cmp.join("actions.csv")).unwrap();
    let mine: String = text
        .lines()
        .filter(|l| l.starts_with("method,") || l.starts_with("greedy,"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&greedy_moves, mine.replace("greedy,", ",")).unwrap();
    let added = cmp.join("../added");
    skycell()
        .args(["compare", "--quiet", "--no-replay", "--samples", "4", "--methods", "direct,optimum", "--config"])
        .arg(&cfg)
        .arg("--add")
        .arg(format!("mine={}", greedy_moves.display()))
        .arg("--out")
        .arg(&added)
        .assert()
        .success();
    let a = read_json(&added.join("compare.json"));
    assert_eq!(row(&a, "mine")["avg_sum_rate"], row(&c, "greedy")["avg_sum_rate"]);
    assert!(std::fs::read_to_string(added.join("compare.svg")).unwrap().contains("mine"));
}

#[test]
fn bad_moves_are_refused_by_flight_step_and_abs_and_write_nothing() {
    let (cfg, cmp) = compared("score-bad");
    let text = std::fs::read_to_string(cmp.join("actions.csv")).unwrap();
    let direct: Vec<&str> = text.lines().filter(|l| l.starts_with("method,") || l.starts_with("direct,")).collect();
    let cases: Vec<(String, &str)> = vec![
        ("flight,step,abs\n0,0,0\n".into(), "no column action"),
        (
            direct.join("\n").replacen("direct,0,0,0,0", "direct,0,0,0,7", 1),
            "flight 0, step 0, ABS 0): action 7 outside 0..=3",
        ),
        (
            direct.join("\n").replacen("direct,0,0,0,0", "direct,0,0,0,1", 1),
            "flight 0, step 0, ABS 0: action 1 leaves the grid",
        ),
        (direct.join("\n").replacen("direct,0,0,0,0", "direct,0,0,0,nan", 1), "row 2"),
        (
            direct.iter().filter(|l| !l.starts_with("direct,3,")).copied().collect::<Vec<_>>().join("\n"),
            "flight 3, step 0, ABS 0: missing",
        ),
    ];
    for (i, (body, says)) in cases.iter().enumerate() {
        let file = cmp.join(format!("../bad-{i}.csv"));
        std::fs::write(&file, format!("{body}\n")).unwrap();
        let out = cmp.join(format!("../bad-out-{i}"));
        let r = score(&cfg, &["--actions", &file.display().to_string()], &out).code(2);
        let err = first_line(&r.get_output().stderr);
        assert!(err.contains(says), "case {i}: {err}");
        assert!(!out.exists(), "case {i}: wrote");
    }
    // A .npy of the wrong shape.
    let npy = cmp.join("../bad.npy");
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    let header = "{'descr': '<i8', 'fortran_order': False, 'shape': (2, 3), }";
    let pad = 64 - (10 + header.len() + 1) % 64;
    let header = format!("{header}{}\n", " ".repeat(pad));
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    bytes.extend(std::iter::repeat_n(0u8, 6 * 8));
    std::fs::write(&npy, bytes).unwrap();
    let out = cmp.join("../bad-npy");
    let r = score(&cfg, &["--actions", &npy.display().to_string()], &out).code(2);
    assert!(first_line(&r.get_output().stderr).contains("expected (flights, steps, ABSs)"));
    assert!(!out.exists());
}

#[test]
fn sca_s_positions_scored_give_its_row_and_bad_positions_are_refused() {
    let (cfg, cmp) = compare_tiny("score-sca", TINY, "4", "optimum,sca");
    let c = read_json(&cmp.join("compare.json"));
    assert_eq!(c["sca"]["chosen"].as_str().map(|s| s == "optimum" || s == "direct"), Some(true));
    let positions = cmp.join("positions.csv");
    let text = std::fs::read_to_string(&positions).unwrap();
    assert!(text.starts_with("method,flight,step,abs,x_m,y_m,h_m\nsca,0,0,0,50,50,100\n"), "{text}");
    let out = cmp.join("../scored-sca");
    score(&cfg, &["--positions", &positions.display().to_string(), "--name", "mine"], &out).success();
    let s = read_json(&out.join("compare.json"));
    for key in ["avg_sum_rate", "reward", "energy_kj", "arrival_rate", "collisions", "gap_to_optimum_pct"] {
        assert_eq!(row(&s, "mine")[key], row(&c, "sca")[key], "{key}");
    }
    assert!(std::fs::read_to_string(out.join("positions.csv")).unwrap().contains("\nmine,0,1,0,"));
    // A step faster than the speed limit (10 m/s x 10 s = 100 m): refused,
    // nothing written.
    let fast = text.replacen("\nsca,0,1,0,", "\nsca,0,1,0,1", 1);
    let file = cmp.join("../fast.csv");
    std::fs::write(&file, fast).unwrap();
    let out = cmp.join("../fast-out");
    let r = score(&cfg, &["--positions", &file.display().to_string()], &out).code(2);
    let err = first_line(&r.get_output().stderr);
    assert!(err.contains("flight 0, step 1, ABS 0") && err.contains("faster than the speed limit 10 m/s"), "{err}");
    assert!(!out.exists());
    // sca where it does not apply: refused by the method's name.
    let r = skycell()
        .args([
            "compare",
            "--quiet",
            "--no-replay",
            "--methods",
            "sca",
            "--set",
            "users.mobility=random-walk",
            "--config",
        ])
        .arg(&cfg)
        .arg("--out")
        .arg(cmp.join("../moving-out"))
        .assert()
        .code(2);
    let err = first_line(&r.get_output().stderr);
    assert!(err.contains("`--methods sca`: sca plans for users who stand still"), "{err}");
}
