"""Wall images of the force–torque–stresslet couplings (model.md §3, "Walls").

`fibersim.hydro.rpy` gives the walls' correction of the translational (monopole)
block only. Here every other block of the 11 × 11 pair and self grand mobility
gets its Blake image too, at the same RPY level: the velocity from torques and
stresslets, the rotation and strain from forces, torques and stresslets of
beads near a no-slip wall (derivation, conventions and checks:
scripts/derive_wall_images.py, which generates `fibersim.hydro._wall_image_kernel`).

Two walls are superposed like the monopole: the bottom wall's image at heights
z, plus the top wall's at h − z mirrored in z (signature ``MIRROR``: U, F keep
x, y and flip z; Ω, T, as pseudovectors, flip x, y; E, S flip their xz and yz
components).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..units import BEAD_RADIUS, VISCOSITY
from ._wall_image_kernel import PROJECT_COLS, PROJECT_ROWS, cartesian_images

_A = BEAD_RADIUS
_C8 = 1.0 / (8.0 * np.pi * VISCOSITY)
#: the sign of each of the 11 components (U 3, Ω 3, E 5) under the reflection z → −z
MIRROR = np.array([1.0, 1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0])


def _nonzeros(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per row of ``rows`` (m, k): its nonzero columns (m, w), values (m, w) and count (m,), zero-padded."""
    width = int((rows != 0.0).sum(axis=1).max())
    idx = np.zeros((rows.shape[0], width), dtype=np.int64)
    val = np.zeros((rows.shape[0], width))
    cnt = np.zeros(rows.shape[0], dtype=np.int64)
    for p, row in enumerate(rows):
        nz = np.flatnonzero(row)
        idx[p, : nz.size], val[p, : nz.size], cnt[p] = nz, row[nz], nz.size
    return idx, val, cnt


# the projections are sparse (20 nonzeros each of 132): applied as index lists, not as matrix products
_ROW_IDX, _ROW_VAL, _ROW_CNT = _nonzeros(PROJECT_ROWS)
_COL_IDX, _COL_VAL, _COL_CNT = _nonzeros(np.ascontiguousarray(PROJECT_COLS.T))
#: the sign of each of the 12 Cartesian rows/columns (u or F 3, then ∂_q u_i or D^{qi} at 3 + 3q + i) under z → −z
_CART_MIRROR = np.array([1.0, 1.0, -1.0] + [s * t for s in (1.0, 1.0, -1.0) for t in (1.0, 1.0, -1.0)])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _project(cart: np.ndarray, out: np.ndarray) -> None:
    """``out`` (11, 11) = _C8 · PROJECT_ROWS @ cart (12, 12) @ PROJECT_COLS, from the projections' nonzeros."""
    tmp = np.zeros((11, 12))
    for p in range(11):
        for a in range(_ROW_CNT[p]):
            r, v = _ROW_IDX[p, a], _ROW_VAL[p, a]
            for c in range(12):
                tmp[p, c] += v * cart[r, c]
    for p in range(11):
        for q in range(11):
            s = 0.0
            for b in range(_COL_CNT[q]):
                s += tmp[p, _COL_IDX[q, b]] * _COL_VAL[q, b]
            out[p, q] = _C8 * s


@nb.njit(cache=True, nogil=True, error_model="numpy")
def wall_image_block(dx: float, dy: float, zi: float, zj: float, out: np.ndarray) -> None:
    """The single-wall (z = 0) image block (11, 11), ``[U; Ω; −E]_i ← [F; T; S]_j``, into ``out``."""
    cart = np.empty((12, 12))
    cartesian_images(dx, dy, zi, zj, _A, cart)
    _project(cart, out)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def add_wall_images(pos: np.ndarray, h: float, g: np.ndarray, skip_translation: bool) -> None:
    """Add both walls' images to the bead-major grand mobility ``g`` (11N, 11N) in place.

    ``skip_translation``: leave the U ← F blocks alone (they already hold `fibersim.hydro.rpy`'s correction).
    The top wall's Cartesian block is mirrored (``_CART_MIRROR``) and added to the bottom's before the one
    projection: the projection commutes with the mirror (``MIRROR`` on the 11 components).
    """
    n = pos.shape[0]
    bot = np.empty((12, 12))
    top = np.empty((12, 12))
    v = np.empty((11, 11))
    for i in range(n):
        for j in range(i, n):  # the image couplings are reciprocal: block (j, i) is block (i, j) transposed
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            cartesian_images(dx, dy, pos[i, 2], pos[j, 2], _A, bot)
            cartesian_images(dx, dy, h - pos[i, 2], h - pos[j, 2], _A, top)
            for p in range(12):
                for q in range(12):
                    bot[p, q] += _CART_MIRROR[p] * _CART_MIRROR[q] * top[p, q]
            _project(bot, v)
            for p in range(11):
                for q in range(11):
                    if skip_translation and p < 3 and q < 3:
                        continue
                    g[11 * i + p, 11 * j + q] += v[p, q]
                    if j != i:
                        g[11 * j + q, 11 * i + p] += v[p, q]
