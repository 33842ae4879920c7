//! The TR 36.777 aerial models against values computed apart from skycell
//! (tests/data/tr36777_values.py, a second transcription of the report's
//! Tables B-1 to B-3, and its output tr36777_values.csv), plus the
//! models' limits and branch switches.

use skycell::channel::{Aerial, AlHourani, Deployment, PathLoss, to_db};
use skycell::config::{ChannelConfig, Config};

fn model(name: &str) -> Aerial {
    let env = match name {
        "3gpp-uma-av" => Deployment::Uma,
        "3gpp-umi-av" => Deployment::Umi,
        "3gpp-rma-av" => Deployment::Rma,
        other => panic!("unknown model {other}"),
    };
    Aerial::new(env, 2e9)
}

fn close(what: &str, got: f64, want: f64) {
    let rel = (got - want).abs() / want.abs().max(1e-300);
    assert!(rel <= 1e-9 || (got - want).abs() <= 1e-12, "{what}: skycell {got}, reference {want} (rel {rel:e})");
}

#[test]
fn every_value_matches_the_independent_computation() {
    let text = include_str!("data/tr36777_values.csv");
    let mut rows = 0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let m = model(f[0]);
        let v: Vec<f64> = f[1..].iter().map(|x| x.parse().unwrap()).collect();
        let (h, d) = (v[0], v[1]);
        let at = format!("{} h {h} d {d}", f[0]);
        close(&format!("{at} P_LoS"), m.p_los(h, d), v[2]);
        close(&format!("{at} LoS dB"), m.los_db(h, d), v[3]);
        close(&format!("{at} NLoS dB"), m.nlos_db(h, d), v[4]);
        close(&format!("{at} mean dB"), to_db(m.path_loss(h, d)), v[5]);
        close(&format!("{at} sigma LoS"), m.shadow_sigma_db(h, true), v[6]);
        close(&format!("{at} sigma NLoS"), m.shadow_sigma_db(h, false), v[7]);
        rows += 1;
    }
    assert_eq!(rows, 209, "every row of the reference table");
}

#[test]
fn los_is_certain_above_the_height_thresholds_and_within_d1() {
    let (uma, rma, umi) = (model("3gpp-uma-av"), model("3gpp-rma-av"), model("3gpp-umi-av"));
    for d in [0.0, 100.0, 1000.0, 3999.0] {
        assert_eq!(uma.p_los(100.5, d), 1.0, "UMa-AV above 100 m");
        assert_eq!(rma.p_los(40.5, d), 1.0, "RMa-AV above 40 m");
    }
    // Below the thresholds, d1 = max(460 log h - 700, 18) at 60 m: 117.9 m.
    let d1 = (460.0 * 60f64.log10() - 700.0f64).max(18.0);
    assert_eq!(uma.p_los(60.0, d1), 1.0);
    assert!(uma.p_los(60.0, d1 + 1.0) < 1.0);
    // UMi-AV at 25 m: d1 = max(294.05 log 25 - 432.94, 18) = 18 m (the floor).
    assert_eq!(umi.p_los(25.0, 18.0), 1.0);
    assert!(umi.p_los(25.0, 18.5) < 1.0);
}

#[test]
fn the_los_probability_is_continuous_at_d1_and_falls_with_distance() {
    for (m, h) in [(model("3gpp-uma-av"), 50.0), (model("3gpp-umi-av"), 120.0), (model("3gpp-rma-av"), 30.0)] {
        let d1 = (2..40_000).map(|i| i as f64 * 0.5).find(|&d| m.p_los(h, d) < 1.0).unwrap() - 0.5;
        let jump = 1.0 - m.p_los(h, d1 + 1e-9);
        assert!(jump < 1e-9, "{:?} at {h} m: jump {jump} at d1 = {d1}", m.deployment);
        let mut last = 1.0;
        for i in 0..400 {
            let p = m.p_los(h, d1 + 10.0 * i as f64);
            assert!(p <= last && p > 0.0, "{:?}: P_LoS must fall", m.deployment);
            last = p;
        }
    }
}

#[test]
fn nlos_is_never_below_los_where_the_report_takes_the_max() {
    for (m, hs) in [(model("3gpp-umi-av"), [25.0, 100.0, 300.0]), (model("3gpp-rma-av"), [15.0, 100.0, 300.0])] {
        for h in hs {
            for d in [0.0, 10.0, 100.0, 1000.0, 4000.0] {
                assert!(m.nlos_db(h, d) >= m.los_db(h, d));
            }
        }
    }
}

#[test]
fn the_free_space_term_is_forty_pi_over_three() {
    // 20 log10(40 pi fc / 3) with fc in GHz is free space at 1 m with
    // c = 3e8 m/s: 20 log10(4 pi / lambda), 38.46 dB at 2 GHz.
    let rma = model("3gpp-rma-av");
    // RMa-AV LoS at 300 m: slope max(23.9 - 1.8 log 300, 20) = 20, so the
    // path loss is free space exactly: 20 log10(4 pi f d / c).
    let d3 = 500f64.hypot(300.0);
    let free = 20.0 * (4.0 * std::f64::consts::PI * 2e9 * d3 / 3e8).log10();
    assert!((rma.los_db(300.0, 500.0) - free).abs() < 1e-9);
}

/// Each `[channel] model` name builds the model the report means: the
/// scenario's gain table is that model's mean gain, computed here apart.
#[test]
fn the_config_chooses_the_model() {
    let uma = |e| Box::new(Aerial::new(e, 2e9)) as Box<dyn PathLoss>;
    for (name, want) in [
        ("al-hourani", Box::new(AlHourani::from(&ChannelConfig::default())) as Box<dyn PathLoss>),
        ("3gpp-uma-av", uma(Deployment::Uma)),
        ("3gpp-umi-av", uma(Deployment::Umi)),
        ("3gpp-rma-av", uma(Deployment::Rma)),
    ] {
        let mut c = Config::from_toml_str(&format!("[channel]\nmodel = \"{name}\"\n")).unwrap();
        c.abs.altitudes_m = vec![35.0];
        c.gbs.height_m = 25.0;
        let sc = c.validate().unwrap();
        assert_eq!(c.channel.model, name);
        let k = sc.users().len();
        for place in [0, 17, sc.grid().places() - 1] {
            let (at, h) = (sc.grid().centre(place), sc.grid().height_m(place));
            for (u, &p) in sc.users().iter().enumerate() {
                let d = (at[0] - p[0]).hypot(at[1] - p[1]);
                assert_eq!(sc.abs_gain()[place * k + u], 1.0 / want.path_loss(h, d), "{name} place {place} user {u}");
            }
        }
        let heights = sc.channel().heights_m();
        assert_eq!(heights, want.heights_m(), "{name}");
    }
    let e = Config::from_toml_str("[channel]\nmodel = \"3gpp-uma\"\n").unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[channel] model") && e.contains("\"3gpp-uma\"") && e.contains("\"3gpp-uma-av\""), "{e}");
}

/// With shadowing, the scenario's gains are one draw per (place, user):
/// repeatable from `shadow_seed`, another seed gives others, and each drawn
/// path loss is the link's LoS or NLoS loss shifted by a finite number of dB.
#[test]
fn a_shadowed_scenario_is_one_repeatable_draw() {
    let cfg = |seed: u64| {
        let mut c = Config::default();
        c.channel.model = "3gpp-uma-av".into();
        c.channel.shadowing = true;
        c.channel.shadow_seed = seed;
        c.validate().unwrap()
    };
    let (a, b, other) = (cfg(5), cfg(5), cfg(6));
    assert_eq!(a.abs_gain(), b.abs_gain());
    assert_eq!(a.gbs_gain(), b.gbs_gain());
    assert_ne!(a.abs_gain(), other.abs_gain());
    let mean = {
        let mut c = Config::default();
        c.channel.model = "3gpp-uma-av".into();
        c.validate().unwrap()
    };
    let k = a.users().len();
    let (mut above, mut n) = (0usize, 0usize);
    for (i, (&g, &g0)) in a.abs_gain().iter().zip(mean.abs_gain()).enumerate() {
        let shift_db = to_db(g0 / g);
        assert!(shift_db.is_finite(), "place {} user {}", i / k, i % k);
        above += usize::from(shift_db > 0.0);
        n += 1;
    }
    // The mean path loss averages in linear terms, so it sits above most
    // drawn LoS links; both signs occur.
    assert!(above > 0 && above < n, "{above} of {n} drawn links lose more than the mean");
}
