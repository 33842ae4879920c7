"""Run a skycell sweep manifest on Ray: one task per shard, then aggregate.

    python examples/ray_sweep.py --manifest examples/sweep.toml --out runs/sweep [--shards 8] [--address auto]

Each task runs `skycell sweep --shard-index I --shard-count N` with one CPU
(`num_cpus=1`, `RAYON_NUM_THREADS=1`), so Ray's scheduler decides the
parallelism. The shards write disjoint folders (OUT/<run>/seed-<s>/); on a
cluster OUT must be on a shared file system. Without --address Ray starts a
local cluster on this machine. The skycell binary is --skycell, else
$SKYCELL_BIN, else `skycell` on PATH.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

import ray


@ray.remote(num_cpus=1)
def run_shard(skycell: str, manifest: str, out: str, index: int, count: int) -> int:
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    cmd = [skycell, "sweep", "--quiet", "--manifest", manifest, "--out", out,
           "--shard-index", str(index), "--shard-count", str(count)]
    subprocess.run(cmd, check=True, env=env)
    return index


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--manifest", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--shards", type=int, default=None, help="number of shards (default: the cluster's CPUs)")
    p.add_argument("--address", default=None, help="Ray cluster address (default: start a local one)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local cluster")
    p.add_argument("--skycell", default=os.environ.get("SKYCELL_BIN", "skycell"))
    a = p.parse_args(argv)
    manifest = os.path.abspath(a.manifest)
    out = os.path.abspath(a.out)
    skycell = a.skycell if os.sep not in a.skycell else os.path.abspath(a.skycell)
    ray.init(address=a.address, num_cpus=a.num_cpus if a.address is None else None,
             include_dashboard=False, log_to_driver=True)
    try:
        shards = a.shards or max(1, int(ray.cluster_resources().get("CPU", 1)))
        done = ray.get([run_shard.remote(skycell, manifest, out, i, shards) for i in range(shards)])
        print(f"{len(done)} shards done", file=sys.stderr)
    finally:
        ray.shutdown()
    subprocess.run([skycell, "aggregate", out, "--out", os.path.join(out, "aggregate")], check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
