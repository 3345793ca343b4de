"""Drags of the time slider during play, in headless Chromium: does the release show the time under the pointer?

Serves the app, picks the mode-2 preset (its replay plays at once, the handle moving along the track), and for each
trial, while playing: hovers the handle, waits ``--pause`` s, presses, moves in 10 steps over 0.6 s to a point
left of the handle, and releases. A drag is *at the pointer* when the time shown after the release is within
3 px of the track's time under the pointer at the release; *a tap* when it is within 3 px of the track's time at
the press's point (the press missed the moving handle and was taken for a tap on the track; the moves did
nothing). docs/app.md quotes the output.

    .venv/bin/python benchmarks/slider_drags.py --trials 10 --pause 0.25
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from serving import CHROMIUM, CHROMIUM_ARGS, FIND, free_port, start_server, stop_server, text, wait_text  # noqa: E402

#: the time slider's track and handle in the page (Bokeh renders in shadow DOM): x of the track's start and its
#: width, the handle's centre, its value and the slider's end
GEOMETRY = f"""() => {{
  {FIND}
  const host = find(document, '.fs-scrub'), root = host.shadowRoot || host;
  const base = find(root, '.noUi-base'), handle = find(root, '.noUi-handle');
  const b = base.getBoundingClientRect(), h = handle.getBoundingClientRect();
  return {{x0: b.x, w: b.width, y: b.y + b.height / 2, hx: h.x + h.width / 2,
          value: +handle.getAttribute('aria-valuenow'), end: +handle.getAttribute('aria-valuemax')}};
}}"""


def drag(page, k: int, pause: float) -> dict:
    """One drag during play, to a point at (0.2 + 0.06 k) of the track; what it showed."""
    if text(page, ".fs-state") != "playing":
        page.locator(".fs-play button").first.click()
        time.sleep(2.5)
    g = page.evaluate(GEOMETRY)
    page.mouse.move(g["hx"], g["y"])
    time.sleep(pause)
    press = page.evaluate(GEOMETRY)
    page.mouse.down()
    x = g["x0"] + (0.2 + 0.06 * k) * g["w"]
    for i in range(1, 11):
        page.mouse.move(press["hx"] + (x - press["hx"]) * i / 10, g["y"])
        time.sleep(0.06)
    release = page.evaluate(GEOMETRY)
    page.mouse.up()
    time.sleep(1.0)
    shown = float(text(page, ".fs-time") or "nan")
    px = release["end"] / release["w"]  # t0 per pixel
    wanted = (x - release["x0"]) * px
    kind = "off"
    if abs(shown - wanted) <= 3 * px:
        kind = "at the pointer"
    elif abs(shown - (g["hx"] - release["x0"]) * px) <= 3 * px:  # the time at the press's point
        kind = "a tap"
    return {"handle moved before the press (px)": round(press["hx"] - g["hx"], 1), "pointer": round(wanted),
            "shown": shown, "off (px)": round((shown - wanted) / px, 1), "kind": kind}  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--pause", type=float, default=0.25, help="seconds between the hover and the press")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    port = free_port()
    with open("/dev/null", "w") as log:
        proc = start_server(port, log=log)
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
                page = browser.new_context(viewport={"width": 1600, "height": 1000}).new_page()
                page.goto(f"http://127.0.0.1:{port}/app", timeout=180_000)
                wait_text(page, ".fs-beads", "10", 180_000)
                page.locator("select").first.select_option(label="mode 2: flexible fiber gathers far from the wall")
                time.sleep(4.0)
                trials = []
                for k in range(args.trials):
                    trials.append(drag(page, k, args.pause))
                    print(json.dumps(trials[-1], ensure_ascii=False), flush=True)
                browser.close()
        finally:
            stop_server(proc)
    kinds = [t["kind"] for t in trials]
    counts = ", ".join(f"{kinds.count(k)} {k}" for k in ("at the pointer", "a tap", "off"))
    print(f"{len(kinds)} drags during play: {counts}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
