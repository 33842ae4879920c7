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
        pos: (0..sc.num_abs).map(|j| env.position(j)).map(|p| [p[0], p[1]]).collect(),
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
        height_m: (sc.grid.levels() > 1).then(|| (0..sc.num_abs).map(|j| env.position(j)[2]).collect()),
        battery_j: sc.energy.battery_j.map(|b| env.spent_j().iter().map(|&e| b - e).collect()),
    }
}

/// Flies `policy` on evaluation flight `f`'s random streams (those of
/// [`crate::training::fly`]) and records every step.
pub fn record(sc: &Arc<Scenario>, method: &str, policy: &dyn Policy, f: u64) -> Run {
    recorded(sc, method, |watch| drop(crate::training::fly_watched(sc, policy, f, watch)))
}

/// [`record`] of a flight off the grid, its positions `tr` (checked),
/// flown by [`crate::training::fly_along`].
pub fn record_along(sc: &Arc<Scenario>, method: &str, tr: &crate::trajectory::Trajectory, f: u64) -> Run {
    recorded(sc, method, |watch| drop(crate::training::fly_along_watched(sc, tr, f, watch)))
}

/// The frames of the flight `fly` makes, calling its watcher before the
/// first step and after every step.
fn recorded(
    sc: &Arc<Scenario>,
    method: &str,
    fly: impl FnOnce(&mut dyn FnMut(&Environment, Option<&crate::environment::StepOutcome>)),
) -> Run {
    let j_abs = sc.num_abs;
    let mut frames = Vec::with_capacity(sc.steps + 1);
    let mut total = 0.0;
    fly(&mut |env, out| match out {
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

/// The caption of an animation frame (the GIF's and the Python
/// environments' `render()`).
pub fn caption(method: &str, step: usize, sum_rate: f64) -> String {
    format!("{method}: step {step}, sum-rate {sum_rate:.2} bit/s/Hz")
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
