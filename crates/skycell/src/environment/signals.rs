//! What a step's interference reads and sums: the gains and powers of
//! every transmitter at a user, in the one order of additions every path
//! (portable, AVX2, AVX-512) keeps.

use crate::allocation::width;
use crate::scenario::Scenario;

/// What a step's interference reads: the gains `gain[(tx * K + k) * N + s]`
/// (tx = J for the GBS), the powers `power[j * N + s]`, who has landed, the
/// noise and the GBS's power (if there is a GBS).
#[derive(Clone, Copy)]
pub(super) struct Signals<'a> {
    pub(super) gain: &'a [f64],
    pub(super) power: &'a [f64],
    pub(super) landed: &'a [bool],
    /// K, all users.
    pub(super) users: usize,
    /// N, sub-channels.
    pub(super) n: usize,
    pub(super) noise_w: f64,
    pub(super) gbs_power_w: Option<f64>,
}

impl<'a> Signals<'a> {
    /// The step of `sc` with these gains, powers and landings.
    pub(super) fn new(sc: &Scenario, gain: &'a [f64], power: &'a [f64], landed: &'a [bool]) -> Self {
        Signals {
            gain,
            power,
            landed,
            users: sc.users.len(),
            n: sc.subchannels,
            noise_w: sc.noise_w,
            gbs_power_w: sc.gbs.as_ref().map(|g| g.power_w),
        }
    }

    /// Interference plus noise (watts) at user k on sub-channel s: the
    /// noise, then every flying ABS other than `me` in index order, then
    /// the GBS (the order every path keeps).
    #[inline(always)]
    pub(super) fn interference(&self, me: usize, k: usize, s: usize) -> f64 {
        let (kk, n, n_abs) = (self.users, self.n, self.landed.len());
        let mut i = self.noise_w;
        for j in 0..n_abs {
            if j != me && !self.landed[j] {
                i += self.power[j * n + s] * self.gain[(j * kk + k) * n + s];
            }
        }
        if let Some(pw) = self.gbs_power_w {
            i += pw * self.gain[(n_abs * kk + k) * n + s];
        }
        i
    }
}

/// [`Signals::interference`] for user k on every sub-channel at once, into `out`
/// (same terms, same order of additions).
#[inline(always)]
pub(super) fn interference_row<const W: usize>(
    sc: &Scenario,
    landed: &[bool],
    gain: &[f64],
    me: usize,
    k: usize,
    powers: &[f64],
    out: &mut [f64],
) {
    let kk = sc.users.len();
    let n = width::<W>(sc.subchannels);
    let out = &mut out[..n];
    out.fill(sc.noise_w);
    for j in 0..sc.num_abs {
        if j != me && !landed[j] {
            let p = &powers[j * n..(j + 1) * n];
            let g = &gain[(j * kk + k) * n..(j * kk + k + 1) * n];
            for s in 0..n {
                out[s] += p[s] * g[s];
            }
        }
    }
    if let Some(gbs) = &sc.gbs {
        let g = &gain[(sc.num_abs * kk + k) * n..(sc.num_abs * kk + k + 1) * n];
        for s in 0..n {
            out[s] += gbs.power_w * g[s];
        }
    }
}
