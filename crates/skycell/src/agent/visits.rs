//! A learning rate per (state, action) that falls as 1 / visits:
//! alpha(s, a) = max(alpha_final, alpha / n(s, a)), n counting the updates of
//! (s, a) including this one. With alpha = 1 and alpha_final = 0 each value
//! is the plain average of its targets (the Robbins-Monro conditions hold
//! for any alpha in (0, 1]); alpha_final > 0 keeps tracking the changing
//! targets of the other ABSs. Needs a visit counter per table entry.

use serde::{Deserialize, Serialize};

/// Visit counts of one ABS, `n[state * A + action]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Visits {
    n: Vec<u32>,
    /// Actions per state, A.
    #[serde(default = "super::four")]
    actions: usize,
}

impl Visits {
    /// No visits yet over `states` states of `actions` actions.
    pub fn new(states: usize, actions: usize) -> Self {
        Self { n: vec![0; states * actions], actions }
    }

    /// Counts a visit of (state, action) and returns its learning rate.
    #[inline]
    pub fn rate(&mut self, state: usize, action: usize, alpha: f64, alpha_final: f64) -> f64 {
        let c = &mut self.n[state * self.actions + action];
        *c = c.saturating_add(1);
        (alpha / f64::from(*c)).max(alpha_final)
    }

    /// Visits of (state, action) so far.
    pub fn count(&self, state: usize, action: usize) -> u32 {
        self.n[state * self.actions + action]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::{QTable, Transition};
    use crate::geometry::ActionMask;

    #[test]
    fn one_over_visits_averages_the_targets() {
        let mut v = Visits::new(2, 4);
        let mut q = QTable::new(2, 100.0);
        for (i, r) in [2.0, 4.0, 9.0].into_iter().enumerate() {
            let tr = Transition {
                state: 1,
                action: 3,
                reward: r,
                next_state: 0,
                next_mask: ActionMask::NONE,
                terminated: true,
            };
            let a = v.rate(1, 3, 1.0, 0.0);
            assert_eq!(a, 1.0 / (i + 1) as f64);
            q.update(&tr, a, 0.9);
        }
        // The initial 100 is forgotten at the first visit; then the mean.
        assert!((q.q[7] - 5.0).abs() < 1e-12);
        assert_eq!(v.count(1, 3), 3);
        assert_eq!(v.rate(0, 0, 0.5, 0.1), 0.5);
        assert_eq!(v.rate(0, 0, 0.5, 0.1), 0.25);
        for _ in 0..10 {
            v.rate(0, 0, 0.5, 0.1);
        }
        assert_eq!(v.rate(0, 0, 0.5, 0.1), 0.1);
    }
}
