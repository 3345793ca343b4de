"""First-use compile time of each hydrodynamic level: ``python -m benchmarks.first_compile [--levels fts sd]``.

Each level runs in a fresh process with an empty numba cache directory of its
own (``NUMBA_CACHE_DIR``, so the project's cache is never touched): what a
user on a fresh machine waits for the first time a level is used. Then one
more process per level with that same directory: the cost of loading it from
the cache. One BLAS thread. Results print as a Markdown table; the machine's
load average is printed before and after (the figures are wall times on a
shared machine: quote them with the load).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

PROBE = (
    "import time, fibersim as fs\n"
    "t = time.perf_counter()\n"
    "fs.Simulation(fs.FiberModel(N=10, A=1.0, z0=10.0, hydrodynamics={level!r})).advance(10.0, 5.0)\n"
    "print(time.perf_counter() - t)\n"
)


def first_use(level: str, cache_dir: str) -> float:
    """Seconds of the first 10-time-unit run of ``level`` in a new process using ``cache_dir``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    out = subprocess.run(
        [sys.executable, "-W", "ignore", "-c", PROBE.format(level=level)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return float(out.stdout.split()[-1])


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--levels", nargs="+", default=["none", "rpy", "fts", "sd"])
    args = p.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    rows = ["| level | first use, empty cache (s) | next process, cached (s) |", "|---|---|---|"]
    for level in args.levels:
        with tempfile.TemporaryDirectory(prefix="fibersim-first-compile-") as d:
            t0 = time.perf_counter()
            cold = first_use(level, d)
            warm = first_use(level, d)
            rows.append(f"| {level} | {cold:.1f} | {warm:.2f} |")
            print(f"{level}: {cold:.1f} s cold, {warm:.2f} s cached ({time.perf_counter() - t0:.0f} s)", flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
