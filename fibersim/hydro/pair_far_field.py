"""The two-sphere far-field resistance R_2B,∞ as 22 scalar functions of the distance (model.md §3, ``sd``).

The ``sd`` level subtracts, for every close pair, the inverse of that pair's own free-space far-field
(RPY-level force–torque–stresslet) grand mobility from the exact two-sphere resistance
(`fibersim.hydro.stokesian.sd_resistance`). By rotation invariance that inverse has the tensor form of the exact
resistance (`fibersim.hydro.pair_lubrication._pair_matrix`), fixed by 22 scalars X^A_11 … Z^M_12 of the distance alone.
They are read off direct inverses at Chebyshev nodes of r ∈ [2a, 6a] and stored as Chebyshev series
(`fibersim/data/pair_far_field_chebyshev.txt`, generated and checked by
``scripts/make_pair_far_field_table.py``: series against direct inverses to ~1e-13 of the largest entry), so a
pair costs a series evaluation instead of building and inverting a 22 × 22 matrix. Overlapping pairs
(r < 2a, where the RPY forms change) and a missing table fall back to the direct inverse.
"""

from __future__ import annotations

from pathlib import Path

import numba as nb
import numpy as np

from ..units import BEAD_RADIUS

_DATA = Path(__file__).resolve().parents[1] / "data" / "pair_far_field_chebyshev.txt"
#: the distances the series covers: contact to the end of the pair lubrication switch-off (gap 4a)
R_MIN, R_MAX = 2.0 * BEAD_RADIUS, 6.0 * BEAD_RADIUS


def _load() -> np.ndarray:
    try:
        coef = np.loadtxt(_DATA, ndmin=2)
    except OSError:  # not generated yet (the generating script imports this package): direct inverses
        return np.zeros((0, 0))
    if coef.shape[0] != 22:
        raise ValueError(f"{_DATA}: expected 22 rows of Chebyshev coefficients, found {coef.shape[0]}")
    return np.ascontiguousarray(coef)


COEFFICIENTS = _load()
HAVE_TABLE = COEFFICIENTS.shape[0] == 22


@nb.njit(cache=True, nogil=True, error_model="numpy")
def far_field_pair_scalars(r: float, coef: np.ndarray, out: np.ndarray) -> None:
    """The 22 scalars (22,) of R_2B,∞ at distance ``r`` in [R_MIN, R_MAX] from the series ``coef`` (22, n)."""
    x = 2.0 * (r - R_MIN) / (R_MAX - R_MIN) - 1.0
    n = coef.shape[1]
    for k in range(22):
        b1 = 0.0
        b2 = 0.0
        for m in range(n - 1, 0, -1):
            b1, b2 = 2.0 * x * b1 - b2 + coef[k, m], b1
        out[k] = x * b1 - b2 + coef[k, 0]
