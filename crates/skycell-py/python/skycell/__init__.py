"""skycell: trajectory design for aerial base stations (Khamidehi & Sousa)
on a Rust simulator.

- :class:`ParallelEnv`: PettingZoo ``ParallelEnv``, one agent per ABS;
- :class:`GymEnv`: Gymnasium ``Env`` for one ABS (the others follow a policy);
- :class:`BatchEnv`: many environments per call, NumPy arrays in and out;
- :func:`train`, :func:`compare`: the Rust trainer and comparison, returning
  the records the CLI writes (plain dicts and lists);
- :class:`ConfigError`: a refused config (a ``ValueError``) with ``key``,
  ``value`` and ``rule``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from . import _core
from ._config import SECTIONS, ConfigError, resolve, toml_value, with_python_words
from .envs import ACTIONS, ACTIONS_3D, BatchEnv, GymEnv, ParallelEnv, StepResult
from .evaluate import Evaluation, evaluate, evaluate_positions

__version__ = _core.VERSION

# `gymnasium.make("skycell/Skycell-v0", others="direct")` works too.
import gymnasium as _gym

if "skycell/Skycell-v0" not in _gym.registry:
    _gym.register(id="skycell/Skycell-v0", entry_point="skycell.envs:GymEnv")

# The methods of `skycell compare`, from the Rust planner registry.
METHODS = tuple(name for name, _about in _core.methods())


def parallel_env(config: Any = None, **kwargs: Any) -> ParallelEnv:
    """PettingZoo's factory convention: ``skycell.parallel_env(...)`` is
    ``skycell.ParallelEnv(...)`` (the same keywords)."""
    return ParallelEnv(config, **kwargs)


def default_config() -> str:
    """The complete default config, commented TOML (``skycell config``)."""
    return _core.default_config_toml()


def train(config: Any = None, **overrides) -> dict:
    """Trains with the Rust trainer (the GIL is released). Returns
    ``{"summary": ..., "records": [...], "policy": ...}``: summary.json, one
    dict per row of metrics.csv (``episode``, ``steps``, ``avg_sum_rate``,
    ``abs`` with ``rate``, ``ret``, ``arrived``, ``collisions``) and
    policy.json of ``skycell train``."""
    text, sets = resolve(config, overrides)
    return json.loads(with_python_words(overrides, _core.train, text, sets))


def compare(config: Any = None, methods: Sequence[str] | None = None, samples: int = 64, **overrides) -> dict:
    """``skycell compare``: the methods on the same evaluation draws, with
    the exact optimum (default methods: as the CLI's, the optimum with
    static users, ``stale``, the ``mpc-*`` planners and ``clairvoyant``
    with users who move).
    Returns compare.json as a dict (``methods``: one row per method with
    ``avg_sum_rate``, ``gap_to_optimum_pct``, ...)."""
    text, sets = resolve(config, overrides)
    return json.loads(with_python_words(overrides, _core.compare, text, sets, list(methods or []), int(samples)))


__all__ = [
    "ACTIONS",
    "ACTIONS_3D",
    "BatchEnv",
    "Evaluation",
    "GymEnv",
    "METHODS",
    "ParallelEnv",
    "SECTIONS",
    "StepResult",
    "ConfigError",
    "compare",
    "default_config",
    "evaluate",
    "evaluate_positions",
    "parallel_env",
    "resolve",
    "toml_value",
    "train",
]
