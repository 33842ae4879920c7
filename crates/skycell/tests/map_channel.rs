//! The map channel in a scenario: the mean gains are the paper's free-space
//! loss with eta_LoS or eta_NLoS as the buildings decide.

use skycell::channel::{AlHourani, horizontal_m};
use skycell::config::{ChannelConfig, Config};

fn map_config(file: &str) -> Config {
    let mut c = Config::default();
    c.channel.model = "map".into();
    c.channel.map = format!("tests/data/maps/{file}");
    c.channel.map_pixel_m = 100.0;
    c
}

#[test]
fn an_open_map_gives_every_link_the_los_loss() {
    let sc = map_config("open.npy").validate().unwrap();
    let free = AlHourani::from(&ChannelConfig::default());
    let k = sc.users().len();
    for place in 0..sc.grid().places() {
        for (u, &p) in sc.users().iter().enumerate() {
            let d = horizontal_m(sc.grid().centre(place), p).hypot(100.0);
            let want = 1.0 / (free.fspl(d) * 1.0);
            assert_eq!(sc.abs_gain()[place * k + u], want);
        }
    }
}

#[test]
fn a_block_between_an_abs_and_a_user_costs_the_nlos_excess() {
    // The GBS-roof map has a 60 m block at pixel (15, 15), the square
    // [1500, 1600] x [1500, 1600]; with the GBS moved off it, a user at
    // (1562, 1953) seen from the cell centre (1550, 1050) at 100 m: the
    // segment crosses the block at heights 100 (1 - t), t in the block from
    // (1500 - 1050) / 903 = 0.498 to 0.609, so at 39-50 m: below the roof.
    let mut c = map_config("gbs-roof.npy");
    c.gbs.position = [500.0, 500.0];
    let sc = c.validate().unwrap();
    let k = sc.users().len();
    let user = sc.users().iter().position(|&p| p == [1562.0, 1953.0]).unwrap();
    let place = sc.grid().snap([1550.0, 1050.0]);
    assert_eq!(sc.grid().centre(place), [1550.0, 1050.0]);
    let free = AlHourani::from(&ChannelConfig::default());
    let d = horizontal_m([1550.0, 1050.0], [1562.0, 1953.0]).hypot(100.0);
    assert_eq!(sc.abs_gain()[place * k + user], 1.0 / (free.fspl(d) * 20.0));
    // From the cell centre (1550, 1750), north of the block like the user,
    // the segment never enters y < 1600: line of sight.
    let above = sc.grid().snap([1550.0, 1750.0]);
    let d = horizontal_m([1550.0, 1750.0], [1562.0, 1953.0]).hypot(100.0);
    assert_eq!(sc.abs_gain()[above * k + user], 1.0 / free.fspl(d));
}

/// TR 36.777 Table B-2, UMa-AV at 2 GHz, written out here (not the
/// library's code): LoS 28 + 22 log d3D + 20 log fc; NLoS
/// -17.5 + (46 - 7 log h) log d3D + 20 log(40 pi fc / 3), dB.
fn uma_db(h: f64, d3d: f64, los: bool) -> f64 {
    let fc: f64 = 2.0;
    if los {
        28.0 + 22.0 * d3d.log10() + 20.0 * fc.log10()
    } else {
        -17.5 + (46.0 - 7.0 * h.log10()) * d3d.log10() + 20.0 * (40.0 * std::f64::consts::PI * fc / 3.0).log10()
    }
}

#[test]
fn with_3gpp_losses_the_map_picks_the_models_los_or_nlos_path_loss() {
    let mut c = map_config("gbs-roof.npy");
    c.gbs.position = [500.0, 500.0];
    c.channel.map_losses = skycell::config::MapLosses::Aerial(skycell::channel::Deployment::Uma);
    let sc = c.validate().unwrap();
    let k = sc.users().len();
    let user = sc.users().iter().position(|&p| p == [1562.0, 1953.0]).unwrap();
    let close = |got: f64, want_db: f64| {
        let want = 10f64.powf(-want_db / 10.0);
        assert!((got - want).abs() <= 1e-12 * want, "{got} vs {want}");
    };
    // Blocked by the 60 m block (the excess-loss test above): NLoS.
    let below = sc.grid().snap([1550.0, 1050.0]);
    let d = horizontal_m([1550.0, 1050.0], [1562.0, 1953.0]).hypot(100.0);
    close(sc.abs_gain()[below * k + user], uma_db(100.0, d, false));
    // North of the block: LoS.
    let above = sc.grid().snap([1550.0, 1750.0]);
    let d = horizontal_m([1550.0, 1750.0], [1562.0, 1953.0]).hypot(100.0);
    close(sc.abs_gain()[above * k + user], uma_db(100.0, d, true));
    // The NLoS loss is the larger here, as the report's curves have it.
    assert!(uma_db(100.0, d, false) > uma_db(100.0, d, true));
}

#[test]
fn on_munich_the_march_by_blocks_decides_every_link_as_the_pixel_march() {
    // configs/munich.toml's map: every (place, user) link of the scenario,
    // the GBS's, and 20,000 links from random places in the air to random
    // ground points (users who move go anywhere).
    let mut c = Config::from_toml_str(include_str!("../../../configs/munich.toml")).unwrap();
    c.channel.map = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/munich/munich.npy").into();
    let sc = c.validate().unwrap();
    let channel = sc.channel().map().expect("a map scenario");
    let (map, grid) = (&channel.map, sc.grid());
    let mut links: Vec<([f64; 2], f64, [f64; 2])> = Vec::new();
    for place in 0..grid.places() {
        for &u in sc.users() {
            links.push((grid.centre(place), grid.height_m(place), u));
        }
    }
    let mut seed = 7u64;
    let mut unit = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (x, y) = (c.area.x_max - c.area.x_min, c.area.y_max - c.area.y_min);
    for _ in 0..20_000 {
        let from = [c.area.x_min + unit() * x, c.area.y_min + unit() * y];
        let to = [c.area.x_min + unit() * x, c.area.y_min + unit() * y];
        links.push((from, 30.0 + unit() * 270.0, to));
    }
    let blocked = links.iter().filter(|&&(f, h, t)| !map.sees(f, h, t)).count();
    for &(f, h, t) in &links {
        assert_eq!(channel.sees(f, h, t), map.sees(f, h, t), "{f:?} at {h} m to {t:?}");
    }
    assert!(blocked > links.len() / 10 && blocked < links.len() * 9 / 10, "{blocked} of {} blocked", links.len());
}
