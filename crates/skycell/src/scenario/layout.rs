//! The random user layouts (`[users] layout = "uniform" | "clustered"`),
//! drawn from `[users] seed` alone so the layout does not change with the
//! training settings.

use crate::config::{Config, Layout};
use crate::rng::{SimRng, Stream, stream_rng, unit_f64};

/// Draws the users of a random layout from `[users] seed` alone.
pub(super) fn draw_users(c: &Config) -> Vec<[f64; 2]> {
    let a = &c.area;
    let u = &c.users;
    let mut rng = stream_rng(u.seed, Stream::Users, &[]);
    let w = a.x_max - a.x_min;
    let h = a.y_max - a.y_min;
    let uniform = |rng: &mut SimRng| [a.x_min + w * unit_f64(rng), a.y_min + h * unit_f64(rng)];
    match u.layout {
        Layout::Clustered => {
            let centres: Vec<[f64; 2]> = (0..u.clusters).map(|_| uniform(&mut rng)).collect();
            (0..u.count)
                .map(|i| {
                    let c0 = centres[i % centres.len()];
                    // Box-Muller: two independent normals.
                    let r = (-2.0 * (1.0 - unit_f64(&mut rng)).ln()).sqrt() * u.cluster_radius_m;
                    let phi = 2.0 * std::f64::consts::PI * unit_f64(&mut rng);
                    [(c0[0] + r * phi.cos()).clamp(a.x_min, a.x_max), (c0[1] + r * phi.sin()).clamp(a.y_min, a.y_max)]
                })
                .collect()
        }
        _ => (0..u.count).map(|_| uniform(&mut rng)).collect(),
    }
}
