"""Rebuilds data/sumo/vehicles.csv: a SUMO simulation of cars on a 3 km x 3 km
grid of streets, its floating-car output converted to a skycell trace.

Needs the `eclipse-sumo` Python package (pip install eclipse-sumo==1.28.0)
and a built skycell (cargo build --release). Every step is seeded, so the
trace rebuilds byte for byte with the same SUMO version:

1. `netgenerate --grid`: 7 x 7 junctions 495 m apart (centre lines over
   [0, 2970] m; with the offset -15, -15 the network sits in the middle of
   the paper's 3 km x 3 km area, lanes included), two lanes each way,
   50 km/h, traffic lights where netgenerate guesses them.
2. `randomTrips.py`: a trip every 1.5 s for six hours between random edges
   (seed 42), routed by duarouter.
3. `sumo --fcd-output` every 10 s (the step of the paper's scenario).
4. `skycell trace --from-sumo` with the default config (the paper's area,
   steps and 20 users): 20 flights of 100 steps from t = 600 s (after the
   network has filled).

  python3 scripts/sumo/make_trace.py [--keep DIR]
"""

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import sumo

ROOT = Path(__file__).resolve().parents[2]


def run(*cmd: str) -> None:
    print("+", " ".join(cmd), file=sys.stderr)
    subprocess.run(cmd, check=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", type=Path, help="write the SUMO files here and keep them")
    ap.add_argument("--skycell", default=str(ROOT / "target/release/skycell"))
    args = ap.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix="skycell-sumo-"))
    work.mkdir(parents=True, exist_ok=True)
    home = Path(sumo.SUMO_HOME)
    os.environ["SUMO_HOME"] = str(home)
    binary = home / "bin"
    net, routes, fcd = work / "grid.net.xml", work / "routes.rou.xml", work / "fcd.xml"
    run(
        str(binary / "netgenerate"),
        "--grid",
        "--grid.number",
        "7",
        "--grid.length",
        "495",
        "--default.lanenumber",
        "2",
        "--default.speed",
        "13.89",
        "--tls.guess",
        "true",
        "--seed",
        "42",
        "-o",
        str(net),
    )
    run(
        sys.executable,
        str(home / "tools/randomTrips.py"),
        "-n",
        str(net),
        "-r",
        str(routes),
        "-o",
        str(work / "trips.xml"),
        "-b",
        "0",
        "-e",
        "21600",
        "-p",
        "1.5",
        "--seed",
        "42",
        "--validate",
    )
    run(
        str(binary / "sumo"),
        "-n",
        str(net),
        "-r",
        str(routes),
        "--begin",
        "0",
        "--end",
        "21600",
        "--seed",
        "42",
        "--fcd-output",
        str(fcd),
        "--device.fcd.period",
        "10",
        "--no-step-log",
        "true",
    )
    (ROOT / "data/sumo").mkdir(exist_ok=True)
    run(
        args.skycell,
        "trace",
        "--from-sumo",
        str(fcd),
        "--sumo-offset=-15,-15",
        "--sumo-begin",
        "600",
        "--flights",
        "20",
        "--out",
        str(ROOT / "data/sumo/vehicles.csv"),
    )


if __name__ == "__main__":
    main()
