//! What the command-line tests share: the binary, temporary folders, the
//! tiny scenario and readers of the outputs.
#![allow(dead_code)] // each test binary uses its own part

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

/// The binary, with an optimum cache of this test process's own (never the
/// user's).
pub fn skycell() -> Command {
    let mut c = Command::cargo_bin("skycell").unwrap();
    c.env("SKYCELL_CACHE_DIR", std::env::temp_dir().join(format!("skycell-test-{}-cache", std::process::id())));
    c
}

pub fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("skycell-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

pub fn first_line(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).lines().next().unwrap_or("").to_string()
}

pub fn train_tiny(out: &Path, extra: &[&str]) {
    let mut cmd = skycell();
    cmd.args(["train", "--quiet", "--episodes", "40", "--set", "eval.flights=6", "--out"]).arg(out).args(extra);
    cmd.assert().success();
}

pub fn read_json(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

pub fn strip_wall(mut v: Value) -> Value {
    let t = v["train"].as_object_mut().unwrap();
    t.remove("wall_s");
    t.remove("env_steps_per_s");
    t.remove("peak_memory_mb");
    v
}

pub const TINY: &str = r#"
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

/// A compare of `config` (written to `<tmp name>/tiny.toml`) with
/// `samples` and `methods` into `<tmp name>/cmp`, without the replay:
/// (the config file, the output folder).
pub fn compare_tiny(
    name: &str,
    config: &str,
    samples: &str,
    methods: &str,
) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = tmp(name);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, config).unwrap();
    let out = dir.join("cmp");
    skycell()
        .args(["compare", "--quiet", "--no-replay", "--samples", samples, "--methods", methods, "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    (cfg, out)
}

/// TINY with pedestrians fast enough to cross cells during the flight.
pub fn tiny_moving(dir: &Path) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let cfg = dir.join("moving.toml");
    let text = TINY.replace(
        "[gbs]",
        "mobility = \"random-waypoint\"\nspeed_min_mps = 2.0\nspeed_max_mps = 6.0\nredraw = \"never\"\n[gbs]",
    );
    std::fs::write(&cfg, text).unwrap();
    cfg
}
