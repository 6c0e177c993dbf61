"""The explorer's update speed (issue 14): a 1000 x 200 bifurcation recompute as the browser
sees it, side by side with the bare API call that it makes.

    python benchmarks/bench_explore.py [--repeats 5]

Target: a drag-zoom on the diagram shows the recomputed 1000 values x 200 iterates
(transient 500, the API's default) in < 1 s, from the mouse-up to the new image painted.

Measured in one run: the server (``python -m stickslip explore``) in a subprocess, driven by
headless Chromium through Playwright (the same helpers as tests/test_explore.py).  Each
repeat drags a box on the diagram (a recompute of the box), then presses Back (a recompute
of the first window).  Per update: the browser's time (mouse-up or click to two animation
frames after the new data arrived), the page's own compute time (inside the worker), and
the peer: ``stickslip.bifurcation`` on the same window in this process, the page absent.
The difference browser - compute is what the page adds (transfer, drawing).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import stickslip  # noqa: E402
from tests.test_explore import (CHROMIUM, FLAGS, RANGES, _data, _open,  # noqa: E402
                                _point_of_page, _start_server, _stop, _wait_new)

PAINTED = ("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() =>"
           " r(performance.now() - window.__t0))))")
START = "() => { window.__t0 = performance.now(); }"


def _drag(page, box):
    page.mouse.move(box["x"] + 0.45 * box["width"], box["y"] + 0.2 * box["height"])
    page.mouse.down()
    page.mouse.move(box["x"] + 0.6 * box["width"], box["y"] + 0.75 * box["height"], steps=4)
    page.evaluate(START)
    page.mouse.up()


def _back(page, box):
    page.evaluate(START)
    page.locator(".ss-back button").click()


def _update(page, action, box) -> tuple[float, float, tuple]:
    """(browser s, page compute s, window) of one recompute."""
    old = _data(page, "ss-bif-image")["x"]
    action(page, box)
    _wait_new(page, "ss-bif-image", "x", old)
    shown = page.evaluate(PAINTED) / 1e3
    img = _data(page, "ss-bif-image")
    assert img["values"] == [1000] and img["points"] == [200_000]
    return shown, img["seconds"][0], tuple(page.evaluate(RANGES)[:2])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    proc, url = _start_server("--M", "3", "--N", "5", "--eta", "2.304")
    rows = []
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            page = browser.new_page(viewport={"width": 1500, "height": 1400})
            _open(page, url)
            page.locator(".ss-plane-info").filter(has_text="limit hit").wait_for(
                timeout=120_000)                     # the map is done: the server is idle
            pt = _point_of_page(page)
            box = page.locator(".ss-bif canvas").first.bounding_box()
            for _ in range(args.repeats):
                for action in (_drag, _back):
                    shown, compute, (lo, hi) = _update(page, action, box)
                    t = time.perf_counter()
                    stickslip.bifurcation(pt.osc, "eta", np.linspace(lo, hi, 1000), n=200,
                                          transient=500)
                    rows.append((shown, compute, time.perf_counter() - t))
            browser.close()
    finally:
        _stop(proc)
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"{'':28s}{'best':>8s}{'median':>8s}")
    for i, name in enumerate(("in the browser", "page compute (worker)",
                              "peer: bare API call")):
        col = [r[i] for r in rows]
        print(f"{name:28s}{min(col):8.3f}{statistics.median(col):8.3f}  s")
    over = [r[0] - r[1] for r in rows]
    print(f"{'page adds (browser-compute)':28s}{min(over):8.3f}{statistics.median(over):8.3f}  s")
    best = min(r[0] for r in rows)
    print(f"target < 1 s in the browser: {'met' if best < 1 else 'NOT met'} (best {best:.3f} s)")


if __name__ == "__main__":
    main()
