"""MAPPO in PyTorch on skycell, in the manner of CleanRL (one file), scored
by skycell's evaluator beside the optimum.

    pip install ./crates/skycell-py torch
    python examples/torch_mappo.py [--steps 4000000] [--out docs/torch-mappo]

The ABSs share one actor (its input: the ABS's own place with sines and
cosines of it, the way to its final place, the step and its parity, the
deadline slack, every ABS's place and the ABS's index, one-hot) and one
centralised critic (every ABS's place and the step); PPO's clipped
surrogate, generalised advantage estimation, action masks (the logits of
moves outside A(s, t) are -inf: every flight lands by the deadline) and an
entropy bonus. The reward is the team's achieved sum-rate of the step
(bit/s/Hz, over 100), the mission's objective; the deadline mask does the
landing. It trains on `skycell.BatchEnv` (many environments per call) and
is scored by `skycell.evaluate` on compare's evaluation flights, its
deterministic policy (the most likely legal move), beside the optimum with
the paired gap. `--out` writes `result.json` (the evaluation, the
settings, the environment steps, the training's wall time and the CPU),
`compare.json` (the row beside the optimum's, as `skycell score` writes
it) and `actions.csv` (its moves: `skycell score --actions` gives the same
row).
"""

import argparse
import json
import os
import time

import numpy as np
import skycell
import torch
from torch import nn


def parse():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=4_000_000, help="environment steps (each moves every ABS once)")
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--rollout", type=int, default=128, help="steps per environment between updates")
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--clip", type=float, default=0.2)
    p.add_argument("--entropy", type=float, default=0.003)
    p.add_argument("--value-coef", type=float, default=0.5)
    p.add_argument("--hidden", type=int, default=128)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--config", default=None, help="a skycell config file (default: the paper scenario)")
    p.add_argument("--out", default=None, help="folder for result.json and actions.csv")
    return p.parse_args()


class Features:
    """The actor's and the critic's inputs from the ABSs' places and the
    step: coordinates over the grid's side, the step over T."""

    def __init__(self, core):
        self.m, self.steps, self.j = core.grid_m, core.steps, core.num_abs
        self.end = np.asarray(core.end_cells)
        self.eye = np.eye(self.j, dtype=np.float32)

    def xy(self, cells: np.ndarray) -> np.ndarray:
        """(..., J) places -> (..., J, 2) coordinates in [0, 1]."""
        c = cells % (self.m * self.m)
        return np.stack([c % self.m, c // self.m], axis=-1).astype(np.float32) / (self.m - 1)

    def actor(self, cells: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(n, J) places, (n,) steps -> (n, J, features)."""
        n, j = cells.shape
        xy = self.xy(cells)
        ex = self.xy(self.end)
        # The deadline slack: steps left less the moves to the end, over T.
        dist = np.abs(xy - ex[None]).sum(-1) * (self.m - 1)
        left = (self.steps - t)[:, None].astype(np.float32)
        slack = (left - dist) / self.steps
        every = np.broadcast_to(xy.reshape(n, 1, j * 2), (n, j, j * 2))
        # The step over T and its parity (hovering near users is a move
        # there and back: the parity tells which).
        clock = np.stack([t / self.steps, t % 2], axis=-1).astype(np.float32)
        tt = np.broadcast_to(clock[:, None, :], (n, j, 2))
        return np.concatenate(
            [self.fourier(xy), (ex[None] - xy), tt, slack[..., None], every, np.broadcast_to(self.eye, (n, j, j))],
            axis=-1,
        ).astype(np.float32)

    @staticmethod
    def fourier(xy: np.ndarray) -> np.ndarray:
        """Coordinates and their sines and cosines at 1, 2, 4 and 8 periods
        over the area: a map of the area a small network can learn."""
        f = np.pi * np.array([1.0, 2.0, 4.0, 8.0], dtype=np.float32)
        z = xy[..., None] * f
        return np.concatenate([xy, np.sin(z).reshape(*xy.shape[:-1], -1), np.cos(z).reshape(*xy.shape[:-1], -1)], -1)

    def critic(self, cells: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(n, J) places, (n,) steps -> (n, features)."""
        n, j = cells.shape
        xy = self.fourier(self.xy(cells)).reshape(n, -1)
        return np.concatenate([xy, (t / self.steps)[:, None], (t % 2)[:, None]], axis=-1).astype(np.float32)


def mlp(inp: int, hidden: int, out: int, gain: float) -> nn.Sequential:
    layers = [nn.Linear(inp, hidden), nn.Tanh(), nn.Linear(hidden, hidden), nn.Tanh(), nn.Linear(hidden, out)]
    for layer in layers:
        if isinstance(layer, nn.Linear):
            nn.init.orthogonal_(layer.weight, np.sqrt(2))
            nn.init.zeros_(layer.bias)
    nn.init.orthogonal_(layers[-1].weight, gain)
    return nn.Sequential(*layers)


def masked(logits: torch.Tensor, mask: torch.Tensor) -> torch.distributions.Categorical:
    # A landed ABS has no legal move: give it one (its action is ignored).
    none = mask.sum(-1, keepdim=True) == 0
    mask = torch.where(none, torch.ones_like(mask), mask)
    return torch.distributions.Categorical(logits=logits.masked_fill(mask == 0, -1e9))


def train(a, env: skycell.BatchEnv, feat: Features):
    n, j, acts = env.num_envs, env.num_abs, env.num_actions
    obs, _ = env.reset(seed=a.seed)
    fa, fc = feat.actor(obs["cell"], obs["step"]).shape[-1], feat.critic(obs["cell"], obs["step"]).shape[-1]
    actor, critic = mlp(fa, a.hidden, acts, 0.01), mlp(fc, a.hidden, 1, 1.0)
    opt = torch.optim.Adam(list(actor.parameters()) + list(critic.parameters()), lr=a.lr, eps=1e-5)
    L = a.rollout
    buf = {
        "fa": torch.zeros(L, n, j, fa),
        "fc": torch.zeros(L, n, fc),
        "mask": torch.zeros(L, n, j, acts),
        "act": torch.zeros(L, n, j, dtype=torch.long),
        "logp": torch.zeros(L, n, j),
        "live": torch.zeros(L, n, j),
        "rew": torch.zeros(L, n),
        "done": torch.zeros(L, n),
        "val": torch.zeros(L, n),
    }
    updates = a.steps // (n * L)
    start, flights, returns = time.time(), 0, []
    ep_rate = np.zeros(n)
    for u in range(updates):
        for g in opt.param_groups:
            g["lr"] = a.lr * (1.0 - u / updates)
        for t in range(L):
            x_a = torch.from_numpy(feat.actor(obs["cell"], obs["step"]))
            x_c = torch.from_numpy(feat.critic(obs["cell"], obs["step"]))
            mask = torch.from_numpy(obs["action_mask"].astype(np.float32))
            with torch.no_grad():
                dist = masked(actor(x_a), mask)
                act = dist.sample()
                val = critic(x_c).squeeze(-1)
            obs, _, term, trunc, info = env.step(act.numpy())
            rate = info["rate"].sum(axis=1)
            done = term | trunc
            buf["fa"][t], buf["fc"][t], buf["mask"][t], buf["act"][t] = x_a, x_c, mask, act
            buf["logp"][t], buf["val"][t] = dist.log_prob(act), val
            buf["live"][t] = (mask.sum(-1) > 0).float()
            buf["rew"][t], buf["done"][t] = torch.from_numpy(rate / 100.0).float(), torch.from_numpy(done).float()
            ep_rate += rate
            for i in np.flatnonzero(done):
                returns.append(ep_rate[i] / feat.steps)
                ep_rate[i] = 0.0
                flights += 1
        # GAE over the rollout (a finished flight's next value is 0: the
        # deadline ends every flight, truncation included).
        with torch.no_grad():
            nxt = critic(torch.from_numpy(feat.critic(obs["cell"], obs["step"]))).squeeze(-1)
            adv = torch.zeros(L, n)
            last = torch.zeros(n)
            for t in reversed(range(L)):
                v_next = nxt if t == L - 1 else buf["val"][t + 1]
                keep = 1.0 - buf["done"][t]
                delta = buf["rew"][t] + a.gamma * v_next * keep - buf["val"][t]
                last = delta + a.gamma * a.gae_lambda * keep * last
                adv[t] = last
            ret = adv + buf["val"]
        flat = lambda k: buf[k].reshape(L * n, *buf[k].shape[2:])  # noqa: E731
        b_fa, b_fc, b_mask, b_act, b_logp, b_live = (flat(k) for k in ("fa", "fc", "mask", "act", "logp", "live"))
        b_adv, b_ret = adv.reshape(-1), ret.reshape(-1)
        size = L * n // a.minibatches
        for _ in range(a.epochs):
            perm = torch.randperm(L * n)
            for s in range(0, L * n, size):
                i = perm[s : s + size]
                dist = masked(actor(b_fa[i]), b_mask[i])
                logp = dist.log_prob(b_act[i])
                ratio = (logp - b_logp[i]).exp()
                ad = b_adv[i]
                ad = ((ad - ad.mean()) / (ad.std() + 1e-8))[:, None]
                live = b_live[i]
                surr = torch.min(ratio * ad, ratio.clamp(1 - a.clip, 1 + a.clip) * ad)
                pg = -(surr * live).sum() / live.sum().clamp(min=1)
                ent = (dist.entropy() * live).sum() / live.sum().clamp(min=1)
                vf = 0.5 * ((critic(b_fc[i]).squeeze(-1) - b_ret[i]) ** 2).mean()
                loss = pg - a.entropy * ent + a.value_coef * vf
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(list(actor.parameters()) + list(critic.parameters()), 0.5)
                opt.step()
        if (u + 1) % max(1, updates // 20) == 0 or u == updates - 1:
            recent = np.mean(returns[-64:]) if returns else float("nan")
            steps = (u + 1) * n * L
            print(
                f"update {u + 1}/{updates}: {steps} env steps, {flights} flights, "
                f"avg sum-rate of the last 64 {recent:.2f} bit/s/Hz, {steps / (time.time() - start):.0f} steps/s",
                flush=True,
            )
    return actor, (u + 1) * n * L, time.time() - start


def policy_of(actor, feat: Features, agents: list[str]):
    """The deterministic policy (the most likely legal move) as
    `skycell.evaluate` flies it: landed ABSs sit at their final places."""
    index = {a: k for k, a in enumerate(agents)}

    def act(observations):
        cells = feat.end.copy()
        step = 0
        for a, o in observations.items():
            cells[index[a]] = int(o["cell"])
            step = int(o["step"])
        x = torch.from_numpy(feat.actor(cells[None], np.array([step])))[0]
        out = {}
        with torch.no_grad():
            logits = actor(x)
        for a, o in observations.items():
            k = index[a]
            mask = torch.from_numpy(np.asarray(o["action_mask"], dtype=np.float32))
            out[a] = int(logits[k].masked_fill(mask == 0, -1e9).argmax())
        return out

    return act


def main():
    a = parse()
    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    torch.set_num_threads(a.threads)
    env = skycell.BatchEnv(a.envs, a.config, seed=a.seed)
    probe = skycell.ParallelEnv(a.config)
    feat = Features(probe.core)
    actor, steps, wall = train(a, env, feat)
    result = skycell.evaluate(policy_of(actor, feat, list(probe.possible_agents)), a.config, name="torch-mappo")
    print(
        f"torch-mappo: {result.avg_sum_rate:.3f} +/- {result.avg_sum_rate_ci95:.3f} bit/s/Hz over {result.flights} "
        f"evaluation flights, {result.gap_pct:.2f}% +/- {result.gap_ci95_pct:.2f} below the {result.reference} "
        f"row; arrival {result.arrival_rate:.0%}, {result.collisions} collisions; {steps} env steps in {wall:.0f} s"
    )
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        # The settings as given (no `config`: the paper scenario).
        settings = {k: v for k, v in vars(a).items() if k != "out" and (k != "config" or v is not None)}
        cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), "")
        row = next(m for m in result.comparison["methods"] if m["name"] == "torch-mappo")
        ref = next((m for m in result.comparison["methods"] if m["name"] == result.reference), None)
        summary = {
            "method": "torch-mappo",
            "settings": settings,
            "env_steps": steps,
            "train_wall_s": wall,
            "cpu": cpu,
            "torch": torch.__version__,
            "avg_sum_rate": row["avg_sum_rate"],
            "arrival_rate": row["arrival_rate"],
            "collisions": row["collisions"],
            "gap_to_reference_pct": row.get("gap_to_optimum_pct"),
            "gap_ci95_pct": row.get("gap_ci95_pct"),
            "reference": result.reference,
            "reference_avg_sum_rate": ref["avg_sum_rate"] if ref else None,
            "flights": result.flights,
        }
        with open(os.path.join(a.out, "result.json"), "w") as f:
            json.dump(summary, f, indent=2)
            f.write("\n")
        with open(os.path.join(a.out, "compare.json"), "w") as f:
            json.dump(result.comparison, f, indent=2)
            f.write("\n")
        with open(os.path.join(a.out, "actions.csv"), "w") as f:
            f.write(result.actions_csv)


if __name__ == "__main__":
    main()
