"""Level ``mbsd-mr``: ``mbsd`` with its many-body correction held fixed between refreshes (multirate).

``mbsd``'s resistance is ``R_MBSD = R_SD + ΔR`` (`fibersim.hydro.multiblob`): ``sd``'s far field and lubrication
plus the shells' irreducible many-body part ΔR = `multiblob.many_body_part` (three beads and more, a pair with a
wall), which costs ~10× the rest of an evaluation and varies only on the scale of the beads' spacing. This level
evaluates ``sd``'s far field and lubrication at every stage, exactly as ``sd`` does, and adds a ΔR computed at a
reference configuration: the integrator (`fibersim.integrate.stepper`) computes it (`mbsd_correction`) when a run
starts and again after an accepted step once a bead has moved by more than ``Level.refresh`` diameters from the
reference (the x, y translation of the whole fiber removed: ΔR does not change under it), and holds it fixed in
between, across stages and steps. At a refresh the level is ``mbsd`` to round-off.

Solved as ``sd``'s mixed problem (`fibersim.hydro.stokesian.sd_velocity`) with the lubrication's (U, Ω) rows L
replaced by L + ΔR: one 11N solve per evaluation, ``sd``'s cost plus the refreshes.

The kernels with the standard signature (`mbsd_mr_mobility_and_ambient`, `mbsd_mr_velocity`) compute ΔR afresh
at each call: they are ``mbsd`` by the ``sd`` route, what a call from Python and one-off evaluations get; the
stepper uses the ``*_with`` kernels, which take the held ΔR.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..flow import bead_ambient_strain
from .multiblob import SHELL_12S, many_body_part
from .stokesian import grand_mobility, mixed_matrix, mixed_mobility_and_ambient, mixed_velocity, sd_lubrication


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd_correction(pos: np.ndarray, walls: bool, h: float) -> np.ndarray:
    """ΔR (6N, 11N): ``mbsd``'s many-body part (`multiblob.many_body_part`, 12-blob shells), (U, Ω) rows, its
    (U, Ω)–(U, Ω) block symmetrised (as `multiblob.mbsd_rows` symmetrises R_VV)."""
    d = many_body_part(pos, walls, h, SHELL_12S)
    m = 6 * pos.shape[0]
    for a in range(m):
        for b in range(a + 1, m):
            s = 0.5 * (d[a, b] + d[b, a])
            d[a, b] = s
            d[b, a] = s
    return d


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _system_with(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray, corr: np.ndarray) -> tuple:
    """``sd``'s mixed-problem matrix (11N, 11N) with L + ΔR on the (U, Ω) rows, G (11N, 11N) and E∞ (5N,)."""
    n = pos.shape[0]
    g = grand_mobility(pos, walls, h)
    lmat = sd_lubrication(pos, walls, h)
    einf = bead_ambient_strain(pos, flow)
    nt = 11 * n
    lv = np.empty((6 * n, nt))
    for i in range(n):
        for k in range(6):
            row = lmat[11 * i + k]
            ro = 6 * i + k
            for c in range(n):
                for m in range(6):
                    lv[ro, 11 * c + m] = row[11 * c + m] + corr[ro, 6 * c + m]
                for m in range(5):  # L J: strain columns negated
                    lv[ro, 11 * c + 6 + m] = -(row[11 * c + 6 + m] + corr[ro, 6 * n + 5 * c + m])
    return mixed_matrix(lv, g), g, einf


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd_mr_velocity_with(
    pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray, corr: np.ndarray
) -> np.ndarray:
    """Bead velocities (N, 3) under forces (N, 3) with the held many-body correction ``corr`` (6N, 11N)."""
    a, g, einf = _system_with(pos, walls, h, flow, corr)
    return mixed_velocity(a, g, einf, pos, force, flow)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd_mr_mobility_and_ambient_with(
    pos: np.ndarray, walls: bool, h: float, flow: np.ndarray, corr: np.ndarray
) -> tuple:
    """Bead mobility (3N, 3N) and ambient velocity (3N,) with the held correction ``corr`` (6N, 11N): the
    mixed problem for 3N + 1 right-hand sides, as `stokesian.sd_mobility_and_ambient`."""
    a, g, einf = _system_with(pos, walls, h, flow, corr)
    return mixed_mobility_and_ambient(a, g, einf, pos, flow)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd_mr_mobility_and_ambient(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """Bead mobility (3N, 3N) and ambient velocity (3N,) with ΔR computed at ``pos``: ``mbsd``'s, by the sd route."""
    return mbsd_mr_mobility_and_ambient_with(pos, walls, h, flow, mbsd_correction(pos, walls, h))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd_mr_velocity(pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> np.ndarray:
    """Bead velocities (N, 3) with ΔR computed at ``pos``: ``mbsd``'s, by the sd route."""
    return mbsd_mr_velocity_with(pos, force, walls, h, flow, mbsd_correction(pos, walls, h))
