//! One frozen draw of every link's large-scale state (docs/model.md 13.3):
//! for each (place, user) pair its LoS state, Bernoulli(P_LoS), and its
//! log-normal shadowing, PL_dB = PL_state_dB + sigma_state z with z ~ N(0, 1).
//!
//! The z of one user over the ABS positions of one level form a Gaussian
//! field with the separable exponential correlation
//! rho_x^|dix| rho_y^|diy|, rho = exp(-cell size / decorrelation distance),
//! built row by row by the two-dimensional first-order autoregression
//! z[i, j] = rho_x z[i-1, j] + rho_y z[i, j-1] - rho_x rho_y z[i-1, j-1]
//!           + sqrt((1 - rho_x^2)(1 - rho_y^2)) w[i, j]
//! (unit variance everywhere). This stands in for the report's exponential
//! correlation in Euclidean distance: the two agree along the axes and the
//! separable form is below it off the axes (Manhattan distance). Levels,
//! users and the LoS states are independent; the GBS's link to each user is
//! one more independent draw. Everything comes from `[channel] shadow_seed`.

use super::{Aerial, Channel, PathLoss, horizontal_m};
use crate::geometry::Grid;
use crate::rng::{SimRng, Stream, normal_pair, stream_rng, unit_f64};

/// The correlation of the shadowing between neighbouring cells `spacing_m`
/// apart for a decorrelation distance `decorrelation_m` (0 for none).
pub fn neighbour_correlation(spacing_m: f64, decorrelation_m: f64) -> f64 {
    if decorrelation_m > 0.0 { (-spacing_m / decorrelation_m).exp() } else { 0.0 }
}

/// The unit-variance field over the grid's cells of one (level, user):
/// `out[cell]`, with neighbour correlations `rho_x` (along x) and `rho_y`.
pub fn field(rng: &mut SimRng, m: usize, rho_x: f64, rho_y: f64, out: &mut [f64]) {
    let (sx, sy) = ((1.0 - rho_x * rho_x).sqrt(), (1.0 - rho_y * rho_y).sqrt());
    let mut spare = None;
    for iy in 0..m {
        for ix in 0..m {
            let w = spare.take().unwrap_or_else(|| {
                let (a, b) = normal_pair(rng);
                spare = Some(b);
                a
            });
            let z = match (ix, iy) {
                (0, 0) => w,
                (_, 0) => rho_x * out[ix - 1] + sx * w,
                (0, _) => rho_y * out[(iy - 1) * m] + sy * w,
                _ => {
                    let (left, below, diag) =
                        (out[iy * m + ix - 1], out[(iy - 1) * m + ix], out[(iy - 1) * m + ix - 1]);
                    rho_x * left + rho_y * below - rho_x * rho_y * diag + sx * sy * w
                }
            };
            out[iy * m + ix] = z;
        }
    }
}

/// A TR 36.777 model with `[channel] shadowing = true`: the scenario's
/// gains are one draw of each (place, user) link's LoS state and
/// shadowing, from `seed`, the shadowing correlated over the grid with
/// `decorrelation_m` ([`draw_gains`]). A link outside that table (none in
/// a scenario: its users stand still) takes the model's mean.
#[derive(Debug, Clone, PartialEq)]
pub struct Shadowed {
    /// The statistical model drawn from.
    pub model: Aerial,
    /// `[channel] shadow_seed`.
    pub seed: u64,
    /// The decorrelation distance over ABS positions, m.
    pub decorrelation_m: f64,
}

impl Channel for Shadowed {
    fn mean_gain(&self, from: [f64; 3], to: [f64; 2]) -> f64 {
        self.model.mean_gain(from, to)
    }
    fn statistical(&self) -> Option<&dyn PathLoss> {
        Some(&self.model)
    }
    fn frozen_gains(
        &self,
        grid: &Grid,
        users: &[[f64; 2]],
        gbs: Option<([f64; 2], f64)>,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        Some(draw_gains(&self.model, grid, users, gbs, self.decorrelation_m, self.seed))
    }
}

/// The path loss (linear) of one drawn link: its LoS state from `u`
/// (uniform 0..1) and its shadowing from `z`.
fn drawn_path_loss(model: &dyn PathLoss, height_m: f64, horizontal: f64, u: f64, z: f64) -> f64 {
    let los = u < model.p_los(height_m, horizontal);
    let pl = if los { model.path_loss_los(height_m, horizontal) } else { model.path_loss_nlos(height_m, horizontal) };
    pl * 10f64.powf(model.shadow_sigma_db(height_m, los) * z / 10.0)
}

/// The drawn mean gains 1/PL of every (place, user) pair, `[place * K + k]`,
/// and of a ground transmitter at (`gbs`, height) to every user.
pub fn draw_gains(
    model: &dyn PathLoss,
    grid: &Grid,
    users: &[[f64; 2]],
    gbs: Option<([f64; 2], f64)>,
    decorrelation_m: f64,
    seed: u64,
) -> (Vec<f64>, Vec<f64>) {
    let (cells, k) = (grid.cells(), users.len());
    let rho_x = neighbour_correlation(grid.dx, decorrelation_m);
    let rho_y = neighbour_correlation(grid.dy, decorrelation_m);
    let mut abs_gain = vec![0.0; grid.places() * k];
    let mut z = vec![0.0; cells];
    for level in 0..grid.levels() {
        for (user, &p) in users.iter().enumerate() {
            let mut rng = stream_rng(seed, Stream::Shadowing, &[level as u64, user as u64]);
            field(&mut rng, grid.m, rho_x, rho_y, &mut z);
            for (cell, &zc) in z.iter().enumerate() {
                let place = grid.place(cell, level);
                let (centre, h) = (grid.centre(place), grid.height_m(place));
                let u = unit_f64(&mut rng);
                abs_gain[place * k + user] = 1.0 / drawn_path_loss(model, h, horizontal_m(centre, p), u, zc);
            }
        }
    }
    let gbs_gain = match gbs {
        None => Vec::new(),
        Some((at, h)) => {
            let mut rng = stream_rng(seed, Stream::Shadowing, &[u64::MAX]);
            users
                .iter()
                .map(|&p| {
                    let (u, z) = (unit_f64(&mut rng), normal_pair(&mut rng).0);
                    1.0 / drawn_path_loss(model, h, horizontal_m(at, p), u, z)
                })
                .collect()
        }
    };
    (abs_gain, gbs_gain)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channel::{Aerial, Deployment};
    use rand::SeedableRng;

    #[test]
    fn the_field_has_unit_variance_and_the_separable_correlation() {
        // Many independent 6x6 fields: the sample variance of each cell and
        // the correlation at lags (1, 0), (0, 2) and (1, 1) against
        // rho_x^|dx| rho_y^|dy|.
        let (m, rho_x, rho_y, n) = (6, 0.6, 0.3, 40_000);
        let mut rng = SimRng::seed_from_u64(7);
        let mut z = vec![0.0; m * m];
        let (mut var, mut c10, mut c02, mut c11) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..n {
            field(&mut rng, m, rho_x, rho_y, &mut z);
            var += z[5 * m + 5] * z[5 * m + 5];
            c10 += z[3 * m + 2] * z[3 * m + 3];
            c02 += z[m + 4] * z[3 * m + 4];
            c11 += z[2 * m + 2] * z[3 * m + 3];
        }
        let f = |s: f64| s / n as f64;
        // Standard errors are about 1/sqrt(n) = 0.005 (0.007 for the variance).
        assert!((f(var) - 1.0).abs() < 0.03, "variance {}", f(var));
        assert!((f(c10) - rho_x).abs() < 0.02, "lag (1,0) {}", f(c10));
        assert!((f(c02) - rho_y * rho_y).abs() < 0.02, "lag (0,2) {}", f(c02));
        assert!((f(c11) - rho_x * rho_y).abs() < 0.02, "lag (1,1) {}", f(c11));
    }

    #[test]
    fn drawn_links_average_to_the_models_los_share_and_log_normal_spread() {
        // One link drawn many times (fresh uniforms and normals): the share
        // of LoS draws is P_LoS, and the dB spread of the LoS draws is sigma_LoS.
        let model = Aerial::new(Deployment::Uma, 2e9);
        let (h, l) = (60.0, 900.0);
        let p = model.p_los(h, l);
        assert!(p > 0.2 && p < 0.9, "a mixed link, P_LoS {p}");
        let los_db = 10.0 * model.path_loss_los(h, l).log10();
        let mut rng = SimRng::seed_from_u64(3);
        let (n, mut hits, mut sq) = (100_000, 0usize, 0.0);
        for _ in 0..n {
            let (u, z) = (unit_f64(&mut rng), normal_pair(&mut rng).0);
            let db = 10.0 * drawn_path_loss(&model, h, l, u, z).log10();
            if u < p {
                hits += 1;
                sq += (db - los_db).powi(2);
            }
        }
        assert!((hits as f64 / n as f64 - p).abs() < 0.005);
        let sigma = (sq / hits as f64).sqrt();
        assert!((sigma - model.shadow_sigma_db(h, true)).abs() < 0.03, "sigma {sigma}");
    }

    #[test]
    fn no_decorrelation_distance_means_independent_cells() {
        assert_eq!(neighbour_correlation(100.0, 0.0), 0.0);
        assert!((neighbour_correlation(100.0, 50.0) - (-2f64).exp()).abs() < 1e-15);
    }
}
