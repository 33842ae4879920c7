"""Env-steps per second through the Python bindings, random legal actions
(one env-step = every ABS moving once), on the paper scenario.

    python examples/python_speed.py [--steps 20000]

Prints one JSON object per API: ParallelEnv (dicts per agent, one call per
step), GymEnv (J = 1 over the paper's users), BatchEnv (n environments per
call, NumPy arrays).
"""

import argparse
import json
import time

import numpy as np
import skycell


def parallel(steps: int, rng) -> float:
    env = skycell.ParallelEnv()
    obs, _ = env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            obs, _ = env.reset()
        acts = {a: env.action_space(a).sample(mask=obs[a]["action_mask"]) for a in env.agents}
        obs, *_ = env.step(acts)
    return steps / (time.perf_counter() - t0)


def parallel_core(steps: int, rng) -> float:
    """The Rust core underneath ParallelEnv, called directly (lists in/out)."""
    env = skycell.ParallelEnv()
    core = env.core
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(steps):
        if core.done():
            core.reset(int(rng.integers(2**62)))
        masks = core.masks()
        core.step([int(np.flatnonzero(m)[0]) if any(m) else 0 for m in masks])
    return steps / (time.perf_counter() - t0)


def gym(steps: int, rng) -> float:
    env = skycell.GymEnv(abs_start=[[50, 50]], abs_end=[[2950, 2950]])
    obs, _ = env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(steps):
        obs, _, term, trunc, _ = env.step(env.action_space.sample(mask=obs["action_mask"]))
        if term or trunc:
            obs, _ = env.reset()
    return steps / (time.perf_counter() - t0)


def batch(steps: int, rng, n: int) -> float:
    env = skycell.BatchEnv(n, seed=0)
    obs, _ = env.reset()
    calls = max(1, steps // n)
    t0 = time.perf_counter()
    for _ in range(calls):
        obs, *_ = env.step(env.sample_actions(obs["action_mask"], rng))
    return calls * n / (time.perf_counter() - t0)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=20000)
    a = p.parse_args()
    rng = np.random.default_rng(0)
    rows = [
        ("ParallelEnv", parallel(a.steps, rng)),
        ("Core (lists, no dicts)", parallel_core(a.steps, rng)),
        ("GymEnv (J=1)", gym(a.steps, rng)),
    ]
    for n in (16, 256, 1024):
        rows.append((f"BatchEnv n={n}", batch(max(a.steps, 10 * n), rng, n)))
    for name, rate in rows:
        print(json.dumps({"api": name, "env_steps_per_s": round(rate)}))


if __name__ == "__main__":
    main()
