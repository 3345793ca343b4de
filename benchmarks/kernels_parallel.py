"""``parallel=True`` variants of the matrix builders, to measure whether threads pay (benchmark d).

Copies of ``fibersim.hydro.rpy.translational_mobility`` and
``fibersim.hydro.stresslets.stresslet_matrices`` with the outer loop over beads
turned into a ``prange`` (each thread fills whole block rows, so every pair is
evaluated twice instead of once), and a ``bead_velocity`` that uses them with
exactly the core's algebra. The pair kernels themselves are the core's.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from fibersim.flow import bead_ambient_strain, bead_free_stream
from fibersim.hydro.rpy import rpy_pair, wall_pair_correction, wall_self_correction
from fibersim.hydro.stresslets import ES_SELF, cholesky_solve, stresslet_pair
from fibersim.units import MU0


@nb.njit(parallel=True, cache=True, error_model="numpy")
def translational_mobility_par(pos: np.ndarray, walls: bool, h: float) -> np.ndarray:
    n = pos.shape[0]
    m = np.zeros((3 * n, 3 * n))
    for i in nb.prange(n):
        blk = np.zeros((3, 3))
        for j in range(n):
            blk[:, :] = 0.0
            if i == j:
                for d in range(3):
                    blk[d, d] = MU0
                if walls:
                    wall_self_correction(pos[i, 2], blk)
                    wall_self_correction(h - pos[i, 2], blk)
            else:
                rpy_pair(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2], blk)
                if walls:
                    xi_, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
                    xj, yj, zj = pos[j, 0], pos[j, 1], pos[j, 2]
                    wall_pair_correction(xi_, yi, zi, xj, yj, zj, 1.0, blk)
                    wall_pair_correction(xi_, yi, h - zi, xj, yj, h - zj, -1.0, blk)
            for p in range(3):
                for q in range(3):
                    m[3 * i + p, 3 * j + q] = blk[p, q]
    return m


@nb.njit(parallel=True, cache=True, error_model="numpy")
def stresslet_matrices_par(pos: np.ndarray) -> tuple:
    n = pos.shape[0]
    mus = np.zeros((3 * n, 5 * n))
    mes = np.zeros((5 * n, 5 * n))
    for i in nb.prange(n):
        us = np.zeros((3, 5))
        es = np.zeros((5, 5))
        for m in range(5):
            mes[5 * i + m, 5 * i + m] = ES_SELF
        for j in range(n):
            if j == i:
                continue
            stresslet_pair(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2], us, es)
            for p in range(3):
                for m in range(5):
                    mus[3 * i + p, 5 * j + m] = us[p, m]
            for m in range(5):
                for k in range(5):
                    mes[5 * i + m, 5 * j + k] = es[m, k]
    return mus, mes


@nb.njit(cache=True, error_model="numpy")
def bead_velocity_par(
    pos: np.ndarray, force: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray
) -> np.ndarray:
    """``fibersim.hydro.velocity.bead_velocity`` (levels 1, 2) with the parallel matrix builders."""
    n = pos.shape[0]
    f = force.reshape(3 * n)
    m = translational_mobility_par(pos, walls, h)
    u = bead_free_stream(pos, flow, True) + m @ f
    if level == 2:
        mus, mes = stresslet_matrices_par(pos)
        low = np.linalg.cholesky(-mes)
        rhs = bead_ambient_strain(pos, flow) - mus.T @ f
        s = cholesky_solve(low, rhs.reshape((5 * n, 1)))
        u += mus @ s[:, 0]
    return u.reshape((n, 3))
