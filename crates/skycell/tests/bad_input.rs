//! The table of bad inputs: every one is rejected before anything runs, with
//! a message that names the key (and the value where there is one).

use skycell::allocation::Instance;
use skycell::config::Config;

/// (overrides, text the message must contain).
const CASES: &[(&[&str], &[&str])] = &[
    (&["area.grid=1"], &["[area] grid", "1"]),
    (&["area.grid=5000"], &["[area] grid", "5000"]),
    (&["area.x_max=-5"], &["[area] x_max", "-5"]),
    (&["area.y_max=0"], &["[area] y_max"]),
    (&["area.x_min=nan"], &["[area] x_min", "finite"]),
    (&["abs.altitudes_m=0"], &["[abs] altitudes_m[0]", "[1, 100000] m"]),
    (&["abs.altitudes_m=[100.0, -10.0]"], &["[abs] altitudes_m[1]", "-10"]),
    (&["abs.altitudes_n=100"], &["unknown key `altitudes_n`", "did you mean `altitudes_m`?"]),
    (&["area.origin_lat_deg=91"], &["[area] origin_lat_deg", "91", "[-90, 90]"]),
    (&["area.origin_lon_deg=nan"], &["[area] origin_lon_deg", "NaN", "[-180, 180]"]),
    (&["area.rotation_deg=-400"], &["[area] rotation_deg", "[-360, 360]"]),
    (&["abs.altitudes_m=[]"], &["[abs] altitudes_m", "at least one level"]),
    (&["abs.altitudes_m=[100.0, 50.0]"], &["[abs] altitudes_m[1]", "50", "strictly ascending"]),
    (&["abs.altitudes_m=[100.0, 100.0]"], &["[abs] altitudes_m[1]", "strictly ascending"]),
    (&["abs.altitudes_m=[50.0, 300.0]"], &["[abs] altitudes_m[1]", "250 m above", "climb_mps"]),
    (&["abs.climb_mps=0"], &["[abs] climb_mps", "> 0"]),
    (&["eval.sca_iterations=0"], &["[eval] sca_iterations", "0", "1..=1000"]),
    (&["eval.sca_iterations=1001"], &["[eval] sca_iterations", "1001", "1..=1000"]),
    (&["eval.sca_trust_m=0.0"], &["[eval] sca_trust_m", "0", "> 0"]),
    (&["eval.sca_trust_m=2000.0"], &["[eval] sca_trust_m", "2000", "[0, 1000] m"]),
    (&["eval.sca_trust_m=nan"], &["[eval] sca_trust_m", "finite"]),
    (&["eval.ppo_env_steps=0"], &["[eval] ppo_env_steps", "0", "1..=1000000000"]),
    (&["eval.ppo_envs=5000"], &["[eval] ppo_envs", "5000", "1..=4096"]),
    (&["eval.ppo_rollout=0"], &["[eval] ppo_rollout", "0", "1..=4096"]),
    (&["eval.ppo_epochs=0"], &["[eval] ppo_epochs", "1..=100"]),
    (&["eval.ppo_minibatches=2000"], &["[eval] ppo_minibatches", "2000", "1..=1024"]),
    (&["eval.ppo_hidden=0"], &["[eval] ppo_hidden", "1..=4096"]),
    (&["eval.ppo_lr=0.0"], &["[eval] ppo_lr", "0", "(0, 1]"]),
    (&["eval.ppo_gamma=1.5"], &["[eval] ppo_gamma", "1.5", "[0, 1]"]),
    (&["eval.ppo_gae_lambda=nan"], &["[eval] ppo_gae_lambda", "finite"]),
    (&["eval.ppo_clip=1.0"], &["[eval] ppo_clip", "1", "(0, 1)"]),
    (&["eval.ppo_entropy=-0.1"], &["[eval] ppo_entropy", "-0.1", "[0, 1]"]),
    (&["abs.speeds_mps=[0.0, 20.0, 10.0]"], &["[abs] speeds_mps[2]", "10", "> the speed before it"]),
    (&["abs.speeds_mps=[-10.0, 10.0]"], &["[abs] speeds_mps[0]", "-10", "[0, 50] m/s"]),
    (&["abs.speeds_mps=[nan]"], &["[abs] speeds_mps[0]", "finite"]),
    (&["abs.speeds_mps=[10.0, 60.0]"], &["[abs] speeds_mps[1]", "60", "[0, 50] m/s"]),
    (&["abs.speeds_mps=[10.0, 15.0]"], &["[abs] speeds_mps[1]", "15", "whole multiple", "speed_mps"]),
    (&["abs.speeds_mps=[0.0]"], &["[abs] speeds_mps", "moving speeds"]),
    (&["abs.speeds_mps=[0.0, 10.0, 20.0, 30.0, 40.0]"], &["[abs] speeds_mps", "1..=3 moving speeds"]),
    (
        &[
            "area.grid=4",
            "area.x_max=400",
            "area.y_max=400",
            "abs.start=[[50.0, 50.0]]",
            "abs.end=[[350.0, 350.0]]",
            "abs.speeds_mps=[10.0, 40.0]",
        ],
        &["[abs] speeds_mps[1]", "40", "jumps over the grid's edge"],
    ),
    (&["abs.speeds_mps=[0.0, 20.0]"], &["[abs] start[0]", "no flight of `[abs] speeds_mps` reaches"]),
    (&["flight.steps=20", "abs.speeds_mps=[0.0, 10.0, 20.0]"], &["[abs] start[0]", "30 moves from its end place"]),
    (&["channel.model=\"3gpp\""], &["model", "3gpp-uma-av"]),
    (
        &["channel.model=\"3gpp-uma-av\"", "channel.los_a=4"],
        &["[channel] los_a", "4", "belongs to model al-hourani", "3gpp-uma-av"],
    ),
    (&["channel.shadowing=true"], &["[channel] shadowing", "true", "3gpp-uma-av / 3gpp-umi-av / 3gpp-rma-av"]),
    (
        &["channel.model=\"3gpp-uma-av\"", "abs.altitudes_m=[20.0]"],
        &["[abs] altitudes_m", "20", "3gpp-uma-av holds for heights in (22.5, 300] m"],
    ),
    (&["channel.model=\"3gpp-umi-av\"", "gbs.height_m=10"], &["[gbs] height_m", "10", "(22.5, 300] m"]),
    (
        &["channel.model=\"3gpp-rma-av\"", "channel.shadowing=true", "users.mobility=\"random-walk\""],
        &["[channel] shadowing", "stand still", "\"random-walk\""],
    ),
    (&["channel.model=\"map\""], &["[channel] map", "needs a map file"]),
    (&["channel.map=\"tests/data/maps/open.npy\""], &["[channel] map", "belongs to model map", "al-hourani"]),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/missing.npy\"", "channel.map_pixel_m=100"],
        &["[channel] map", "missing.npy", "cannot be read"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/truncated.npy\"", "channel.map_pixel_m=100"],
        &["[channel] map", "truncated", "7200 bytes"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/not-npy.npy\"", "channel.map_pixel_m=100"],
        &["[channel] map", "not a NumPy .npy file", "magic"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/int.npy\"", "channel.map_pixel_m=100"],
        &["[channel] map", "dtype '<i4'"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/nan.npy\"", "channel.map_pixel_m=100"],
        &["[channel] map", "row 1, column 7", "NaN"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/negative.npy\"", "channel.map_pixel_m=100"],
        &["[channel] map", "column 5", "-2"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/small.npy\"", "channel.map_pixel_m=100"],
        &["[channel] map", "covers [0, 2000] x [0, 2000] m", "not the area [0, 3000] x [0, 3000] m"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/user-inside.npy\"", "channel.map_pixel_m=100"],
        &["user 1", "1242", "inside a building", "40 m"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/tall.npy\"", "channel.map_pixel_m=100"],
        &["[abs] altitudes_m", "100", "cell (0, 0) has 150 m"],
    ),
    (
        &["channel.model=\"map\"", "channel.map=\"tests/data/maps/gbs-roof.npy\"", "channel.map_pixel_m=100"],
        &["[gbs] height_m", "30", "below the building at the GBS (60 m)"],
    ),
    (
        &[
            "channel.model=\"map\"",
            "channel.map=\"tests/data/maps/open.npy\"",
            "channel.map_pixel_m=100",
            "channel.map_pixel_m=0",
        ],
        &["[channel] map_pixel_m", "> 0"],
    ),
    (
        &[
            "channel.model=\"map\"",
            "channel.map=\"tests/data/maps/open.npy\"",
            "channel.map_pixel_m=100",
            "channel.map_losses=\"3gpp-uma-av\"",
            "gbs.height_m=20",
        ],
        &["[gbs] height_m", "20", "map_losses = \"3gpp-uma-av\" holds for heights in (22.5, 300] m"],
    ),
    (
        &[
            "channel.model=\"map\"",
            "channel.map=\"tests/data/maps/open.npy\"",
            "channel.map_pixel_m=100",
            "channel.map_losses=\"3gpp-umi-av\"",
            "channel.eta_nlos=30",
        ],
        &["[channel] eta_nlos", "30", "map_losses = \"excess\"", "\"3gpp-umi-av\""],
    ),
    (&["channel.map_losses=\"3gpp-rma-av\""], &["[channel] map_losses", "belongs to model map", "al-hourani"]),
    (
        &["channel.model=\"3gpp-rma-av\"", "channel.shadow_decorrelation_m=-1"],
        &["[channel] shadow_decorrelation_m", "-1", ">= 0"],
    ),
    (
        &["abs.altitudes_m=[50.0, 100.0]", "abs.start_height_m=[70.0, 100.0]"],
        &["[abs] start_height_m[0]", "70", "one of"],
    ),
    (&["abs.end_height_m=[100.0]"], &["[abs] end_height_m", "1 entries", "one entry per ABS"]),
    (&["abs.battery_j=-1"], &["[abs] battery_j", "-1", ">= 0"]),
    (&["abs.battery_j=1000"], &["[abs] battery_j", "1000", "shortest flight of ABS 0"]),
    (&["eval.objective=\"bits\""], &["objective", "energy-efficiency"]),
    (
        &[
            "eval.objective=\"energy-efficiency\"",
            "abs.start=[[50.0, 50.0], [2950.0, 50.0], [50.0, 2950.0]]",
            "abs.end=[[2950.0, 2950.0], [50.0, 2950.0], [2950.0, 50.0]]",
        ],
        &["[eval] objective", "energy-efficiency", "at most 2 ABSs"],
    ),
    (
        &["eval.objective=\"energy-efficiency\"", "users.mobility=\"random-walk\""],
        &["[eval] objective", "energy-efficiency", "users who stand still"],
    ),
    (
        &[
            "eval.objective=\"energy-efficiency\"",
            "abs.altitudes_m=[50.0, 100.0]",
            "abs.start_height_m=[100.0, 100.0]",
            "abs.end_height_m=[100.0, 100.0]",
            "abs.battery_j=200000",
        ],
        &["[eval] objective", "energy-efficiency", "battery with several levels"],
    ),
    (&["energy.weight_n=nan"], &["[energy] weight_n", "finite"]),
    (&["energy.rotor_radius_m=-0.4"], &["[energy] rotor_radius_m", "-0.4", "> 0"]),
    (&["energy.profile_drag=-1"], &["[energy] profile_drag", ">= 0"]),
    (&["reward.beta_energy=inf"], &["[reward] beta_energy", "finite"]),
    (&["abs.speed_mps=0"], &["[abs] speed_mps"]),
    (&["abs.p_max_w=0"], &["[abs] p_max_w"]),
    (&["abs.p_max_w=inf"], &["[abs] p_max_w", "finite"]),
    (&["abs.d_min_m=-1"], &["[abs] d_min_m"]),
    (&["abs.d_min_m=0"], &["[abs] d_min_m", "> 0"]),
    (&["abs.d_min_m=150"], &["[abs] d_min_m", "150", "< the cell's shorter side (100 m)"]),
    (&["abs.d_min_m=100"], &["[abs] d_min_m", "100"]),
    (&["abs.start=[]"], &["[abs] start"]),
    (&["abs.end=[[1.0, 1.0]]"], &["[abs] end", "1 entries"]),
    (&["abs.start=[[5000.0, 50.0], [2950.0, 50.0]]"], &["[abs] start[0]", "5000"]),
    (&["abs.end=[[60.0, 40.0], [50.0, 2950.0]]"], &["[abs] end[0]", "start and end must differ"]),
    (&["flight.steps=0"], &["[flight] steps"]),
    (&["flight.steps=20"], &["[abs] start[0]", "58 moves", "steps` = 20"]),
    (&["flight.arrival=\"soon\""], &["soon"]),
    (&["users.positions=[]"], &["[users] positions"]),
    (&["users.positions=[[10.0, 99999.0]]"], &["[users] positions[0]", "99999"]),
    (&["users.layout=\"uniform\"", "users.count=0"], &["[users] count"]),
    (&["users.layout=\"clustered\"", "users.clusters=0"], &["[users] clusters"]),
    (&["users.layout=\"clustered\"", "users.cluster_radius_m=0"], &["[users] cluster_radius_m"]),
    (&["users.association=[0, 1]"], &["[users] association", "2 entries"]),
    (&["users.association=[0,1,0,1,0,1,0,1,0,1,0,1,0,1,0,1,0,1,0,5]"], &["[users] association[19]", "5"]),
    (&["users.layout=\"hexagonal\""], &["hexagonal"]),
    (&["users.mobility=\"random-waypoint\"", "users.speed_min_mps=0"], &["[users] speed_min_mps", "decays"]),
    (&["users.mobility=\"random-walk\"", "users.speed_max_mps=0.1"], &["[users] speed_max_mps", "speed_min_mps"]),
    (&["users.mobility=\"random-waypoint\"", "users.pause_s=-1"], &["[users] pause_s"]),
    (&["users.mobility=\"gauss-markov\"", "users.gm_alpha=1.5"], &["[users] gm_alpha", "[0, 1]"]),
    (&["users.mobility=\"gauss-markov\"", "users.gm_speed_std_mps=-1"], &["[users] gm_speed_std_mps"]),
    // The keys of a model that is not selected are checked all the same.
    (&["users.mobility=\"gauss-markov\"", "users.pause_s=-3"], &["[users] pause_s", "-3"]),
    (&["users.mobility=\"gauss-markov\"", "users.speed_min_mps=nan"], &["[users] speed_min_mps", "NaN"]),
    (&["users.gm_alpha=2"], &["[users] gm_alpha", "[0, 1]"]),
    (&["users.walk_interval_s=0"], &["[users] walk_interval_s"]),
    (&["users.cluster_radius_m=-5"], &["[users] cluster_radius_m", "-5"]),
    (&["users.layout=\"uniform\"", "users.positions=[[nan, 1.0]]"], &["[users] positions[0]", "finite"]),
    (&["gbs.enabled=false", "gbs.power_w=-1"], &["[gbs] power_w", "-1"]),
    (&["gbs.enabled=false", "gbs.height_m=nan"], &["[gbs] height_m"]),
    (&["users.mobility=\"trace\""], &["[users] trace", "needs a CSV"]),
    (&["users.mobility=\"trace\"", "users.trace=\"/no/such/file.csv\""], &["[users] trace", "cannot be read"]),
    (&["users.trace=\"t.csv\""], &["[users] trace", "mobility = \"trace\""]),
    (&["users.mobility=\"teleport\""], &["teleport"]),
    (&["users.association=\"closest\""], &["association"]),
    (&["channel.carrier_hz=0"], &["[channel] carrier_hz"]),
    (&["channel.eta_nlos=0"], &["[channel] eta_nlos"]),
    (&["channel.subchannels=0"], &["[channel] subchannels"]),
    (&["channel.noise_dbm=500"], &["[channel] noise_dbm", "500"]),
    (&["channel.fading=\"rician\""], &["rician"]),
    (&["channel.los_a=-1"], &["[channel] los_a"]),
    (&["gbs.height_m=0"], &["[gbs] height_m"]),
    (&["gbs.power_w=-1"], &["[gbs] power_w"]),
    (&["allocation.method=\"greedy\""], &["greedy"]),
    (&["allocation.dual_tolerance=0"], &["[allocation] dual_tolerance"]),
    (&["allocation.best_response_max_rounds=0"], &["[allocation] best_response_max_rounds"]),
    (&["reward.distance_unit=\"mile\""], &["mile"]),
    (&["reward.beta_rate=nan"], &["[reward] beta_rate", "finite"]),
    (&["reward.rate_of=\"both\""], &["both"]),
    (&["reward.rate_of=\"all\"", "reward.others_weight=1.5"], &["[reward] others_weight", "[0, 1]"]),
    (&["reward.others_weight=0.5"], &["[reward] others_weight", "rate_of"]),
    (
        &["learning.update=\"model\"", "learning.state=\"cell-time\"", "learning.model_prior=-1"],
        &["[learning] model_prior", "-1"],
    ),
    (&["learning.epsilon=1.5"], &["[learning] epsilon", "1.5"]),
    (&["learning.alpha=0"], &["[learning] alpha", "(0, 1]"]),
    (&["learning.gamma=1.2"], &["[learning] gamma"]),
    (&["learning.episodes=0"], &["[learning] episodes"]),
    (&["eval.flights=0"], &["[eval] flights"]),
    (&["area.grid=1900", "flight.arrival=\"free\"", "abs.d_min_m=1"], &["[area] grid", "512 MiB"]),
    (&["abs.pmax=1"], &["pmax", "p_max_w"]),
    (&["area.grid=\"thirty\""], &["thirty"]),
    (&["seed=-1"], &["seed"]),
    (&["nosection.key=1"], &["nosection"]),
    (&["abs=1"], &["section"]),
];

#[test]
fn every_bad_config_is_rejected_with_a_message_naming_it() {
    assert!(CASES.len() >= 30);
    for (sets, needles) in CASES {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let err = match Config::from_toml_with_overrides("", &sets) {
            Err(e) => e.to_string(),
            Ok(c) => match c.validate() {
                Err(e) => e.to_string(),
                Ok(_) => panic!("{sets:?} was accepted"),
            },
        };
        assert!(!err.contains('\n'), "{sets:?}: message on several lines: {err}");
        for n in *needles {
            assert!(err.contains(n), "{sets:?}: {err:?} does not contain {n:?}");
        }
    }
}

#[test]
fn bad_alloc_instances_name_the_field() {
    let cases: &[(&str, &str)] = &[
        (r#"{"gain": [[1, 2], [3]], "noise_w": 1, "p_max_w": 1}"#, "gain[1]"),
        (r#"{"gain": [[1, -2]], "noise_w": 1, "p_max_w": 1}"#, "gain[0][1]"),
        (r#"{"gain": [[1, 2]], "noise_w": -1, "p_max_w": 1}"#, "noise_w"),
        (r#"{"gain": [[1, 2]], "noise_w": 1, "p_max_w": 0}"#, "p_max_w"),
        (r#"{"gain": [[]], "noise_w": 1, "p_max_w": 1}"#, "gain[0]"),
        (r#"{"gain": [[1]], "interference_w": [[-1]], "noise_w": 1, "p_max_w": 1}"#, "interference_w[0][0]"),
        (r#"{"gain": [[1, 1]], "interference_w": [[1]], "noise_w": 1, "p_max_w": 1}"#, "interference_w[0]"),
        (r#"{"gain": [[1e308]], "noise_w": 1e-308, "p_max_w": 1}"#, "infinite SINR"),
    ];
    for (json, needle) in cases {
        let inst: Instance = serde_json::from_str(json).unwrap();
        let err = inst.solve().unwrap_err().to_string();
        assert!(err.contains(needle), "{json}: {err}");
    }
}

/// The environment's collision rule (two flying ABSs closer than `d_min_m`)
/// and the planners' and the optimum's (never two flying ABSs in one cell)
/// are one rule on every scenario validation accepts: on grids of several
/// shapes and for collision distances across the accepted range, a pair of
/// cells is closer than d_min exactly when it is one cell.
#[test]
fn collision_distance_means_sharing_a_cell() {
    for (grid, x_max, y_max) in [(30usize, 3000.0, 3000.0), (7, 700.0, 350.0), (5, 123.0, 987.0)] {
        let side = (x_max / grid as f64).min(y_max / grid as f64);
        for frac in [1e-6, 0.05, 0.5, 0.999, 1.0 - 1e-8] {
            let mut c = Config::default();
            c.area.grid = grid;
            c.area.x_max = x_max;
            c.area.y_max = y_max;
            c.abs.start = vec![[0.0, 0.0], [x_max, 0.0]];
            c.abs.end = vec![[x_max, y_max], [0.0, y_max]];
            c.flight.steps = 4 * grid;
            c.users.positions = vec![[x_max / 2.0, y_max / 2.0]];
            c.gbs.position = [x_max / 2.0, y_max / 2.0];
            c.abs.d_min_m = frac * side;
            let sc = c.validate().unwrap_or_else(|e| panic!("{grid} {frac}: {e}"));
            for a in 0..sc.grid().cells() {
                for b in 0..sc.grid().cells() {
                    let collide = sc.grid().distance2_m(a, b) < sc.d_min2_m2();
                    assert_eq!(collide, a == b, "grid {grid}, d_min {}: cells {a}, {b}", c.abs.d_min_m);
                }
            }
        }
        let mut c = Config::default();
        c.area.grid = grid;
        c.area.x_max = x_max;
        c.area.y_max = y_max;
        c.abs.d_min_m = side;
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("[abs] d_min_m") && err.contains("shorter side"), "{err}");
    }
}
