//! PPO for the ABSs on candle: one actor shared by the ABSs (their index
//! one-hot in its input, [`super::features`]), a critic that sees the ABS's
//! own observation (IPPO) or the centralised state with the ABS's index
//! (MAPPO), generalised advantage estimation, the clipped surrogate, action
//! masks (the logits of moves outside A(s, t) are pushed to -1e9: every
//! flight lands by the deadline) and an entropy bonus.
//!
//! The reward of a step is the team's achieved sum-rate (bit/s/Hz, over
//! 100), shared by the ABSs: the mission's objective. Training flies
//! `envs` environments in lockstep (the flights of training episode e,
//! users and fading as the tabular learners draw them), steps them in
//! parallel and updates every `rollout` steps: `epochs` passes over
//! `minibatches` minibatches, Adam with a learning rate decayed linearly to
//! 0, the gradient's norm clipped at 0.5, the value loss weighted 0.5.
//! Every random draw (weights, actions, minibatches) comes from the run's
//! seed: a run is reproducible.

use std::sync::Arc;
use std::time::Instant;

use candle_core::{D, DType, Device, Tensor, Var};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rayon::prelude::*;

use super::features::{self, Sizes};
use crate::channel::fading::FadingRng;
use crate::environment::Environment;
use crate::geometry::ActionMask;
use crate::mobility::FlightOf;
use crate::rng::{SimRng, Stream, below, stream_rng, unit_f64};
use crate::scenario::Scenario;

/// The settings of one training (`[eval] ppo_*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The critic sees the centralised state (MAPPO), else the ABS's own
    /// observation (IPPO).
    pub centralised: bool,
    /// Environment steps (each moves every ABS once).
    pub env_steps: usize,
    /// Environments flown in lockstep.
    pub envs: usize,
    /// Steps per environment between updates.
    pub rollout: usize,
    /// Passes over a rollout.
    pub epochs: usize,
    /// Minibatches per pass.
    pub minibatches: usize,
    /// Adam's first learning rate.
    pub lr: f64,
    /// The discount.
    pub gamma: f64,
    /// GAE's lambda.
    pub gae_lambda: f64,
    /// PPO's clip.
    pub clip: f64,
    /// The entropy bonus.
    pub entropy: f64,
    /// Units of each of the two hidden layers.
    pub hidden: usize,
}

impl Settings {
    /// The settings of `[eval]`, for IPPO or MAPPO.
    pub fn of(sc: &Scenario, centralised: bool) -> Self {
        let e = &sc.config.eval;
        Self {
            centralised,
            env_steps: e.ppo_env_steps,
            envs: e.ppo_envs,
            rollout: e.ppo_rollout,
            epochs: e.ppo_epochs,
            minibatches: e.ppo_minibatches,
            lr: e.ppo_lr,
            gamma: e.ppo_gamma,
            gae_lambda: e.ppo_gae_lambda,
            clip: e.ppo_clip,
            entropy: e.ppo_entropy,
            hidden: e.ppo_hidden,
        }
    }
}

type Result<T> = candle_core::Result<T>;

/// A perceptron with two ReLU hidden layers.
struct Mlp {
    w: Vec<Var>,
    b: Vec<Var>,
}

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut SimRng) -> f64 {
    let u: f64 = 1.0 - unit_f64(rng);
    let v: f64 = unit_f64(rng);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// An (out, inp) matrix with orthonormal rows or columns (whichever are
/// fewer) times `gain`: Gram-Schmidt over normal draws.
fn orthogonal(out: usize, inp: usize, gain: f64, rng: &mut SimRng) -> Vec<f32> {
    let (k, len) = (out.min(inp), out.max(inp));
    let mut v: Vec<Vec<f64>> = Vec::with_capacity(k);
    while v.len() < k {
        let mut x: Vec<f64> = (0..len).map(|_| normal(rng)).collect();
        for u in &v {
            let d: f64 = x.iter().zip(u).map(|(a, b)| a * b).sum();
            x.iter_mut().zip(u).for_each(|(a, b)| *a -= d * b);
        }
        let n = x.iter().map(|a| a * a).sum::<f64>().sqrt();
        if n > 1e-6 {
            v.push(x.into_iter().map(|a| a / n).collect());
        }
    }
    let mut m = vec![0.0f32; out * inp];
    for r in 0..out {
        for c in 0..inp {
            let x = if out <= inp { v[r][c] } else { v[c][r] };
            m[r * inp + c] = (gain * x) as f32;
        }
    }
    m
}

impl Mlp {
    fn new(inp: usize, hidden: usize, out: usize, last_gain: f64, rng: &mut SimRng, dev: &Device) -> Result<Self> {
        let dims = [(inp, hidden, 2f64.sqrt()), (hidden, hidden, 2f64.sqrt()), (hidden, out, last_gain)];
        let mut w = Vec::new();
        let mut b = Vec::new();
        for (i, o, g) in dims {
            w.push(Var::from_tensor(&Tensor::from_vec(orthogonal(o, i, g, rng), (o, i), dev)?)?);
            b.push(Var::zeros(o, DType::F32, dev)?);
        }
        Ok(Self { w, b })
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        for (k, (w, b)) in self.w.iter().zip(&self.b).enumerate() {
            h = h.matmul(&w.as_tensor().t()?)?.broadcast_add(b.as_tensor())?;
            if k + 1 < self.w.len() {
                h = h.relu()?;
            }
        }
        Ok(h)
    }

    fn vars(&self) -> impl Iterator<Item = &Var> {
        self.w.iter().chain(&self.b)
    }
}

/// A trained actor: the most likely legal move of each ABS.
pub struct Actor {
    net: Mlp,
    sizes: Sizes,
    dev: Device,
}

/// What a training did.
#[derive(Debug, Clone, PartialEq)]
pub struct Trained {
    /// Environment steps taken.
    pub env_steps: usize,
    /// Training flights finished.
    pub flights: usize,
    /// The mean average sum-rate of the last 64 training flights.
    pub last_rate: f64,
    /// Wall time, seconds.
    pub wall_s: f64,
}

/// The critic's input of each ABS of `env` (J rows of `width`) appended to
/// `out`: its own observation (`obs`, J rows) or the centralised state
/// with its index, one-hot.
fn critic_rows(env: &Environment, centralised: bool, obs: &[f32], out: &mut Vec<f32>, scratch: &mut Vec<f32>) {
    if !centralised {
        out.extend_from_slice(obs);
        return;
    }
    let j_abs = env.scenario().num_abs;
    scratch.clear();
    features::critic(env, scratch);
    for j in 0..j_abs {
        out.extend_from_slice(scratch);
        out.extend((0..j_abs).map(|k| if k == j { 1.0 } else { 0.0 }));
    }
}

/// The critic's input width.
fn critic_width(s: Sizes, centralised: bool) -> usize {
    if centralised { s.critic + s.abs } else { s.actor }
}

/// Masks as 0/1 rows of `actions` (a row without a legal move, a landed
/// ABS's, is all ones: its action is ignored); whether each row is live.
fn mask_rows(env: &Environment, actions: usize, out: &mut Vec<f32>, live: &mut Vec<f32>) {
    for j in 0..env.scenario().num_abs {
        let m = if env.landed()[j] { ActionMask::NONE } else { env.mask(j) };
        live.push(if m.is_empty() { 0.0 } else { 1.0 });
        out.extend((0..actions).map(|a| if m.is_empty() || m.contains(a) { 1.0 } else { 0.0 }));
    }
}

/// One training flight's environment and fading.
struct Slot {
    env: Environment,
    fading: FadingRng,
    rate: f64,
}

fn begin(sc: &Arc<Scenario>, slot: &mut Slot, e: u64) {
    slot.env.begin_flight(FlightOf::Train(e));
    slot.fading = FadingRng::for_stream(sc.config.seed, Stream::TrainFading, &[e]);
    slot.rate = 0.0;
}

/// The networks and what updates them.
struct Nets {
    actor: Mlp,
    critic: Mlp,
    vars: Vec<Var>,
    opt: AdamW,
    rng: SimRng,
}

/// One rollout's rows: ABS j of environment i at step t is row
/// (t * envs + i) * J + j; rewards and ends are per (t, i).
#[derive(Default)]
struct Rollout {
    obs: Vec<f32>,
    crit: Vec<f32>,
    mask: Vec<f32>,
    live: Vec<f32>,
    act: Vec<u32>,
    logp: Vec<f32>,
    val: Vec<f32>,
    rew: Vec<f32>,
    done: Vec<f32>,
    scratch: Vec<f32>,
    /// The average sum-rate of every finished training flight.
    returns: Vec<f64>,
}

impl Rollout {
    fn clear(&mut self) {
        for v in [&mut self.obs, &mut self.crit, &mut self.mask, &mut self.live, &mut self.logp, &mut self.val] {
            v.clear();
        }
        self.act.clear();
        self.rew.clear();
        self.done.clear();
    }

    /// The mean of the last 64 finished flights.
    fn recent(&self) -> f64 {
        let r = &self.returns[self.returns.len().saturating_sub(64)..];
        r.iter().sum::<f64>() / r.len().max(1) as f64
    }
}

/// The training environments and the next training episode's index.
struct Fleet {
    slots: Vec<Slot>,
    flights: u64,
    actions: Vec<Vec<usize>>,
}

impl Fleet {
    fn new(sc: &Arc<Scenario>, n: usize) -> Self {
        let mut f = Self {
            slots: (0..n)
                .map(|_| Slot {
                    env: Environment::new(sc),
                    fading: FadingRng::for_stream(0, Stream::TrainFading, &[0]),
                    rate: 0.0,
                })
                .collect(),
            flights: 0,
            actions: vec![vec![0usize; sc.num_abs]; n],
        };
        for i in 0..n {
            f.restart(sc, i);
        }
        f
    }

    fn restart(&mut self, sc: &Arc<Scenario>, i: usize) {
        begin(sc, &mut self.slots[i], self.flights);
        self.flights += 1;
    }
}

/// Flies `s.rollout` steps of every environment with the current actor,
/// sampling the moves, into `ro`.
fn collect(sc: &Arc<Scenario>, s: Settings, nets: &mut Nets, fleet: &mut Fleet, ro: &mut Rollout) -> Result<()> {
    let dev = Device::Cpu;
    let sizes = Sizes::of(sc);
    let (j_abs, acts, n) = (sc.num_abs, sc.grid.actions(), s.envs);
    let (fa, fc) = (sizes.actor, critic_width(sizes, s.centralised));
    for _ in 0..s.rollout {
        let (o0, c0, m0) = (ro.obs.len(), ro.crit.len(), ro.mask.len());
        for slot in &fleet.slots {
            let k = ro.obs.len();
            features::actor(&slot.env, &mut ro.obs);
            critic_rows(&slot.env, s.centralised, &ro.obs[k..], &mut ro.crit, &mut ro.scratch);
            mask_rows(&slot.env, acts, &mut ro.mask, &mut ro.live);
        }
        let x = Tensor::from_slice(&ro.obs[o0..], (n * j_abs, fa), &dev)?;
        let logits = masked(&nets.actor.forward(&x)?, &ro.mask[m0..], n * j_abs, acts)?;
        let probs = candle_nn::ops::softmax_last_dim(&logits)?.to_vec2::<f32>()?;
        let v = nets.critic.forward(&Tensor::from_slice(&ro.crit[c0..], (n * j_abs, fc), &dev)?)?;
        ro.val.extend(v.flatten_all()?.to_vec1::<f32>()?);
        for (r, p) in probs.iter().enumerate() {
            let a = sample(p, &mut nets.rng);
            ro.act.push(a as u32);
            ro.logp.push(p[a].max(1e-30).ln());
            fleet.actions[r / j_abs][r % j_abs] = a;
        }
        let out: Vec<(f64, bool)> = fleet
            .slots
            .par_iter_mut()
            .zip(&fleet.actions)
            .map(|(slot, a)| {
                let o = slot.env.step(a, &mut slot.fading);
                let rate: f64 = (0..j_abs).filter(|&j| o.acted[j]).map(|j| o.rate[j]).sum();
                (rate, o.done)
            })
            .collect();
        for (i, (rate, d)) in out.into_iter().enumerate() {
            ro.rew.push((rate / 100.0) as f32);
            ro.done.push(if d { 1.0 } else { 0.0 });
            fleet.slots[i].rate += rate;
            if d {
                ro.returns.push(fleet.slots[i].rate / sc.steps as f64);
                fleet.restart(sc, i);
            }
        }
    }
    Ok(())
}

/// The critic's values of the states the rollout ends in.
fn next_values(sc: &Scenario, s: Settings, nets: &Nets, fleet: &Fleet, ro: &mut Rollout) -> Result<Vec<f32>> {
    let fc = critic_width(Sizes::of(sc), s.centralised);
    let mut next = Vec::with_capacity(s.envs * sc.num_abs * fc);
    let mut own = Vec::new();
    for slot in &fleet.slots {
        own.clear();
        features::actor(&slot.env, &mut own);
        critic_rows(&slot.env, s.centralised, &own, &mut next, &mut ro.scratch);
    }
    let t = Tensor::from_slice(&next, (s.envs * sc.num_abs, fc), &Device::Cpu)?;
    nets.critic.forward(&t)?.flatten_all()?.to_vec1::<f32>()
}

/// `s.epochs` passes of minibatch steps over the rollout `ro`.
fn update(sc: &Scenario, s: Settings, nets: &mut Nets, ro: &Rollout, next: &[f32]) -> Result<()> {
    let dev = Device::Cpu;
    let sizes = Sizes::of(sc);
    let (j_abs, acts) = (sc.num_abs, sc.grid.actions());
    let rows = s.rollout * s.envs * j_abs;
    let (fa, fc) = (sizes.actor, critic_width(sizes, s.centralised));
    let (adv, ret) = gae(&ro.rew, &ro.done, &ro.val, next, s.envs, j_abs, s.gamma as f32, s.gae_lambda as f32);
    let batch = Batch {
        obs: Tensor::from_slice(&ro.obs, (rows, fa), &dev)?,
        crit: Tensor::from_slice(&ro.crit, (rows, fc), &dev)?,
        mask: Tensor::from_slice(&ro.mask, (rows, acts), &dev)?,
        act: Tensor::from_slice(&ro.act, rows, &dev)?,
        logp: Tensor::from_slice(&ro.logp, rows, &dev)?,
        adv: Tensor::from_slice(&adv, rows, &dev)?,
        ret: Tensor::from_slice(&ret, rows, &dev)?,
        live: Tensor::from_slice(&ro.live, rows, &dev)?,
    };
    let size = (rows / s.minibatches.max(1)).max(1);
    for _ in 0..s.epochs {
        let mut perm: Vec<u32> = (0..rows as u32).collect();
        for i in (1..perm.len()).rev() {
            perm.swap(i, below(&mut nets.rng, i as u32 + 1) as usize);
        }
        for chunk in perm.chunks(size) {
            let idx = Tensor::from_slice(chunk, chunk.len(), &dev)?;
            let loss = batch.loss(&nets.actor, &nets.critic, &idx, s)?;
            let mut grads = loss.backward()?;
            clip(&nets.vars, &mut grads, 0.5)?;
            nets.opt.step(&grads)?;
        }
    }
    Ok(())
}

/// Trains the actor on `sc` with `s`; `progress` is called after every
/// update with (env steps, mean sum-rate of the last 64 flights).
pub fn train(sc: &Arc<Scenario>, s: Settings, progress: &mut dyn FnMut(usize, f64)) -> Result<(Actor, Trained)> {
    let start = Instant::now();
    let dev = Device::Cpu;
    let sizes = Sizes::of(sc);
    let mut rng = stream_rng(sc.config.seed, Stream::TrainAgent, &[u64::from(s.centralised), 0x7070]);
    let actor = Mlp::new(sizes.actor, s.hidden, sc.grid.actions(), 0.01, &mut rng, &dev)?;
    let critic = Mlp::new(critic_width(sizes, s.centralised), s.hidden, 1, 1.0, &mut rng, &dev)?;
    let vars: Vec<Var> = actor.vars().chain(critic.vars()).cloned().collect();
    let params = ParamsAdamW { lr: s.lr, beta1: 0.9, beta2: 0.999, eps: 1e-5, weight_decay: 0.0 };
    let opt = AdamW::new(vars.clone(), params)?;
    let mut nets = Nets { actor, critic, vars, opt, rng };
    let mut fleet = Fleet::new(sc, s.envs);
    let mut ro = Rollout::default();
    let updates = (s.env_steps / (s.envs * s.rollout)).max(1);
    for u in 0..updates {
        nets.opt.set_learning_rate(s.lr * (1.0 - u as f64 / updates as f64));
        ro.clear();
        collect(sc, s, &mut nets, &mut fleet, &mut ro)?;
        let next = next_values(sc, s, &nets, &fleet, &mut ro)?;
        update(sc, s, &mut nets, &ro, &next)?;
        progress((u + 1) * s.envs * s.rollout, ro.recent());
    }
    let trained = Trained {
        env_steps: updates * s.envs * s.rollout,
        flights: ro.returns.len(),
        last_rate: ro.recent(),
        wall_s: start.elapsed().as_secs_f64(),
    };
    Ok((Actor { net: nets.actor, sizes, dev }, trained))
}

/// `logits` with the moves outside each row's mask pushed to -1e9.
fn masked(logits: &Tensor, mask: &[f32], rows: usize, acts: usize) -> Result<Tensor> {
    let m = Tensor::from_slice(mask, (rows, acts), logits.device())?;
    logits + ((m - 1.0)? * 1e9)?
}

/// A draw from the distribution `p`.
fn sample(p: &[f32], rng: &mut SimRng) -> usize {
    let u: f32 = unit_f64(rng) as f32 * p.iter().sum::<f32>();
    let mut acc = 0.0;
    for (a, &q) in p.iter().enumerate() {
        acc += q;
        if u < acc && q > 0.0 {
            return a;
        }
    }
    p.iter().rposition(|&q| q > 0.0).unwrap_or(0)
}

/// Generalised advantage estimation over a rollout of `n` environments of
/// `j` ABSs: the team's reward `rew[t * n + i]`, the flight's end
/// `done[t * n + i]` (a finished flight's next value is 0: the deadline
/// ends every flight), values `val[(t * n + i) * j + k]` and the values
/// after the last step `next[i * j + k]`. Returns (advantages, returns).
#[allow(clippy::too_many_arguments)]
fn gae(
    rew: &[f32],
    done: &[f32],
    val: &[f32],
    next: &[f32],
    n: usize,
    j: usize,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let l = rew.len() / n;
    let mut adv = vec![0f32; val.len()];
    let mut last = vec![0f32; n * j];
    for t in (0..l).rev() {
        for i in 0..n {
            let keep = 1.0 - done[t * n + i];
            for k in 0..j {
                let r = (t * n + i) * j + k;
                let v_next = if t + 1 == l { next[i * j + k] } else { val[r + n * j] };
                let delta = rew[t * n + i] + gamma * v_next * keep - val[r];
                last[i * j + k] = delta + gamma * lambda * keep * last[i * j + k];
                adv[r] = last[i * j + k];
            }
        }
    }
    let ret = adv.iter().zip(val).map(|(a, v)| a + v).collect();
    (adv, ret)
}

/// A rollout as tensors, one row per (step, environment, ABS).
struct Batch {
    obs: Tensor,
    crit: Tensor,
    mask: Tensor,
    act: Tensor,
    logp: Tensor,
    adv: Tensor,
    ret: Tensor,
    live: Tensor,
}

impl Batch {
    /// PPO's loss on the rows `idx`.
    fn loss(&self, actor: &Mlp, critic: &Mlp, idx: &Tensor, s: Settings) -> Result<Tensor> {
        let pick = |t: &Tensor| t.index_select(idx, 0);
        let mask = pick(&self.mask)?;
        let logits = (actor.forward(&pick(&self.obs)?)? + ((mask - 1.0)? * 1e9)?)?;
        let all = candle_nn::ops::log_softmax(&logits, D::Minus1)?;
        let logp = all.gather(&pick(&self.act)?.unsqueeze(1)?, 1)?.squeeze(1)?;
        let ratio = (logp - pick(&self.logp)?)?.exp()?;
        let adv = pick(&self.adv)?;
        let mean = adv.mean_all()?;
        let centred = adv.broadcast_sub(&mean)?;
        let std = centred.sqr()?.mean_all()?.sqrt()?;
        let adv = centred.broadcast_div(&(std + 1e-8)?)?;
        let live = pick(&self.live)?;
        let alive = live.sum_all()?.maximum(1.0)?;
        let surr = (&ratio * &adv)?.minimum(&(ratio.clamp(1.0 - s.clip, 1.0 + s.clip)? * &adv)?)?;
        let pg = (surr * &live)?.sum_all()?.neg()?.broadcast_div(&alive)?;
        let entropy = (all.exp()? * &all)?.sum(1)?.neg()?;
        let ent = (entropy * &live)?.sum_all()?.broadcast_div(&alive)?;
        let v = critic.forward(&pick(&self.crit)?)?.squeeze(1)?;
        let vf = ((v - pick(&self.ret)?)?.sqr()?.mean_all()? * 0.5)?;
        (pg - (ent * s.entropy)?)? + (vf * 0.5)?
    }
}

/// Scales `grads` so that their joint norm is at most `max`.
fn clip(vars: &[Var], grads: &mut candle_core::backprop::GradStore, max: f64) -> Result<()> {
    let mut sq = 0.0f64;
    for v in vars {
        if let Some(g) = grads.get(v.as_tensor()) {
            sq += f64::from(g.sqr()?.sum_all()?.to_scalar::<f32>()?);
        }
    }
    let norm = sq.sqrt();
    if norm > max {
        let scale = max / (norm + 1e-6);
        for v in vars {
            if let Some(g) = grads.remove(v.as_tensor()) {
                grads.insert(v.as_tensor(), (g * scale)?);
            }
        }
    }
    Ok(())
}

impl Actor {
    /// The most likely legal move of every live ABS of each environment of
    /// `envs` (rows of J; a landed ABS's entry is left as it is).
    pub fn act(&self, envs: &[&Environment], actions: &mut [Vec<usize>]) -> Result<()> {
        let j_abs = self.sizes.abs;
        let mut obs = Vec::with_capacity(envs.len() * j_abs * self.sizes.actor);
        for env in envs {
            features::actor(env, &mut obs);
        }
        let x = Tensor::from_slice(&obs, (envs.len() * j_abs, self.sizes.actor), &self.dev)?;
        let logits = self.net.forward(&x)?.to_vec2::<f32>()?;
        for (i, env) in envs.iter().enumerate() {
            for j in 0..j_abs {
                if env.landed()[j] {
                    continue;
                }
                let m = env.mask(j);
                let row = &logits[i * j_abs + j];
                actions[i][j] = m.iter().fold(m.nth(0), |b, a| if row[a] > row[b] { a } else { b });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthogonal_rows_are_orthonormal_times_the_gain() {
        let mut rng = stream_rng(1, Stream::TrainAgent, &[0]);
        let m = orthogonal(3, 5, 2.0, &mut rng);
        for a in 0..3 {
            for b in 0..3 {
                let d: f32 = (0..5).map(|c| m[a * 5 + c] * m[b * 5 + c]).sum();
                assert!((d - if a == b { 4.0 } else { 0.0 }).abs() < 1e-5, "{a} {b} {d}");
            }
        }
    }

    #[test]
    fn gae_of_one_flight_is_the_discounted_sum_of_td_errors() {
        // One environment, one ABS, three steps, the flight ends at the last.
        let (rew, done, val) = ([1.0f32, 2.0, 3.0], [0.0f32, 0.0, 1.0], [0.5f32, 0.25, 0.125]);
        let (g, l) = (0.9f32, 0.8f32);
        let (adv, ret) = gae(&rew, &done, &val, &[7.0], 1, 1, g, l);
        let d2 = 3.0 - 0.125;
        let d1 = 2.0 + g * 0.125 - 0.25;
        let d0 = 1.0 + g * 0.25 - 0.5;
        let want = [d0 + g * l * (d1 + g * l * d2), d1 + g * l * d2, d2];
        for k in 0..3 {
            assert!((adv[k] - want[k]).abs() < 1e-6);
            assert!((ret[k] - (want[k] + val[k])).abs() < 1e-6);
        }
    }

    #[test]
    fn sampling_follows_the_probabilities_and_never_picks_a_zero() {
        let mut rng = stream_rng(2, Stream::TrainAgent, &[0]);
        let p = [0.0f32, 0.25, 0.0, 0.75];
        let mut count = [0usize; 4];
        for _ in 0..20_000 {
            count[sample(&p, &mut rng)] += 1;
        }
        assert_eq!((count[0], count[2]), (0, 0));
        assert!((count[3] as f64 / 20_000.0 - 0.75).abs() < 0.015, "{count:?}");
    }
}
