//! Model-based learning with optimism (the R-max / UCRL family, decentralised):
//! each ABS keeps the mean of the rewards it has observed on arriving at each
//! cell (its own learned reward map) and how often it arrived there, and after
//! every episode plans its next flight by dynamic programming over its own
//! (cell, step) under the deadline mask:
//!
//! ```text
//! value(c)  = mean(c) + kappa R / sqrt(n(c))    (visited, n(c) arrivals)
//!           = max_c' mean(c') + kappa R         (never visited)
//! V(c, T)   = 0,   V(end, t) = 0                (landed: no more reward)
//! Q((c, t-1), a) = value(c') + V(c', t)   for a in A(c, t), c' = move(c, a)
//! V(c, t-1) = max_{a in A(c, t)} Q((c, t-1), a)
//! ```
//!
//! where R is the range of the cell means seen so far (so one `kappa` fits
//! any reward scale, user count or layout), the landing move earns 0 (the
//! environment's reward of a landed ABS) and the plan is the undiscounted
//! return over the window (the objective; `gamma` is not used). The plan is
//! written into the ABS's acting table (state = "cell-time": row (c, t)), so
//! the ABS acts greedily on it (`epsilon` may be 0: the bonus explores);
//! after the last training episode it is planned once more without the bonus,
//! so the policy evaluated is the map's best flight.
//!
//! With `model_map = "cell-step"` the value of a cell at step t adds the mean
//! residual of the rewards observed at step t (reward minus its cell's mean):
//! a per-step correction for what changes along the flight (the other ABSs'
//! interference and collisions), learned from the ABS's own clock. With
//! `model_map = "cell-window"` (skycell's recommended learner) the map holds
//! one mean per (cell, window of `model_window` steps), so a cell can be
//! good early and poor late (when the other ABS is there); a window without
//! data falls back to the cell's mean with the full bonus; with
//! `model_prior = p > 0` every window's mean is shrunk toward its cell's,
//! (n_w m_w + q m_c) / (n_w + q) with q = min(p, n_c), and its bonus counts
//! n_w + q visits, so a window with little data borrows from its cell (the
//! recommended learners use p = 10). A new reward's
//! weight in its mean is max(1/n, `model_forgetting`) (0: the plain mean).
//! The plan visits only the states reachable from the start under A(s, t)
//! (built once from the [`World`]); entries of other states keep `q_init`.
//!
//! What the ABS needs: its own rewards, its cell and clock, its moves and
//! deadline mask (the [`World`] it flies in), one mean and one counter per
//! cell (and per step or window); no channel model, no user positions,
//! nothing of the other ABSs.

use serde::{Deserialize, Serialize};

use super::StateKind;
use super::learner::{LearnerSpec, RuleParams, StepSize, UpdateRule, World};
use super::{QTable, Transition};
use crate::error::ConfigError;
use crate::geometry::ActionMask;
use crate::rng::SimRng;

crate::config::section! {
    /// The model-based rule's `[learning]` keys.
    ModelParams {
        /// update = "model": optimism kappa; a cell's value is its mean + kappa R / sqrt(visits),
        /// an unvisited one's the best mean + kappa R, R the range of the cell means (scale-free).
        bonus: f64 = 1.0,
        /// update = "model": "cell" (a mean per cell), "cell-step" (plus a mean correction per
        /// step, for what changes along the flight: the other ABSs' interference) or
        /// "cell-window" (a mean per cell and window of model_window steps).
        model_map: ModelMap = ModelMap::Cell,
        /// update = "model": a new reward's weight in its cell's mean is max(1 / visits, this): 0
        /// keeps the plain mean; > 0 forgets old rewards (the other ABSs' flights change).
        model_forgetting: f64 = 0.0,
        /// update = "model", model_map = "cell-window": steps per window.
        model_window: usize = 10,
        /// update = "model", model_map = "cell-window": a window's mean is shrunk toward its
        /// cell's mean, which counts as this many observations of the window (at most the
        /// cell's arrivals), and so is its bonus: 0 keeps the windows apart, large tends to a
        /// cell map.
        model_prior: f64 = 0.0,
        /// update = "model", model_map = "cell-window": > 0 adds a mean per (cell, step), shrunk
        /// toward its window's value, which counts as this many observations of the step (at
        /// most the window's); 0 plans on the windows alone.
        model_step_prior: f64 = 0.0,
    }
}

impl RuleParams for ModelParams {
    fn check(&self) -> Result<(), ConfigError> {
        use crate::config::check::{in_unit, non_negative};
        if !(self.bonus.is_finite() && self.bonus >= 0.0) {
            return Err(ConfigError::invalid("[learning] bonus", self.bonus, "must be finite and >= 0"));
        }
        in_unit("[learning] model_forgetting", self.model_forgetting, false)?;
        non_negative("[learning] model_prior", self.model_prior)?;
        non_negative("[learning] model_step_prior", self.model_step_prior)?;
        if self.model_step_prior > 0.0 && self.model_map != ModelMap::CellWindow {
            return Err(ConfigError::invalid(
                "[learning] model_step_prior",
                self.model_step_prior,
                "step means refine the windows of model_map = \"cell-window\": set that map, or 0",
            ));
        }
        if self.model_window == 0 {
            return Err(ConfigError::invalid("[learning] model_window", 0, "must be >= 1"));
        }
        Ok(())
    }
}

/// `[learning] model_map`: what the model-based learner's reward map is
/// indexed by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelMap {
    /// One mean per cell.
    Cell,
    /// One mean per cell plus one correction per step.
    CellStep,
    /// One mean per (cell, window of `model_window` steps), falling back to
    /// the cell's mean (with the full bonus) where the window has no data.
    CellWindow,
}

/// The reward map and visit counts of one ABS.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelBased {
    /// Cells M^2.
    cells: usize,
    /// The window T.
    steps: usize,
    /// kappa.
    bonus: f64,
    /// The map's kind.
    map: ModelMap,
    /// The weight floor of a new reward in its cell's mean (0: the plain
    /// mean).
    forgetting: f64,
    /// The mean reward observed on arriving at each cell (weights
    /// max(1/n, forgetting)).
    means: Vec<f64>,
    /// Arrivals at each cell.
    count: Vec<u32>,
    /// Sum of the residuals (reward minus the cell's mean at the time) per
    /// step 1..=T, with `map = "cell-step"`.
    step_sum: Vec<f64>,
    /// Residuals per step.
    step_count: Vec<u32>,
    /// Steps per window, with `map = "cell-window"`.
    window: usize,
    /// Mean reward per (window, cell): `win_means[w * cells + c]`.
    win_means: Vec<f64>,
    /// Arrivals per (window, cell).
    win_count: Vec<u32>,
    /// The weight of a cell's mean in its windows' (pseudo-observations, at
    /// most the cell's arrivals), with `map = "cell-window"`.
    #[serde(default)]
    prior: f64,
    /// The weight of a window's value in its steps' means (pseudo-observations,
    /// at most the window's), with `map = "cell-window"`; 0: no step means.
    #[serde(default)]
    step_prior: f64,
    /// Mean reward per (step, cell), steps 1..=T: `step_means[(t - 1) * cells + c]`
    /// (with `step_prior > 0`).
    #[serde(default)]
    step_means: Vec<f64>,
    /// Arrivals per (step, cell).
    #[serde(default)]
    step_arrivals: Vec<u32>,
    /// The plan's scratch (rebuilt after a resume; boxed: the rule enum stays small).
    #[serde(skip)]
    scratch: Box<Scratch>,
}

/// What the DP reuses between plans: V(c, t) and, built once from the
/// [`World`], the (cell, mask, next cells) of every state reachable from the
/// start, step by step.
#[derive(Debug, Clone, Default)]
struct Scratch {
    /// V(c, t), row t * cells + c (only reachable entries are read).
    value: Vec<f64>,
    /// The reachable states after t steps: `reach[first[t]..first[t + 1]]`.
    reach: Vec<Reach>,
    /// The places the reachable states' allowed actions reach.
    next: Vec<u32>,
    first: Vec<usize>,
}

/// A reachable flying state and its moves: the places its allowed actions
/// reach are `Scratch::next[at..]`, in the mask's order.
#[derive(Debug, Clone, Copy)]
struct Reach {
    cell: u32,
    mask: ActionMask,
    at: u32,
}

impl PartialEq for Scratch {
    /// Scratch is not state: two learners with the same map are equal.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Scratch {
    /// The states reachable from the world's start, flying (not landed),
    /// after 0..T steps, with their allowed moves.
    fn build(world: &dyn World, cells: usize, steps: usize) -> Self {
        let (mut reach, mut next) = (Vec::new(), Vec::new());
        let mut first = vec![0];
        let mut seen = vec![usize::MAX; cells];
        let mut frontier = vec![world.start()];
        for t in 0..steps {
            let mut next_frontier = Vec::new();
            for &c in &frontier {
                let mask = world.allowed(c, t + 1);
                let at = next.len() as u32;
                for a in mask.iter() {
                    let n = world.next(c, a);
                    next.push(n as u32);
                    if n != world.end() && seen[n] != t + 1 {
                        seen[n] = t + 1;
                        next_frontier.push(n);
                    }
                }
                reach.push(Reach { cell: c as u32, mask, at });
            }
            first.push(reach.len());
            next_frontier.sort_unstable();
            frontier = next_frontier;
        }
        Self { value: vec![0.0; cells * (steps + 1)], reach, next, first }
    }
}

impl ModelBased {
    /// An empty map over `cells` cells and a window of `steps`.
    pub fn new(
        cells: usize,
        steps: usize,
        bonus: f64,
        map: ModelMap,
        forgetting: f64,
        window: usize,
        prior: f64,
    ) -> Self {
        let per_step = if map == ModelMap::CellStep { steps + 1 } else { 0 };
        let window = window.max(1);
        let per_window = if map == ModelMap::CellWindow { cells * steps.div_ceil(window) } else { 0 };
        Self {
            cells,
            steps,
            bonus,
            map,
            forgetting,
            means: vec![0.0; cells],
            count: vec![0; cells],
            step_sum: vec![0.0; per_step],
            step_count: vec![0; per_step],
            window,
            win_means: vec![0.0; per_window],
            win_count: vec![0; per_window],
            prior,
            step_prior: 0.0,
            step_means: Vec::new(),
            step_arrivals: Vec::new(),
            scratch: Box::default(),
        }
    }

    /// [`ModelBased::new`] with step means under a window map, shrunk toward
    /// their window's value with weight at most `step_prior` (0: none).
    pub fn with_step_prior(mut self, step_prior: f64) -> Self {
        if self.map == ModelMap::CellWindow && step_prior > 0.0 {
            self.step_prior = step_prior;
            self.step_means = vec![0.0; self.cells * self.steps];
            self.step_arrivals = vec![0; self.cells * self.steps];
        }
        self
    }

    /// Arrivals observed at `cell`.
    pub fn visits(&self, cell: usize) -> u32 {
        self.count[cell]
    }

    /// The mean reward observed on arriving at `cell` (None if never).
    pub fn mean(&self, cell: usize) -> Option<f64> {
        (self.count[cell] > 0).then(|| self.means[cell])
    }

    /// Records the reward of arriving at `cell` after `done` steps (1..=T).
    pub fn observe(&mut self, cell: usize, done: usize, reward: f64) {
        if self.map == ModelMap::CellStep
            && let Some(m) = self.mean(cell)
        {
            self.step_sum[done] += reward - m;
            self.step_count[done] += 1;
        }
        self.count[cell] = self.count[cell].saturating_add(1);
        let w = (1.0 / f64::from(self.count[cell])).max(self.forgetting);
        self.means[cell] += w * (reward - self.means[cell]);
        if self.map == ModelMap::CellWindow {
            let i = (done.max(1) - 1) / self.window * self.cells + cell;
            self.win_count[i] = self.win_count[i].saturating_add(1);
            let w = (1.0 / f64::from(self.win_count[i])).max(self.forgetting);
            self.win_means[i] += w * (reward - self.win_means[i]);
            if self.step_prior > 0.0 {
                let i = (done.max(1) - 1) * self.cells + cell;
                self.step_arrivals[i] = self.step_arrivals[i].saturating_add(1);
                let w = (1.0 / f64::from(self.step_arrivals[i])).max(self.forgetting);
                self.step_means[i] += w * (reward - self.step_means[i]);
            }
        }
    }

    /// The per-step correction at `done` steps (0 without data).
    fn correction(&self, done: usize) -> f64 {
        match self.map {
            ModelMap::Cell | ModelMap::CellWindow => 0.0,
            ModelMap::CellStep => {
                let n = self.step_count[done];
                if n == 0 { 0.0 } else { self.step_sum[done] / f64::from(n) }
            }
        }
    }

    /// The value of every cell for planning with `kappa` (0: the map's own
    /// means), test helper: [`ModelBased::values_at`] of a cell map.
    #[cfg(test)]
    fn cell_values(&self, kappa: f64) -> Vec<f64> {
        let mut out = Vec::new();
        self.values_at(1, kappa, self.best_and_range(), &mut out);
        out
    }

    /// The best cell mean and the range of the cell means (0 and 1 before
    /// any data).
    fn best_and_range(&self) -> (f64, f64) {
        let means: Vec<f64> = (0..self.cells).filter_map(|c| self.mean(c)).collect();
        let hi = means.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lo = means.iter().copied().fold(f64::INFINITY, f64::min);
        if means.is_empty() { (0.0, 1.0) } else { (hi, (hi - lo).max(f64::MIN_POSITIVE)) }
    }

    /// The value of every cell for arriving after `done` steps, into `out`:
    /// its mean plus kappa R / sqrt(visits) (never visited: the best mean plus
    /// kappa R), or with `map = "cell-window"` its window's mean plus the
    /// bonus (a window without data: the cell's mean, or the best, plus
    /// kappa R); with step means, the step's mean shrunk toward that
    /// window value. `(hi, range)`: [`ModelBased::best_and_range`].
    fn values_at(&self, done: usize, kappa: f64, spread: (f64, f64), out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.cells).map(|c| self.value_at(c, done, kappa, spread)));
    }

    /// Cell c's value of [`ModelBased::values_at`].
    #[inline]
    fn value_at(&self, c: usize, done: usize, kappa: f64, (hi, range): (f64, f64)) -> f64 {
        if self.map == ModelMap::CellWindow {
            let base = (done.max(1) - 1) / self.window * self.cells;
            let (m, weight) = self.window_value(base + c, c);
            if self.step_prior > 0.0 && weight > 0.0 {
                // The step's mean, shrunk toward its window's value.
                let i = (done.max(1) - 1) * self.cells + c;
                let n = f64::from(self.step_arrivals[i]);
                let q = self.step_prior.min(weight);
                let m = (n * self.step_means[i] + q * m) / (n + q);
                return m + kappa * range / (n + q).sqrt();
            }
            if weight > 0.0 {
                return m + kappa * range / weight.sqrt();
            }
            return self.mean(c).unwrap_or(hi) + kappa * range;
        }
        match self.mean(c) {
            Some(m) => m + kappa * range / f64::from(self.count[c]).sqrt(),
            None => hi + kappa * range,
        }
    }

    /// A window's value for cell c (`i` = its index in `win_means`) and the
    /// observations it counts: its own mean, shrunk toward the cell's with
    /// the prior (0 observations: no data in the window or the cell).
    fn window_value(&self, i: usize, c: usize) -> (f64, f64) {
        let n = f64::from(self.win_count[i]);
        let p = self.prior.min(f64::from(self.count[c]));
        // Without the prior the window's own mean (bit for bit the map
        // before the prior existed).
        if n > 0.0 && p == 0.0 {
            return (self.win_means[i], n);
        }
        if n + p > 0.0 {
            return ((n * self.win_means[i] + p * self.means[c]) / (n + p), n + p);
        }
        (0.0, 0.0)
    }

    /// Plans over (cell, step) and writes Q((c, t), a) into `q` (a
    /// cell-time table: row t * cells + c) for every allowed move of every
    /// state reachable from the start; other entries keep whatever they held
    /// (never chosen: masked, or never reached). `kappa` is the bonus.
    pub fn plan(&mut self, q: &mut QTable, world: &dyn World, kappa: f64) {
        let (cells, steps) = (self.cells, self.steps);
        debug_assert_eq!(q.states, cells * (steps + 1));
        if self.scratch.first.len() != steps + 1 {
            *self.scratch = Scratch::build(world, cells, steps);
        }
        // The means' spread is computed once per plan; a cell map's values
        // once, a windowed map's at each window boundary.
        let spread = self.best_and_range();
        let mut values = Vec::with_capacity(cells);
        let end = world.end() as u32;
        // With step means every step has its own values: only those of the
        // cells the moves into step t reach are computed (the states at t).
        let per_step = self.map == ModelMap::CellWindow && self.step_prior > 0.0;
        if per_step {
            values.resize(cells, 0.0);
        }
        for t in (1..=steps).rev() {
            if per_step {
                let Scratch { reach, next, first, .. } = &*self.scratch;
                if t < steps {
                    for r in &reach[first[t]..first[t + 1]] {
                        values[r.cell as usize] = self.value_at(r.cell as usize, t, kappa, spread);
                    }
                } else {
                    for r in &reach[first[t - 1]..first[t]] {
                        let moves = &next[r.at as usize..][..r.mask.count() as usize];
                        for &n in moves.iter().filter(|&&n| n != end) {
                            values[n as usize] = self.value_at(n as usize, t, kappa, spread);
                        }
                    }
                }
            } else if values.is_empty() || (self.map == ModelMap::CellWindow && t % self.window == 0) {
                self.values_at(t, kappa, spread, &mut values);
            }
            let corr = self.correction(t);
            let Scratch { value, reach, next: nexts, first } = &mut *self.scratch;
            let (before, after) = value.split_at_mut(t * cells);
            let now = &mut before[(t - 1) * cells..];
            for r in &reach[first[t - 1]..first[t]] {
                let width = q.actions;
                let row = &mut q.q[((t - 1) * cells + r.cell as usize) * width..][..width];
                let mut best = f64::NEG_INFINITY;
                for (a, &next) in r.mask.iter().zip(&nexts[r.at as usize..]) {
                    let v = if next == end { 0.0 } else { values[next as usize] + corr + after[next as usize] };
                    row[a] = v;
                    best = best.max(v);
                }
                now[r.cell as usize] = if best == f64::NEG_INFINITY { 0.0 } else { best };
            }
        }
    }

    /// V(c, t) of the last plan.
    pub fn planned_value(&self, cell: usize, done: usize) -> f64 {
        self.scratch.value[done * self.cells + cell]
    }
}

impl UpdateRule for ModelBased {
    const NAME: &'static str = "model";
    const ABOUT: &'static str = "a map of the mean reward on arriving at each cell, planned over (cell, step) under the \
         deadline mask every episode, optimistic where little is known; needs state = \"cell-time\", a mean and a \
         counter per cell; ignores alpha and gamma";
    type Params = ModelParams;

    fn check(_: &ModelParams, spec: &LearnerSpec) -> Result<(), ConfigError> {
        if spec.states.kind != StateKind::CellTime {
            return Err(ConfigError::invalid(
                "[learning] state",
                "\"cell\"",
                "update = \"model\" plans over (cell, step) and acts on that plan: it needs state = \"cell-time\"",
            ));
        }
        Ok(())
    }

    fn memory(p: &ModelParams, spec: &LearnerSpec, _table_bytes: u64) -> Option<(String, u64)> {
        let steps = spec.states.steps as u64;
        let (windows, per_step) = match p.model_map {
            ModelMap::CellWindow => (steps.div_ceil(p.model_window.max(1) as u64), 0),
            ModelMap::CellStep => (0, steps + 1),
            ModelMap::Cell => (0, 0),
        };
        let (cells, states) = (spec.states.cells as u64, spec.states.count() as u64);
        // A mean (8 B) and a count (4 B) per cell (and window, and step),
        // V(c, t) and the reachable states with their moves (at most every
        // state).
        // With step means: a mean and a count per (cell, step).
        let step_means = if p.model_map == ModelMap::CellWindow && p.model_step_prior > 0.0 { steps } else { 0 };
        let bytes = cells * 12 * (1 + windows + step_means) + per_step * 12 + states * 8 + states * 24;
        Some((format!("model: reward map, plan values and reachable states ({windows} windows)"), bytes))
    }

    fn new(p: &ModelParams, spec: &LearnerSpec, _start: &QTable) -> Self {
        ModelBased::new(
            spec.states.cells,
            spec.states.steps,
            p.bonus,
            p.model_map,
            p.model_forgetting,
            p.model_window,
            p.model_prior,
        )
        .with_step_prior(p.model_step_prior)
    }

    #[inline]
    fn learn(
        &mut self,
        _q: &mut QTable,
        tr: Transition,
        _rate: &mut StepSize<'_>,
        _gamma: f64,
        _episode_over: bool,
        _rng: &mut SimRng,
    ) {
        // The landing move earns 0 by definition: nothing to learn of it.
        if !tr.terminated {
            self.observe(tr.next_state % self.cells, tr.next_state / self.cells, tr.reward);
        }
    }

    fn end_episode(&mut self, q: &mut QTable, world: &dyn World, last: bool) {
        let kappa = if last { 0.0 } else { self.bonus };
        self.plan(q, world, kappa);
    }
}

/// A mask-respecting helper for tests: the greedy move of a planned table.
#[cfg(test)]
fn best(q: &QTable, state: usize, mask: ActionMask) -> usize {
    let row = q.row(state);
    mask.iter().fold(mask.nth(0), |b, a| if row[a] > row[b] { a } else { b })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::ACTIONS;

    /// A 1-D corridor of `n` cells (0..n), moves 0 = right, 1 = left (2, 3
    /// never allowed), the end at cell n - 1, the deadline mask of a window
    /// of `steps`.
    struct Corridor {
        n: usize,
        steps: usize,
    }

    impl World for Corridor {
        fn start(&self) -> usize {
            0
        }
        fn end(&self) -> usize {
            self.n - 1
        }
        fn next(&self, cell: usize, a: usize) -> usize {
            if a == 0 { cell + 1 } else { cell - 1 }
        }
        fn allowed(&self, cell: usize, t: usize) -> ActionMask {
            let mut m = ActionMask::NONE;
            let left = self.steps - t;
            if cell + 1 < self.n && self.n - 1 - (cell + 1) <= left {
                m.insert(0);
            }
            if cell > 0 && self.n - 1 - (cell - 1) <= left {
                m.insert(1);
            }
            m
        }
    }

    #[test]
    fn plans_by_hand_over_a_corridor() {
        // Cells 0 1 2 3, start 0, end 3, window 5: the flight 0 -> 1 -> 2 -> 1 -> 2 -> 3
        // (two spare moves) is the only one through cell 2 twice.
        let w = Corridor { n: 4, steps: 5 };
        let mut m = ModelBased::new(4, 5, 0.0, ModelMap::Cell, 0.0, 1, 0.0);
        m.observe(1, 1, 1.0);
        m.observe(2, 2, 10.0);
        m.observe(0, 1, 4.0);
        // A (wrongly recorded) high reward at the end cell: landing must still
        // be worth 0 and end the flight's value.
        m.observe(3, 3, 50.0);
        let mut q = QTable::new(4 * 6, 0.0);
        m.plan(&mut q, &w, 0.0);
        // From (cell 0, 0 steps): right = 1 + V(1, 1). Best from cell 1 at step 1
        // with 4 moves left: 2 (10), then 1 (1) or 3 (land)... the DP's value:
        // 0 -> 1 -> 2 -> 1 -> 2 -> 3 = 1 + 10 + 1 + 10 + 0 = 22.
        assert_eq!(q.q[0], 22.0);
        // Landing earns 0 and does not bootstrap: landing from (cell 2, 2 steps
        // done) is worth 0, not the end cell's 50 (nor anything after it),
        // while turning back is worth 1 + 10 = 11.
        assert_eq!(q.q[(2 * 4 + 2) * ACTIONS], 0.0);
        assert_eq!(q.q[(2 * 4 + 2) * ACTIONS + 1], 11.0);
        assert_eq!(m.planned_value(1, 1), 21.0);
        // At (cell 2, step 4) only landing is allowed: the higher value of
        // moving left (cell 1, mean 1) is masked and not written.
        assert_eq!(w.allowed(2, 5).iter().collect::<Vec<_>>(), vec![0]);
        assert_eq!(q.q[(4 * 4 + 2) * ACTIONS + 1], 0.0);
        // At (cell 1, 1 step done) the plan goes right, to the best cell.
        assert_eq!(best(&q, 4 + 1, w.allowed(1, 2)), 0);
    }

    #[test]
    fn a_masked_higher_value_is_never_used() {
        // Window 3 from cell 0 to cell 3: exactly 3 moves, no detour; cell 0's
        // high mean can never be revisited.
        let w = Corridor { n: 4, steps: 3 };
        let mut m = ModelBased::new(4, 3, 0.0, ModelMap::Cell, 0.0, 1, 0.0);
        m.observe(0, 1, 100.0);
        m.observe(1, 1, 1.0);
        m.observe(2, 2, 2.0);
        let mut q = QTable::new(4 * 4, 0.0);
        m.plan(&mut q, &w, 0.0);
        assert_eq!(q.q[0], 3.0);
    }

    #[test]
    fn the_bonus_makes_unvisited_cells_optimistic() {
        let mut m = ModelBased::new(4, 5, 1.0, ModelMap::Cell, 0.0, 1, 0.0);
        m.observe(1, 1, 5.0);
        m.observe(1, 1, 5.0);
        m.observe(1, 1, 5.0);
        m.observe(1, 1, 5.0);
        m.observe(2, 2, 1.0);
        // Means: cell 1 = 5 (n 4), cell 2 = 1 (n 1): R = 4; values 5 + 4 / 2 = 7,
        // 1 + 4 = 5; cell 0 never visited: 5 + 4 = 9.
        assert_eq!(m.cell_values(1.0), vec![9.0, 7.0, 5.0, 9.0]);
        // Without the bonus an unvisited cell takes the best mean.
        assert_eq!(m.cell_values(0.0), vec![5.0, 5.0, 1.0, 5.0]);
    }

    #[test]
    fn step_corrections_by_hand() {
        let mut m = ModelBased::new(4, 5, 0.0, ModelMap::CellStep, 0.0, 1, 0.0);
        m.observe(1, 1, 4.0); // first visit: no residual yet
        m.observe(1, 3, 6.0); // residual 6 - 4 = 2 at step 3
        m.observe(1, 3, 2.0); // mean now 5: residual -3 at step 3
        assert_eq!(m.correction(3), -0.5);
        assert_eq!(m.correction(2), 0.0);
        assert_eq!(m.mean(1), Some(4.0));
    }

    /// 4 cells, T = 4, windows of 2 steps, prior 2, kappa 1, with step
    /// means at `step_prior`: four arrivals, cell means 14/3 (n 3) and 0
    /// (n 1), so hi = R = 14/3.
    fn four_arrivals(step_prior: f64) -> ModelBased {
        let mut m = ModelBased::new(4, 4, 1.0, ModelMap::CellWindow, 0.0, 2, 2.0).with_step_prior(step_prior);
        m.observe(1, 1, 4.0);
        m.observe(1, 2, 8.0);
        m.observe(1, 3, 2.0);
        m.observe(2, 1, 0.0);
        m
    }

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }

    #[test]
    fn a_window_prior_shrinks_toward_the_cell_mean_by_hand() {
        let m = four_arrivals(0.0);
        let spread = m.best_and_range();
        let r = 14.0 / 3.0;
        let mut v = Vec::new();
        m.values_at(1, 1.0, spread, &mut v);
        // Window 0, cell 1: n = 2 (mean 6), p = min(2, 3) = 2:
        // (2 * 6 + 2 * 14/3) / 4 = 16/3, bonus R / sqrt(4).
        close(v[1], 16.0 / 3.0 + r / 2.0);
        // Cell 2: n = 1 (mean 0), p = min(2, 1) = 1: 0, bonus R / sqrt(2).
        close(v[2], r / 2f64.sqrt());
        // Cell 0 never visited: hi + R.
        close(v[0], 2.0 * r);
        m.values_at(3, 0.0, spread, &mut v);
        // Window 1, cell 1: n = 1 (mean 2), p = 2: (2 + 2 * 14/3) / 3 = 34/9.
        close(v[1], 34.0 / 9.0);
        // Window 1, cell 2: no data in the window, the cell's mean alone.
        close(v[2], 0.0);
        // Prior 0: the window's own mean (the map without shrinkage).
        let mut plain = m.clone();
        plain.prior = 0.0;
        plain.values_at(3, 0.0, spread, &mut v);
        close(v[1], 2.0);
    }

    #[test]
    fn a_plan_with_step_means_is_the_dp_on_every_cells_values() {
        // A corridor of 6 cells over 8 steps, windows of 3, step means: the
        // plan computes values only at the states it reaches; the DP below
        // computes every cell's at every step, over every state.
        let w = Corridor { n: 6, steps: 8 };
        let mut m = ModelBased::new(6, 8, 0.7, ModelMap::CellWindow, 0.0, 3, 2.0).with_step_prior(1.5);
        for (i, (c, t)) in [(1, 1), (2, 2), (1, 3), (2, 4), (3, 5), (4, 6), (2, 2), (3, 3)].into_iter().enumerate() {
            m.observe(c, t, 1.0 + i as f64 * 0.37);
        }
        let mut q = QTable::new(6 * 9, -7.0);
        m.plan(&mut q, &w, 0.7);
        let spread = m.best_and_range();
        let (mut v, mut vals) = (vec![0.0; 6 * 9], Vec::new());
        let mut want = vec![[f64::NAN; ACTIONS]; 6 * 9];
        for t in (1..=8).rev() {
            m.values_at(t, 0.7, spread, &mut vals);
            for c in 0..6 {
                let mut best = f64::NEG_INFINITY;
                for a in w.allowed(c, t).iter() {
                    let n = w.next(c, a);
                    let x = if n == w.end() { 0.0 } else { vals[n] + v[t * 6 + n] };
                    want[(t - 1) * 6 + c][a] = x;
                    best = best.max(x);
                }
                v[(t - 1) * 6 + c] = if best == f64::NEG_INFINITY { 0.0 } else { best };
            }
        }
        // Every state the flight can reach from the start.
        let mut at = vec![0];
        for t in 0..8 {
            let mut next = Vec::new();
            for &c in &at {
                for a in w.allowed(c, t + 1).iter() {
                    assert_eq!(q.q[(t * 6 + c) * ACTIONS + a], want[t * 6 + c][a], "({c}, {t}) move {a}");
                    let n = w.next(c, a);
                    if n != w.end() && !next.contains(&n) {
                        next.push(n);
                    }
                }
                assert_eq!(m.planned_value(c, t), v[t * 6 + c], "V({c}, {t})");
            }
            at = next;
        }
        assert!(q.q[0] > 0.0);
    }

    #[test]
    fn step_means_shrink_toward_their_window_by_hand() {
        // As above, with step means and a step prior of 1.
        let m = four_arrivals(1.0);
        let spread = m.best_and_range();
        let r = 14.0 / 3.0;
        let mut v = Vec::new();
        // Step 1, cell 1: one arrival (4), its window's value 16/3 counting
        // 4 observations, q = min(1, 4) = 1: (4 + 16/3) / 2 = 14/3, bonus R / sqrt(2).
        m.values_at(1, 1.0, spread, &mut v);
        close(v[1], 14.0 / 3.0 + r / 2f64.sqrt());
        // Step 2, cell 1: (8 + 16/3) / 2 = 20/3; cell 2 never arrived at
        // step 2: its window's value 0 with the step's bonus R / sqrt(1).
        m.values_at(2, 1.0, spread, &mut v);
        close(v[1], 20.0 / 3.0 + r / 2f64.sqrt());
        close(v[2], r);
        // Step 4, cell 1: no arrival, the window's value 34/9 alone.
        m.values_at(4, 0.0, spread, &mut v);
        close(v[1], 34.0 / 9.0);
        // Cell 0 never visited: hi + R, as without step means.
        close(v[0], 14.0 / 3.0);
        // A step prior of 0 is the windows' map bit for bit.
        let plain = ModelBased::new(4, 4, 1.0, ModelMap::CellWindow, 0.0, 2, 2.0).with_step_prior(0.0);
        assert!(plain.step_means.is_empty());
    }
}
