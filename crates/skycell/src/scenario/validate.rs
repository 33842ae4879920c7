//! `Config::validate`: every key checked once, one function per config
//! section, then the scenario built. Each error names the key, the value and
//! the rule.

use std::sync::Arc;

use super::layout::draw_users;
use super::{Gbs, MAX_ABS, MAX_GAIN_TABLE, MAX_GRID, MAX_LEVELS, MAX_SUBCHANNELS, Reach, Scenario};
use crate::allocation::Solver;
use crate::channel::{Channel, MODELS, dbm_to_w};
use crate::config::check::{finite, fmt_pos, in_range, in_unit, non_negative, positive};
use crate::config::{Arrival, Association, AssociationRule, Config, Layout, Schedule};
use crate::energy::{EnergyModel, FlightEnergy};
use crate::error::ConfigError;
use crate::geometry::Grid;
use crate::mobility::{MODELS as MOBILITY, Motion, Moving, nearest_flying};

/// Whether `p` lies inside the area (edges included).
fn inside(c: &Config, p: [f64; 2]) -> bool {
    let a = &c.area;
    p[0].is_finite() && p[1].is_finite() && p[0] >= a.x_min && p[0] <= a.x_max && p[1] >= a.y_min && p[1] <= a.y_max
}

/// `[area]`: the grid.
fn area(c: &Config) -> Result<Grid, ConfigError> {
    let a = &c.area;
    for (k, v) in
        [("[area] x_min", a.x_min), ("[area] x_max", a.x_max), ("[area] y_min", a.y_min), ("[area] y_max", a.y_max)]
    {
        finite(k, v)?;
    }
    if a.x_max <= a.x_min {
        return Err(ConfigError::invalid("[area] x_max", a.x_max, format!("must be > `[area] x_min` = {}", a.x_min)));
    }
    if a.y_max <= a.y_min {
        return Err(ConfigError::invalid("[area] y_max", a.y_max, format!("must be > `[area] y_min` = {}", a.y_min)));
    }
    if a.grid < 2 || a.grid > MAX_GRID {
        return Err(ConfigError::invalid("[area] grid", a.grid, format!("must be in 2..={MAX_GRID}")));
    }
    for (k, v, limit) in [
        ("[area] origin_lat_deg", a.origin_lat_deg, 90.0),
        ("[area] origin_lon_deg", a.origin_lon_deg, 180.0),
        ("[area] rotation_deg", a.rotation_deg, 360.0),
    ] {
        if v.is_nan() || v.abs() > limit {
            return Err(ConfigError::invalid(k, v, format!("must be in [-{limit}, {limit}]")));
        }
    }
    let grid = Grid::new(a.grid, a.x_min, a.x_max, a.y_min, a.y_max).with_levels(levels(&c.abs.altitudes_m)?);
    Ok(match speeds(&c.abs.speeds_mps, c.abs.speed_mps, a.grid)? {
        Some(k) => grid.with_speeds(k),
        None => grid,
    })
}

/// The fastest speed `[abs] speeds_mps` takes, m/s: the rotary-wing model
/// (Zeng, Xu and Zhang 2019, eq. (12)) describes forward flight at advance
/// ratios V / U_tip well below one; 50 m/s is 0.42 at its 120 m/s tip speed,
/// and above what the multirotors it models fly.
pub const MAX_SPEED_MPS: f64 = 50.0;

/// `[abs] speeds_mps` as cells per step (`None`: empty, the one speed):
/// ascending, finite, in [0, MAX_SPEED_MPS], each a whole multiple k of
/// `speed_mps` with k below the grid's side M (a move of M cells leaves the
/// grid from every cell), at least one and at most
/// [`crate::geometry::MAX_MOVING_SPEEDS`] moving.
pub(crate) fn speeds(list: &[f64], speed_mps: f64, m: usize) -> Result<Option<Vec<u32>>, ConfigError> {
    if list.is_empty() {
        return Ok(None);
    }
    positive("[abs] speed_mps", speed_mps)?;
    let mut cells = Vec::with_capacity(list.len());
    for (i, &v) in list.iter().enumerate() {
        let key = format!("[abs] speeds_mps[{i}]");
        in_range(&key, v, 0.0, MAX_SPEED_MPS, "m/s")?;
        if i > 0 && v <= list[i - 1] {
            return Err(ConfigError::invalid(key, v, format!("must be > the speed before it ({})", list[i - 1])));
        }
        let k = (v / speed_mps).round();
        if (v - k * speed_mps).abs() > 1e-9 * speed_mps.max(v) {
            return Err(ConfigError::invalid(
                key,
                v,
                format!(
                    "must be a whole multiple of `[abs] speed_mps` = {speed_mps} m/s (a move covers whole cells in a step)"
                ),
            ));
        }
        if k as usize >= m {
            return Err(ConfigError::invalid(
                key,
                v,
                format!(
                    "covers {k} cells a step; a move of `[area] grid` = {m} cells or more jumps over the grid's edge"
                ),
            ));
        }
        cells.push(k as u32);
    }
    let moving = cells.iter().filter(|&&k| k > 0).count();
    if moving == 0 || moving > crate::geometry::MAX_MOVING_SPEEDS {
        return Err(ConfigError::invalid(
            "[abs] speeds_mps",
            format!("{list:?}"),
            format!("needs 1..={} moving speeds (above 0)", crate::geometry::MAX_MOVING_SPEEDS),
        ));
    }
    Ok(Some(cells))
}

/// `[abs] altitudes_m`: at least one level, each in [1, 1e5] m, strictly
/// ascending.
fn levels(h: &[f64]) -> Result<Vec<f64>, ConfigError> {
    if h.is_empty() {
        return Err(ConfigError::invalid("[abs] altitudes_m", "[]", "needs at least one level"));
    }
    if h.len() > MAX_LEVELS {
        return Err(ConfigError::invalid(
            "[abs] altitudes_m",
            format!("{} levels", h.len()),
            format!("at most {MAX_LEVELS} levels"),
        ));
    }
    for (l, &x) in h.iter().enumerate() {
        in_range(&format!("[abs] altitudes_m[{l}]"), x, 1.0, 1e5, "m")?;
        if l > 0 && x <= h[l - 1] {
            return Err(ConfigError::invalid(
                format!("[abs] altitudes_m[{l}]"),
                x,
                format!("must be > the level below it ({} m): levels are strictly ascending", h[l - 1]),
            ));
        }
    }
    Ok(h.to_vec())
}

/// `[energy] model`: the energy model it names (its keys checked by its
/// entry; a key only another model reads keeps its default), built.
fn energy(c: &Config) -> Result<Arc<dyn EnergyModel>, ConfigError> {
    let entry = crate::energy::MODELS.chosen("model", &c.energy.model)?;
    crate::registry::foreign_keys::<crate::energy::Models, _>("energy", "model", &c.energy, entry)?;
    entry.build(c)
}

/// `[abs] climb_mps` against the level gaps, and `[abs] battery_j`: enough
/// for a landing flight of every ABS.
fn flight_energy(
    c: &Config,
    grid: &Grid,
    places: &Places,
    step_s: f64,
    p: &dyn EnergyModel,
) -> Result<FlightEnergy, ConfigError> {
    let b = &c.abs;
    positive("[abs] climb_mps", b.climb_mps)?;
    for l in 1..grid.levels() {
        let gap = grid.heights_m[l] - grid.heights_m[l - 1];
        if gap > b.climb_mps * step_s * (1.0 + 1e-12) {
            return Err(ConfigError::invalid(
                format!("[abs] altitudes_m[{l}]"),
                grid.heights_m[l],
                format!(
                    "is {gap} m above the level below; a move up climbs at most `[abs] climb_mps` x step = {} m",
                    b.climb_mps * step_s
                ),
            ));
        }
    }
    non_negative("[abs] battery_j", b.battery_j)?;
    let energy = FlightEnergy::new(p, grid, b.speed_mps, step_s, b.battery_j);
    if let Some(battery) = energy.battery_j.filter(|_| grid.unit_moves()) {
        for j in 0..places.start.len() {
            let need = energy.to_land(grid, places.start[j], places.end[j]);
            if !energy.holds(need) {
                return Err(ConfigError::invalid(
                    "[abs] battery_j",
                    battery,
                    format!("is less than the {need:.1} J the shortest flight of ABS {j} to its end takes"),
                ));
            }
        }
    }
    Ok(energy)
}

/// `[abs] d_min_m`: in (0, the cell's shorter side). ABSs fly between cell
/// centres, so two flying ABSs are closer than d_min exactly when they share
/// a cell: the environment's collision rule (distance < d_min) is then the
/// rule the planners and the optimum enforce (never two flying ABSs in one
/// cell). The bound keeps a relative margin of 1e-9 below the side, for the
/// rounding of the centres' coordinates.
fn collision_distance(d_min_m: f64, grid: &Grid) -> Result<f64, ConfigError> {
    positive("[abs] d_min_m", d_min_m)?;
    let side = grid.dx.min(grid.dy);
    if d_min_m > side * (1.0 - 1e-9) {
        return Err(ConfigError::invalid(
            "[abs] d_min_m",
            d_min_m,
            format!(
                "must be < the cell's shorter side ({side} m): the planners and the optimum forbid only sharing a cell, so a collision must mean sharing a cell"
            ),
        ));
    }
    Ok(d_min_m)
}

/// `[abs]` after its scalar checks: the start and end places.
struct Places {
    start: Vec<usize>,
    end: Vec<usize>,
}

/// `[abs] start_height_m` or `end_height_m`: empty, or one level per ABS.
fn heights(key: &str, list: &[f64], grid: &Grid, j_abs: usize) -> Result<Vec<usize>, ConfigError> {
    if list.is_empty() {
        return Ok(vec![0; j_abs]);
    }
    if list.len() != j_abs {
        return Err(ConfigError::invalid(
            key,
            format!("{} entries", list.len()),
            format!("must be empty (the lowest level) or have one entry per ABS ({j_abs})"),
        ));
    }
    list.iter()
        .enumerate()
        .map(|(j, &h)| {
            grid.level_at(h).ok_or_else(|| {
                ConfigError::invalid(
                    format!("{key}[{j}]"),
                    h,
                    format!("must be one of `[abs] altitudes_m` = {:?}", grid.heights_m),
                )
            })
        })
        .collect()
}

/// `[abs]`: the scalars, then the start and end places.
fn abs(c: &Config, grid: &Grid) -> Result<Places, ConfigError> {
    let (a, b) = (&c.area, &c.abs);
    positive("[abs] speed_mps", b.speed_mps)?;
    positive("[abs] p_max_w", b.p_max_w)?;
    in_range("[abs] p_max_w", b.p_max_w, 1e-30, 1e6, "W")?;
    collision_distance(b.d_min_m, grid)?;
    if b.start.is_empty() {
        return Err(ConfigError::invalid("[abs] start", "[]", "needs at least one ABS"));
    }
    if b.start.len() > MAX_ABS {
        return Err(ConfigError::invalid(
            "[abs] start",
            format!("{} entries", b.start.len()),
            format!("at most {MAX_ABS} ABSs"),
        ));
    }
    if b.end.len() != b.start.len() {
        return Err(ConfigError::invalid(
            "[abs] end",
            format!("{} entries", b.end.len()),
            format!("must have one entry per ABS, like `[abs] start` ({} entries)", b.start.len()),
        ));
    }
    let snap = |list: &[[f64; 2]], name: &str| -> Result<Vec<usize>, ConfigError> {
        list.iter()
            .enumerate()
            .map(|(j, &p)| {
                if inside(c, p) {
                    Ok(grid.snap(p))
                } else {
                    Err(ConfigError::invalid(
                        format!("[abs] {name}[{j}]"),
                        fmt_pos(p),
                        format!("must lie inside the area [{}, {}] x [{}, {}] m", a.x_min, a.x_max, a.y_min, a.y_max),
                    ))
                }
            })
            .collect()
    };
    let j_abs = b.start.len();
    let (hs, he) = (
        heights("[abs] start_height_m", &b.start_height_m, grid, j_abs)?,
        heights("[abs] end_height_m", &b.end_height_m, grid, j_abs)?,
    );
    let (start, end) = (snap(&b.start, "start")?, snap(&b.end, "end")?);
    let places = Places {
        start: (0..j_abs).map(|j| grid.place(start[j], hs[j])).collect(),
        end: (0..j_abs).map(|j| grid.place(end[j], he[j])).collect(),
    };
    for j in 0..j_abs {
        if places.start[j] == places.end[j] {
            return Err(ConfigError::invalid(
                format!("[abs] end[{j}]"),
                fmt_pos(b.end[j]),
                format!(
                    "is in the start cell of ABS {j} ({}) at its height; start and end must differ",
                    fmt_pos(b.start[j])
                ),
            ));
        }
    }
    Ok(places)
}

/// `[flight]`: the window, and in deadline mode that every ABS can land.
fn flight(c: &Config, grid: &Grid, cells: &Places) -> Result<(), ConfigError> {
    let f = &c.flight;
    if f.steps == 0 || f.steps > 1_000_000 {
        return Err(ConfigError::invalid("[flight] steps", f.steps, "must be in 1..=1000000"));
    }
    if f.arrival == Arrival::Deadline && grid.unit_moves() {
        for j in 0..cells.start.len() {
            let d = grid.manhattan(cells.start[j], cells.end[j]);
            if d > f.steps {
                return Err(ConfigError::invalid(
                    format!("[abs] start[{j}]"),
                    fmt_pos(c.abs.start[j]),
                    format!(
                        "is {d} moves from its end place but `[flight] steps` = {} (arrival = \"deadline\")",
                        f.steps
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// With several speeds or hover, each ABS's reach tables, and that each
/// can land: by `[flight] steps` in deadline mode, within its battery.
fn reach(c: &Config, grid: &Grid, cells: &Places, energy: &FlightEnergy) -> Result<Vec<Reach>, ConfigError> {
    if grid.unit_moves() {
        return Ok(Vec::new());
    }
    let deadline = c.flight.arrival == Arrival::Deadline;
    (0..cells.start.len())
        .map(|j| {
            let r = Reach::new(grid, (cells.start[j], cells.end[j]), c.flight.steps, Some(energy));
            let d = r.to_end(cells.start[j]);
            if d == usize::MAX || (deadline && d > c.flight.steps) {
                let moves = if d == usize::MAX {
                    "no flight of `[abs] speeds_mps` reaches".into()
                } else {
                    format!("{d} moves from")
                };
                return Err(ConfigError::invalid(
                    format!("[abs] start[{j}]"),
                    fmt_pos(c.abs.start[j]),
                    format!("is {moves} its end place; `[flight] steps` = {}", c.flight.steps),
                ));
            }
            if let Some(battery) = energy.battery_j {
                let need = r.land_j(cells.start[j], deadline.then_some(c.flight.steps));
                if !energy.holds(need) {
                    return Err(ConfigError::invalid(
                        "[abs] battery_j",
                        battery,
                        format!("is less than the {need:.1} J the cheapest landing flight of ABS {j} takes"),
                    ));
                }
            }
            Ok(r)
        })
        .collect()
}

/// `[users]`: the positions of the layout.
fn user_positions(c: &Config) -> Result<Vec<[f64; 2]>, ConfigError> {
    let u = &c.users;
    // The keys of the layouts not selected: checked on their own (a rule
    // that ties them to the area or to each other applies where they are read).
    for (k, &p) in u.positions.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(ConfigError::invalid(format!("[users] positions[{k}]"), fmt_pos(p), "must be finite"));
        }
    }
    if u.count == 0 || u.count > 1_000_000 {
        return Err(ConfigError::invalid("[users] count", u.count, "must be in 1..=1000000"));
    }
    if u.clusters == 0 {
        return Err(ConfigError::invalid("[users] clusters", u.clusters, "must be >= 1"));
    }
    positive("[users] cluster_radius_m", u.cluster_radius_m)?;
    match u.layout {
        Layout::Positions => {
            if u.positions.is_empty() {
                return Err(ConfigError::invalid(
                    "[users] positions",
                    "[]",
                    "needs at least one user with layout = \"positions\"",
                ));
            }
            for (k, &p) in u.positions.iter().enumerate() {
                if !inside(c, p) {
                    return Err(ConfigError::invalid(
                        format!("[users] positions[{k}]"),
                        fmt_pos(p),
                        "must lie inside the area",
                    ));
                }
            }
            Ok(u.positions.clone())
        }
        Layout::Uniform | Layout::Clustered => {
            if u.layout == Layout::Clustered && u.clusters > u.count {
                return Err(ConfigError::invalid(
                    "[users] clusters",
                    u.clusters,
                    format!("must be in 1..=`[users] count` ({})", u.count),
                ));
            }
            Ok(draw_users(c))
        }
    }
}

/// `[users] association`: the users of each ABS at t = 0, ascending
/// (with "nearest" the environment re-assigns them at every step), and
/// whether it does.
fn users_of(
    c: &Config,
    users: &[[f64; 2]],
    grid: &Grid,
    start: &[usize],
) -> Result<(Vec<Vec<usize>>, bool), ConfigError> {
    let (k_users, j_abs) = (users.len(), start.len());
    let mut nearest_each_step = false;
    let owner: Vec<usize> = match &c.users.association {
        Association::Rule(AssociationRule::Mod) => (0..k_users).map(|k| k % j_abs).collect(),
        Association::List(list) if list.is_empty() => (0..k_users).map(|k| k % j_abs).collect(),
        Association::Rule(rule) => {
            nearest_each_step = *rule == AssociationRule::Nearest;
            // At t = 0 every ABS flies from its start cell.
            let none_landed = vec![false; j_abs];
            users
                .iter()
                .map(|&p| nearest_flying(p, start.iter().map(|&s| grid.centre(s)), &none_landed).expect("J >= 1"))
                .collect()
        }
        Association::List(list) => {
            if list.len() != k_users {
                return Err(ConfigError::invalid(
                    "[users] association",
                    format!("{} entries", list.len()),
                    format!(
                        "must list one ABS per user ({k_users} users), or be \"mod\", \"nearest\" or \"nearest-start\""
                    ),
                ));
            }
            for (k, &o) in list.iter().enumerate() {
                if o >= j_abs {
                    return Err(ConfigError::invalid(
                        format!("[users] association[{k}]"),
                        o,
                        format!("must be an ABS index in 0..{j_abs}"),
                    ));
                }
            }
            list.clone()
        }
    };
    let mut users_of = vec![Vec::new(); j_abs];
    for (k, &o) in owner.iter().enumerate() {
        users_of[o].push(k);
    }
    Ok((users_of, nearest_each_step))
}

/// `[users] mobility`: the model it names (every model's keys checked),
/// built.
fn mobility(c: &Config) -> Result<Moving, ConfigError> {
    let entry = MOBILITY.chosen("mobility", &c.users.mobility)?;
    MOBILITY.all().iter().try_for_each(|m| m.check(c))?;
    entry.build(c)
}

/// `[channel]`: the channel model (its own keys checked by its entry) and
/// the noise power, W.
fn channel(c: &Config) -> Result<(Arc<dyn Channel>, f64), ConfigError> {
    let ch = &c.channel;
    let entry = MODELS.chosen("model", &ch.model)?;
    crate::registry::foreign_keys::<crate::channel::models::Models, _>("channel", "model", ch, entry)?;
    positive("[channel] carrier_hz", ch.carrier_hz)?;
    if ch.subchannels == 0 || ch.subchannels > MAX_SUBCHANNELS {
        return Err(ConfigError::invalid(
            "[channel] subchannels",
            ch.subchannels,
            format!("must be in 1..={MAX_SUBCHANNELS}"),
        ));
    }
    finite("[channel] noise_dbm", ch.noise_dbm)?;
    if !(-300.0..=100.0).contains(&ch.noise_dbm) {
        return Err(ConfigError::invalid("[channel] noise_dbm", ch.noise_dbm, "must be in -300..=100 dBm"));
    }
    Ok((entry.build(c)?, dbm_to_w(ch.noise_dbm)))
}

/// With a map: no user inside a building, every ABS level above the
/// buildings under every cell centre, the GBS on or above its roof.
fn map_clearances(c: &Config, grid: &Grid, users: &[[f64; 2]], channel: &dyn Channel) -> Result<(), ConfigError> {
    let Some(m) = channel.map() else { return Ok(()) };
    let map = &m.map;
    if let Some((k, &p)) = users.iter().enumerate().find(|(_, p)| map.height_at(**p) > 0.0) {
        return Err(ConfigError::invalid(
            format!("user {k}"),
            fmt_pos(p),
            format!("is inside a building of the map ({} m); users stand in the open", map.height_at(p)),
        ));
    }
    let tallest = (0..grid.cells())
        .map(|cell| (cell, map.height_at(grid.centre(cell))))
        .fold((0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
    if grid.heights_m[0] <= tallest.1 {
        let (ix, iy) = grid.coords(tallest.0);
        return Err(ConfigError::invalid(
            "[abs] altitudes_m",
            grid.heights_m[0],
            format!(
                "the lowest level must be above every building under a cell centre: cell ({ix}, {iy}) has {} m",
                tallest.1
            ),
        ));
    }
    let g = &c.gbs;
    if g.enabled && g.height_m < map.height_at(g.position) {
        return Err(ConfigError::invalid(
            "[gbs] height_m",
            g.height_m,
            format!("is below the building at the GBS ({} m)", map.height_at(g.position)),
        ));
    }
    Ok(())
}

/// `[gbs]`: the ground base station, if enabled.
fn gbs(c: &Config) -> Result<Option<Gbs>, ConfigError> {
    let g = &c.gbs;
    // Checked even when the GBS is disabled.
    if !(g.position[0].is_finite() && g.position[1].is_finite()) {
        return Err(ConfigError::invalid("[gbs] position", fmt_pos(g.position), "must be finite"));
    }
    in_range("[gbs] height_m", g.height_m, 1.0, 1e5, "m")?;
    non_negative("[gbs] power_w", g.power_w)?;
    in_range("[gbs] power_w", g.power_w, 0.0, 1e6, "W")?;
    if !g.enabled {
        return Ok(None);
    }
    Ok(Some(Gbs { position: g.position, height_m: g.height_m, power_w: g.power_w }))
}

/// `[allocation]`.
fn allocation(c: &Config) -> Result<(), ConfigError> {
    let al = &c.allocation;
    let tol = positive("[allocation] dual_tolerance", al.dual_tolerance)?;
    if tol >= 1.0 {
        return Err(ConfigError::invalid("[allocation] dual_tolerance", tol, "must be < 1"));
    }
    if al.dual_max_iterations == 0 {
        return Err(ConfigError::invalid("[allocation] dual_max_iterations", 0, "must be >= 1"));
    }
    positive("[allocation] best_response_tolerance_w", al.best_response_tolerance_w)?;
    if al.best_response_max_rounds == 0 {
        return Err(ConfigError::invalid("[allocation] best_response_max_rounds", 0, "must be >= 1"));
    }
    Ok(())
}

/// `[reward]`, `[learning]` and `[eval]`.
fn reward_learning_eval(c: &Config) -> Result<(), ConfigError> {
    let r = &c.reward;
    finite("[reward] beta_rate", r.beta_rate)?;
    finite("[reward] beta_distance", r.beta_distance)?;
    finite("[reward] beta_collision", r.beta_collision)?;
    finite("[reward] beta_energy", r.beta_energy)?;
    in_unit("[reward] others_weight", r.others_weight, false)?;
    if r.rate_of == crate::config::RateOf::Own && r.others_weight != 1.0 {
        return Err(ConfigError::invalid(
            "[reward] others_weight",
            r.others_weight,
            "weighs the other ABSs' users only with rate_of = \"all\" or \"difference\"",
        ));
    }
    let l = &c.learning;
    finite("[learning] q_init", l.q_init)?;
    in_unit("[learning] epsilon", l.epsilon, false)?;
    in_unit("[learning] alpha", l.alpha, true)?;
    in_unit("[learning] gamma", l.gamma, false)?;
    in_unit("[learning] epsilon_final", l.epsilon_final, false)?;
    in_unit("[learning] alpha_final", l.alpha_final, true)?;
    positive("[learning] sight_radius_m", l.sight_radius_m)?;
    if l.episodes == 0 {
        return Err(ConfigError::invalid("[learning] episodes", 0, "must be >= 1"));
    }
    if l.epsilon_schedule == Schedule::Visits {
        return Err(ConfigError::invalid(
            "[learning] epsilon_schedule",
            "\"visits\"",
            "is for alpha_schedule only; choose \"constant\", \"linear\" or \"exponential\"",
        ));
    }
    update_rules(c)?;
    if c.eval.flights == 0 {
        return Err(ConfigError::invalid("[eval] flights", 0, "must be >= 1"));
    }
    if !(1..=1000).contains(&c.eval.sca_iterations) {
        return Err(ConfigError::invalid("[eval] sca_iterations", c.eval.sca_iterations, "must be in 1..=1000"));
    }
    positive("[eval] sca_trust_m", c.eval.sca_trust_m)?;
    in_range("[eval] sca_trust_m", c.eval.sca_trust_m, 0.0, 1000.0, "m")?;
    ppo_keys(&c.eval)
}

/// The deep learners' `[eval] ppo_*` keys.
fn ppo_keys(e: &crate::config::EvalConfig) -> Result<(), ConfigError> {
    for (key, v, hi) in [
        ("[eval] ppo_env_steps", e.ppo_env_steps, 1_000_000_000),
        ("[eval] ppo_envs", e.ppo_envs, 4096),
        ("[eval] ppo_rollout", e.ppo_rollout, 4096),
        ("[eval] ppo_epochs", e.ppo_epochs, 100),
        ("[eval] ppo_minibatches", e.ppo_minibatches, 1024),
        ("[eval] ppo_hidden", e.ppo_hidden, 4096),
    ] {
        if !(1..=hi).contains(&v) {
            return Err(ConfigError::invalid(key, v, format!("must be in 1..={hi}")));
        }
    }
    in_unit("[eval] ppo_lr", e.ppo_lr, true)?;
    in_unit("[eval] ppo_gamma", e.ppo_gamma, false)?;
    in_unit("[eval] ppo_gae_lambda", e.ppo_gae_lambda, false)?;
    in_unit("[eval] ppo_entropy", e.ppo_entropy, false)?;
    in_unit("[eval] ppo_clip", e.ppo_clip, true)?;
    if e.ppo_clip >= 1.0 {
        return Err(ConfigError::invalid("[eval] ppo_clip", e.ppo_clip, "must be in (0, 1)"));
    }
    Ok(())
}

/// `[learning] update` names a registered rule, and every rule's own keys
/// check (the chosen rule's also against the other keys).
fn update_rules(c: &Config) -> Result<(), ConfigError> {
    let spec = crate::agent::learner::LearnerSpec::of(c);
    crate::agent::rules::RULES.chosen("update", &spec.update)?;
    crate::agent::rules::all().iter().try_for_each(|r| r.check(&spec))
}

/// `[eval] objective`: the objective it names over the window (every
/// objective's keys read, the chosen one's checked).
fn objective(c: &Config, step_s: f64) -> Result<crate::objective::Measure, ConfigError> {
    use crate::objective::{OBJECTIVES, Window};
    OBJECTIVES.all().iter().try_for_each(|o| o.values(&c.eval.objectives.0).map(drop))?;
    crate::objective::measure(c, Window { steps: c.flight.steps, step_s })
}

/// The mean gains 1/PL of every (place, user) pair at the place's height and of
/// the GBS to every user, after the memory check.
fn mean_gains(
    c: &Config,
    grid: &Grid,
    users: &[[f64; 2]],
    channel: &dyn Channel,
    gbs: Option<&Gbs>,
) -> Result<(Vec<f64>, Vec<f64>), ConfigError> {
    let entries = grid.places().saturating_mul(users.len());
    if entries > MAX_GAIN_TABLE {
        return Err(ConfigError::invalid(
            "[area] grid",
            c.area.grid,
            format!(
                "{} places (cells x levels) x {} users = {entries} mean gains exceed the limit of {MAX_GAIN_TABLE} (512 MiB); use a smaller grid, fewer levels or fewer users",
                grid.places(),
                users.len()
            ),
        ));
    }
    if let Some(frozen) = channel.frozen_gains(grid, users, gbs.map(|g| (g.position, g.height_m))) {
        return Ok(frozen);
    }
    let mut abs_gain = Vec::with_capacity(entries);
    for place in 0..grid.places() {
        let (centre, h) = (grid.centre(place), grid.height_m(place));
        for &p in users {
            abs_gain.push(channel.mean_gain([centre[0], centre[1], h], p));
        }
    }
    let gbs_gain = match gbs {
        Some(g) => users.iter().map(|&p| channel.mean_gain([g.position[0], g.position[1], g.height_m], p)).collect(),
        None => Vec::new(),
    };
    Ok((abs_gain, gbs_gain))
}

impl Config {
    /// Checks every key and builds the scenario. The error names the key, the
    /// value and the rule.
    pub fn validate(&self) -> Result<Arc<Scenario>, ConfigError> {
        let c = self;
        let grid = area(c)?;
        let cells = abs(c, &grid)?;
        flight(c, &grid, &cells)?;
        let propulsion = energy(c)?;
        let step_s = grid.dx / c.abs.speed_mps;
        let flight_energy = flight_energy(c, &grid, &cells, step_s, propulsion.as_ref())?;
        let reach = reach(c, &grid, &cells, &flight_energy)?;
        let moving = mobility(c)?;
        // A trace brings its own users: their positions at t = 0 of its
        // first flight.
        let users = match &moving {
            Moving::Trace(tr) => (0..tr.users()).map(|k| tr.position(0, k, 0.0)).collect(),
            _ => user_positions(c)?,
        };
        let (users_of, nearest_each_step) = users_of(c, &users, &grid, &cells.start)?;
        let (channel, noise_w) = channel(c)?;
        let gbs = gbs(c)?;
        allocation(c)?;
        reward_learning_eval(c)?;
        map_clearances(c, &grid, &users, channel.as_ref())?;
        let (abs_gain, gbs_gain) = mean_gains(c, &grid, &users, channel.as_ref(), gbs.as_ref())?;
        let objective = objective(c, step_s)?;
        crate::planning::optimum::check_method(c)?;
        let (b, al) = (&c.abs, &c.allocation);
        Ok(Arc::new(Scenario {
            config: c.clone(),
            step_s,
            objective,
            motion: Motion::of(c, step_s, moving),
            propulsion,
            energy: flight_energy,
            reach,
            nearest_each_step,
            num_abs: cells.start.len(),
            start: cells.start,
            end: cells.end,
            steps: c.flight.steps,
            arrival: c.flight.arrival,
            users,
            users_of,
            subchannels: c.channel.subchannels,
            noise_w,
            fading: c.channel.fading,
            channel,
            gbs,
            abs_gain,
            gbs_gain,
            p_max_w: b.p_max_w,
            d_min2_m2: b.d_min_m * b.d_min_m,
            solver: Solver::from(al),
            interference: al.interference,
            br_tolerance_w: al.best_response_tolerance_w,
            br_max_rounds: al.best_response_max_rounds,
            grid,
        }))
    }
}
