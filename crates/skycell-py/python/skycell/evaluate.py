"""Any policy scored by skycell's evaluator: the flights of ``skycell
compare`` (the same fading draws, the same days) flown through the
PettingZoo environment, then scored as ``skycell score`` scores a file of
moves, beside the reference (the optimum; with users who move, the
clairvoyant flight) with the gap's paired 95% interval."""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from . import _core
from ._config import resolve, with_python_words
from .envs import ParallelEnv

Policy = Callable[[dict[str, Any]], Mapping[str, int]]


@dataclass(frozen=True)
class Evaluation:
    """A policy's row on the evaluation flights (compare's fields)."""

    name: str
    #: Average sum-rate per flight, bit/s/Hz: mean and 95% CI half-width.
    avg_sum_rate: float
    avg_sum_rate_ci95: float
    #: Fraction of (flight, ABS) pairs landed by T.
    arrival_rate: float
    #: Collision events over all flights.
    collisions: int
    #: Propulsion energy of all ABSs per flight, kJ (mean).
    energy_kj: float
    #: The RL reward summed over ABSs and steps, per flight (mean).
    reward: float
    #: Gap to the reference, % (None without one), and its paired 95% CI.
    gap_pct: float | None
    gap_ci95_pct: float | None
    #: The reference's name ("optimum", "clairvoyant") or None.
    reference: str | None
    #: Evaluation flights flown.
    flights: int
    #: The whole comparison (compare.json): the row and the reference's.
    comparison: dict[str, Any] = field(repr=False)
    #: The moves flown, as ``skycell score --actions`` reads them.
    actions_csv: str = field(repr=False, default="")
    #: The positions flown (``evaluate_positions``), as ``skycell score
    #: --positions`` reads them.
    positions_csv: str = field(repr=False, default="")


def evaluate(policy: Policy, config: Any = None, *, flights: int | None = None, name: str = "policy",
             samples: int = 64, reference: bool = True, **overrides: Any) -> Evaluation:
    """Flies ``policy`` on evaluation flights 0..``flights`` - 1 (default:
    the config's ``[eval] flights``) and scores its moves.

    ``policy(observations)`` maps the ParallelEnv's observations of the live
    agents (their ``action_mask`` included) to one action per live agent; a
    move the mask does not allow is refused with its flight, step and agent
    (``strict_actions``), as is an answer that is not a mapping of every
    live agent to an integer."""
    if flights is not None:
        if isinstance(flights, bool) or not isinstance(flights, int) or flights < 1:
            raise ValueError(f"flights is {flights!r}; must be a whole number >= 1")
        overrides = {**overrides, "eval_flights": flights}
    env = ParallelEnv(config, strict_actions=True, **overrides)
    n = int(tomllib.loads(env.core.config_toml())["eval"]["flights"])
    rows = ["flight,step,abs,action"]
    for f in range(n):
        obs, _ = env.reset(options={"eval_flight": f})
        step = 0
        while env.agents:
            live = {a: obs[a] for a in env.agents}
            actions = policy(live)
            if not isinstance(actions, Mapping):
                raise TypeError(f"flight {f}, step {step}: the policy returned {type(actions).__name__}, "
                                "not a mapping of agent to action")
            for a in env.agents:
                if a not in actions:
                    raise ValueError(f"flight {f}, step {step}: no action for live agent {a!r}")
                act = actions[a]
                if isinstance(act, bool) or not isinstance(act, int) and not hasattr(act, "__index__"):
                    raise TypeError(f"flight {f}, step {step}, {a}: the action is {act!r}, not an integer")
                rows.append(f"{f},{step},{a.removeprefix('abs_')},{int(act)}")
            try:
                obs, *_ = env.step({a: int(actions[a]) for a in env.agents})
            except ValueError as e:
                raise ValueError(f"flight {f}, step {step}: {e}") from None
            step += 1
    csv_text = "\n".join(rows) + "\n"
    return _scored(config, overrides, csv_text, name, samples, reference, n, actions_csv=csv_text)


def evaluate_positions(positions: Any, config: Any = None, *, name: str = "positions", samples: int = 64,
                       reference: bool = True, **overrides: Any) -> Evaluation:
    """Scores flights off the grid: ``positions[f][j]`` is ABS j's
    [x, y, h] m at steps 0 (its start) to its landing (its final cell's
    centre) or T, for every evaluation flight f (a nested list, or an array
    of shape (flights, T + 1, J, 3) whose rows after an ABS landed are NaN).
    They are flown by the evaluator's rules for positions (docs/model.md
    2); a step faster than the speed limit, a wrong start or a flight that
    has not landed is refused by flight, step and ABS."""
    rows = ["flight,step,abs,x_m,y_m,h_m"]
    for f, flight in enumerate(positions):
        for j, path in enumerate(flight):
            for t, p in enumerate(path):
                x, y, h = (float(v) for v in p)
                if math.isnan(x):
                    break
                rows.append(f"{f},{t},{j},{x!r},{y!r},{h!r}")
    csv_text = "\n".join(rows) + "\n"
    n = len(positions)
    return _scored(config, overrides, csv_text, name, samples, reference, n, positions_csv=csv_text)


def _scored(config: Any, overrides: dict[str, Any], csv_text: str, name: str, samples: int, reference: bool,
            n: int, **texts: str) -> Evaluation:
    """The row of ``csv_text`` (moves or positions) scored beside the
    reference."""
    text, sets = resolve(config, overrides)
    out = json.loads(with_python_words(overrides, _core.score, text, sets, csv_text, name, int(samples), reference))
    row = out["methods"][0]
    ref = "optimum" if out.get("optimum") else "clairvoyant" if out.get("clairvoyant") else None
    return Evaluation(
        name=row["name"],
        avg_sum_rate=row["avg_sum_rate"]["mean"],
        avg_sum_rate_ci95=row["avg_sum_rate"]["ci95"],
        arrival_rate=row["arrival_rate"],
        collisions=row["collisions"],
        energy_kj=row["energy_kj"]["mean"],
        reward=row["reward"]["mean"],
        gap_pct=row.get("gap_to_optimum_pct"),
        gap_ci95_pct=row.get("gap_ci95_pct"),
        reference=ref,
        flights=n,
        comparison=out,
        **texts,
    )
