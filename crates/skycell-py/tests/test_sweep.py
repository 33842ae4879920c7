"""Sweeps beyond one machine: the same manifest unsharded, as 3 shards by
hand, as Slurm array tasks and as Ray tasks gives identical aggregates."""

import os
import pathlib
import subprocess
import sys

import pytest
from conftest import need

ROOT = pathlib.Path(__file__).resolve().parents[3]
MANIFEST = ROOT / "examples" / "sweep.toml"
FILES = ["aggregate.csv", "aggregate-curves.csv", "aggregate.json"]


def run(*cmd, env=None):
    subprocess.run([str(c) for c in cmd], check=True, env=env, cwd=ROOT)


@pytest.fixture(scope="module")
def unsharded(skycell_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("unsharded")
    run(skycell_bin, "sweep", "--quiet", "--manifest", MANIFEST, "--out", out / "runs")
    run(skycell_bin, "aggregate", "--quiet", out / "runs", "--out", out / "agg")
    return {f: (out / "agg" / f).read_bytes() for f in FILES}


def test_manifest_has_2_configurations_x_4_seeds(unsharded):
    lines = unsharded["aggregate.csv"].decode().splitlines()
    assert lines[0] == "run,n_seeds,mean_avg_sum_rate,ci95_avg_sum_rate"
    assert [ln.split(",")[:2] for ln in lines[1:]] == [["pmax-200mW", "4"], ["pmax-100mW", "4"]]


def test_three_shards_by_hand_equal_the_unsharded_sweep(skycell_bin, unsharded, tmp_path):
    for i in range(3):
        run(skycell_bin, "sweep", "--quiet", "--manifest", MANIFEST, "--out", tmp_path / "runs",
            "--shard-index", i, "--shard-count", 3)
    run(skycell_bin, "aggregate", "--quiet", tmp_path / "runs", "--out", tmp_path / "agg")
    for f in FILES:
        assert (tmp_path / "agg" / f).read_bytes() == unsharded[f], f


def test_slurm_array_tasks_equal_the_unsharded_sweep(skycell_bin, unsharded, tmp_path):
    for i in range(4):
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(i), SLURM_ARRAY_TASK_COUNT="4", SLURM_ARRAY_TASK_MIN="0",
                   SKYCELL=skycell_bin, MANIFEST=str(MANIFEST), OUT=str(tmp_path / "runs"))
        run("bash", ROOT / "examples" / "slurm_sweep.sbatch", env=env)
    run(skycell_bin, "aggregate", "--quiet", tmp_path / "runs", "--out", tmp_path / "agg")
    for f in FILES:
        assert (tmp_path / "agg" / f).read_bytes() == unsharded[f], f


def test_ray_tasks_equal_the_unsharded_sweep(skycell_bin, unsharded, tmp_path):
    try:
        import ray  # noqa: F401
    except ImportError:
        need("ray")
    run(sys.executable, ROOT / "examples" / "ray_sweep.py", "--manifest", MANIFEST, "--out", tmp_path / "runs",
        "--shards", 3, "--num-cpus", 2, "--skycell", skycell_bin)
    for f in FILES:
        assert (tmp_path / "runs" / "aggregate" / f).read_bytes() == unsharded[f], f
