//! The command line end to end, on tiny configs: `skycell sweep` and
//! `aggregate`: shards, manifests.

mod common;

use common::*;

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
