//! What a run will need in memory, known from its config before anything is
//! allocated: the Q-tables times the learner's copies, the learner's own
//! state, the mean-gain table, the convergence trace, the optimum's DP tables,
//! and the process itself. The outputs are written from the live tables
//! (streamed), so they add only their buffers.

use crate::config::{Config, Schedule};

/// One line of an estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// What it is, with the numbers that drive it.
    pub what: String,
    /// Bytes.
    pub bytes: u64,
}

/// A peak-memory estimate: its items add up.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Estimate {
    /// The items, largest first after [`Estimate::sorted`].
    pub items: Vec<Item>,
}

/// The resident size of the skycell process before it allocates anything of
/// a run's (binary, allocator, thread stacks), bytes; measured on Linux
/// x86_64 (`skycell train` of a 2 x 2 grid: 7-9 MiB).
pub const PROCESS_BASE: u64 = 8 << 20;

impl Estimate {
    fn add(&mut self, what: String, bytes: u64) {
        if bytes > 0 {
            self.items.push(Item { what, bytes });
        }
    }

    /// The total, bytes.
    pub fn total(&self) -> u64 {
        self.items.iter().map(|i| i.bytes).sum()
    }

    /// Its items, largest first.
    pub fn sorted(mut self) -> Self {
        self.items.sort_by_key(|i| std::cmp::Reverse(i.bytes));
        self
    }

    /// `runs` copies of every item but the process (runs in parallel).
    pub fn times(mut self, runs: usize) -> Self {
        if runs > 1 {
            for i in &mut self.items {
                i.bytes = i.bytes.saturating_mul(runs as u64);
                i.what = format!("{} x {runs} runs at once", i.what);
            }
        }
        self
    }

    /// Adds another estimate's items.
    pub fn with(mut self, other: Estimate) -> Self {
        self.items.extend(other.items);
        self
    }

    /// Adds the items of another estimate that this one does not hold yet
    /// (the same tables built by two planners count once).
    pub fn union(mut self, other: Estimate) -> Self {
        for i in other.items {
            if !self.items.contains(&i) {
                self.items.push(i);
            }
        }
        self
    }

    /// A table: total, then each item.
    pub fn describe(&self) -> String {
        let mut s = format!("estimated peak memory {}\n", human(self.total()));
        for i in &self.items {
            s.push_str(&format!("  {:>10}  {}\n", human(i.bytes), i.what));
        }
        s
    }
}

/// Bytes in binary units.
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.2} GiB", b / (1u64 << 30) as f64)
    } else if b >= (1u64 << 20) as f64 {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    } else {
        format!("{:.0} KiB", b / 1024.0)
    }
}

/// Actions per state of `c`: four moves, six with several levels, four
/// more per further speed and one for hover.
fn actions(c: &Config) -> u64 {
    places(c).0.actions() as u64
}

/// The acting Q-tables of every ABS of `c`, bytes.
pub fn q_tables(c: &Config) -> u64 {
    (c.abs.start.len() as u64).saturating_mul(c.state_space().count() as u64).saturating_mul(actions(c) * 8)
}

/// A training run of `c` (train, one run of a sweep or study), outputs
/// included, without the process base.
pub fn training(c: &Config) -> Estimate {
    let mut e = Estimate::default();
    let j = c.abs.start.len() as u64;
    let space = c.state_space();
    let states = space.count() as u64;
    let cells = space.cells as u64;
    let users = match c.users.layout {
        crate::config::Layout::Positions => c.users.positions.len(),
        _ => c.users.count,
    } as u64;
    let table = states.saturating_mul(actions(c) * 8);
    e.add(
        format!(
            "Q-tables: J = {j} x {states} states ({space_kind}) x {a} actions x 8 B",
            space_kind = kind(c),
            a = actions(c)
        ),
        q_tables(c),
    );
    let spec = crate::agent::learner::LearnerSpec::of(c);
    if let Some((what, bytes)) = spec.rule().and_then(|r| r.memory(&spec, table)) {
        e.add(format!("{what} per ABS"), j.saturating_mul(bytes));
    }
    if c.learning.alpha_schedule == Schedule::Visits {
        e.add("visit counts: 4 B per table entry".into(), j * states * actions(c) * 4);
    }
    e.add(format!("mean gains: {cells} cells x {users} users x 8 B (and the GBS row)"), (cells * users + users) * 8);
    // The convergence trace: every episode's value and moving average up to
    // 10,000 episodes, 900 columns beyond (the run keeps no records).
    let episodes = c.learning.episodes as u64;
    let trace = if episodes as usize > crate::report::tally::MAX_RAW_POINTS {
        (crate::report::tally::COLUMNS * std::mem::size_of::<crate::report::tally::Column>()) as u64
    } else {
        episodes * 16
    };
    e.add(format!("convergence trace of {episodes} episodes"), trace);
    // Output buffers (streamed files) and the figures' pixel buffers.
    e.add("output buffers and figures".into(), 12 << 20);
    e
}

fn kind(c: &Config) -> &'static str {
    match c.learning.state {
        crate::agent::StateKind::Cell => "cell",
        crate::agent::StateKind::CellTime => "cell-time",
        crate::agent::StateKind::Sight => "sight",
    }
}

/// The grid of `c` and each ABS's start and end place: its cell at its
/// height's level (the lowest where none is given).
pub(crate) fn places(c: &Config) -> (crate::geometry::Grid, Vec<usize>, Vec<usize>) {
    let a = &c.area;
    let mut grid = crate::geometry::Grid::new(a.grid, a.x_min, a.x_max, a.y_min, a.y_max);
    if c.abs.altitudes_m.len() > 1 {
        grid = grid.with_levels(c.abs.altitudes_m.clone());
    }
    if let Ok(Some(k)) = crate::scenario::validate::speeds(&c.abs.speeds_mps, c.abs.speed_mps, a.grid) {
        grid = grid.with_speeds(k);
    }
    let cell =
        |p: &[f64; 2], h: Option<&f64>| grid.place(grid.snap(*p), h.and_then(|&h| grid.level_at(h)).unwrap_or(0));
    let (hs, he) = (&c.abs.start_height_m, &c.abs.end_height_m);
    let start = c.abs.start.iter().enumerate().map(|(j, p)| cell(p, hs.get(j))).collect();
    let end = c.abs.end.iter().enumerate().map(|(j, p)| cell(p, he.get(j))).collect();
    (grid, start, end)
}

/// A PPO learner's training (`ippo`, `mappo`: `name`) of `c`: the
/// rollout's rows (observation, critic input, mask and six scalars, as
/// vectors and again as tensors), one minibatch's activations and their
/// gradients (two layers of `ppo_hidden` units in each network, three
/// copies), and the networks' weights with their gradients and Adam's two
/// moments.
pub fn ppo(c: &Config, name: &str, centralised: bool) -> Estimate {
    let mut e = Estimate::default();
    let j = c.abs.start.len().max(1);
    let s = crate::deep::features::Sizes::for_abs(j);
    let (fa, fc) = (s.actor as u64, if centralised { (s.critic + s.abs) as u64 } else { s.actor as u64 });
    let ev = &c.eval;
    let (h, acts) = (ev.ppo_hidden as u64, actions(c));
    let rows = (ev.ppo_rollout as u64).saturating_mul(ev.ppo_envs as u64).saturating_mul(j as u64);
    e.add(
        format!("{name}: the rollout's {rows} rows of {fa} + {fc} inputs, vectors and tensors, 4 B each"),
        rows.saturating_mul(fa + fc + acts + 6).saturating_mul(8),
    );
    let mini = rows / ev.ppo_minibatches.max(1) as u64;
    e.add(
        format!("{name}: a minibatch's activations and gradients, {mini} rows x {h} units x 4 layers x 3"),
        mini.saturating_mul(h).saturating_mul(4 * 3 * 4),
    );
    let weights = (fa + 1) * h + (h + 1) * h + (h + 1) * acts + (fc + 1) * h + (h + 1) * h + h + 1;
    e.add(format!("{name}: the networks' {weights} weights, gradients and Adam's moments, 4 x 4 B"), weights * 16);
    e
}

/// The optimum's DP of `c` (compare, study), without the process base.
pub fn optimum(c: &Config) -> Estimate {
    let mut e = Estimate::default();
    let levels = c.abs.altitudes_m.len().max(1);
    let cells = (c.area.grid as u64).saturating_mul(c.area.grid as u64).saturating_mul(levels as u64);
    let t = c.flight.steps as u64 + 1;
    let j = c.abs.start.len();
    if j == 2 {
        let pairs = cells.saturating_mul(cells);
        let (grid, start, end) = places(c);
        let reach = |j: usize| {
            (!grid.unit_moves()).then(|| crate::scenario::Reach::new(&grid, (start[j], end[j]), c.flight.steps, None))
        };
        let reach = [reach(0), reach(1)];
        let layers = crate::planning::optimum::prune::Layers::of(
            &grid,
            [start[0], start[1]],
            [end[0], end[1]],
            [reach[0].as_ref(), reach[1].as_ref()],
            (c.flight.steps, c.flight.steps),
        );
        let (states, most) = (layers.len() as u64, layers.widest() as u64);
        e.add(
            format!("optimum: joint positions' rates, bounds, mixed rates and best through, 4 x {cells}^2 x 8 B"),
            pairs.saturating_mul(32),
        );
        e.add(
            format!("optimum: the {states} both-flying states' moves and prefix bounds, 5 B each"),
            states.saturating_mul(5),
        );
        e.add(format!("optimum: joint DP values of two steps, 2 x {most} x 8 B"), most.saturating_mul(16));
    } else if let Some(size) = crate::planning::optimum::exact_size(c) {
        e.add(
            format!(
                "optimum (exact DP, J = {j}): the {} states of every subset still flying, value and move, 10 B each",
                size.states
            ),
            size.states.saturating_mul(10),
        );
        e.add(
            format!("optimum (exact DP, J = {j}): every subset's positions' rates and marks, {} x 9 B", size.table),
            size.table.saturating_mul(9),
        );
        e.add(
            format!(
                "optimum (exact DP, J = {j}): the list of at most {} positions to compute, 8 B each",
                size.positions
            ),
            size.positions.saturating_mul(8),
        );
    } else {
        e.add(
            format!("optimum: single-ABS DP tables, {j} x {t} steps x {cells} cells x 9 B"),
            (j as u64).saturating_mul(t).saturating_mul(cells).saturating_mul(9),
        );
    }
    e
}

/// The memory this process may use: the smaller of the machine's available
/// memory and the cgroup's limit (Linux); None where neither can be read.
pub fn available() -> Option<u64> {
    let meminfo = proc_kb("/proc/meminfo", "MemAvailable:");
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok().and_then(|s| s.trim().parse::<u64>().ok());
    match (meminfo, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// This process's peak resident memory so far (Linux `VmHWM`), bytes.
pub fn peak_rss() -> Option<u64> {
    proc_kb("/proc/self/status", "VmHWM:")
}

/// The `key: N kB` line of a Linux /proc file, in bytes.
fn proc_kb(file: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse::<u64>().ok().map(|kb| kb * 1024)
}

/// Parses a size: `8G`, `512M`, `2.5GiB`, `1000000` (bytes).
pub fn parse_size(s: &str) -> Result<u64, crate::error::ValueError> {
    use crate::error::ValueError;
    let t = s.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let n: f64 = num.parse().map_err(|_| ValueError::new(s, "is not a size (e.g. 8G, 512M)"))?;
    let mult = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1u64,
        "k" | "kb" | "kib" => 1 << 10,
        "m" | "mb" | "mib" => 1 << 20,
        "g" | "gb" | "gib" => 1 << 30,
        "t" | "tb" | "tib" => 1 << 40,
        u => return Err(ValueError::new(s, format!("has the unknown unit `{u}` (use K, M, G or T)"))),
    };
    if !(n.is_finite() && n > 0.0) {
        return Err(ValueError::new(s, "must be > 0"));
    }
    Ok((n * mult as f64) as u64)
}

/// The processor's model name as the system reports it (`model name` of
/// /proc/cpuinfo on Linux), to name the machine of a measurement; "unknown"
/// elsewhere.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_big_cell_time_run_of_the_issue_needs_its_tables() {
        let mut c = Config::default();
        c.area.grid = 300;
        c.flight.steps = 800;
        c.learning.state = crate::agent::StateKind::CellTime;
        let e = training(&c);
        // 90,000 cells x 801 steps x 4 actions x 8 B = 2,306,880,000 B per ABS.
        assert_eq!(e.items[0].bytes, 2 * 2_306_880_000);
        assert!(e.total() > 2 * 2_306_880_000 && e.total() < 2 * 2_306_880_000 + (200 << 20));
        assert!(e.describe().contains("Q-tables: J = 2 x 72090000 states (cell-time)"), "{}", e.describe());
    }

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("8G").unwrap(), 8 << 30);
        assert_eq!(parse_size("512 MiB").unwrap(), 512 << 20);
        assert_eq!(parse_size("1.5g").unwrap(), 3 << 29);
        assert_eq!(parse_size("4096").unwrap(), 4096);
        assert!(parse_size("lots").is_err() && parse_size("3X").is_err() && parse_size("0").is_err());
    }
}
