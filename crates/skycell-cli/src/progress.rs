//! Progress on the terminal: an observer of the training.

use std::ops::ControlFlow;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use skycell::training::{EpisodeRecord, Observer, Trainer};

/// A progress bar with episodes/s, the running average sum-rate and the ETA.
/// Draws nothing when `quiet` or when stderr is not a terminal.
pub struct Progress {
    bar: ProgressBar,
    window: Vec<f64>,
    next: usize,
}

impl Progress {
    /// A bar over `total` episodes (starting at `done`).
    pub fn new(total: usize, done: usize, quiet: bool) -> Self {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} episodes  {per_sec}  avg sum-rate {msg}  ETA {eta}")
                .expect("a valid template"),
        );
        bar.set_position(done as u64);
        Self { bar, window: Vec::with_capacity(100), next: 0 }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Observer for Progress {
    fn on_episode(&mut self, r: &EpisodeRecord, _trainer: &Trainer) -> ControlFlow<()> {
        if self.window.len() < 100 {
            self.window.push(r.avg_sum_rate);
        } else {
            self.window[self.next] = r.avg_sum_rate;
            self.next = (self.next + 1) % 100;
        }
        if r.episode.is_multiple_of(25) {
            let avg = self.window.iter().sum::<f64>() / self.window.len() as f64;
            self.bar.set_message(format!("{avg:.2} bit/s/Hz"));
        }
        self.bar.inc(1);
        ControlFlow::Continue(())
    }
}
