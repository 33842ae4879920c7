//! Replays: one evaluation flight recorded step by step (cells, powers,
//! served users, SINRs, rates, rewards) for `replay.json`, the
//! self-contained `replay.html` and the animated `flight.gif`.
//!
//! A replay of flight f flies the policy with evaluation flight f's random
//! streams, so its average sum-rate is the one [`crate::training::fly`]
//! reports for that flight.
//!
//! Schema of `replay.json` (version [`SCHEMA`]): `area` (x_min, x_max,
//! y_min, y_max, grid, cell_m), `users` ([x, y] m), `user_abs` (serving ABS
//! of each user), `gbs` ([x, y] or null), `starts`/`ends` ([x, y] per ABS),
//! `subchannels`, `steps` (T), `flight` (the evaluation flight's index), and
//! `runs`: one per method, each with `method`, `avg_sum_rate` and `frames`:
//! one per step t = 0 (the start, nothing served) ..= the last step, each
//! with `step`, `pos` ([x, y] m per ABS), `landed`, `collided`, `rate` (F1
//! per ABS, bit/s/Hz), `reward` (per ABS), `sum_rate`, `power_w` (ABS x N),
//! `served` (ABS x N: user index or null), `sinr_db` (ABS x N, null where
//! unused), `user_rate` (bit/s/Hz per user) and `user_sinr_db` (the best
//! SINR of each served user, null if unserved); with users who move also
//! `users` (each user's [x, y] m after the step; `users` at the top is t =
//! 0), and with `[users] association = "nearest"` `user_abs` (each user's
//! ABS in the step).

use crate::report::figures::FigureError;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

use crate::allocation::NO_USER;
use crate::environment::Environment;
use crate::policy::Policy;
use crate::scenario::Scenario;

/// The version of `replay.json`'s schema.
pub const SCHEMA: u32 = 1;

/// The area and grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Area {
    /// West edge, m.
    pub x_min: f64,
    /// East edge, m.
    pub x_max: f64,
    /// South edge, m.
    pub y_min: f64,
    /// North edge, m.
    pub y_max: f64,
    /// Cells per side.
    pub grid: usize,
    /// Cell side, m (x).
    pub cell_m: f64,
}

/// One step of one method's flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Steps done (0: the start).
    pub step: usize,
    /// Position of each ABS (its cell centre), m.
    pub pos: Vec<[f64; 2]>,
    /// Landed (in this step or before).
    pub landed: Vec<bool>,
    /// Collided in this step (F3).
    pub collided: Vec<bool>,
    /// F1 of each ABS, bit/s/Hz.
    pub rate: Vec<f64>,
    /// Reward of each ABS.
    pub reward: Vec<f64>,
    /// Sum over ABSs of F1.
    pub sum_rate: f64,
    /// Power of each ABS on each sub-channel, W.
    pub power_w: Vec<Vec<f64>>,
    /// The user each sub-channel serves.
    pub served: Vec<Vec<Option<usize>>>,
    /// SINR of each served sub-channel, dB.
    pub sinr_db: Vec<Vec<Option<f64>>>,
    /// Achieved rate of each user, bit/s/Hz.
    pub user_rate: Vec<f64>,
    /// The best SINR of each user over the sub-channels serving it, dB.
    pub user_sinr_db: Vec<Option<f64>>,
    /// Users who move: each user's position after the step, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub users: Option<Vec<[f64; 2]>>,
    /// Association "nearest": each user's serving ABS in the step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub user_abs: Option<Vec<usize>>,
    /// With several altitude levels: each ABS's height after the step, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<Vec<f64>>,
    /// With a battery: the energy each ABS has left after the step, J.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_j: Option<Vec<f64>>,
}

/// One method's flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// The method's name.
    pub method: String,
    /// (1/T) sum_t sum_j F1, bit/s/Hz.
    pub avg_sum_rate: f64,
    /// Steps 0..=last.
    pub frames: Vec<Frame>,
}

/// A replay: the scenario's geometry and one or more methods' flights on
/// the same fading draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Replay {
    /// [`SCHEMA`].
    pub schema: u32,
    /// The area.
    pub area: Area,
    /// User positions, m.
    pub users: Vec<[f64; 2]>,
    /// Serving ABS of each user.
    pub user_abs: Vec<usize>,
    /// GBS position, m.
    pub gbs: Option<[f64; 2]>,
    /// Start of each ABS, m.
    pub starts: Vec<[f64; 2]>,
    /// Final position of each ABS, m.
    pub ends: Vec<[f64; 2]>,
    /// Sub-channels N.
    pub subchannels: usize,
    /// The window T.
    pub steps: usize,
    /// The evaluation flight replayed.
    pub flight: u64,
    /// `[abs] battery_j`, J (the gauge's full scale), with a battery.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_j: Option<f64>,
    /// One flight per method.
    pub runs: Vec<Run>,
}

impl Replay {
    /// The geometry of `sc`, no runs yet.
    pub fn new(sc: &Scenario, flight: u64) -> Self {
        let a = &sc.config.area;
        let mut user_abs = vec![0; sc.users.len()];
        for (j, mine) in sc.users_of.iter().enumerate() {
            for &k in mine {
                user_abs[k] = j;
            }
        }
        Self {
            schema: SCHEMA,
            area: Area {
                x_min: a.x_min,
                x_max: a.x_max,
                y_min: a.y_min,
                y_max: a.y_max,
                grid: a.grid,
                cell_m: sc.grid.dx,
            },
            users: sc.users.clone(),
            user_abs,
            gbs: sc.gbs.as_ref().map(|g| g.position),
            starts: sc.start.iter().map(|&c| sc.grid.centre(c)).collect(),
            ends: sc.end.iter().map(|&c| sc.grid.centre(c)).collect(),
            subchannels: sc.subchannels,
            steps: sc.steps,
            flight,
            battery_j: sc.energy.battery_j,
            runs: Vec::new(),
        }
    }
}

fn db(x: f64) -> f64 {
    10.0 * x.log10()
}

/// The frame of the environment's last step.
fn frame(env: &Environment, rate: &[f64], reward: &[f64], collided: &[bool]) -> Frame {
    let sc = env.scenario();
    let n = sc.subchannels;
    let mut user_rate = vec![0.0; sc.users.len()];
    let mut user_sinr = vec![f64::NEG_INFINITY; sc.users.len()];
    let mut served = Vec::new();
    let mut sinr_db = Vec::new();
    let mut power_w = Vec::new();
    for j in 0..sc.num_abs {
        let sinrs = env.sinrs(j);
        let row = &env.served_users()[j * n..(j + 1) * n];
        let p = &env.powers()[j * n..(j + 1) * n];
        let mut srv = Vec::with_capacity(n);
        let mut sdb = Vec::with_capacity(n);
        for ch in 0..n {
            let live = sinrs[ch] > 0.0 && row[ch] != NO_USER;
            let k = live.then_some(row[ch] as usize);
            srv.push(k);
            sdb.push(live.then(|| db(sinrs[ch])));
            if let Some(k) = k {
                user_rate[k] += (1.0 + sinrs[ch]).log2();
                user_sinr[k] = user_sinr[k].max(db(sinrs[ch]));
            }
        }
        let landed = env.landed()[j];
        power_w.push(if landed { vec![0.0; n] } else { p.to_vec() });
        served.push(srv);
        sinr_db.push(sdb);
    }
    Frame {
        step: env.t(),
        pos: env.cells().iter().map(|&c| sc.grid.centre(c)).collect(),
        landed: env.landed().to_vec(),
        collided: collided.to_vec(),
        rate: rate.to_vec(),
        reward: reward.to_vec(),
        sum_rate: rate.iter().sum(),
        power_w,
        served,
        sinr_db,
        user_rate,
        user_sinr_db: user_sinr.iter().map(|&s| s.is_finite().then_some(s)).collect(),
        users: env.user_paths().map(|_| env.user_positions(env.t()).to_vec()),
        user_abs: sc.nearest_each_step.then(|| {
            let mut owner = vec![0; sc.users.len()];
            for j in 0..sc.num_abs {
                env.users_of(j).iter().for_each(|&k| owner[k] = j);
            }
            owner
        }),
        height_m: (sc.grid.levels() > 1).then(|| env.cells().iter().map(|&c| sc.grid.height_m(c)).collect()),
        battery_j: sc.energy.battery_j.map(|b| env.spent_j().iter().map(|&e| b - e).collect()),
    }
}

/// Flies `policy` on evaluation flight `f`'s random streams (those of
/// [`crate::training::fly`]) and records every step.
pub fn record(sc: &Arc<Scenario>, method: &str, policy: &dyn Policy, f: u64) -> Run {
    let j_abs = sc.num_abs;
    let mut frames = Vec::with_capacity(sc.steps + 1);
    let mut total = 0.0;
    crate::training::fly_watched(sc, policy, f, |env, out| match out {
        None => frames.push(frame(env, &vec![0.0; j_abs], &vec![0.0; j_abs], &vec![false; j_abs])),
        Some(out) => {
            // In fly's order: ABS by ABS, step by step (the same bits).
            for j in 0..j_abs {
                if out.acted[j] {
                    total += out.rate[j];
                }
            }
            frames.push(frame(env, &out.rate, &out.reward, &out.collided));
        }
    });
    // The same rounding as training::fly: total x (1 / T).
    Run { method: method.into(), avg_sum_rate: total * (1.0 / sc.steps as f64), frames }
}

/// `replay.html`: one self-contained page (data, script and styles inline;
/// no network) that plays `replay` back.
pub fn html(replay: &Replay) -> String {
    let json = serde_json::to_string(replay).expect("a replay serialises");
    // Inside a <script> element only "</" could end it early.
    let json = json.replace("</", "<\\/");
    include_str!("replay.html").replace("/*REPLAY_DATA*/null", &json)
}

/// Palette entries kept exact: each ABS colour and its users' 55% tint.
const EXACT: usize = 20;
/// Greys after the exact colours and the 6 x 6 x 6 cube.
const GREYS: usize = 256 - 1 - EXACT - 216;

/// The exact colours: ABS j's colour, then its tint over white.
fn exact_colours() -> [[u8; 3]; EXACT] {
    let mut out = [[0u8; 3]; EXACT];
    for j in 0..EXACT / 2 {
        let c = crate::report::figures::colour(j);
        let tint = |v: u8| (0.55 * f64::from(v) + 0.45 * 255.0).round() as u8;
        out[j] = [c.0, c.1, c.2];
        out[EXACT / 2 + j] = [tint(c.0), tint(c.1), tint(c.2)];
    }
    out
}

/// Grey i of the ramp: evenly between the cube's greys' extremes.
fn ramp(i: usize) -> u8 {
    (12.0 + i as f64 * 231.0 / (GREYS - 1) as f64).round() as u8
}

/// The GIF palette: the exact colours, a 6 x 6 x 6 colour cube, a grey ramp;
/// index 255 is transparent (a pixel the frame does not change).
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for c in exact_colours() {
        p.extend_from_slice(&c);
    }
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend_from_slice(&[r * 51, g * 51, b * 51]);
            }
        }
    }
    for i in 0..GREYS {
        let v = ramp(i);
        p.extend_from_slice(&[v, v, v]);
    }
    p.extend_from_slice(&[255, 0, 255]);
    p
}

/// The palette index of an RGB pixel: an exact colour if it is one (within
/// 2 per channel), else the nearer of its cube colour and (for greys) the
/// ramp.
fn index_of(px: &[u8], exact: &[[u8; 3]; EXACT]) -> u8 {
    if let Some(i) = exact.iter().position(|c| (0..3).all(|k| (c[k] as i32 - px[k] as i32).abs() <= 2)) {
        return i as u8;
    }
    let (r, g, b) = (px[0] as i32, px[1] as i32, px[2] as i32);
    let q = |c: i32| ((c + 25) / 51) as u8;
    let cube = (EXACT as u8) + q(r) * 36 + q(g) * 6 + q(b);
    let spread = r.max(g).max(b) - r.min(g).min(b);
    if spread > 6 {
        return cube;
    }
    let v = (r + g + b) / 3;
    let i = (((v - 12) as f64) * (GREYS - 1) as f64 / 231.0).round().clamp(0.0, (GREYS - 1) as f64) as usize;
    let cube_grey = (q(v) as i32) * 51;
    if (ramp(i) as i32 - v).abs() < (cube_grey - v).abs() { (EXACT + 216 + i) as u8 } else { (EXACT as u8) + q(v) * 43 }
}

/// `flight.gif`: run `r`'s flight, one frame per step (trails so far, each
/// ABS, the step and its sum-rate), `side` pixels square, `delay_cs`
/// hundredths of a second per frame (the last held 2 s). Frames after the
/// first store only the rectangle that changed, unchanged pixels
/// transparent, so the file stays small.
pub fn gif(sc: &Scenario, r: &Run, side: u32, delay_cs: u16) -> Result<Vec<u8>, FigureError> {
    let e = |e: gif::EncodingError| FigureError::Encode(e.to_string());
    let mut out = Vec::new();
    {
        let pal = palette();
        let exact = exact_colours();
        let mut enc = gif::Encoder::new(&mut out, side as u16, side as u16, &pal).map_err(e)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(e)?;
        let mut prev: Option<Vec<u8>> = None;
        let j_abs = r.frames.first().map_or(0, |f| f.pos.len());
        for (i, f) in r.frames.iter().enumerate() {
            let paths: Vec<Vec<[f64; 2]>> =
                (0..j_abs).map(|j| r.frames[..=i].iter().map(|fr| fr.pos[j]).collect()).collect();
            let panel = caption(&r.method, f.step, f.sum_rate);
            let users = match (f.users.as_deref(), f.user_abs.as_deref()) {
                (None, None) => None,
                (pos, owner) => Some(crate::report::figures::UsersAt { pos: pos.unwrap_or(&sc.users), owner }),
            };
            let rgb = crate::report::figures::flight_frame_rgb_with(
                sc,
                &crate::report::figures::PathSet { title: panel, paths },
                &f.pos,
                users,
                side,
            )?;
            let idx: Vec<u8> = rgb.chunks_exact(3).map(|px| index_of(px, &exact)).collect();
            let mut frame = match &prev {
                None => gif::Frame {
                    width: side as u16,
                    height: side as u16,
                    buffer: idx.clone().into(),
                    ..Default::default()
                },
                Some(p) => changed_rect(p, &idx, side as usize),
            };
            frame.delay = if i + 1 == r.frames.len() { 200 } else { delay_cs };
            frame.dispose = gif::DisposalMethod::Keep;
            if prev.is_some() {
                frame.transparent = Some(255);
            }
            enc.write_frame(&frame).map_err(e)?;
            prev = Some(idx);
        }
    }
    Ok(out)
}

/// The caption of an animation frame (the GIF's and the Python
/// environments' `render()`).
pub fn caption(method: &str, step: usize, sum_rate: f64) -> String {
    format!("{method}: step {step}, sum-rate {sum_rate:.2} bit/s/Hz")
}

/// The smallest rectangle holding every pixel of `now` that differs from
/// `prev` (one pixel if none), unchanged pixels transparent (255).
fn changed_rect(prev: &[u8], now: &[u8], side: usize) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (side, side, 0, 0);
    for y in 0..side {
        for x in 0..side {
            if prev[y * side + x] != now[y * side + x] {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let mut buf = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = y * side + x;
            buf.push(if prev[i] == now[i] { 255 } else { now[i] });
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
        buffer: buf.into(),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::policy::Direct;

    #[test]
    fn a_replay_is_the_evaluation_flight() {
        let sc = Config::default().validate().unwrap();
        let policy = Direct { grid: &sc.grid, end: &sc.end };
        for f in [0, 3] {
            let run = record(&sc, "direct", &policy, f);
            let flight = crate::training::fly(&sc, &policy, f);
            assert_eq!(run.avg_sum_rate, flight.avg_sum_rate);
            assert_eq!(run.frames.len(), flight.steps + 1);
            for (j, path) in flight.path.iter().enumerate() {
                let pos: Vec<[f64; 2]> = run.frames.iter().take(path.len()).map(|fr| fr.pos[j]).collect();
                let want: Vec<[f64; 2]> = path.iter().map(|&c| sc.grid.centre(c)).collect();
                assert_eq!(pos, want);
            }
            // Each frame's users' rates add up to its sum-rate; powers stay
            // within the budget; the start frame serves nobody.
            for fr in &run.frames {
                let users: f64 = fr.user_rate.iter().sum();
                assert!((users - fr.sum_rate).abs() <= 1e-9 * fr.sum_rate.max(1.0));
                for p in &fr.power_w {
                    assert!(p.iter().sum::<f64>() <= sc.p_max_w * (1.0 + 1e-9));
                }
            }
            assert!(run.frames[0].served.iter().flatten().all(Option::is_none));
            // Static users: no per-frame positions; one level and no
            // battery: no heights, no gauge.
            assert!(run.frames.iter().all(|fr| fr.users.is_none() && fr.user_abs.is_none()));
            assert!(run.frames.iter().all(|fr| fr.height_m.is_none() && fr.battery_j.is_none()));
        }
    }

    #[test]
    fn a_3d_replay_on_a_battery_carries_the_heights_and_the_energy_left() {
        let mut c = Config::default();
        c.abs.altitudes_m = vec![50.0, 100.0, 200.0];
        c.abs.start_height_m = vec![200.0, 50.0];
        c.abs.end_height_m = vec![100.0, 100.0];
        c.abs.battery_j = 110_000.0;
        let sc = c.validate().unwrap();
        let policy = Direct { grid: &sc.grid, end: &sc.end };
        let run = record(&sc, "direct", &policy, 1);
        let flight = crate::training::fly(&sc, &policy, 1);
        let mut replay = Replay::new(&sc, 1);
        assert_eq!(replay.battery_j, Some(110_000.0));
        for (j, path) in flight.path.iter().enumerate() {
            // The energy left after each step: the battery less every move
            // of the path so far (each move's energy from its action).
            let mut left = 110_000.0;
            for (t, fr) in run.frames.iter().enumerate().take(path.len()) {
                if t > 0 {
                    let a = sc.grid.action_between(path[t - 1], path[t]).unwrap();
                    left -= sc.energy.of_move(&sc.grid, path[t - 1], a);
                }
                assert_eq!(fr.height_m.as_ref().unwrap()[j], sc.grid.height_m(path[t]));
                let got = fr.battery_j.as_ref().unwrap()[j];
                assert!((got - left).abs() <= 1e-9 * left, "ABS {j}, step {t}: {got} vs {left}");
            }
            assert!(left > 0.0, "the battery mask lands every flight");
        }
        assert_eq!(run.frames[0].height_m.as_deref(), Some(&[200.0, 50.0][..]));
        replay.runs.push(run);
        assert!(html(&replay).contains("battery left"));
    }

    #[test]
    fn a_replay_of_moving_users_carries_their_positions_and_association() {
        let mut c = Config::default();
        c.users.mobility = "random-waypoint".into();
        c.users.association = crate::config::Association::Rule(crate::config::AssociationRule::Nearest);
        let sc = c.validate().unwrap();
        let policy = Direct { grid: &sc.grid, end: &sc.end };
        let run = record(&sc, "direct", &policy, 2);
        assert_eq!(run.avg_sum_rate, crate::training::fly(&sc, &policy, 2).avg_sum_rate);
        let mut env = Environment::new(&sc);
        env.begin_flight(crate::mobility::FlightOf::Eval(2));
        for fr in &run.frames {
            assert_eq!(fr.users.as_deref(), Some(env.user_positions(fr.step)));
            let owner = fr.user_abs.as_ref().unwrap();
            assert_eq!(owner.len(), sc.users.len());
        }
        assert_eq!(run.frames[0].users.as_deref(), Some(&sc.users[..]), "t = 0: the layout");
        assert_ne!(run.frames[0].users, run.frames[50].users, "they moved");
        let gif = gif(&sc, &run, 200, 8).unwrap();
        assert_eq!(&gif[..6], b"GIF89a");
    }

    #[test]
    fn the_palette_keeps_white_black_and_the_abs_colours_close() {
        let pal = palette();
        let exact = exact_colours();
        assert_eq!(pal.len(), 256 * 3);
        let cases =
            [([255u8, 255, 255], 0), ([0, 0, 0], 0), ([31, 119, 180], 0), ([214, 39, 40], 0), ([128, 128, 128], 4)];
        for (rgb, tol) in cases.into_iter().chain([([100, 200, 50], 25)]) {
            let i = index_of(&rgb, &exact) as usize;
            assert_ne!(i, 255);
            for c in 0..3 {
                assert!(
                    (pal[i * 3 + c] as i32 - rgb[c] as i32).abs() <= tol,
                    "{rgb:?} -> {:?}",
                    &pal[i * 3..i * 3 + 3]
                );
            }
        }
    }

    #[test]
    fn the_gif_has_a_frame_per_step_and_decodes() {
        let mut c = Config::default();
        c.area.grid = 10;
        c.flight.steps = 24;
        c.abs.start = vec![[50.0, 50.0], [2950.0, 50.0]];
        c.abs.end = vec![[2950.0, 2950.0], [50.0, 2950.0]];
        let sc = c.validate().unwrap();
        let run = record(&sc, "direct", &Direct { grid: &sc.grid, end: &sc.end }, 0);
        let bytes = gif(&sc, &run, 200, 10).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut d = opts.read_info(&bytes[..]).unwrap();
        assert_eq!((d.width(), d.height()), (200, 200));
        let mut frames = 0;
        while let Some(f) = d.read_next_frame().unwrap() {
            assert!(f.width <= 200 && f.height <= 200);
            frames += 1;
        }
        assert_eq!(frames, run.frames.len());
    }

    #[test]
    fn the_page_inlines_its_data_and_loads_nothing() {
        let sc = Config::default().validate().unwrap();
        let mut r = Replay::new(&sc, 0);
        r.runs.push(record(&sc, "direct", &Direct { grid: &sc.grid, end: &sc.end }, 0));
        let page = html(&r);
        assert!(!page.contains("/*REPLAY_DATA*/"));
        assert!(page.contains("\"schema\":1"));
        for remote in ["http://", "https://", "src=\"//", "<link"] {
            assert!(!page.contains(remote), "the page references {remote}");
        }
    }
}
