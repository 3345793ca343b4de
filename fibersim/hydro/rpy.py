"""Translational (monopole) mobility of the beads (model.md §3, "Free-space
kernels" and "Walls").

* Free space: Rotne–Prager–Yamakawa tensor for equal spheres, with the
  overlap regularisation for r < 2a (Zuk et al. 2014),
  ``M_ij = 1/(8πηr) [(1 + 2a²/3r²) I + (1 - 2a²/r²) êê]`` for r ≥ 2a,
  ``M_ij = μ0 [(1 - 9r/32a) I + (3r/32a) êê]`` for r < 2a, ``M_ii = μ0 I``.
* One wall at z = 0: the Rotne–Prager–Blake correction (Blake 1971 images,
  RPY-regularised by Swan & Brady 2007). With the image vector
  ``R = (x_i - x_j, y_i - y_j, z_i + z_j)/a``, ``ê = R/|R|`` and
  ``ĥ = z_j/(z_i + z_j)``, the pair correction is
  ``ΔM_ij = 1/(8πηa) [f1 I + f2 êê + f3 ê ẑ + f4 ẑ ê + f5 ẑẑ]``; the self
  correction is ``-μ0 (9/16 ξ - 1/8 ξ³ + 1/16 ξ⁵)`` parallel and
  ``-μ0 (9/8 ξ - 1/2 ξ³ + 1/8 ξ⁵)`` perpendicular, ``ξ = a/z``.
* Two walls: superposition ``M = M_free + ΔM(z=0) + ΔM(z=h)``; the top wall's
  correction is the bottom one's mirrored by ``z → h - z`` (components with
  one z index change sign).

All kernels work on positions of shape (N, 3) and return dense (3N, 3N)
matrices in reduced units.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..units import BEAD_RADIUS, MU0, VISCOSITY

_A = BEAD_RADIUS
_C8 = 1.0 / (8.0 * np.pi * VISCOSITY)  # 1/(8πη)
_WALL = 1.0 / (8.0 * np.pi * VISCOSITY * BEAD_RADIUS)  # 1/(8πηa)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rpy_pair(rx: float, ry: float, rz: float, out: np.ndarray) -> None:
    """Free-space RPY block M_ij (3, 3) for separation r = r_i - r_j, into ``out``."""
    r2 = rx * rx + ry * ry + rz * rz
    r = np.sqrt(r2)
    e0 = rx / r
    e1 = ry / r
    e2 = rz / r
    if r >= 2.0 * _A:
        a2r2 = _A * _A / r2
        c1 = _C8 / r * (1.0 + 2.0 / 3.0 * a2r2)
        c2 = _C8 / r * (1.0 - 2.0 * a2r2)
    else:
        c1 = MU0 * (1.0 - 9.0 * r / (32.0 * _A))
        c2 = MU0 * (3.0 * r / (32.0 * _A))
    out[0, 0] = c1 + c2 * e0 * e0
    out[0, 1] = c2 * e0 * e1
    out[0, 2] = c2 * e0 * e2
    out[1, 0] = out[0, 1]
    out[1, 1] = c1 + c2 * e1 * e1
    out[1, 2] = c2 * e1 * e2
    out[2, 0] = out[0, 2]
    out[2, 1] = out[1, 2]
    out[2, 2] = c1 + c2 * e2 * e2


@nb.njit(cache=True, nogil=True, error_model="numpy")
def wall_self_correction(z: float, out: np.ndarray) -> None:
    """Add the single-wall (wall at 0) self correction for a bead at height z to ``out`` (3, 3)."""
    xi = _A / z
    xi3 = xi * xi * xi
    xi5 = xi3 * xi * xi
    par = -MU0 * (9.0 / 16.0 * xi - 1.0 / 8.0 * xi3 + 1.0 / 16.0 * xi5)
    perp = -MU0 * (9.0 / 8.0 * xi - 1.0 / 2.0 * xi3 + 1.0 / 8.0 * xi5)
    out[0, 0] += par
    out[1, 1] += par
    out[2, 2] += perp


@nb.njit(cache=True, nogil=True, error_model="numpy")
def wall_pair_correction(
    xi_: float, yi: float, zi: float, xj: float, yj: float, zj: float, sign: float, out: np.ndarray
) -> None:
    """Add the Blake-image correction ΔM_ij (wall at z = 0) to ``out`` (3, 3).

    ``sign = -1`` adds the correction mirrored in z (used for the top wall, with
    heights already measured from it): components with one z index flip sign.
    """
    rx = (xi_ - xj) / _A
    ry = (yi - yj) / _A
    rz = (zi + zj) / _A
    hh = zj / (zi + zj)
    inv_r = 1.0 / np.sqrt(rx * rx + ry * ry + rz * rz)
    ex = rx * inv_r
    ey = ry * inv_r
    ez = rz * inv_r
    ir3 = inv_r * inv_r * inv_r
    ir5 = ir3 * inv_r * inv_r
    ez2 = ez * ez
    f1 = (
        -(
            3.0 * (1.0 + 2.0 * hh * (1.0 - hh) * ez2) * inv_r
            + 2.0 * (1.0 - 3.0 * ez2) * ir3
            - 2.0 * (1.0 - 5.0 * ez2) * ir5
        )
        / 3.0
    )
    f2 = (
        -(
            3.0 * (1.0 - 6.0 * hh * (1.0 - hh) * ez2) * inv_r
            - 6.0 * (1.0 - 5.0 * ez2) * ir3
            + 10.0 * (1.0 - 7.0 * ez2) * ir5
        )
        / 3.0
    )
    f3 = (
        ez
        * (
            3.0 * hh * (1.0 - 6.0 * (1.0 - hh) * ez2) * inv_r
            - 6.0 * (1.0 - 5.0 * ez2) * ir3
            + 10.0 * (2.0 - 7.0 * ez2) * ir5
        )
        * 2.0
        / 3.0
    )
    f4 = ez * (3.0 * hh * inv_r - 10.0 * ir5) * 2.0 / 3.0
    f5 = -(3.0 * hh * hh * ez2 * inv_r + 3.0 * ez2 * ir3 + (2.0 - 15.0 * ez2) * ir5) * 4.0 / 3.0
    e = (ex, ey, ez)
    for p in range(3):
        for q in range(3):
            c = f2 * e[p] * e[q]
            if p == q:
                c += f1
            if q == 2:
                c += f3 * e[p]
            if p == 2:
                c += f4 * e[q]
            if p == 2 and q == 2:
                c += f5
            if (p == 2) != (q == 2):
                c *= sign
            out[p, q] += _WALL * c


@nb.njit(cache=True, nogil=True, error_model="numpy")
def translational_mobility(pos: np.ndarray, walls: bool, h: float) -> np.ndarray:
    """Monopole mobility matrix (3N, 3N): RPY, plus both walls' Blake corrections if ``walls``."""
    n = pos.shape[0]
    m = np.zeros((3 * n, 3 * n))
    blk = np.zeros((3, 3))
    for i in range(n):
        for d in range(3):
            m[3 * i + d, 3 * i + d] = MU0
        for j in range(i + 1, n):
            rpy_pair(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2], blk)
            for p in range(3):
                for q in range(3):
                    m[3 * i + p, 3 * j + q] = blk[p, q]
                    m[3 * j + q, 3 * i + p] = blk[p, q]
    if walls:  # the walled mobility is symmetric (reciprocity): ΔM_ji = ΔM_ijᵀ, so each pair once
        for i in range(n):
            blk[:, :] = 0.0
            wall_self_correction(pos[i, 2], blk)
            wall_self_correction(h - pos[i, 2], blk)
            for p in range(3):
                for q in range(3):
                    m[3 * i + p, 3 * i + q] += blk[p, q]
            xi_, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
            for j in range(i + 1, n):
                blk[:, :] = 0.0
                xj, yj, zj = pos[j, 0], pos[j, 1], pos[j, 2]
                wall_pair_correction(xi_, yi, zi, xj, yj, zj, 1.0, blk)
                wall_pair_correction(xi_, yi, h - zi, xj, yj, h - zj, -1.0, blk)
                for p in range(3):
                    for q in range(3):
                        m[3 * i + p, 3 * j + q] += blk[p, q]
                        m[3 * j + q, 3 * i + p] += blk[p, q]
    return m
