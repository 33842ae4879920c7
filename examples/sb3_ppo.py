"""Stable-Baselines3 PPO on skycell's Gymnasium environment: ABS 0 of the
paper scenario learns while ABS 1 flies straight to its final cell.

    pip install ./crates/skycell-py stable-baselines3
    python examples/sb3_ppo.py [--timesteps 50000]

PPO has no action masking: moves outside A(s, t) are replaced by the
environment (the legal move closest to the final cell), so every flight
still lands. Prints the average sum-rate of the greedy (deterministic) PPO
policy and of the direct flight over the same evaluation flights.
"""

import argparse

import numpy as np
import skycell
from stable_baselines3 import PPO


def average_sum_rate(env, act, flights: int) -> float:
    rates = []
    for f in range(flights):
        obs, _ = env.reset(options={"eval_flight": f})
        total, done = 0.0, False
        while not done:
            obs, _, term, trunc, info = env.step(act(obs))
            total += info["sum_rate"]
            done = term or trunc
        # The other ABS may still be flying after ABS 0 lands: finish its flight.
        while not env.core.done():
            out = env.core.step(env.core.direct_actions())
            total += sum(out[0])
        rates.append(total / env.core.steps)
    return float(np.mean(rates))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--timesteps", type=int, default=50_000)
    p.add_argument("--flights", type=int, default=20)
    a = p.parse_args()
    env = skycell.GymEnv(others="direct")
    model = PPO("MultiInputPolicy", env, seed=0, verbose=0)
    model.learn(total_timesteps=a.timesteps)
    ppo = average_sum_rate(env, lambda o: int(model.predict(o, deterministic=True)[0]), a.flights)
    direct = average_sum_rate(env, lambda o: env.core.direct_actions()[0], a.flights)
    print(f"PPO ({a.timesteps} steps) avg sum-rate {ppo:.3f} bit/s/Hz; direct flight {direct:.3f}")


if __name__ == "__main__":
    main()
