#!/usr/bin/env python3
"""The replay page in a real browser (headless Chromium).

    python3 scripts/browser_test.py SKYCELL_BINARY

Writes the replay of the paper's policy (docs/paper/policy.json), opens
replay.html from file:// at two slider positions (the page reads ?step=),
and checks: no script error, the map canvases and the slider are there, the
step shown follows the query, the values shown are the replay.json values of
that step and change with it, and a screenshot is a non-empty PNG. Exits 0
with a notice when no Chromium can be found (scripts/test installs Debian's
where it can).
"""

import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def run_browser(browser, profile, *args):
    cmd = [browser, *FLAGS, f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    binary = sys.argv[1]
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    browser = chromium()
    if browser is None:
        print("browser test: SKIPPED, no Chromium found (install Debian's `chromium`)")
        return
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "replay")
        subprocess.run(
            [binary, "replay", "--quiet", "--policy", os.path.join(root, "docs/paper/policy.json"), "--out", out],
            check=True,
        )
        for name in ("replay.html", "replay.json", "flight.gif"):
            assert os.path.getsize(os.path.join(out, name)) > 0, name
        gif_size = os.path.getsize(os.path.join(out, "flight.gif"))
        assert gif_size <= 500_000, f"flight.gif is {gif_size} bytes"
        with open(os.path.join(out, "replay.json")) as f:
            replay = json.load(f)
        frames = replay["runs"][0]["frames"]
        page = "file://" + os.path.join(out, "replay.html")
        seen = {}
        for step in (5, 60):
            profile = os.path.join(tmp, f"profile-{step}")
            r = run_browser(browser, profile, "--enable-logging=stderr", "--v=0", "--dump-dom", f"{page}?step={step}")
            dom = r.stdout
            assert r.returncode == 0 and "<body" in dom, f"chromium failed: {r.stderr[-2000:]}"
            console_errors = [ln for ln in r.stderr.splitlines() if "Uncaught" in ln or ("CONSOLE" in ln and "rror" in ln)]
            assert not console_errors, f"script errors in the console: {console_errors}"
            assert 'data-ready="1"' in dom, "the page's script did not finish"
            assert "data-errors" not in dom, "the page reported script errors"
            assert f'data-step="{step}"' in dom, f"the body does not show step {step}"
            assert re.search(rf'id="step-label">{step}<', dom), f"the step label is not {step}"
            assert 'type="range"' in dom and 'id="slider"' in dom, "no slider"
            assert 'id="map-0"' in dom and "<canvas" in dom, "no map canvas"
            rates = re.findall(r'<td class="rate">([^<]*)</td>', dom)
            rewards = re.findall(r'<td class="reward">([^<]*)</td>', dom)
            frame = frames[step]
            want_rates = [f"{x:.3f}" for x in frame["rate"]]
            want_rewards = [f"{x:.2f}" for x in frame["reward"]]
            assert rates == want_rates, f"step {step}: page shows rates {rates}, replay.json {want_rates}"
            assert rewards == want_rewards, f"step {step}: page rewards {rewards}, replay.json {want_rewards}"
            seen[step] = (rates, html.unescape(dom.split('id="info-0"')[1][:4000]))
        assert seen[5] != seen[60], "moving the slider changed nothing"
        # Without ?step= the page opens where run 0's sum-rate peaks, with
        # the map's legend.
        peak = max(range(len(frames)), key=lambda s: (frames[s]["sum_rate"], -s))
        r = run_browser(browser, os.path.join(tmp, "profile-open"), "--dump-dom", page)
        dom = r.stdout
        assert r.returncode == 0 and 'data-ready="1"' in dom, f"chromium failed: {r.stderr[-2000:]}"
        assert peak > 0 and f'data-step="{peak}"' in dom, f"the page does not open at the peak step {peak}"
        assert 'id="legend"' in dom and "ground base station" in dom, "no legend"
        shot = os.path.join(tmp, "shot.png")
        r = run_browser(browser, os.path.join(tmp, "profile-shot"), "--window-size=1300,1000",
                        f"--screenshot={shot}", f"{page}?step=40")
        assert r.returncode == 0 and os.path.exists(shot), f"no screenshot: {r.stderr[-2000:]}"
        with open(shot, "rb") as f:
            png = f.read()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000, f"screenshot of {len(png)} bytes"
        keep = os.environ.get("SKYCELL_SCREENSHOT")
        if keep:
            shutil.copy(shot, keep)
        print(f"browser test: passed in {os.path.basename(browser)} (steps 5 and 60, screenshot {len(png)} bytes, "
              f"flight.gif {gif_size} bytes)")


if __name__ == "__main__":
    main()
