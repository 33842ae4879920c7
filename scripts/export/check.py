"""The paper's optimum flight, exported by `skycell export` in every format
and read back by the tool each format is for:

- wpl: pymavlink's MAVWPLoader (what MAVLink tools read);
- qgc-plan: QGroundControl's documented plan schema (jsonschema), and the
  same mission items as the WPL file;
- kml: Python's XML reader (the KML 2.2 and gx namespaces);
- geojson: the geojson package's validation;
- ns2: ns-3's Ns2MobilityHelper (Debian's libns3-dev), every ABS's
  position at every step within 1 cm of skycell's;
- csv: the places and times against those of compare's moves
  (actions.csv) walked here from the starts, and the latitudes and
  longitudes against an independent local-plane formula (within 1 cm).

Usage: python scripts/export/check.py path/to/skycell WORKDIR
(needs pymavlink, geojson and jsonschema; g++ and libns3-dev for ns-3).
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from datetime import UTC, datetime
from pathlib import Path

import geojson
import jsonschema
from pymavlink import mavwp

HERE = Path(__file__).resolve().parent
ORIGIN = (48.137, 11.575)  # Munich, for a place on the map
ROTATION_DEG = 20.0
TAKEOFF = "2026-06-01T09:30:00Z"
FORMATS = ["qgc-plan", "wpl", "kml", "geojson", "ns2", "csv"]


def run(*args: str) -> None:
    subprocess.run(args, check=True)


def expected_geo(x: float, y: float) -> tuple[float, float]:
    """Latitude and longitude under the point of the tangent plane at the
    origin (east, north) (ENU -> ECEF -> geodetic on WGS 84, Bowring's
    iteration): a computation of its own, not skycell's geodesic; the two
    agree to O(d^3 / R^2), well under a millimetre over a few kilometres."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    lat0, lon0 = math.radians(ORIGIN[0]), math.radians(ORIGIN[1])
    r = math.radians(ROTATION_DEG)
    east, north = x * math.cos(r) + y * math.sin(r), -x * math.sin(r) + y * math.cos(r)
    n0 = a / math.sqrt(1 - e2 * math.sin(lat0) ** 2)
    x0, y0, z0 = n0 * math.cos(lat0) * math.cos(lon0), n0 * math.cos(lat0) * math.sin(lon0), n0 * (1 - e2) * math.sin(lat0)
    sl, cl, sp, cp = math.sin(lon0), math.cos(lon0), math.sin(lat0), math.cos(lat0)
    px, py, pz = x0 - sl * east - sp * cl * north, y0 + cl * east - sp * sl * north, z0 + cp * north
    lon = math.atan2(py, px)
    p = math.hypot(px, py)
    lat = math.atan2(pz, p * (1 - e2))
    for _ in range(10):
        n = a / math.sqrt(1 - e2 * math.sin(lat) ** 2)
        lat = math.atan2(pz + e2 * n * math.sin(lat), p)
    return math.degrees(lat), math.degrees(lon)


def metres(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Distance of two nearby points, m (equirectangular, ample at 1 cm)."""
    k = 6371008.8 * math.pi / 180
    return math.hypot((lat2 - lat1) * k, (lon2 - lon1) * k * math.cos(math.radians(lat1)))


def main() -> None:
    skycell, work = sys.argv[1], Path(sys.argv[2])
    work.mkdir(parents=True, exist_ok=True)
    # An optimum cache of this check's own (never the user's).
    os.environ["SKYCELL_CACHE_DIR"] = str(work / "cache")
    cmp, out = work / "compare", work / "out"
    sets = [f"area.origin_lat_deg={ORIGIN[0]}", f"area.origin_lon_deg={ORIGIN[1]}", f"area.rotation_deg={ROTATION_DEG}"]
    run(skycell, "compare", "--quiet", "--no-replay", "--methods", "optimum", "--flights", "2",
        *[a for s in sets for a in ("--set", s)], "--out", str(cmp))
    for fmt in FORMATS:
        run(skycell, "export", "--quiet", "--from", str(cmp), "--method", "optimum", "--flight", "1",
            "--format", fmt, "--takeoff-utc", TAKEOFF, "--out", str(out / f"flight.{fmt}"))
    cfg = tomllib.loads((cmp / "config.toml").read_text())
    step_s = (cfg["area"]["x_max"] - cfg["area"]["x_min"]) / cfg["area"]["grid"] / cfg["abs"]["speed_mps"]
    tracks = read_csv(out / "flight.csv", flown(cmp / "actions.csv", cfg), step_s)
    check_wpl_and_plan(out, tracks, step_s)
    check_kml(out / "flight.kml", tracks)
    check_geojson(out / "flight.geojson", tracks)
    check_ns3(out / "flight.ns2", tracks, step_s, work)
    print("export check: the paper's optimum flight, every format read back by its tool")


def flown(actions: Path, cfg: dict) -> list[dict[str, float]]:
    """Flight 1 of the optimum: each ABS's places, walked from its start
    (snapped to its cell centre) by its moves (docs/model.md 2)."""
    a = cfg["area"]
    cell = (a["x_max"] - a["x_min"]) / a["grid"]
    delta = {0: (1, 0), 1: (-1, 0), 2: (0, 1), 3: (0, -1)}
    height = cfg["abs"]["altitudes_m"][0]
    rows = [r for r in csv.DictReader(actions.open()) if r["method"] == "optimum" and r["flight"] == "1"]
    out = []
    for j, start in enumerate(cfg["abs"]["start"]):
        ix, iy = int((start[0] - a["x_min"]) // cell), int((start[1] - a["y_min"]) // cell)
        moves = [int(r["action"]) for r in rows if int(r["abs"]) == j]
        for step in range(len(moves) + 1):
            x, y = a["x_min"] + (ix + 0.5) * cell, a["y_min"] + (iy + 0.5) * cell
            out.append({"step": step, "abs": j, "x_m": x, "y_m": y, "h_m": height})
            if step < len(moves):
                ix, iy = ix + delta[moves[step]][0], iy + delta[moves[step]][1]
    return out


def read_csv(exported: Path, flown: list[dict[str, float]], step_s: float) -> dict[int, list[dict[str, float]]]:
    """The exported CSV: the places of the flown flight, at their times,
    with latitudes and longitudes where the local-plane formula puts them."""
    rows = list(csv.DictReader(exported.open()))
    assert len(rows) == len(flown) > 0, (len(rows), len(flown))
    tracks: dict[int, list[dict[str, float]]] = {}
    worst = 0.0
    for r, p in zip(rows, flown, strict=True):
        for k in ("step", "abs", "x_m", "y_m", "h_m"):
            assert float(r[k]) == float(p[k]), (k, r, p)
        assert float(r["t_s"]) == float(r["step"]) * step_s
        lat, lon = expected_geo(float(r["x_m"]), float(r["y_m"]))
        worst = max(worst, metres(lat, lon, float(r["lat_deg"]), float(r["lon_deg"])))
        tracks.setdefault(int(r["abs"]), []).append({k: float(v) for k, v in r.items()})
    assert worst < 0.01, f"latitude/longitude {worst} m from the local-plane formula"
    print(f"csv: {len(rows)} places, those of compare's moves walked from the starts; "
          f"geo-reference within {worst * 1000:.2f} mm of the local-plane formula")
    return tracks


def check_wpl_and_plan(out: Path, tracks: dict[int, list[dict[str, float]]], step_s: float) -> None:
    schema = json.loads((HERE / "qgc-plan.schema.json").read_text())
    for j, pts in tracks.items():
        loader = mavwp.MAVWPLoader()
        n = loader.load(str(out / f"flight-abs{j}.wpl"))
        items = [loader.wp(i) for i in range(n)]
        home, takeoff, speed, land = items[0], items[1], items[2], items[-1]
        start, end = pts[0], pts[-1]
        assert (takeoff.command, speed.command, land.command) == (22, 178, 21)
        for m, p in ((home, start), (takeoff, start), (land, end)):
            assert metres(m.x, m.y, p["lat_deg"], p["lon_deg"]) < 1e-3
        assert takeoff.z == start["h_m"] and land.z == 0
        # Waypoints at the flight's places, in its order; loiters fill the
        # rest of its time: the mission lasts as long as the flight.
        places = [(p["lat_deg"], p["lon_deg"], p["h_m"]) for p in pts]
        at = 0
        duration = 0.0
        for m in items[3:-1]:
            if m.command == 16:
                while at < len(places) and metres(m.x, m.y, places[at][0], places[at][1]) > 1e-3:
                    at += 1
                assert at < len(places) and m.z == places[at][2], f"ABS {j}: waypoint {m.seq} is not a later place"
                duration += step_s
            else:
                assert m.command == 19 and m.param1 > 0, m
                duration += m.param1
        assert abs(duration - end["t_s"]) < 1e-9, (duration, end["t_s"])
        plan = json.loads((out / f"flight-abs{j}.qgc-plan").read_text())
        jsonschema.validate(plan, schema)
        simple = plan["mission"]["items"]
        assert [i["command"] for i in simple] == [m.command for m in items[1:]]
        for i, m in zip(simple, items[1:], strict=True):
            if i["frame"] == 3:
                assert i["params"][4:] == [m.x, m.y, m.z], (i, m)
        loiters = sum(1 for m in items if m.command == 19)
        print(f"wpl: pymavlink read {n} items of ABS {j} ({loiters} loiters, {duration:.0f} s as flown); "
              f"qgc-plan: valid against the plan schema, the same {len(simple)} items")


def check_kml(path: Path, tracks: dict[int, list[dict[str, float]]]) -> None:
    ns = {"k": "http://www.opengis.net/kml/2.2", "gx": "http://www.google.com/kml/ext/2.2"}
    root = ET.parse(path).getroot()
    marks = root.findall("k:Document/k:Placemark", ns)
    assert len(marks) == len(tracks)
    t0 = datetime.strptime(TAKEOFF, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=UTC)
    for j, mark in enumerate(marks):
        when = [w.text or "" for w in mark.findall("gx:Track/k:when", ns)]
        coord = [(c.text or "").split() for c in mark.findall("gx:Track/gx:coord", ns)]
        pts = tracks[j]
        assert len(when) == len(coord) == len(pts)
        for w, c, p in zip(when, coord, pts, strict=True):
            t = datetime.fromisoformat(w.replace("Z", "+00:00"))
            assert abs((t - t0).total_seconds() - p["t_s"]) < 1e-3, (w, p["t_s"])
            assert [float(v) for v in c] == [p["lon_deg"], p["lat_deg"], p["h_m"]]
    print(f"kml: {len(marks)} tracks, {sum(len(p) for p in tracks.values())} timed points, as exported")


def check_geojson(path: Path, tracks: dict[int, list[dict[str, float]]]) -> None:
    text = path.read_text()
    valid = geojson.loads(text)
    assert valid.is_valid, valid.errors()
    # The values as written (the geojson package rounds to 6 decimals).
    doc = json.loads(text)
    for f in doc["features"]:
        pts = tracks[f["properties"]["abs"]]
        assert f["geometry"]["coordinates"] == [[p["lon_deg"], p["lat_deg"], p["h_m"]] for p in pts]
        assert f["properties"]["times_s"] == [p["t_s"] for p in pts]
    print(f"geojson: valid, {len(doc['features'])} LineStrings with their times")


def check_ns3(trace: Path, tracks: dict[int, list[dict[str, float]]], step_s: float, work: Path) -> None:
    exe = work / "ns2_positions"
    run("g++", "-std=c++17", "-O1", "-I/usr/include", str(HERE / "ns2_positions.cc"), "-o", str(exe),
        "-lns3-mobility", "-lns3-network", "-lns3-core")
    steps = max(len(p) for p in tracks.values()) - 1
    got = subprocess.run([str(exe), str(trace), str(len(tracks)), str(step_s), str(steps)],
                         check=True, capture_output=True, text=True).stdout
    worst, n = 0.0, 0
    for r in csv.DictReader(got.splitlines()):
        pts = tracks[int(r["node"])]
        k = round(float(r["t_s"]) / step_s)
        p = pts[min(k, len(pts) - 1)]  # a landed ABS stays where it landed
        d = math.dist((float(r["x_m"]), float(r["y_m"]), float(r["z_m"])), (p["x_m"], p["y_m"], p["h_m"]))
        worst, n = max(worst, d), n + 1
    assert n == len(tracks) * (steps + 1), n
    assert worst < 0.01, f"ns-3 put a node {worst} m from skycell's place"
    print(f"ns2: ns-3's Ns2MobilityHelper placed {len(tracks)} nodes at {steps + 1} steps, at most {worst * 100:.4f} cm from skycell's")


if __name__ == "__main__":
    main()
