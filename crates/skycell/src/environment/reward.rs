//! The reward (paper eqs. 13, 22, 23, docs/model.md 7):
//! r_j = beta_rate F1_j - beta_distance F2_j - beta_collision F3_j, with F1
//! the achieved sum-rate of ABS j's users in the step (bits/s/Hz), F2 the
//! squared distance from the new position to the final one (in
//! `[reward] distance_unit`) and F3 = 1 if any other flying ABS is closer than
//! `[abs] d_min_m`. A landed ABS earns 0. With `[reward] rate_of = "all"`
//! F1 is every ABS's users' achieved sum-rate (the team's total), or with
//! `others_weight = w < 1` the ABS's own plus w times the others'. With
//! `rate_of = "difference"` F1 is the ABS's own users' rate minus the rate
//! its interference took from the others' users in the step (the
//! environment's `harm`): the team's total less the others' rates with this
//! ABS silent (their powers and users as they chose them), a term its move
//! changes only through the others' allocation, which reacts to it
//! (`crates/skycell/tests/difference_reward.rs` measures how much). The
//! environment subtracts `[reward] beta_energy` times the step's propulsion
//! energy in kJ (docs/model.md 12; 0 by default).

use crate::config::{RateOf, RewardConfig};

/// The reward weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// beta_rate, per bit/s/Hz.
    pub rate: f64,
    /// beta_distance, per squared distance unit.
    pub distance: f64,
    /// beta_collision.
    pub collision: f64,
    /// Whose sum-rate is F1.
    pub rate_of: RateOf,
    /// The others' weight in F1 with `rate_of = All` (w times their rates)
    /// and `Difference` (w times the rate taken from them).
    pub others_weight: f64,
    /// beta_energy, per kJ of the step's propulsion energy (docs/model.md 12).
    pub beta_energy: f64,
}

impl From<&RewardConfig> for RewardWeights {
    fn from(r: &RewardConfig) -> Self {
        Self {
            rate: r.beta_rate,
            distance: r.beta_distance,
            collision: r.beta_collision,
            rate_of: r.rate_of,
            others_weight: r.others_weight,
            beta_energy: r.beta_energy,
        }
    }
}

impl RewardWeights {
    /// ABS j's F1 from every ABS's achieved rate of the step (a landed ABS's
    /// is 0) and, for `rate_of = "difference"`, the rate each ABS's
    /// interference took from the others' users (`harm`). A planner that
    /// knows only expected rates passes `None`: the difference reward then
    /// counts as the (weighed) team's total, to which it is aligned (the two
    /// differ by a term ABS j's move does not change).
    #[inline]
    pub fn f1(&self, rates: &[f64], harm: Option<&[f64]>, j: usize) -> f64 {
        match (self.rate_of, harm) {
            (RateOf::Own, _) => rates[j],
            (RateOf::Difference, Some(h)) => rates[j] - self.others_weight * h[j],
            // The team's total, summed in ABS order.
            (RateOf::All | RateOf::Difference, _) if self.others_weight == 1.0 => rates.iter().sum(),
            (RateOf::All | RateOf::Difference, _) => {
                let others: f64 = rates.iter().enumerate().filter(|&(i, _)| i != j).map(|(_, r)| r).sum();
                rates[j] + self.others_weight * others
            }
        }
    }

    /// The reward of a flying ABS.
    #[inline]
    pub fn reward(&self, rate: f64, distance2: f64, collided: bool) -> f64 {
        self.rate * rate - self.distance * distance2 - if collided { self.collision } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_weights() {
        let w = RewardWeights::from(&RewardConfig::default());
        assert_eq!(w.reward(3.0, 16.0, false), 30.0 - 4.0);
        assert_eq!(w.reward(3.0, 16.0, true), 30.0 - 4.0 - 1000.0);
        assert_eq!(w.reward(0.0, 0.0, false), 0.0);
        assert_eq!(w.f1(&[3.0, 4.0, 0.0], None, 1), 4.0);
    }

    #[test]
    fn the_team_f1_is_every_abs_rate() {
        let r = RewardConfig { rate_of: RateOf::All, ..RewardConfig::default() };
        let w = RewardWeights::from(&r);
        assert_eq!(w.f1(&[3.0, 4.0, 0.0], None, 1), 7.0);
        assert_eq!(w.f1(&[3.0, 4.0, 0.0], None, 2), 7.0);
    }

    #[test]
    fn a_mixed_f1_weighs_the_others() {
        let r = RewardConfig { rate_of: RateOf::All, others_weight: 0.5, ..RewardConfig::default() };
        let w = RewardWeights::from(&r);
        assert_eq!(w.f1(&[3.0, 4.0, 1.0], None, 0), 3.0 + 0.5 * 5.0);
        assert_eq!(w.f1(&[3.0, 4.0, 1.0], None, 1), 4.0 + 0.5 * 4.0);
        let none = RewardWeights { others_weight: 0.0, ..w };
        assert_eq!(none.f1(&[3.0, 4.0, 1.0], None, 2), 1.0);
    }

    #[test]
    fn the_difference_f1_takes_off_the_weighed_harm() {
        let text = "[reward]\nrate_of = \"difference\"\nothers_weight = 0.5\n";
        let c = crate::config::Config::from_toml_with_overrides(text, &[]).unwrap();
        let w = RewardWeights::from(&c.reward);
        assert_eq!(w.rate_of, RateOf::Difference);
        assert_eq!(w.f1(&[3.0, 4.0], Some(&[1.0, 0.5]), 0), 3.0 - 0.5 * 1.0);
        assert_eq!(w.f1(&[3.0, 4.0], Some(&[1.0, 0.5]), 1), 4.0 - 0.5 * 0.5);
        // Without the counterfactual (a planner): the weighed team's total
        // it is aligned with.
        assert_eq!(w.f1(&[3.0, 4.0], None, 1), 4.0 + 0.5 * 3.0);
        // A weight needs rate_of = "all" or "difference".
        let own = crate::config::Config::from_toml_with_overrides("[reward]\nothers_weight = 0.5\n", &[]).unwrap();
        let e = own.validate().unwrap_err().to_string();
        assert!(e.contains("others_weight") && e.contains("difference"), "{e}");
    }
}
