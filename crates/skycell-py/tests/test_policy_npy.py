"""A policy written with --policy-format npy loads with numpy alone."""

import json
import subprocess

import numpy as np


def test_a_policy_loads_with_numpy_load(skycell_bin, tmp_path):
    common = ["train", "--quiet", "--no-replay", "--episodes", "60", "--set", "eval.flights=4"]
    subprocess.run([skycell_bin, *common, "--policy-format", "npy", "--out", str(tmp_path / "npy")], check=True)
    subprocess.run([skycell_bin, *common, "--policy-format", "json", "--out", str(tmp_path / "json")], check=True)
    q = np.load(tmp_path / "npy" / "policy.npy")
    meta = json.loads((tmp_path / "npy" / "policy.json").read_text())
    inline = json.loads((tmp_path / "json" / "policy.json").read_text())
    # Shape (J, states, 4), float64, the same values and checksum as the
    # inline JSON of the same run; the JSON beside it names the file.
    assert q.dtype == np.float64 and q.shape == (2, 900, 4)
    assert meta["q_npy"] == "policy.npy" and meta["q"] == []
    assert meta["checksum"] == inline["checksum"]
    assert np.array_equal(q.reshape(2, -1), np.array(inline["q"]))
    # skycell eval reads it back through either file.
    for name in ("policy.npy", "policy.json"):
        out = subprocess.run([skycell_bin, "eval", "--policy", str(tmp_path / "npy" / name), "--flights", "4",
                              "--out", str(tmp_path / f"eval-{name}")], check=True, capture_output=True, text=True)
        assert "greedy policy" in out.stdout


def test_gym_env_follows_an_npy_policy_like_the_inline_one(skycell_bin, tmp_path):
    import skycell

    common = ["train", "--quiet", "--no-replay", "--episodes", "60", "--set", "eval.flights=4"]
    for fmt in ("npy", "json"):
        subprocess.run([skycell_bin, *common, "--policy-format", fmt, "--out", str(tmp_path / fmt)], check=True)
    envs = [skycell.GymEnv(others=str(tmp_path / "npy" / "policy.npy")),
            skycell.GymEnv(others=str(tmp_path / "json" / "policy.json"))]
    obs = [e.reset(seed=3)[0] for e in envs]
    for _ in range(30):
        a = int(np.flatnonzero(obs[0]["action_mask"])[0])
        steps = [e.step(a) for e in envs]
        obs = [s[0] for s in steps]
        assert steps[0][1] == steps[1][1]
        for k in obs[0]:
            assert np.array_equal(obs[0][k], obs[1][k]), k
        if steps[0][2] or steps[0][3]:
            break
