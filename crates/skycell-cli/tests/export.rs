//! `skycell export` end to end on tiny runs: every format from a compare
//! and a train output, and each bad input refused by name with nothing
//! written. (scripts/export/check.py reads the paper's optimum flight back
//! with pymavlink, ns-3 and the KML, GeoJSON and plan readers.)

mod common;

use std::path::{Path, PathBuf};

use common::*;

/// A tiny compare output (direct and optimum) placed in Munich.
fn compared(name: &str) -> PathBuf {
    let placed = TINY.replace("grid = 6", "grid = 6\norigin_lat_deg = 48.137\norigin_lon_deg = 11.575");
    compare_tiny(name, &placed, "2", "direct,optimum").1
}

fn export(from: &Path, args: &[&str], out: &Path) -> assert_cmd::assert::Assert {
    skycell().args(["export", "--quiet", "--from"]).arg(from).args(args).arg("--out").arg(out).assert()
}

#[test]
fn every_format_is_written_from_a_compare_and_a_train_output() {
    let cmp = compared("export-all");
    let paths = std::fs::read_to_string(cmp.join("actions.csv")).unwrap();
    assert!(paths.starts_with("method,flight,step,abs,action\n"));
    // 8 flights of each method; direct flies each ABS in 10 moves.
    assert_eq!(paths.lines().filter(|l| l.starts_with("direct,")).count(), 8 * 2 * 10);
    let starts = |m: &str| paths.lines().filter(|l| l.starts_with(m) && l.split(',').nth(2) == Some("0")).count();
    assert_eq!((starts("direct,"), starts("optimum,")), (8 * 2, 8 * 2));
    let out = cmp.join("../out");
    for fmt in ["qgc-plan", "wpl", "kml", "geojson", "ns2", "csv"] {
        export(&cmp, &["--method", "optimum", "--flight", "7", "--format", fmt], &out.join(format!("f.{fmt}")))
            .success();
    }
    // A mission holds one ABS: one file each.
    for j in 0..2 {
        let wpl = std::fs::read_to_string(out.join(format!("f-abs{j}.wpl"))).unwrap();
        assert!(wpl.starts_with("QGC WPL 110\n"));
        let plan: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join(format!("f-abs{j}.qgc-plan"))).unwrap()).unwrap();
        assert_eq!(plan["fileType"], "Plan");
        assert_eq!(plan["mission"]["items"].as_array().unwrap().len(), wpl.lines().count() - 2);
    }
    // The CSV: flight 7's places, a move after each but the first, in Munich.
    let csv = std::fs::read_to_string(out.join("f.csv")).unwrap();
    assert_eq!(csv.lines().count() - 1, paths.lines().filter(|l| l.starts_with("optimum,7,")).count() + 2);
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[..7], ["7", "0", "0", "0", "50", "50", "100"]);
    let (lat, lon): (f64, f64) = (first[7].parse().unwrap(), first[8].parse().unwrap());
    assert!((lat - 48.137).abs() < 0.001 && (lon - 11.575).abs() < 0.001, "{lat} {lon}");
    // `--abs` writes one mission into the file named.
    export(&cmp, &["--method", "optimum", "--format", "wpl", "--abs", "1"], &out.join("one.wpl")).success();
    assert!(out.join("one.wpl").is_file());
    // A train output's one method is its learner, the default.
    let run = tmp("export-train");
    train_tiny(&run, &[]);
    export(&run, &["--format", "geojson"], &run.join("flight.geojson")).success();
    let g: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("flight.geojson")).unwrap()).unwrap();
    assert_eq!(g["features"][0]["properties"]["method"], "qlearning");
}

#[test]
fn bad_requests_are_refused_by_name_and_write_nothing() {
    let cmp = compared("export-bad");
    let empty = tmp("export-empty");
    std::fs::create_dir_all(&empty).unwrap();
    let cases: [(&Path, &[&str], &str); 8] = [
        (&empty, &["--format", "kml"], "has no config.toml"),
        (&cmp, &["--format", "kml"], "name one with `--method`"),
        (&cmp, &["--method", "optimun", "--format", "kml"], "did you mean `optimum`"),
        (&cmp, &["--method", "optimum", "--format", "kmz"], "a similar value exists: 'kml'"),
        (&cmp, &["--method", "optimum", "--flight", "8", "--format", "kml"], "`--flight` = 8: out of range"),
        (&cmp, &["--method", "optimum", "--format", "wpl", "--abs", "2"], "`--abs` = 2"),
        (&cmp, &["--method", "optimum", "--format", "kml", "--abs", "0"], "`--abs` goes with a mission format"),
        (&cmp, &["--method", "optimum", "--format", "kml", "--takeoff-utc", "2026-02-30T00:00:00Z"], "--takeoff-utc"),
    ];
    for (i, (from, args, says)) in cases.iter().enumerate() {
        let out = cmp.join(format!("../bad-{i}/f.out"));
        let r = export(from, args, &out).code(2);
        let err = String::from_utf8_lossy(&r.get_output().stderr).to_string();
        assert!(err.contains(says), "case {i}: {err}");
        assert!(!out.parent().unwrap().exists(), "case {i}: wrote");
    }
    // A config.toml whose geo-reference is out of range.
    let text = std::fs::read_to_string(cmp.join("config.toml"))
        .unwrap()
        .replace("origin_lat_deg = 48.137", "origin_lat_deg = 91.0");
    std::fs::write(cmp.join("config.toml"), text).unwrap();
    let out = cmp.join("../bad-lat/f.kml");
    let r = export(&cmp, &["--method", "optimum", "--format", "kml"], &out).code(2);
    assert!(String::from_utf8_lossy(&r.get_output().stderr).contains("[area] origin_lat_deg"));
    assert!(!out.parent().unwrap().exists());
}

#[test]
fn a_flight_off_the_grid_is_exported_from_its_positions() {
    let placed = TINY.replace("grid = 6", "grid = 6\norigin_lat_deg = 48.137\norigin_lon_deg = 11.575");
    let cmp = compare_tiny("export-sca", &placed, "2", "optimum,sca").1;
    let positions = std::fs::read_to_string(cmp.join("positions.csv")).unwrap();
    let out = cmp.join("../out");
    for fmt in ["qgc-plan", "kml", "csv"] {
        export(&cmp, &["--method", "sca", "--flight", "1", "--format", fmt], &out.join(format!("s.{fmt}"))).success();
    }
    // The CSV holds sca's positions of flight 1, each at its step's time.
    let csv = std::fs::read_to_string(out.join("s.csv")).unwrap();
    let second: Vec<&str> = csv.lines().nth(2).unwrap().split(',').collect();
    let row: Vec<&str> = positions.lines().find(|l| l.starts_with("sca,1,1,0,")).unwrap().split(',').collect();
    // flight, step, t_s, abs: step 1 of ABS 0 at 10 s.
    assert_eq!((second[0], second[1], second[2], second[3]), ("1", "1", "10", "0"), "{csv}");
    let (x, y): (f64, f64) = (second[4].parse().unwrap(), second[5].parse().unwrap());
    assert_eq!((x, y), (row[4].parse().unwrap(), row[5].parse().unwrap()));
    assert!(x.fract() != 0.0 || y.fract() != 0.0, "a position off the centres: {x}, {y}");
    let plan: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("s-abs0.qgc-plan")).unwrap()).unwrap();
    assert_eq!(plan["fileType"], "Plan");
}
