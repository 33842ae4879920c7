//! What the deep learners see: fixed-size vectors of f32 built from an
//! environment's state, the same for training and evaluation.
//!
//! The actor's observation of ABS j (its input, shared by the ABSs):
//! - its place: x and y over the grid's side in [0, 1], and their sines and
//!   cosines at 1, 2, 4 and 8 half periods over the area (a map a small
//!   network can learn: 18 values);
//! - its level over the levels in [0, 1] (0 with one level);
//! - the way to its final place (x, y in the same units, 2 values);
//! - the step t/T and its parity (hovering near users is a move there and
//!   back: the parity says which);
//! - the deadline slack: steps left less the moves to its final place,
//!   over T;
//! - its battery left over the battery (1 without one);
//! - every ABS's place (x, y each, 2J values; a landed ABS at its final
//!   place) and its own index, one-hot (J values);
//! - the users, a coarse density map: the share of the users in each
//!   cell of a [`MAP`] x [`MAP`] split of the area, now (`MAP`^2 values).
//!
//! The centralised critic's state (MAPPO): every ABS's place with its
//! sines and cosines (18J values) and level (J), the step and its parity,
//! every ABS's battery left (J) and the users' map.

use crate::environment::Environment;
use crate::scenario::Scenario;

/// The users' density map is `MAP` x `MAP` over the area.
pub const MAP: usize = 4;

/// The half periods of the place's sines and cosines.
const PERIODS: [f32; 4] = [1.0, 2.0, 4.0, 8.0];

/// The sizes of the inputs for one scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    /// ABSs, J.
    pub abs: usize,
    /// Values of one ABS's observation.
    pub actor: usize,
    /// Values of the centralised state.
    pub critic: usize,
}

/// 2 coordinates and their sines and cosines.
const PLACE: usize = 2 + 2 * 2 * PERIODS.len();

impl Sizes {
    /// The sizes for scenario `sc`.
    pub fn of(sc: &Scenario) -> Self {
        Self::for_abs(sc.num_abs)
    }

    /// The sizes for J ABSs.
    pub fn for_abs(j: usize) -> Self {
        Self { abs: j, actor: PLACE + 1 + 2 + 2 + 1 + 1 + 3 * j + MAP * MAP, critic: j * (PLACE + 2) + 2 + MAP * MAP }
    }
}

/// The state of one environment in the units of the inputs.
struct Now {
    /// Per ABS: its place (a landed ABS at its final place), x, y over the
    /// side, level over the levels, battery left.
    places: Vec<usize>,
    xy: Vec<[f32; 2]>,
    level: Vec<f32>,
    battery: Vec<f32>,
    /// t/T and the parity of t.
    clock: [f32; 2],
    /// The users' map.
    map: [f32; MAP * MAP],
}

fn unit(sc: &Scenario, place: usize) -> [f32; 2] {
    let (x, y) = sc.grid.coords(place);
    let side = (sc.grid.m.max(2) - 1) as f32;
    [x as f32 / side, y as f32 / side]
}

fn now(env: &Environment) -> Now {
    let sc = env.scenario();
    let levels = (sc.grid.levels().max(2) - 1) as f32;
    let places: Vec<usize> =
        (0..sc.num_abs).map(|j| if env.landed()[j] { sc.end[j] } else { env.cells()[j] }).collect();
    let battery = (0..sc.num_abs)
        .map(|j| sc.energy.battery_j.map_or(1.0, |b| ((b - env.spent_j()[j]) / b).clamp(0.0, 1.0) as f32))
        .collect();
    let t = env.t();
    let mut map = [0.0f32; MAP * MAP];
    let users = env.user_positions(t);
    let [x0, x1, y0, y1] = sc.grid.bounds();
    let share = 1.0 / users.len().max(1) as f32;
    for u in users {
        let ix = (((u[0] - x0) / (x1 - x0) * MAP as f64) as usize).min(MAP - 1);
        let iy = (((u[1] - y0) / (y1 - y0) * MAP as f64) as usize).min(MAP - 1);
        map[iy * MAP + ix] += share;
    }
    Now {
        xy: places.iter().map(|&p| unit(sc, p)).collect(),
        level: places.iter().map(|&p| sc.grid.level(p) as f32 / levels).collect(),
        battery,
        clock: [t as f32 / sc.steps as f32, (t % 2) as f32],
        map,
        places,
    }
}

fn place_features(xy: [f32; 2], out: &mut Vec<f32>) {
    out.extend(xy);
    for f in PERIODS {
        out.extend(xy.map(|v| (std::f32::consts::PI * f * v).sin()));
    }
    for f in PERIODS {
        out.extend(xy.map(|v| (std::f32::consts::PI * f * v).cos()));
    }
}

/// Appends every ABS's observation of `env` (J rows of [`Sizes::actor`])
/// to `out`.
pub fn actor(env: &Environment, out: &mut Vec<f32>) {
    let sc = env.scenario();
    let n = now(env);
    let left = (sc.steps - env.t()) as f32;
    for j in 0..sc.num_abs {
        place_features(n.xy[j], out);
        out.push(n.level[j]);
        let end = unit(sc, sc.end[j]);
        out.extend([end[0] - n.xy[j][0], end[1] - n.xy[j][1]]);
        out.extend(n.clock);
        let place = n.places[j];
        let moves = sc.reach(j).map_or_else(|| sc.grid.manhattan(place, sc.end[j]), |r| r.to_end(place));
        out.push((left - moves as f32) / sc.steps as f32);
        out.push(n.battery[j]);
        for xy in &n.xy {
            out.extend(xy);
        }
        out.extend((0..sc.num_abs).map(|k| if k == j { 1.0 } else { 0.0 }));
        out.extend(n.map);
    }
}

/// Appends the centralised state of `env` ([`Sizes::critic`] values) to
/// `out`.
pub fn critic(env: &Environment, out: &mut Vec<f32>) {
    let n = now(env);
    for j in 0..n.xy.len() {
        place_features(n.xy[j], out);
        out.push(n.level[j]);
        out.push(n.battery[j]);
    }
    out.extend(n.clock);
    out.extend(n.map);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inputs_have_their_sizes_and_say_where_the_abss_are() {
        let sc = crate::config::Config::default().validate().unwrap();
        let env = Environment::new(&sc);
        let s = Sizes::of(&sc);
        let (mut a, mut c) = (Vec::new(), Vec::new());
        actor(&env, &mut a);
        critic(&env, &mut c);
        assert_eq!(a.len(), s.abs * s.actor);
        assert_eq!(c.len(), s.critic);
        // The paper's starts: the south-west and south-east corners.
        let (x0, y0) = sc.grid.coords(sc.start[0]);
        assert_eq!(&a[..2], &[x0 as f32 / 29.0, y0 as f32 / 29.0]);
        // The users' map sums to one; the clock starts at 0; ABS 1 is
        // one-hot in its own row.
        let map = &a[s.actor - MAP * MAP..s.actor];
        assert!((map.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert_eq!(a[PLACE + 3..PLACE + 5], [0.0, 0.0]);
        let row1 = &a[s.actor..2 * s.actor];
        let hot = &row1[PLACE + 7 + 2 * s.abs..PLACE + 7 + 3 * s.abs];
        assert_eq!(hot, &[0.0, 1.0]);
        // The slack at t = 0: T less the Manhattan distance, over T.
        let d = sc.grid.manhattan(sc.start[0], sc.end[0]) as f32;
        assert!((a[PLACE + 5] - (sc.steps as f32 - d) / sc.steps as f32).abs() < 1e-6);
    }
}
