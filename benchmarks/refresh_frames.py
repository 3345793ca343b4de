"""How often a held hydrodynamic correction would be refreshed, by the frame it is held in (docs/performance.md).

``mbsd-mr`` refreshes its many-body correction once a bead has moved ``Level.refresh`` (0.02 d) from the
reference, the x, y translation of the whole fiber removed. Held in the fiber's own frame instead (rotated with
the best-fit rigid rotation, Kabsch), it would be refreshed only when the shape, or the centroid's height over
the wall, changes by that much. Along one run per cell (``fts``, N = 10, walls, sampled every 0.1 t0) this
counts the refreshes a greedy check at every sample would make under each criterion. Usage::

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 python -m benchmarks.refresh_frames [--t-run 5000] [--refresh 0.02]
"""

from __future__ import annotations

import argparse

import numpy as np

import fibersim as fs
from fibersim.observers import Sampler

#: (A, z0): cells of the N = 10 row started at their planes (docs/results.md)
CELLS = ((2.0, 6.4), (0.5, 8.0), (0.2, 14.5), (0.05, 22.3))


def rigid_fit(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Positions p (N, 3) moved by the rigid motion that best fits them to q (Kabsch), their centroid's z kept."""
    cp, cq = p.mean(0), q.mean(0)
    u, _, vt = np.linalg.svd((p - cp).T @ (q - cq))
    rot = (u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt).T
    return (p - cp) @ rot.T + np.array([cq[0], cq[1], cp[2]])


def lab_move(p: np.ndarray, q: np.ndarray) -> float:
    """Largest bead move (d) from p to q, the mean x, y translation removed (`fibersim.integrate.moved`)."""
    d = q - p
    d[:, :2] -= d[:, :2].mean(0)
    return float(np.sqrt((d**2).sum(1)).max())


def body_move(p: np.ndarray, q: np.ndarray) -> float:
    """Largest bead move (d) from p to q after the best-fit rigid motion (the centroid's height change kept)."""
    return float(np.sqrt(((q - rigid_fit(p, q)) ** 2).sum(1)).max())


def refreshes(x: np.ndarray, move, limit: float) -> int:
    """Refreshes along samples x (S, N, 3), the first included: a new reference once ``move`` exceeds ``limit``."""
    n, ref = 1, x[0]
    for q in x[1:]:
        if move(ref, q) > limit:
            n, ref = n + 1, q
    return n


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-run", type=float, default=5000.0, help="simulated time per cell (t0)")
    ap.add_argument("--refresh", type=float, default=0.02, help="refresh distance (d)")
    args = ap.parse_args(argv)
    print(f"| A | z0 | flips | lab frame | fiber's frame | ratio |  ({args.t_run:g} t0, refresh {args.refresh:g} d)")
    for a, z0 in CELLS:
        sim = fs.Simulation(fs.FiberModel(N=10, A=a, z0=z0, hydrodynamics="fts"))
        sampler = Sampler(10)
        sim.run_to(args.t_run, 0.1, [sampler])
        x = np.asarray(sampler.positions)
        lab, body = refreshes(x, lab_move, args.refresh), refreshes(x, body_move, args.refresh)
        print(f"| {a:g} | {z0:g} | {len(sim.flips)} | {lab} | {body} | {lab / body:.1f} |")


if __name__ == "__main__":
    main()
