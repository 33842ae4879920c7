"""The Python environments: their libraries' own checkers, equality with
the Rust environment, seeding, configs and actions."""

import gymnasium
import numpy as np
import pytest
import skycell
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test
from skycell import _core

FOUR = dict(
    abs_start=[[50, 50], [2950, 50], [50, 2950], [2950, 2950]],
    abs_end=[[2950, 2950], [50, 2950], [2950, 50], [50, 50]],
)
SMALL = dict(area_grid=6, flight_steps=14, users_count=8, channel_subchannels=4)


@pytest.mark.parametrize("kw", [{}, FOUR], ids=["paper", "J=4"])
def test_pettingzoo_checkers_pass(kw):
    parallel_api_test(skycell.ParallelEnv(**kw), num_cycles=1000)
    parallel_seed_test(lambda: skycell.ParallelEnv(**kw))


def test_pettingzoo_checkers_pass_in_free_arrival_mode():
    parallel_api_test(skycell.ParallelEnv(flight_arrival="free", flight_steps=20), num_cycles=100)


@pytest.mark.parametrize(
    "kw",
    [
        dict(abs_start=[[50, 50]], abs_end=[[2950, 2950]]),
        dict(others="direct"),
        dict(others="direct", agent=2, **FOUR),
        dict(others=lambda name, obs: int(np.flatnonzero(obs["action_mask"])[0]), agent=1, **FOUR),
    ],
    ids=["J=1", "paper, others direct", "J=4, others direct", "J=4, others callable"],
)
def test_gymnasium_check_env_passes(kw):
    check_env(skycell.GymEnv(render_mode="rgb_array", **kw))


def random_legal(obs, agents, rng):
    return {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"]))) for a in agents}


@pytest.mark.parametrize("kw", [{}, FOUR, dict(flight_arrival="free", flight_steps=40)], ids=["paper", "J=4", "free"])
def test_python_env_equals_the_rust_env(kw):
    """Same Rust seed, same actions: identical observations and rewards."""
    env = skycell.ParallelEnv(**kw)
    rng = np.random.default_rng(7)
    obs, _ = env.reset(options={"fading_seed": 12345})
    j_abs = len(env.possible_agents)
    actions, seen = [], []
    while env.agents:
        act = random_legal(obs, env.agents, rng)
        full = [act.get(f"abs_{j}", 0) for j in range(j_abs)]
        actions.append(full)
        obs, rew, term, trunc, info = env.step(act)
        seen.append((obs, rew))
    text, sets = skycell.resolve(None, kw)
    rust = _core.rollout(text, sets, 12345, actions)
    assert len(rust) == len(seen) == len(actions)
    for (obs, rew), (cells, rewards, _rates, masks, _landed) in zip(seen, rust, strict=True):
        for a in obs:
            j = int(a.split("_")[1])
            assert obs[a]["cell"] == cells[j]
            assert rew[a] == rewards[j]  # bit for bit
            expect = [(masks[j] >> b) & 1 for b in range(4)]
            assert obs[a]["action_mask"].tolist() == expect


def direct_action(obs, m):
    """Python re-implementation of the Rust direct flight (the axis with more
    moves left first, x on ties)."""
    x, y = int(obs["cell"]) % m, int(obs["cell"]) // m
    tx = int((obs["target"][0] - 0) // (3000 / m))
    ty = int((obs["target"][1] - 0) // (3000 / m))
    dx, dy = tx - x, ty - y
    along_x = 0 if dx > 0 else 1
    along_y = 2 if dy > 0 else 3
    prefer = [along_x, along_y] if abs(dx) >= abs(dy) and dx != 0 else [along_y, along_x]
    mask = obs["action_mask"]
    for a in prefer:
        moves = dx != 0 if a < 2 else dy != 0
        if moves and mask[a]:
            return a
    return int(np.flatnonzero(mask)[0])


def test_eval_flights_replay_the_rust_evaluation_bit_for_bit():
    """The trainer's summary (direct baseline and greedy policy), recomputed
    by flying the Python environment on the same evaluation flights."""
    flights = 5
    result = skycell.train(learning_episodes=200, eval_flights=flights)
    s = result["summary"]
    env = skycell.ParallelEnv()
    m, steps = env.core.grid_m, env.core.steps

    def fly(choose):
        per_flight = []
        for f in range(flights):
            obs, _ = env.reset(options={"eval_flight": f})
            total = 0.0
            while env.agents:
                obs, _, _, _, info = env.step(choose(obs))
                for j in range(len(env.possible_agents)):
                    a = f"abs_{j}"
                    if a in info:
                        total += info[a]["rate"]
            per_flight.append(total * (1.0 / steps))
        return sum(per_flight) / flights

    direct = fly(lambda obs: {a: direct_action(o, m) for a, o in obs.items() if o["action_mask"].any()})
    assert direct == s["baselines"]["direct"]["avg_sum_rate"]["mean"]
    import json
    env.core.load_policy(json.dumps(result["policy"]))

    def greedy(obs):
        acts = env.core.greedy_actions()
        return {a: acts[int(a.split("_")[1])] for a in obs if obs[a]["action_mask"].any()}

    assert fly(greedy) == s["eval"]["avg_sum_rate"]["mean"]
    assert len(result["records"]) == 200
    assert set(result["records"][0]) >= {"episode", "steps", "avg_sum_rate", "abs"}


def test_seeding_follows_the_python_generator():
    env = skycell.ParallelEnv(**SMALL)
    _, i1 = env.reset(seed=5)
    _, i2 = env.reset()
    _, i3 = env.reset(seed=5)
    s1, s2, s3 = (i["abs_0"]["fading_seed"] for i in (i1, i2, i3))
    assert s1 == s3 and s1 != s2
    g = skycell.GymEnv(abs_start=[[50, 50]], abs_end=[[2950, 2950]])
    _, a = g.reset(seed=5)
    _, b = g.reset(seed=6)
    assert a["fading_seed"] != b["fading_seed"]


def test_configs_by_keyword_dict_and_file_agree(tmp_path):
    a = skycell.ParallelEnv(abs_p_max_w=0.2, seed=3)
    b = skycell.ParallelEnv(config={"abs": {"p_max_w": 0.2}, "seed": 3})
    p = tmp_path / "c.toml"
    p.write_text("seed = 3\n[abs]\np_max_w = 0.2\n")
    c = skycell.ParallelEnv(config=str(p))
    assert a.core.config_toml() == b.core.config_toml() == c.core.config_toml()
    assert "p_max_w = 0.2" in a.core.config_toml()


def test_typos_are_named_as_the_keywords_written():
    with pytest.raises(ValueError) as e:
        skycell.ParallelEnv(users_cuont=3)
    msg = str(e.value)
    assert "keyword `users_cuont=3`" in msg and "did you mean `users_count`?" in msg, msg
    assert "--set" not in msg, msg
    with pytest.raises(ValueError, match="keyword `abs_p_max_w='big'`"):
        skycell.BatchEnv(2, abs_p_max_w="big")
    with pytest.raises(TypeError, match="did you mean 'learning_episodes'"):
        skycell.ParallelEnv(learnign_episodes=5)


def test_bad_configs_name_the_key_and_value():
    with pytest.raises(ValueError, match="p_max_w"):
        skycell.ParallelEnv(abs_p_max_w=-1.0)
    with pytest.raises(ValueError, match="no_such_key"):
        skycell.ParallelEnv(abs_no_such_key=1)
    with pytest.raises(TypeError, match="wibble"):
        skycell.ParallelEnv(wibble=1)
    with pytest.raises(ValueError, match="GymEnv controls one ABS"):
        skycell.GymEnv()


def test_unmasked_actions_are_replaced_and_every_flight_lands():
    env = skycell.ParallelEnv(**SMALL)
    rng = np.random.default_rng(1)
    replaced = 0
    for ep in range(20):
        env.reset(seed=ep)
        while env.agents:
            obs, rew, term, trunc, info = env.step({a: int(rng.integers(4)) for a in env.agents})
            replaced += sum(i["action_replaced"] for i in info.values())
            assert not any(trunc.values())
        assert env.core.landed() == [True, True]
    assert replaced > 0
    strict = skycell.ParallelEnv(strict_actions=True, **SMALL)
    obs, _ = strict.reset(seed=0)
    illegal = int(np.flatnonzero(obs["abs_0"]["action_mask"] == 0)[0])
    with pytest.raises(ValueError, match="not allowed"):
        strict.step({"abs_0": illegal, "abs_1": 0})
    with pytest.raises(ValueError, match="must be 0..=3"):
        env.reset(seed=0)
        env.step({"abs_0": 7, "abs_1": 0})


def test_returned_arrays_are_fresh_and_spaces_cached():
    env = skycell.ParallelEnv()
    o1, _ = env.reset(seed=0)
    o2, *_ = env.step(random_legal(o1, env.agents, np.random.default_rng(0)))
    assert o1["abs_0"]["action_mask"] is not o2["abs_0"]["action_mask"]
    assert env.observation_space("abs_0") is env.observation_space("abs_0")
    assert env.observation_space("abs_0") is not env.observation_space("abs_1")
    assert env.state().shape == env.state_space.shape
    assert env.state_space.contains(env.state())


def test_render_draws_the_trajectory_map():
    env = skycell.ParallelEnv(render_mode="rgb_array", render_size=256)
    obs, _ = env.reset(seed=0)
    blank = env.render()
    while env.agents:
        obs, *_ = env.step(random_legal(obs, env.agents, np.random.default_rng(0)))
    img = env.render()
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8
    assert (img != blank).any()  # the paths were drawn
    assert skycell.ParallelEnv().render() is None


def test_batch_env_steps_many_envs_and_auto_resets():
    n = 8
    b = skycell.BatchEnv(n, seed=1, **SMALL)
    obs, _ = b.reset()
    assert obs["cell"].shape == (n, 2) and obs["action_mask"].shape == (n, 2, 4)
    assert b.observation_space.contains(obs)
    rng = np.random.default_rng(0)
    flights = 0
    for _ in range(3 * 14):
        a = b.sample_actions(obs["action_mask"], rng)
        assert b.action_space.contains(a)
        obs, rew, term, trunc, info = b.step(a)
        assert rew.shape == (n,) and info["rewards"].shape == (n, 2)
        assert np.array_equal(rew, info["rewards"].sum(axis=1))
        assert not info["action_replaced"].any()
        flights += int((term | trunc).sum())
    assert flights == 3 * n  # deadline: every flight ends at T = 14
    # Same seed and actions: same numbers; other envs of the batch differ.
    b2 = skycell.BatchEnv(n, seed=1, **SMALL)
    o2, _ = b2.reset()
    a = np.zeros((n, 2), dtype=np.int64)
    a[:] = np.argmax(o2["action_mask"], axis=-1)
    r1 = b2.step(a)[4]["rewards"]
    b3 = skycell.BatchEnv(n, seed=1, **SMALL)
    b3.reset()
    assert (b3.step(a)[4]["rewards"] == r1).all()
    assert len({tuple(r) for r in r1}) > 1
    with pytest.raises(ValueError, match="shape"):
        b3.step(np.zeros((n, 3), dtype=np.int64))


def test_batch_env_autoresets_keeping_the_final_observation():
    n = 4
    b = skycell.BatchEnv(n, seed=2, **SMALL)
    obs, _ = b.reset()
    rng = np.random.default_rng(1)
    for t in range(1, 15):
        obs, rew, term, trunc, info = b.step(b.sample_actions(obs["action_mask"], rng))
        if t < 14:
            assert "final_obs" not in info and (obs["step"] == t).all()
    # T = 14 under the deadline: every ABS landed on its final cell.
    assert term.all() and not trunc.any() and info["_final_obs"].all()
    final = info["final_obs"]
    assert (final["step"] == 14).all() and (obs["step"] == 0).all()
    pe = skycell.ParallelEnv(**SMALL)
    first, _ = pe.reset(seed=0)
    for i in range(n):
        for j in range(2):
            assert np.allclose(pe.core.centre(int(final["cell"][i, j])), first[f"abs_{j}"]["target"])
    # The next flight starts from the starts again; the final cells are not them.
    assert (obs["cell"] == obs["cell"][0]).all() and not (final["cell"] == obs["cell"]).all()
    assert (info["final_info"]["rewards"] == info["rewards"]).all()
    # Gymnasium's vector wrappers apply: the episode return is the team's.
    w = gymnasium.wrappers.vector.RecordEpisodeStatistics(skycell.BatchEnv(n, seed=2, **SMALL))
    obs, _ = w.reset()
    rng, total = np.random.default_rng(1), np.zeros(n)
    for _ in range(14):
        obs, rew, term, trunc, info = w.step(w.env.sample_actions(obs["action_mask"], rng))
        total += rew
    assert np.allclose(info["episode"]["r"], total) and (info["episode"]["l"] == 14).all()


def test_methods_come_from_the_rust_registry():
    # The registry's names, in its order, each with its line of help; no
    # list of names is written here.
    registry = skycell._core.methods()
    assert skycell.METHODS == tuple(name for name, _ in registry)
    assert len(set(skycell.METHODS)) == len(skycell.METHODS) and all(about for _, about in registry)
    assert {"direct", "optimum"} <= set(skycell.METHODS)


def test_compare_returns_the_cli_records():
    c = skycell.compare(methods=["direct", "greedy", "optimum"], samples=8, eval_flights=4, **SMALL)
    names = [r["name"] for r in c["methods"]]
    assert names == ["direct", "greedy", "optimum"]
    opt = c["methods"][2]["avg_sum_rate"]["mean"]
    assert all(r["avg_sum_rate"]["mean"] <= opt + 1e-9 + r["avg_sum_rate"]["ci95"] + c["methods"][2]["avg_sum_rate"]["ci95"] for r in c["methods"])
    assert c["optimum"]["proven"] is True
    with pytest.raises(ValueError, match="unknown method"):
        skycell.compare(methods=["nope"])
    # A method that does not apply is refused by name (the extension is
    # built without the deep learners).
    with pytest.raises(ValueError, match='method "ippo": .*--features deep'):
        skycell.compare(methods=["ippo"], **SMALL)


BATCH_SCRIPT = """
import numpy as np, skycell
b = skycell.BatchEnv(64, seed=3, area_grid=6, flight_steps=14, users_count=8, channel_subchannels=4)
obs, _ = b.reset()
rng = np.random.default_rng(0)
acc = []
for _ in range(30):
    obs, rew, term, trunc, info = b.step(b.sample_actions(obs["action_mask"], rng))
    acc.append(info["rewards"].copy())
print(np.concatenate(acc).tobytes().hex())
"""


def test_batch_env_numbers_do_not_depend_on_the_thread_count():
    import os
    import subprocess
    import sys

    outs = []
    for threads in ("1", "2"):
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        outs.append(subprocess.run([sys.executable, "-c", BATCH_SCRIPT], env=env, check=True, capture_output=True, text=True).stdout)
    assert outs[0] == outs[1] and len(outs[0]) > 1000


def test_batch_env_checks_every_action_before_moving():
    b = skycell.BatchEnv(4, seed=0, strict_actions=True, **SMALL)
    obs, _ = b.reset()
    a = np.argmax(obs["action_mask"], axis=-1)
    a[3, 1] = int(np.flatnonzero(obs["action_mask"][3, 1] == 0)[0])
    with pytest.raises(ValueError, match="env 3"):
        b.step(a)
    a[3, 1] = int(np.argmax(obs["action_mask"][3, 1]))
    obs2, *_ = b.step(a)
    assert (obs2["step"] == 1).all()  # nobody moved on the refused call


def test_gymnasium_make_finds_the_registered_env():
    import gymnasium as gym

    env = gym.make("skycell/Skycell-v0", others="direct", render_mode="rgb_array")
    check_env(env.unwrapped)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)


def test_parallel_env_is_the_pettingzoo_factory():
    from pettingzoo.test import parallel_api_test

    env = skycell.parallel_env(abs_p_max_w=0.1)
    assert isinstance(env, skycell.ParallelEnv)
    assert "p_max_w = 0.1" in env.core.config_toml()
    parallel_api_test(env, num_cycles=20)


def test_a_step_outcome_has_named_fields_from_the_core():
    env = skycell.ParallelEnv()
    env.reset(seed=3)
    out = env.core.step([0, 1])
    assert isinstance(out, skycell.StepResult) and type(out).__name__ == "StepOutcome"
    assert len(out.rate) == len(out.reward) == len(out.cells) == 2 and out.done is False
    assert out.energy_j == out.spent_j and all(e > 0 for e in out.energy_j)
    assert all(1 <= u <= 10 for u in out.users_served)  # 20 users, 10 per ABS (k mod J)
    assert all(0 < s <= 8 for s in out.subchannels_used)
    # The infos are its fields by agent; `sum_rate` is the team's.
    env.reset(seed=3)
    _, _, _, _, infos = env.step({"abs_0": 0, "abs_1": 1})
    assert infos["abs_0"]["rate"] == out.rate[0] and infos["abs_1"]["rate"] == out.rate[1]
    assert infos["abs_0"]["sum_rate"] == pytest.approx(sum(out.rate), rel=1e-15)
    assert "rate=" in repr(out) and "done=False" in repr(out)
    with pytest.raises(AttributeError):
        out.rate = [0.0, 0.0]


def test_a_config_error_carries_its_key_value_and_rule():
    with pytest.raises(skycell.ConfigError) as e:
        skycell.ParallelEnv(abs_p_max_w=-1.0)
    assert isinstance(e.value, ValueError)
    assert (e.value.key, e.value.value, e.value.rule) == ("[abs] p_max_w", "-1", "must be > 0"), str(e.value)
    assert e.value.suggestion is None
    with pytest.raises(skycell.ConfigError) as e:
        skycell.ParallelEnv(users_cuont=3)
    assert (e.value.key, e.value.value) == ("users_cuont", "3")
    assert e.value.suggestion == ("count", "users.count")
    assert e.value.rule.startswith("unknown key `cuont` in `[users]`: did you mean `users_count`?"), e.value.rule
    with pytest.raises(skycell.ConfigError) as e:
        skycell.train(channel_model="3gpp-uma")
    assert e.value.key == "[channel] model" and e.value.value == '"3gpp-uma"' and "3gpp-uma-av" in e.value.rule


THREE_D = dict(
    abs_altitudes_m=[50.0, 100.0, 200.0, 300.0],
    abs_start_height_m=[100.0, 100.0],
    abs_end_height_m=[100.0, 100.0],
    abs_battery_j=110000.0,
)


def test_the_checkers_pass_on_a_3d_battery_scenario():
    parallel_api_test(skycell.ParallelEnv(**THREE_D), num_cycles=300)
    parallel_seed_test(lambda: skycell.ParallelEnv(**THREE_D))
    check_env(skycell.GymEnv(render_mode="rgb_array", others="direct", **THREE_D))


def test_3d_flights_have_six_actions_heights_and_a_battery_that_never_runs_dry():
    env = skycell.ParallelEnv(**THREE_D)
    assert env.action_space("abs_0").n == 6 == len(skycell.ACTIONS_3D)
    rng = np.random.default_rng(3)
    obs, _ = env.reset(seed=5)
    heights = {50.0, 100.0, 200.0, 300.0}
    for a in env.agents:
        assert obs[a]["height_m"][0] == 100.0 and obs[a]["level"] == 1
        assert obs[a]["battery_j"][0] == 110000.0
        assert obs[a]["action_mask"].shape == (6,)
    spent = {a: 0.0 for a in env.agents}
    climbs = 0
    while env.agents:
        act = random_legal(obs, env.agents, rng)
        climbs += sum(v >= 4 for v in act.values())
        obs, _, term, trunc, info = env.step(act)
        for a in info:
            # The step's energy adds up to the flight's, and the battery
            # observed is what is left of it.
            spent[a] += info[a]["energy_j"]
            assert info[a]["spent_j"] == pytest.approx(spent[a], rel=1e-12)
            assert obs[a]["battery_j"][0] == pytest.approx(110000.0 - spent[a], rel=1e-6)
            assert obs[a]["battery_j"][0] >= 0.0
            assert float(obs[a]["height_m"][0]) in heights
            assert not trunc[a], "the deadline and the battery masks let every flight land"
    assert climbs > 0, "random legal flights use the vertical moves"


def test_the_batch_env_takes_the_vertical_moves():
    env = skycell.BatchEnv(8, seed=1, **THREE_D)
    assert env.num_actions == 6
    obs, _ = env.reset()
    assert obs["action_mask"].shape == (8, 2, 6)
    rng = np.random.default_rng(0)
    for _ in range(150):
        obs, _, _, _, info = env.step(env.sample_actions(obs["action_mask"], rng))
        assert not info["action_replaced"].any()
    # Places run over the levels: level * M^2 + cell.
    assert obs["cell"].max() < 4 * 30 * 30


SPEEDS = dict(abs_speeds_mps=[0.0, 10.0, 20.0])


def test_speeds_and_hover_are_named_actions_that_every_env_takes():
    env = skycell.ParallelEnv(**SPEEDS)
    assert env.action_space("abs_0").n == 9
    assert env.action_names[:5] == ("right x1", "left x1", "forward x1", "backward x1", "right x2")
    assert env.action_names[8] == "hover"
    assert skycell.ParallelEnv().action_names == skycell.ACTIONS
    parallel_api_test(skycell.ParallelEnv(**SPEEDS), num_cycles=200)
    rng = np.random.default_rng(7)
    obs, _ = env.reset(seed=2)
    hovers = 0
    while env.agents:
        act = random_legal(obs, env.agents, rng)
        hovers += sum(v == 8 for v in act.values())
        before = {a: int(obs[a]["cell"]) for a in act}
        obs, _, term, trunc, info = env.step(act)
        for a, v in act.items():
            if v == 8 and not term[a]:
                assert int(obs[a]["cell"]) == before[a], "hover stays in place"
            assert not trunc[a], "the mask lets every flight land"
    assert hovers > 0
    batch = skycell.BatchEnv(4, seed=1, **SPEEDS)
    assert batch.num_actions == 9 and batch.action_names == env.action_names
    obs, _ = batch.reset()
    assert obs["action_mask"].shape == (4, 2, 9)


def test_an_action_beyond_the_moves_is_refused_by_name():
    env = skycell.ParallelEnv(strict_actions=True)
    env.reset(seed=1)
    with pytest.raises(ValueError, match=r"must be 0..=3"):
        env.step({"abs_0": 4, "abs_1": 0})
    env3 = skycell.ParallelEnv(strict_actions=True, **THREE_D)
    env3.reset(seed=1)
    with pytest.raises(ValueError, match=r"must be 0..=5 .*4 up, 5 down"):
        env3.step({"abs_0": 6, "abs_1": 0})
