"""A classroom on one server: 30 viewers of the served app, each playing a fiber (docs/app.md quotes its output).

``panel serve app/app.py`` (one process) and 30 client sessions (tests/load_clients.py: a websocket each, speaking
Bokeh's protocol as a browser does; the frames are counted, not rendered), made and measured by ``tests/test_load.py``'s
`measure`: each session opens the app with its URL arguments and presses Play; meanwhile a separate process
times HTTP requests every 0.25 s and the server's memory is sampled; then the sessions close and a probe in
the server counts what is left (run threads, explorers, periodic callbacks, sessions). The server is looked into
only at the end of the load unless ``--probes`` asks for more: a look is a session of its own and a search of the
server's objects, which costs it seconds. 24 different fibers (N = 5–30, fts, some side by side) and 6 that
repeat one of them (computed once, watched twice). Besides the frames it reports where the two cores went: the
server's event loop (and how long it waited for a core), its run threads, the clients' process.

    .venv/bin/python benchmarks/app_classroom.py             # 30 viewers, 60 s
    .venv/bin/python benchmarks/app_classroom.py --viewers 8 --seconds 30
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_load import measure  # noqa: E402


def fibers(n: int) -> list[dict[str, str]]:
    """``n`` viewers' URL arguments: distinct fibers, and every fifth viewer repeats the one before."""
    out: list[dict[str, str]] = []
    for i in range(n):
        if i % 5 == 4:
            out.append(dict(out[-1]))
            continue
        f = {"N": str(5 + (3 * i) % 26), "A": f"{0.05 + 0.1 * (i % 7):.2f}", "z0": f"{12 + i % 9}", "speed": "5000"}
        if i % 6 == 3:
            f["side_by_side"] = "true"
        out.append(f)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--viewers", type=int, default=30)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--probes", type=int, default=0, help="looks into the server during the load (each costs it)")
    args = ap.parse_args(argv)
    viewers = fibers(args.viewers)
    with tempfile.TemporaryDirectory() as tmp:
        rec = measure(Path(tmp), viewers, args.seconds, probes=args.probes)
    t_end, last = rec["changes"][-1]
    t_mid, mid = next((t, c) for t, c in reversed(rec["changes"]) if t < args.seconds / 2)
    fps = sorted((b - a) / (t_end - t_mid) for a, b in zip(mid, last, strict=True))  # the second half of the load
    end = rec["probe_end"]
    lat = np.sort([x for x in rec["latency"] if np.isfinite(x)])
    rss = [r / 2**20 for t, r in rec["rss"] if t >= args.seconds / 3]
    after = rec["after"][-1][1]
    keys = {(f["N"], f["A"], f["z0"], slot) for f in viewers for slot in range(2 if f.get("side_by_side") else 1)}
    opened = rec["open_s"]
    print(f"{len(viewers)} viewers, {len(keys)} distinct runs, {args.seconds:.0f} s of play, opened in {opened:.1f} s")
    print(
        f"frames/s per viewer received by the clients, second half: min {fps[0]:.1f}, median {np.median(fps):.1f},"
        f" max {fps[-1]:.1f} ({args.probes} probes during the load)"
    )
    print(
        f"HTTP GET / every 0.25 s: {len(lat)} requests, {len(rec['latency']) - len(lat)} failed, median"
        f" {1e3 * np.median(lat):.0f} ms, p99 {1e3 * np.percentile(lat, 99):.0f} ms, max {1e3 * lat[-1]:.0f} ms"
    )
    # the CPU split over the second half (sampled with the frame counts, at the same times)
    (ta, c0), (tb, c1) = next(c for c in rec["cpu"] if c[0] >= t_mid), rec["cpu"][-1]
    counts = dict(rec["changes"])
    use = {k: (c1[k] - c0[k]) / (tb - ta) for k in c1 if k in c0}
    frames = sum(counts[tb]) - sum(counts[ta])
    waited = f", waiting for a core {use['main_waited']:.2f}" if "main_waited" in use else ""
    print(
        f"CPU in cores, second half: the server's event loop {use['main']:.2f}{waited}; its run threads"
        f" {use['others']:.2f}; the clients {use['clients']:.2f}. Event loop per frame sent:"
        f" {1e3 * (c1['main'] - c0['main']) / max(frames, 1):.2f} ms"
    )
    print(f"server RSS over the last two thirds: {rss[0]:.0f} → {rss[-1]:.0f} MiB (peak {max(rss):.0f})")
    print(f"run threads at the end of the load: {len(end['threads'])} (one per distinct run)")
    print(
        f"after closing ({rec['after'][-1][0]:.0f} s): threads {after['threads']}, explorers {after['explorers']},"
        f" active {after['active']}, callbacks {after['callbacks']}, sessions {len(after['sessions'])};"
        f" idle server CPU {rec['cpu_after']:.0f} %"
    )
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
