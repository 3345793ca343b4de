"""The served app's simulated speed and frame rate beside the core's standalone speed, and the drawing's cost.

For each case (N, level), in one run on the same machine and load:

* ``standalone``: `fibersim.Simulation.advance` alone in this process, in chunks of 0.1 s, for ``seconds``;
* ``client`` and ``served``: ``panel serve app/app.py`` in a subprocess, one session at a time, first from a
  websocket client (Bokeh's protocol, as a browser speaks it; no rendering: the server has the CPU), then in
  headless Chromium (Playwright, rendering on the same cores) at
  ``?N=…&hydrodynamics=…&speed=20000``: presses Play, reads the readout's ``t = …`` and frame counter
  ``seconds`` apart (after 4 s of play: the view follows the computing once it has measured its rate), and
  the server's CPU time meanwhile;
* ``draw``: the explorer in-process on a Bokeh Document, CPU time of the thread that draws each frame
  (the physics runs in the run's own thread and does not count).

    .venv/bin/python benchmarks/app_fps.py                   # N = 10, 20 at fts and sd
    .venv/bin/python benchmarks/app_fps.py --cases 10:fts --seconds 10
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

sys.path.insert(0, str(ROOT / "tests"))
from load_clients import Client, Loop  # noqa: E402
from serving import CHROMIUM, CHROMIUM_ARGS, free_port, start_server, stop_server, text, wait_text  # noqa: E402

START = {"A": 0.2, "z0": 15.0}


def standalone(N: int, level: str, seconds: float) -> float:
    """Simulated t0 per wall second of `Simulation.advance` alone, from the app's start."""
    import fibersim as fs

    sim = fs.Simulation(fs.FiberModel(N=N, hydrodynamics=level, **START))
    sim.advance(1.0, 1.0)  # compiled (or loaded from the cache)
    t0, w0 = sim.time, time.perf_counter()
    rate = 1000.0
    while time.perf_counter() - w0 < seconds and not sim.stopped:
        sim.advance(sim.time + rate * 0.1, 50.0)
        rate = (sim.time - t0) / (time.perf_counter() - w0) if sim.time > t0 else rate
    return (sim.time - t0) / (time.perf_counter() - w0)


def draw_cost(N: int = 20, frames: int = 60) -> dict:
    """Median and p90 CPU ms of a frame's drawing at ``N`` (fts), rendered into a Document as served."""
    from bokeh.document import Document

    from app.explorer import Explorer

    ex = Explorer(N=N, speed=20000.0, **START)
    Document().add_root(ex.panel().get_root(Document()))
    ex.playing = True
    cpu = []
    while len(cpu) < frames:
        c0 = time.thread_time()
        if ex.tick():
            cpu.append(time.thread_time() - c0)
        time.sleep(0.04)
    ex.close()
    return {"median_ms": 1000 * float(np.median(cpu[5:])), "p90_ms": 1000 * float(np.percentile(cpu[5:], 90))}


def _cpu(procs) -> float:
    """CPU seconds of these processes so far (those that ended count 0)."""
    total = 0.0
    for p in procs:
        try:
            c = p.cpu_times()
            total += c.user + c.system
        except Exception:
            pass
    return total


def _read(page, server, browser) -> tuple[int, float, float, float, float]:
    """Frames drawn and simulated time shown (the readout), server and browser CPU seconds, wall seconds."""
    return int(text(page, ".fs-frames")), float(text(page, ".fs-time")), _cpu([server]), _cpu(browser), time.time()


def served(cases: list[tuple[int, str]], seconds: float) -> list[dict]:
    """Per case: simulated t0/s and frames/s shown in Chromium, and the CPU (cores) of the server and Chromium."""
    import psutil
    from playwright.sync_api import sync_playwright

    port = free_port()
    proc = start_server(port)
    server = psutil.Process(proc.pid)
    out = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
            for N, level in cases:
                page = browser.new_page(viewport={"width": 1600, "height": 1100})
                url = f"http://127.0.0.1:{port}/app?N={N}&hydrodynamics={level}&speed=20000"
                page.goto(url + "".join(f"&{k}={v}" for k, v in START.items()), timeout=180000)
                wait_text(page, ".fs-beads", str(N), 120000)
                page.wait_for_timeout(1500)
                page.locator(".fs-play button").first.click()
                page.wait_for_timeout(4000)
                chromium = [c for c in psutil.Process().children(recursive=True) if "chrom" in c.name().lower()]
                f0, t0, c0, b0, w0 = _read(page, server, chromium)
                page.wait_for_timeout(seconds * 1000)
                f1, t1, c1, b1, w1 = _read(page, server, chromium)
                out.append({"N": N, "level": level, "fps": (f1 - f0) / (w1 - w0), "speed": (t1 - t0) / (w1 - w0),
                            "server_cores": (c1 - c0) / (w1 - w0), "browser_cores": (b1 - b0) / (w1 - w0)})  # fmt: skip
                page.close()
            browser.close()
    finally:
        stop_server(proc)
    return out


def _readout(c: Client) -> tuple[int, float]:
    """Frames drawn and simulated time shown, from the latest readout a client received."""
    import html
    import re

    found = re.search(r'fs-time">([^<]*)<.*fs-frames">(\d+)<', html.unescape(c.readout), re.S)  # sent escaped
    if not found:
        raise RuntimeError("no readout received")
    return int(found.group(2)), float(found.group(1))


def beating(c: Client, seconds: float) -> None:
    """Wait ``seconds``, reporting to the server every 0.5 s that the page of client ``c`` is open."""
    for _ in range(int(seconds / 0.5)):
        c.beat()
        time.sleep(0.5)


def client(cases: list[tuple[int, str]], seconds: float) -> list[dict]:
    """As `served`, with a websocket client speaking Bokeh's protocol (tests/load_clients.py) instead of
    Chromium, so the server has the machine's CPU to itself; the client reads each frame without drawing it."""
    import psutil

    port = free_port()
    proc = start_server(port)
    server = psutil.Process(proc.pid)
    out = []
    loop = Loop()
    try:
        for N, level in cases:
            args = {"N": str(N), "hydrodynamics": level, "speed": "20000", **{k: str(v) for k, v in START.items()}}
            c = Client(loop, f"http://127.0.0.1:{port}/app", args)
            c.click("play")

            beating(c, 4.0)
            (f0, t0), c0, w0 = _readout(c), _cpu([server]), time.time()
            beating(c, seconds)
            (f1, t1), c1, w1 = _readout(c), _cpu([server]), time.time()
            out.append({"N": N, "level": level, "fps": (f1 - f0) / (w1 - w0), "speed": (t1 - t0) / (w1 - w0),
                        "server_cores": (c1 - c0) / (w1 - w0)})  # fmt: skip
            c.close()
            c.wait_closed(30)
    finally:
        stop_server(proc)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", default=["10:fts", "20:fts", "10:sd", "20:sd"], help="N:level …")
    ap.add_argument("--seconds", type=float, default=8.0)
    args = ap.parse_args(argv)
    cases = [(int(c.split(":")[0]), c.split(":")[1]) for c in args.cases]
    d = draw_cost()
    print(f"drawing at N = 20 (fts): CPU per frame median {d['median_ms']:.2f} ms, p90 {d['p90_ms']:.2f} ms")
    alone = {c: standalone(*c, args.seconds) for c in cases}
    for r in client(cases, args.seconds):
        a = alone[(r["N"], r["level"])]
        print(
            f"N = {r['N']:2d} {r['level']:4s}: served to a websocket client {r['speed']:7.0f} t0/s at {r['fps']:4.1f}"
            f" frames/s (server {r['server_cores']:.2f} cores); standalone {a:7.0f} t0/s; ratio {r['speed'] / a:.2f}"
        )
    for r in served(cases, args.seconds):
        a = alone[(r["N"], r["level"])]
        print(
            f"N = {r['N']:2d} {r['level']:4s}: served to Chromium {r['speed']:7.0f} t0/s at {r['fps']:4.1f} frames/s"
            f" (CPU: server {r['server_cores']:.2f} cores, physics included; Chromium {r['browser_cores']:.2f});"
            f" standalone {a:7.0f} t0/s; ratio {r['speed'] / a:.2f}"
        )
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
