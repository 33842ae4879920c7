//! What a training run's summary and convergence figure need of its
//! episodes, gathered one episode at a time in memory that does not grow
//! with the run: a run of 10^7 episodes holds no more than one of 10^4
//! (its rows go to `metrics.csv` as they come).
//!
//! [`ConvergenceTrace`] keeps every episode's average sum-rate and its
//! moving average while the run has at most [`MAX_RAW_POINTS`] episodes;
//! beyond, it keeps [`COLUMNS`] columns (min, max and the moving average at
//! the column's centre), the envelope the figure draws. [`TrainTally`]
//! adds the counts and the moments of the last 10% of episodes.

use crate::stats::{MeanCi, t975};
use crate::training::EpisodeRecord;

/// Up to this many episodes the convergence figure draws each one; beyond,
/// a min / max envelope of [`COLUMNS`] columns (so its SVG stays under
/// 1 MB at 10^7 episodes and still shows the spread).
pub const MAX_RAW_POINTS: usize = 10_000;

/// Columns of a decimated convergence figure (about its plot's width in
/// pixels).
pub const COLUMNS: usize = 900;

/// The moving-average window of a convergence figure over `episodes`.
pub fn smoothing_window(episodes: usize) -> usize {
    (episodes / 50).clamp(1, 100)
}

/// One column of a decimated trace: its centre episode, the min and max of
/// its episodes, and the moving average at the centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column {
    /// The centre episode (half-integer for an even count).
    pub centre: f64,
    /// The lowest average sum-rate of its episodes.
    pub lo: f64,
    /// The highest.
    pub hi: f64,
    /// The moving average at episode `floor(centre)`.
    pub smooth: f64,
}

/// The convergence curve of a run of `total` episodes, fed one episode at
/// a time (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceTrace {
    total: usize,
    window: usize,
    /// Episodes fed so far.
    n: usize,
    /// The last `window` values (ring), and their running sum (the same
    /// additions and subtractions, in the same order, as
    /// [`super::moving_average`]).
    ring: Vec<f64>,
    acc: f64,
    /// Every value and its moving average (`total` <= [`MAX_RAW_POINTS`]).
    raw: Vec<f64>,
    smooth: Vec<f64>,
    /// Episodes per column, and the columns (otherwise).
    per: usize,
    columns: Vec<Column>,
}

impl ConvergenceTrace {
    /// An empty trace of a run of `total` episodes, smoothed over `window`.
    pub fn new(total: usize, window: usize) -> Self {
        let window = window.max(1);
        let decimate = total > MAX_RAW_POINTS;
        let per = if decimate { total.div_ceil(COLUMNS) } else { 1 };
        Self {
            total,
            window,
            n: 0,
            ring: vec![0.0; window],
            acc: 0.0,
            raw: Vec::with_capacity(if decimate { 0 } else { total }),
            smooth: Vec::with_capacity(if decimate { 0 } else { total }),
            per,
            columns: Vec::with_capacity(if decimate { total.div_ceil(per) } else { 0 }),
        }
    }

    /// The trace of `raw`, all at once.
    pub fn of(raw: &[f64], window: usize) -> Self {
        let mut t = Self::new(raw.len(), window);
        raw.iter().for_each(|&v| t.push(v));
        t
    }

    /// The next episode's average sum-rate.
    pub fn push(&mut self, v: f64) {
        let i = self.n;
        let slot = i % self.window;
        self.acc += v;
        if i >= self.window {
            self.acc -= self.ring[slot];
        }
        self.ring[slot] = v;
        let smooth = self.acc / (i + 1).min(self.window) as f64;
        self.n += 1;
        if !self.decimated() {
            self.raw.push(v);
            self.smooth.push(smooth);
            return;
        }
        let c = i / self.per;
        let first = c * self.per;
        let len = self.per.min(self.total.max(self.n).saturating_sub(first)).max(1);
        if i == first {
            let centre = first as f64 + (len - 1) as f64 / 2.0;
            self.columns.push(Column { centre, lo: v, hi: v, smooth });
        }
        let col = self.columns.last_mut().expect("a column was opened");
        col.lo = col.lo.min(v);
        col.hi = col.hi.max(v);
        if i == first + (len - 1) / 2 {
            col.smooth = smooth;
        }
    }

    /// Whether it keeps columns rather than every episode.
    pub fn decimated(&self) -> bool {
        self.total > MAX_RAW_POINTS
    }

    /// Episodes fed.
    pub fn len(&self) -> usize {
        self.n
    }

    /// No episode fed.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The moving-average window.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Every episode's value (empty when decimated).
    pub fn raw(&self) -> &[f64] {
        &self.raw
    }

    /// Every episode's moving average (empty when decimated).
    pub fn smooth(&self) -> &[f64] {
        &self.smooth
    }

    /// The columns (empty unless decimated).
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }
}

/// The plain sum (for the mean: the same additions in the same order as
/// [`MeanCi::of`], so the same bits) and the sums around a shift (the
/// first value, for the variance): the mean and 95% CI of a stream without
/// keeping it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Moments {
    n: usize,
    total: f64,
    shift: f64,
    sum: f64,
    sum2: f64,
}

impl Moments {
    /// One more value.
    pub fn push(&mut self, x: f64) {
        if self.n == 0 {
            self.shift = x;
        }
        let d = x - self.shift;
        self.n += 1;
        self.total += x;
        self.sum += d;
        self.sum2 += d * d;
    }

    /// Mean (as [`MeanCi::of`], bit for bit) and 95% CI (to rounding).
    pub fn mean_ci(&self) -> MeanCi {
        let n = self.n;
        if n == 0 {
            return MeanCi { mean: f64::NAN, ci95: f64::NAN };
        }
        let mean = self.total / n as f64;
        if n == 1 {
            return MeanCi { mean, ci95: 0.0 };
        }
        let var = ((self.sum2 - self.sum * self.sum / n as f64) / (n - 1) as f64).max(0.0);
        MeanCi { mean, ci95: t975(n - 1) * (var / n as f64).sqrt() }
    }
}

/// A training run's episodes as its summary and figure need them, in
/// memory that does not grow with the run (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct TrainTally {
    /// Episodes fed.
    pub episodes: usize,
    /// Environment steps over them.
    pub env_steps: u64,
    /// Steps whose best-response coupling hit its round cap.
    pub best_response_capped: u64,
    /// The first episode of the final 10% (of the run's total).
    tail_from: usize,
    tail: Moments,
    /// The average sum-rate curve.
    pub trace: ConvergenceTrace,
}

impl TrainTally {
    /// An empty tally of a run of `total` episodes.
    pub fn new(total: usize) -> Self {
        Self {
            episodes: 0,
            env_steps: 0,
            best_response_capped: 0,
            tail_from: total - (total / 10).max(1).min(total),
            tail: Moments::default(),
            trace: ConvergenceTrace::new(total, smoothing_window(total)),
        }
    }

    /// The tally of `records`, a whole run.
    pub fn of(records: &[EpisodeRecord]) -> Self {
        let mut t = Self::new(records.len());
        records.iter().for_each(|r| t.push(r));
        t
    }

    /// The next episode.
    pub fn push(&mut self, r: &EpisodeRecord) {
        if self.episodes >= self.tail_from {
            self.tail.push(r.avg_sum_rate);
        }
        self.episodes += 1;
        self.env_steps += r.steps as u64;
        self.best_response_capped += u64::from(r.best_response_capped);
        self.trace.push(r.avg_sum_rate);
    }

    /// Mean and 95% CI of the average sum-rate over the last 10% of the
    /// episodes (exploring).
    pub fn final_avg_sum_rate(&self) -> MeanCi {
        self.tail.mean_ci()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::moving_average;

    fn series(n: usize) -> Vec<f64> {
        (0..n).map(|i| 100.0 + ((i % 97) as f64).sin() * 3.0 + (i as f64).sqrt() * 0.01).collect()
    }

    #[test]
    fn a_short_trace_keeps_every_value_and_the_exact_moving_average() {
        let raw = series(5000);
        let t = ConvergenceTrace::of(&raw, 100);
        assert!(!t.decimated());
        assert_eq!(t.raw(), &raw[..]);
        // Bit for bit the slice's moving average.
        assert_eq!(t.smooth(), &moving_average(&raw, 100)[..]);
    }

    #[test]
    fn a_long_trace_keeps_columns_with_the_extremes_and_the_centre_s_average() {
        let mut raw = series(1_000_003);
        raw[123_456] = 250.0;
        raw[654_321] = -40.0;
        let t = ConvergenceTrace::of(&raw, 100);
        assert!(t.decimated() && t.raw().is_empty());
        let cols = t.columns();
        assert!(cols.len() <= COLUMNS, "{}", cols.len());
        let per = raw.len().div_ceil(COLUMNS);
        let smooth = moving_average(&raw, 100);
        for (c, (col, chunk)) in cols.iter().zip(raw.chunks(per)).enumerate() {
            let lo = chunk.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = chunk.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!((col.lo, col.hi), (lo, hi), "column {c}");
            assert_eq!(col.centre, (c * per) as f64 + (chunk.len() - 1) as f64 / 2.0);
            assert_eq!(col.smooth, smooth[col.centre as usize], "column {c}");
        }
        assert_eq!(cols.len(), raw.chunks(per).len());
        let hi = cols.iter().map(|c| c.hi).fold(f64::NEG_INFINITY, f64::max);
        let lo = cols.iter().map(|c| c.lo).fold(f64::INFINITY, f64::min);
        assert_eq!((lo, hi), (-40.0, 250.0));
    }

    #[test]
    fn streamed_moments_match_the_two_pass_mean_and_ci() {
        for xs in [vec![5.0], vec![1.0, 2.0, 3.0], series(10_000)] {
            let mut m = Moments::default();
            xs.iter().for_each(|&x| m.push(x));
            let (a, b) = (m.mean_ci(), MeanCi::of(&xs));
            assert_eq!(a.mean, b.mean);
            assert!((a.ci95 - b.ci95).abs() <= 1e-9 * b.ci95.abs().max(1e-300), "{a:?} {b:?}");
        }
        assert!(Moments::default().mean_ci().mean.is_nan());
    }

    #[test]
    fn the_tally_counts_and_takes_the_last_tenth() {
        let rec = |e: usize, v: f64| EpisodeRecord {
            episode: e,
            steps: 3,
            avg_sum_rate: v,
            abs: Vec::new(),
            best_response_capped: u32::from(e == 7),
        };
        let records: Vec<EpisodeRecord> = (0..40).map(|e| rec(e, e as f64)).collect();
        let t = TrainTally::of(&records);
        assert_eq!((t.episodes, t.env_steps, t.best_response_capped), (40, 120, 1));
        // The last 4 of 40: 36..=39.
        assert_eq!(t.final_avg_sum_rate().mean, 37.5);
        let one = TrainTally::of(&records[..1]);
        assert_eq!(one.final_avg_sum_rate().mean, 0.0);
    }
}
