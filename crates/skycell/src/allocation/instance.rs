//! One allocation instance as data (the `skycell alloc` tool's JSON), checked
//! before it is solved.

use serde::{Deserialize, Serialize};

use super::{DualStop, NO_USER, Problem, Scratch, dual, exact};
use crate::config::Method;
use crate::error::InstanceError;

/// An allocation instance: K users x N sub-channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instance {
    /// Linear channel power gains |h|^2, `gain[k][n]`.
    pub gain: Vec<Vec<f64>>,
    /// Interference power at user k on sub-channel n, watts (all zero if
    /// absent).
    #[serde(default)]
    pub interference_w: Option<Vec<Vec<f64>>>,
    /// Noise power per sub-channel, watts.
    pub noise_w: f64,
    /// Power budget, watts.
    pub p_max_w: f64,
    /// The solver ("exact" if absent).
    #[serde(default)]
    pub method: Option<Method>,
}

/// The solution of an instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// Power per sub-channel, watts.
    pub power_w: Vec<f64>,
    /// Served user per sub-channel, or null where it gets no power.
    pub user: Vec<Option<usize>>,
    /// Sum-rate, bits/s/Hz.
    pub sum_rate: f64,
    /// Dual method: iterations taken (absent for exact).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
}

fn bad(field: impl Into<String>, rule: impl Into<String>) -> InstanceError {
    InstanceError::Invalid { field: field.into(), rule: rule.into() }
}

impl Instance {
    /// Checks shapes and values; returns (K, N, normalised gains h = g / (I + noise)).
    pub fn normalised(&self) -> Result<(usize, usize, Vec<f64>), InstanceError> {
        let k = self.gain.len();
        if k == 0 {
            return Err(bad("gain", "needs at least one user (row)"));
        }
        let n = self.gain[0].len();
        if n == 0 {
            return Err(bad("gain[0]", "needs at least one sub-channel (column)"));
        }
        if k * n > 1 << 24 {
            return Err(bad("gain", format!("{k} x {n} entries exceed the limit of 2^24")));
        }
        if !(self.noise_w.is_finite() && self.noise_w > 0.0) {
            return Err(bad("noise_w", format!("is {}; must be finite and > 0", self.noise_w)));
        }
        if !(self.p_max_w.is_finite() && self.p_max_w > 0.0) {
            return Err(bad("p_max_w", format!("is {}; must be finite and > 0", self.p_max_w)));
        }
        if let Some(i) = &self.interference_w
            && i.len() != k
        {
            return Err(bad(
                "interference_w",
                format!("has {} rows; must have one per user ({k}), like `gain`", i.len()),
            ));
        }
        let mut h = Vec::with_capacity(k * n);
        for (u, row) in self.gain.iter().enumerate() {
            if row.len() != n {
                return Err(bad(
                    format!("gain[{u}]"),
                    format!("has {} entries; every row must have N = {n}", row.len()),
                ));
            }
            let irow = self.interference_w.as_ref().map(|i| &i[u]);
            if let Some(ir) = irow
                && ir.len() != n
            {
                return Err(bad(
                    format!("interference_w[{u}]"),
                    format!("has {} entries; must have N = {n}", ir.len()),
                ));
            }
            for s in 0..n {
                let g = row[s];
                if !(g.is_finite() && g >= 0.0) {
                    return Err(bad(format!("gain[{u}][{s}]"), format!("is {g}; must be finite and >= 0")));
                }
                let i = irow.map_or(0.0, |r| r[s]);
                if !(i.is_finite() && i >= 0.0) {
                    return Err(bad(format!("interference_w[{u}][{s}]"), format!("is {i}; must be finite and >= 0")));
                }
                let v = g / (i + self.noise_w);
                if !v.is_finite() {
                    return Err(bad(format!("gain[{u}][{s}]"), "gives an infinite SINR with this noise_w"));
                }
                h.push(v);
            }
        }
        Ok((k, n, h))
    }

    /// Solves the instance with its method.
    pub fn solve(&self) -> Result<Solution, InstanceError> {
        let (k, n, h) = self.normalised()?;
        let mut power = vec![0.0; n];
        let mut user = vec![NO_USER; n];
        let problem = Problem { h: &h, k, n, p_max: self.p_max_w };
        let (sum_rate, iterations) = match self.method.unwrap_or(Method::Exact) {
            Method::Exact => (exact(problem, &mut power, &mut user, &mut Scratch::new(n)), None),
            Method::Dual => {
                let d = crate::config::AllocationConfig::default();
                let stop = DualStop { tolerance: d.dual_tolerance, max_iterations: d.dual_max_iterations };
                let out = dual(problem, stop, &mut power, &mut user);
                (out.sum_rate, Some(out.iterations))
            }
        };
        Ok(Solution {
            power_w: power,
            user: user.iter().map(|&u| if u == NO_USER { None } else { Some(u as usize) }).collect(),
            sum_rate,
            iterations,
        })
    }
}
