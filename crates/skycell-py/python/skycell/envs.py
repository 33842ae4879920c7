"""PettingZoo and Gymnasium environments on skycell's Rust simulator.

Observation of an ABS (a ``gymnasium.spaces.Dict``, one cached space object
per agent):

- ``cell``: its grid cell, ``iy * M + ix`` (``Discrete(M * M)``);
- ``step``: steps done in the flight, 0..T (``Discrete(T + 1)``);
- ``position``: the cell centre, metres (``Box``, float32);
- ``target``: the centre of its final cell, metres;
- ``action_mask``: A(s, t) as one 0/1 int8 value per action (docs/model.md 2:
  inside the area and, in deadline mode, still able to land by T; with a
  battery, still able to land on what is left); all 0 once landed;
- with several altitude levels (``[abs] altitudes_m``), also ``level``
  (``Discrete(L)``) and ``height_m`` (``Box``, float32);
- with a battery (``[abs] battery_j``), also ``battery_j``: the energy left,
  J (``Box`` from 0 to the battery, float32).

Actions: ``Discrete(4)``: 0 right (+x), 1 left (-x), 2 forward (+y),
3 backward (-y); with several levels ``Discrete(6)``: also 4 up and 5 down
(one level each). Every step's ``info`` has ``energy_j`` (the step's
propulsion energy, J) and ``spent_j`` (the flight's so far). An action outside the mask is replaced by the legal action
that brings the ABS closest to its final cell (reported as
``info["action_replaced"]``), or raises ``ValueError`` with
``strict_actions=True``.

Rewards are docs/model.md 7 (sum-rate, distance to the final cell, collision
penalty); an ABS that lands earns 0 from that step on. ``terminations``: the
ABS landed; ``truncations``: step T was reached before landing (free mode).

Seeding: ``reset(seed=s)`` makes the environment's NumPy generator from
``s``; every reset draws the Rust fading seed from that generator (so two
environments reset with the same seed and fed the same actions are equal).
``reset(options={"fading_seed": u})`` uses a Rust seed directly and
``reset(options={"eval_flight": f})`` replays evaluation flight ``f`` of the
config's seed, the draws of ``skycell train``'s evaluation.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo.utils.env import ParallelEnv as _PZParallelEnv

from . import _core
from ._config import resolve, with_python_words


def _policy_files(path) -> tuple[str, bytes | None]:
    """The text of a policy.json (given it or the policy.npy beside it) and,
    when its Q values are in a .npy file, that file's bytes."""
    path = os.fspath(path)
    if path.endswith(".npy"):
        path = path[: -len(".npy")] + ".json"
    with open(path, encoding="utf-8") as f:
        text = f.read()
    name = json.loads(text).get("q_npy")
    if not name:
        return text, None
    with open(os.path.join(os.path.dirname(path), name), "rb") as f:
        return text, f.read()
ACTIONS = ("right", "left", "forward", "backward")
#: The actions with several altitude levels (``Discrete(6)``).
ACTIONS_3D = ACTIONS + ("up", "down")


def _fading_seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**63 - 1, dtype=np.int64))


class _Sim:
    """What both environments share: the Rust core, spaces and observations."""

    def __init__(self, config, overrides, strict_actions, render_mode, render_size):
        text, sets = resolve(config, overrides)
        self.core = with_python_words(overrides, _core.Core, text, sets, strict_actions)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: only 'rgb_array' (or None) is supported")
        self.render_mode = render_mode
        self.render_size = int(render_size)
        c = self.core
        self.num_abs = c.num_abs
        self.m = c.grid_m
        self.steps = c.steps
        self.num_actions = c.num_actions
        #: The actions' names in index order (``ACTIONS`` or ``ACTIONS_3D``
        #: with one speed; ``right x2`` ... and ``hover`` with several).
        self.action_names = tuple(c.action_names)
        self.heights = list(c.heights_m)
        self.battery = c.battery_j
        x0, y0, x1, y1 = c.area
        self.lo = np.array([x0, y0], dtype=np.float32)
        self.hi = np.array([x1, y1], dtype=np.float32)
        self.span = np.array([x1 - x0, y1 - y0], dtype=np.float64)
        self.origin = np.array([x0, y0], dtype=np.float64)
        self.centres = [tuple(c.centre(cell)) for cell in range(self.m * self.m)] if self.m <= 300 else None
        self.targets = [self.centre(e % (self.m * self.m)) for e in c.end_cells]

    def centre(self, cell: int):
        return self.centres[cell] if self.centres is not None else tuple(self.core.centre(cell))

    def observation_space(self) -> spaces.Dict:
        space: dict[str, spaces.Space] = {
            "cell": spaces.Discrete(self.m * self.m),
            "step": spaces.Discrete(self.steps + 1),
            "position": spaces.Box(self.lo, self.hi, dtype=np.float32),
            "target": spaces.Box(self.lo, self.hi, dtype=np.float32),
            "action_mask": spaces.Box(0, 1, shape=(self.num_actions,), dtype=np.int8),
        }
        if len(self.heights) > 1:
            space["level"] = spaces.Discrete(len(self.heights))
            space["height_m"] = spaces.Box(min(self.heights), max(self.heights), shape=(1,), dtype=np.float32)
        if self.battery is not None:
            space["battery_j"] = spaces.Box(0.0, self.battery, shape=(1,), dtype=np.float32)
        return spaces.Dict(space)

    def observe(self, j: int, places, masks, t: int, spent=None) -> dict:
        """ABS j's observation; `places` as the core gives them (``level *
        M^2 + cell``), `spent` the energy spent (the core's when None)."""
        cells = self.m * self.m
        place = int(places[j])
        obs = {
            "cell": np.int64(place % cells),
            "step": np.int64(t),
            "position": np.array(self.centre(place % cells), dtype=np.float32),
            "target": np.array(self.targets[j], dtype=np.float32),
            "action_mask": np.array(masks[j], dtype=np.int8),
        }
        if len(self.heights) > 1:
            obs["level"] = np.int64(place // cells)
            obs["height_m"] = np.array([self.heights[place // cells]], dtype=np.float32)
        if self.battery is not None:
            used = (self.core.spent_j() if spent is None else spent)[j]
            obs["battery_j"] = np.array([min(max(self.battery - used, 0.0), self.battery)], dtype=np.float32)
        return obs

    def reset_core(self, rng: np.random.Generator, options: dict | None) -> dict:
        options = options or {}
        if "eval_flight" in options:
            f = int(options["eval_flight"])
            self.core.reset_eval_flight(f)
            return {"eval_flight": f}
        seed = int(options["fading_seed"]) if "fading_seed" in options else _fading_seed(rng)
        self.core.reset(seed)
        return {"fading_seed": seed}

    def state(self) -> np.ndarray:
        cells = self.core.cells()
        landed = self.core.landed()
        out = np.empty(3 * self.num_abs + 1, dtype=np.float32)
        for j, cell in enumerate(cells):
            p = (np.array(self.centre(cell)) - self.origin) / self.span
            out[3 * j : 3 * j + 2] = p
            out[3 * j + 2] = float(landed[j])
        out[-1] = self.core.t() / self.steps
        return out

    def state_space(self) -> spaces.Box:
        return spaces.Box(0.0, 1.0, shape=(3 * self.num_abs + 1,), dtype=np.float32)

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn("render() without render_mode: pass render_mode='rgb_array'")
            return None
        side = self.render_size
        rgb = self.core.render_rgb(side)
        return np.frombuffer(rgb, dtype=np.uint8).reshape(side, side, 3).copy()


#: An agent's observation: a dict of NumPy arrays (``cell``, ``step``,
#: ``position``, ``target``, ``action_mask``, and with levels ``level`` and
#: ``height_m``, with a battery ``battery_j``).
Observation = dict[str, Any]
#: An agent's info after a step (see ``_info``).
Info = dict[str, Any]

#: One step of the Rust core (``Core.step``), by name: per ABS but ``done``
#: (the class is the core's own, ``skycell._core.StepOutcome``).
StepResult = _core.StepOutcome


def _step(core: _core.Core, actions: list[int]) -> StepResult:
    return core.step(actions)


def _info(out: StepResult, j: int) -> dict[str, Any]:
    """An agent's info after a step: ``rate`` its own users' achieved
    sum-rate in the step (bit/s/Hz), ``sum_rate`` every ABS's users' (the
    team's, what the optimum maximises), ``collided``, ``action_replaced``
    (its action was outside the mask), ``power_w``, ``users_served``,
    ``subchannels_used``, ``energy_j`` (the step's propulsion energy, J) and
    ``spent_j`` (the flight's so far)."""
    return {
        "rate": float(out.rate[j]),
        "sum_rate": float(sum(out.rate)),
        "collided": bool(out.collided[j]),
        "action_replaced": bool(out.replaced[j]),
        "power_w": float(out.power_w[j]),
        "users_served": int(out.users_served[j]),
        "subchannels_used": int(out.subchannels_used[j]),
        "energy_j": float(out.energy_j[j]),
        "spent_j": float(out.spent_j[j]),
    }


class ParallelEnv(_PZParallelEnv):
    """PettingZoo ``ParallelEnv``: one agent per ABS (``"abs_0"``, ...).

    ``ParallelEnv(config=None, render_mode=None, strict_actions=False,
    render_size=512, **overrides)``: ``config`` is None (the paper's
    scenario), a TOML path or a nested dict ``{"abs": {...}}``; keyword
    overrides are named ``<section>_<key>`` (``abs_p_max_w=0.2``,
    ``learning_episodes=300``) or ``seed``.
    """

    metadata = {"name": "skycell_v0", "render_modes": ["rgb_array"], "render_fps": 4, "is_parallelizable": True}

    def __init__(self, config: Any = None, *, render_mode: str | None = None, strict_actions: bool = False,
                 render_size: int = 512, **overrides):
        self._sim = _Sim(config, overrides, strict_actions, render_mode, render_size)
        self.render_mode = render_mode
        self.possible_agents = [f"abs_{j}" for j in range(self._sim.num_abs)]
        self.agents: list[str] = []
        self._index = {a: j for j, a in enumerate(self.possible_agents)}
        self._obs_spaces = {a: self._sim.observation_space() for a in self.possible_agents}
        self._act_spaces = {a: spaces.Discrete(self._sim.num_actions) for a in self.possible_agents}
        #: The actions' names in index order (``Discrete(n)``'s meaning).
        self.action_names = self._sim.action_names
        self.state_space = self._sim.state_space()
        self._np_random: np.random.Generator | None = None

    @property
    def core(self) -> _core.Core:
        """The Rust simulator (``skycell._core.Core``)."""
        return self._sim.core

    def observation_space(self, agent: str) -> spaces.Dict:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._act_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Observation], dict[str, Info]]:
        """A new flight: each agent's observation and info. ``options``:
        ``{"fading_seed": u}`` sets the Rust fading seed, ``{"eval_flight":
        f}`` replays evaluation flight f of the config's seed."""
        if seed is not None or self._np_random is None:
            self._np_random, _ = seeding.np_random(seed)
        info = self._sim.reset_core(self._np_random, options)
        self.agents = self.possible_agents[:]
        cells, masks = self.core.cells(), self.core.masks()
        obs = {a: self._sim.observe(j, cells, masks, 0) for j, a in enumerate(self.agents)}
        return obs, {a: dict(info) for a in self.agents}

    def step(
        self, actions: dict[str, int]
    ) -> tuple[
        dict[str, Observation], dict[str, float], dict[str, bool], dict[str, bool], dict[str, Info]
    ]:
        """One step of every live agent: observations, rewards,
        terminations (landed), truncations (T reached before landing) and
        infos (see ``_info``), for the agents live before the step."""
        if not self.agents:
            raise RuntimeError("every agent is done: call reset()")
        live = self.agents
        acts = [0] * self._sim.num_abs
        for a in live:
            if a not in actions:
                raise ValueError(f"no action for live agent {a!r}")
            acts[self._index[a]] = int(actions[a])
        out = _step(self.core, acts)
        t = self.core.t()
        masks = self.core.masks()
        obs, rew, term, trunc, infos = {}, {}, {}, {}, {}
        for a in live:
            j = self._index[a]
            obs[a] = self._sim.observe(j, out.cells, masks, t, out.spent_j)
            rew[a] = float(out.reward[j])
            term[a] = bool(out.landed[j])
            trunc[a] = bool(out.done and not out.landed[j])
            infos[a] = _info(out, j)
        self.agents = [a for a in live if not (term[a] or trunc[a])]
        return obs, rew, term, trunc, infos

    def state(self) -> np.ndarray:
        """Global state for centralised critics: per ABS (x, y) in [0, 1]
        and landed, then t / T."""
        return self._sim.state()

    def render(self) -> np.ndarray | None:
        return self._sim.render()

    def close(self) -> None:
        pass


Follower = Callable[[str, dict], int]


class GymEnv(gymnasium.Env):
    """Gymnasium ``Env`` controlling one ABS.

    ``GymEnv(config=None, agent=0, others=None, render_mode=None,
    strict_actions=False, render_size=512, **overrides)``. With J = 1 no
    ``others`` is needed. With J > 1 the ABS ``agent`` is controlled and the
    others follow ``others``: ``"direct"`` (the straight flight to their
    final cells), a path to a ``policy.json`` of ``skycell train`` (its
    greedy policy), or a callable ``f(agent_name, observation) -> action``.
    The episode ends for the controlled ABS when it lands (terminated) or at
    T (truncated); ``info["sum_rate"]`` is the sum over every ABS.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, config: Any = None, *, agent: int = 0, others: str | os.PathLike | Follower | None = None,
                 render_mode: str | None = None, strict_actions: bool = False, render_size: int = 512, **overrides):
        self._sim = _Sim(config, overrides, strict_actions, render_mode, render_size)
        self.render_mode = render_mode
        j_abs = self._sim.num_abs
        if not 0 <= agent < j_abs:
            raise ValueError(f"agent = {agent}; must be in 0..{j_abs - 1} (J = {j_abs})")
        self.agent = agent
        self._follow: Callable[[], list[int]] | None = None
        if j_abs > 1:
            if others is None:
                raise ValueError(
                    f"J = {j_abs}: GymEnv controls one ABS; say what the others do with others='direct', "
                    "a policy.json path, or a callable f(agent_name, observation) -> action (or use ParallelEnv)"
                )
            if isinstance(others, str) and others == "direct":
                self._follow = self.core.direct_actions
            elif isinstance(others, (str, os.PathLike)):
                self.core.load_policy(*_policy_files(others))
                self._follow = self.core.greedy_actions
            elif callable(others):
                def follow(fn=others):
                    cells, masks, t = self.core.cells(), self.core.masks(), self.core.t()
                    return [0 if j == self.agent else int(fn(f"abs_{j}", self._sim.observe(j, cells, masks, t)))
                            for j in range(j_abs)]
                self._follow = follow
            else:
                raise TypeError(f"others must be 'direct', a policy.json path or a callable, not {type(others).__name__}")
        self.observation_space = self._sim.observation_space()
        self.action_space = spaces.Discrete(self._sim.num_actions)
        #: The actions' names in index order.
        self.action_names = self._sim.action_names

    @property
    def core(self) -> _core.Core:
        """The Rust simulator (``skycell._core.Core``)."""
        return self._sim.core

    def _obs(self) -> Observation:
        return self._sim.observe(self.agent, self.core.cells(), self.core.masks(), self.core.t())

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Observation, Info]:
        super().reset(seed=seed)
        info = self._sim.reset_core(self.np_random, options)
        return self._obs(), info

    def step(self, action: int) -> tuple[Observation, float, bool, bool, Info]:
        acts = self._follow() if self._follow is not None else [0] * self._sim.num_abs
        acts[self.agent] = int(action)
        out = _step(self.core, acts)
        j = self.agent
        info = _info(out, j)
        info["rewards"] = [float(r) for r in out.reward]
        return self._obs(), float(out.reward[j]), bool(out.landed[j]), bool(out.done and not out.landed[j]), info

    def render(self):
        return self._sim.render()

    def state(self) -> np.ndarray:
        return self._sim.state()


class BatchEnv(gymnasium.vector.VectorEnv):
    """Many environments of one config stepped in one call, NumPy in and
    out, without the GIL and on several cores: a Gymnasium ``VectorEnv``
    whose single environment is the whole team of J ABSs (its action one
    move per ABS), so Gymnasium's vector wrappers apply.

    ``BatchEnv(num_envs, config=None, seed=0, strict_actions=False,
    **overrides)``. ``reset()`` and ``step(actions)`` (an ``(n, J)`` integer
    array) give observations ``{"cell": (n, J), "step": (n,),
    "action_mask": (n, J, A)}`` (A = ``num_actions``: 4, or 6 with several
    levels, where ``cell`` is the place ``level * M^2 + cell``). ``step``
    returns the team's reward (n,) (the sum over its ABSs), terminated (n,)
    (every ABS landed) and truncated (n,) (T reached with an ABS flying),
    and infos with each ABS's own: ``rewards``, ``terminated``,
    ``truncated``, ``rate`` (its users' achieved sum-rate, bit/s/Hz) and
    ``action_replaced``, all (n, J). Autoreset is Gymnasium's ``SAME_STEP``:
    a finished environment starts its next flight at once and returns that
    flight's first observation; the finished flight's last one is in
    ``info["final_obs"]`` (arrays over all n, meaningful where
    ``info["_final_obs"]``), its infos in ``info["final_info"]``.
    """

    metadata = {"autoreset_mode": gymnasium.vector.AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int, config: Any = None, *, seed: int = 0, strict_actions: bool = False, **overrides):
        text, sets = resolve(config, overrides)
        self.core = with_python_words(overrides, _core.BatchCore, text, sets, int(num_envs), int(seed), strict_actions)
        self.num_envs = self.core.num_envs
        self.num_abs = self.core.num_abs
        self.num_actions = self.core.num_actions
        #: The actions' names in index order.
        self.action_names = tuple(self.core.action_names)
        j, a = self.num_abs, self.num_actions
        self.single_observation_space = spaces.Dict(
            {
                "cell": spaces.MultiDiscrete([self.core.places] * j),
                "step": spaces.Discrete(self.core.steps + 1),
                "action_mask": spaces.MultiBinary([j, a]),
            }
        )
        self.single_action_space = spaces.MultiDiscrete([a] * j)
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)

    def _obs(self, cells, t, masks) -> dict:
        n, j = self.num_envs, self.num_abs
        return {"cell": cells.reshape(n, j), "step": t, "action_mask": masks.reshape(n, j, self.num_actions)}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Restarts every environment (with the streams of ``seed`` if
        given): the observations and an empty info."""
        return self._obs(*self.core.reset(seed)), {}

    def step(self, actions) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, dict]:
        n, j = self.num_envs, self.num_abs
        a = np.ascontiguousarray(actions, dtype=np.int64).reshape(n, j)
        obs, reward, rate, term, trunc, done, repl, last = self.core.step(a)
        reward, term, trunc = reward.reshape(n, j), term.reshape(n, j), trunc.reshape(n, j)
        # An env's flight ends when every ABS has landed (terminated) or T
        # is reached with one still flying (truncated).
        truncated = done & trunc.any(axis=1)
        terminated = done & ~truncated
        info: dict[str, Any] = {
            "rewards": reward,
            "terminated": term,
            "truncated": trunc,
            "rate": rate.reshape(n, j),
            "action_replaced": repl.reshape(n, j),
        }
        if done.any():
            info["final_obs"] = self._obs(*last)
            info["_final_obs"] = done.copy()
            info["final_info"] = {k: v for k, v in info.items() if not k.startswith("final") and not k.startswith("_")}
            info["_final_info"] = done.copy()
        return self._obs(*obs), reward.sum(axis=1), terminated, truncated, info

    @staticmethod
    def sample_actions(action_mask: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Uniformly random legal actions for an ``(n, J, A)`` mask (0 where
        nothing is legal)."""
        u = rng.random(action_mask.shape) * action_mask
        return u.argmax(axis=-1)
