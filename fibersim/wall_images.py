"""Wall images of the force–torque–stresslet couplings (model.md §3, "Walls"; issue 8).

`fibersim.rpy` gives the walls' correction of the translational (monopole)
block only. Here every other block of the 11 × 11 pair and self grand mobility
gets its Blake image too, at the same RPY level: the velocity from torques and
stresslets, the rotation and strain from forces, torques and stresslets of
beads near a no-slip wall (derivation, conventions and checks:
scripts/derive_wall_images.py, which generates `fibersim._wall_image_kernel`).

Two walls are superposed like the monopole: the bottom wall's image at heights
z, plus the top wall's at h − z mirrored in z (signature ``MIRROR``: U, F keep
x, y and flip z; Ω, T, as pseudovectors, flip x, y; E, S flip their xz and yz
components).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ._wall_image_kernel import PROJECT_COLS, PROJECT_ROWS, cartesian_images
from .units import BEAD_RADIUS, VISCOSITY

_A = BEAD_RADIUS
_C8 = 1.0 / (8.0 * np.pi * VISCOSITY)
#: the sign of each of the 11 components (U 3, Ω 3, E 5) under the reflection z → −z
MIRROR = np.array([1.0, 1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0])


@nb.njit(cache=True, error_model="numpy")
def wall_image_block(dx: float, dy: float, zi: float, zj: float, out: np.ndarray) -> None:
    """The single-wall (z = 0) image block (11, 11), ``[U; Ω; −E]_i ← [F; T; S]_j``, into ``out``."""
    cart = np.empty((12, 12))
    cartesian_images(dx, dy, zi, zj, _A, cart)
    tmp = PROJECT_ROWS @ cart
    res = tmp @ PROJECT_COLS
    for p in range(11):
        for q in range(11):
            out[p, q] = _C8 * res[p, q]


@nb.njit(cache=True, error_model="numpy")
def add_wall_images(pos: np.ndarray, h: float, g: np.ndarray, skip_translation: bool) -> None:
    """Add both walls' images to the bead-major grand mobility ``g`` (11N, 11N) in place.

    ``skip_translation``: leave the U ← F blocks alone (they already hold `fibersim.rpy`'s correction).
    """
    n = pos.shape[0]
    bot = np.empty((11, 11))
    top = np.empty((11, 11))
    for i in range(n):
        for j in range(i, n):  # the image couplings are reciprocal: block (j, i) is block (i, j) transposed
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            wall_image_block(dx, dy, pos[i, 2], pos[j, 2], bot)
            wall_image_block(dx, dy, h - pos[i, 2], h - pos[j, 2], top)
            for p in range(11):
                for q in range(11):
                    if skip_translation and p < 3 and q < 3:
                        continue
                    v = bot[p, q] + MIRROR[p] * MIRROR[q] * top[p, q]
                    g[11 * i + p, 11 * j + q] += v
                    if j != i:
                        g[11 * j + q, 11 * i + p] += v
