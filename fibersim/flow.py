"""Ambient flows (model.md §1): Poiseuille between the walls, or simple shear.

Every ambient flow here is unidirectional along x and quadratic in z,
``v0x(z) = c0 + c1 z + c2 z²``, which covers both the channel's Poiseuille
profile and a simple shear for validation. Its derived quantities are

* shear rate          ``γ̇(z) = c1 + 2 c2 z``,
* rate of strain      ``E∞ = ½ γ̇ (x̂ẑ + ẑx̂)``,
* Laplacian           ``∇²v0 = 2 c2 x̂`` (constant).

The numba kernels take the three coefficients as a plain float array;
`bead_free_stream` and `bead_ambient_strain` give v0 (with the Faxén term)
and E∞ at the beads for every hydrodynamic level.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from .units import BEAD_RADIUS


@dataclass(frozen=True)
class QuadraticFlow:
    """Unidirectional flow ``v0 = (c0 + c1 z + c2 z²) x̂`` in reduced units (v_m = 1)."""

    c0: float
    c1: float
    c2: float
    name: str = "quadratic"

    @property
    def coefficients(self) -> np.ndarray:
        """The coefficients (c0, c1, c2) as a float64 array of shape (3,)."""
        return np.array([self.c0, self.c1, self.c2], dtype=np.float64)

    def velocity(self, z: np.ndarray | float) -> np.ndarray | float:
        """Ambient x-velocity ``v0x(z)`` (units v_m)."""
        z = np.asarray(z, dtype=float)
        return self.c0 + self.c1 * z + self.c2 * z * z

    def shear_rate(self, z: np.ndarray | float) -> np.ndarray | float:
        """Local shear rate ``γ̇(z) = dv0x/dz`` (units 1/t0)."""
        return self.c1 + 2.0 * self.c2 * np.asarray(z, dtype=float)

    def strain_rate(self, z: float) -> np.ndarray:
        """Rate-of-strain tensor ``E∞(z)``, shape (3, 3)."""
        g = float(self.shear_rate(z))
        e = np.zeros((3, 3))
        e[0, 2] = e[2, 0] = 0.5 * g
        return e

    @property
    def laplacian(self) -> np.ndarray:
        """``∇²v0`` as a vector of shape (3,) (constant for this family)."""
        return np.array([2.0 * self.c2, 0.0, 0.0])


def poiseuille(h: float) -> QuadraticFlow:
    """Channel flow ``v0 = 4 z (h - z) / h² x̂`` with maximum speed 1 at z = h/2."""
    return QuadraticFlow(0.0, 4.0 / h, -4.0 / (h * h), name="poiseuille")


def simple_shear(shear_rate: float, z_ref: float = 0.0) -> QuadraticFlow:
    """Simple shear ``v0 = γ̇ (z - z_ref) x̂`` (for validation against Jeffery)."""
    return QuadraticFlow(-shear_rate * z_ref, shear_rate, 0.0, name="simple_shear")


# ------------------------------------------------------------------ the ambient flow at the beads (numba)

_S2 = np.sqrt(2.0)
_FAXEN = BEAD_RADIUS * BEAD_RADIUS / 6.0


@nb.njit(cache=True, nogil=True, error_model="numpy")
def bead_ambient_strain(pos: np.ndarray, flow: np.ndarray) -> np.ndarray:
    """E∞ at each bead (5N,) in the 5-basis of `fibersim.hydro.stresslets`: only the xz component γ̇/√2."""
    n = pos.shape[0]
    e = np.zeros(5 * n)
    for i in range(n):
        e[5 * i + 3] = (flow[1] + 2.0 * flow[2] * pos[i, 2]) / _S2
    return e


@nb.njit(cache=True, nogil=True, error_model="numpy")
def bead_free_stream(pos: np.ndarray, flow: np.ndarray, faxen: bool) -> np.ndarray:
    """v0(r_i) at each bead (3N,), with ``faxen`` plus the Faxén term (a²/6)∇²v0."""
    n = pos.shape[0]
    u = np.zeros(3 * n)
    add = _FAXEN * 2.0 * flow[2] if faxen else 0.0
    for i in range(n):
        z = pos[i, 2]
        u[3 * i] = flow[0] + flow[1] * z + flow[2] * z * z + add
    return u
