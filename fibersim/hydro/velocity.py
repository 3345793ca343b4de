"""Bead velocities ``U = U_amb(r) + M(r)·F`` at each hydrodynamic level (model.md §3).

* ``none`` (0): ``U_i = v0(r_i) + μ0 F_i``.
* ``rpy``  (1): ``U_i = v0(r_i) + (a²/6)∇²v0 + Σ_j M^UF_ij F_j`` (walls: Blake images).
* ``fts``  (2): as ``rpy`` plus ``Σ_j M^US_ij S_j``, the stresslets solving
  ``E∞(r_i) + Σ_j (M^EF_ij F_j + M^ES_ij S_j) = 0``. Eliminating S gives
  ``M = M^UF - M^US (LLᵀ)⁻¹ M^USᵀ`` with ``-M^ES = LLᵀ``, and
  ``U_amb = v0 + (a²/6)∇²v0 + M^US (LLᵀ)⁻¹ E∞``.
* ``sd``   (3): ``fts`` plus pair and sphere–wall lubrication, in resistance form
  (`stokesian.py`).
* ``mbsd`` (4): ``sd`` plus the many-body hydrodynamics (three beads and more, a pair
  with a wall) of beads resolved as rigid, sphere-fitted 12-blob shells (`multiblob.py`).
* ``mbsd42`` (5): ``mbsd`` with sphere-fitted 42-blob shells: the resolution check of ``mbsd``.
* ``mbsd-mr`` (6): ``mbsd`` with its many-body correction held between refreshes (`multirate.py`;
  `bead_velocity_with`).

The ambient flow is passed as its coefficients ``flow = (c0, c1, c2)`` of
``v0x = c0 + c1 z + c2 z²`` (see `flow.py`). Positions (N, 3), forces (N, 3),
velocities (N, 3), matrices (3N, 3N), all in reduced units.

Each level is its own pair of kernels (`MOBILITY_AT_LEVEL`, `VELOCITY_AT_LEVEL`, from the registry
`fibersim.levels`). `mobility_and_ambient` and `bead_velocity` select one by the level code: from Python
by looking it up, in compiled code (`fibersim.integrate`'s per-level steppers) at compile time, with the
level a constant. Either way only that level's kernels are compiled.
"""

from __future__ import annotations

import sys
from importlib import import_module

import numba as nb
import numpy as np
from numba import types
from numba.extending import overload

from ..flow import bead_ambient_strain, bead_free_stream
from ..levels import LEVELS
from ..units import MU0
from .rpy import translational_mobility
from .stresslets import cholesky_solve, forward_substitute, stresslet_matrices


@nb.njit(cache=True, nogil=True, error_model="numpy")
def free_draining_mobility_and_ambient(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """``none``: mobility μ0·I (3N, 3N) and the free stream v0(r_i) (3N,)."""
    n = pos.shape[0]
    m = np.zeros((3 * n, 3 * n))
    for i in range(3 * n):
        m[i, i] = MU0
    return m, bead_free_stream(pos, flow, False)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rpy_mobility_and_ambient(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """``rpy``: RPY (+ Blake images) mobility (3N, 3N) and v0 + Faxén term (3N,)."""
    return translational_mobility(pos, walls, h), bead_free_stream(pos, flow, True)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def fts_mobility_and_ambient(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """``fts``: ``M^UF − M^US (LLᵀ)⁻¹ M^USᵀ`` (3N, 3N) and ``v0 + Faxén + M^US (LLᵀ)⁻¹ E∞`` (3N,)."""
    n = pos.shape[0]
    m = translational_mobility(pos, walls, h)
    u = bead_free_stream(pos, flow, True)
    mus, mes = stresslet_matrices(pos)
    low = np.linalg.cholesky(-mes)
    y = np.ascontiguousarray(mus.T)  # (5N, 3N) → L⁻¹ M^USᵀ, so M^US (LLᵀ)⁻¹ M^USᵀ = YᵀY
    forward_substitute(low, y)
    m -= y.T @ y
    e = bead_ambient_strain(pos, flow).reshape((5 * n, 1))
    forward_substitute(low, e)
    u += y.T @ e.reshape(5 * n)
    return m, u


@nb.njit(cache=True, nogil=True, error_model="numpy")
def free_draining_velocity(pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> np.ndarray:
    """``none``: ``v0(r_i) + μ0 F_i`` (N, 3)."""
    n = pos.shape[0]
    return (bead_free_stream(pos, flow, False) + MU0 * force.reshape(3 * n)).reshape((n, 3))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rpy_velocity(pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> np.ndarray:
    """``rpy``: ``v0 + Faxén + M^UF F`` (N, 3)."""
    n = pos.shape[0]
    u = bead_free_stream(pos, flow, True) + translational_mobility(pos, walls, h) @ force.reshape(3 * n)
    return u.reshape((n, 3))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def fts_velocity(pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> np.ndarray:
    """``fts``: ``v0 + Faxén + M^UF F + M^US S`` with the stresslets S of rigid beads (N, 3)."""
    n = pos.shape[0]
    f = force.reshape(3 * n)
    u = bead_free_stream(pos, flow, True) + translational_mobility(pos, walls, h) @ f
    mus, mes = stresslet_matrices(pos)
    low = np.linalg.cholesky(-mes)
    rhs = bead_ambient_strain(pos, flow) - mus.T @ f  # E∞ + M^EF F
    s = cholesky_solve(low, rhs.reshape((5 * n, 1)))  # S = (LLᵀ)⁻¹ (E∞ + M^EF F)
    u += mus @ s.reshape(5 * n)
    return u.reshape((n, 3))


# Level selection. A call from Python picks the level's own kernel from the registry's tables, and compiles only
# that level. Inside compiled code a level given as a constant (`fibersim.integrate`'s per-level steppers) reaches
# these selectors' overloads as a literal, and only that level's kernels are compiled: a user of `fts` never
# waits for the `sd` kernels. A compiled caller that passes a level only known at run time is recompiled with it
# as a constant (`numba.literally`), one copy per level it meets.


_BAD_LEVEL = "hydrodynamic level (code) is not one of " + ", ".join(f"{lv.code} {lv.name}" for lv in LEVELS)


def _kernel(module: str, name: str):
    """The kernel ``name`` of the package module ``module`` (this one for the far-field levels)."""
    return getattr(sys.modules[__name__] if module == "velocity" else import_module(f"{__package__}.{module}"), name)


#: the kernels of each level, indexed by its code (`fibersim.levels.Level`)
MOBILITY_AT_LEVEL = tuple(_kernel(lv.module, lv.mobility) for lv in LEVELS)
VELOCITY_AT_LEVEL = tuple(_kernel(lv.module, lv.velocity) for lv in LEVELS)
#: by level code: its correction kernel and the mobility and velocity kernels taking the held correction (None
#: for a level without one: `fibersim.levels.Level.correction`)
CORRECTION_AT_LEVEL = tuple(_kernel(lv.module, lv.correction) if lv.correction else None for lv in LEVELS)
MOBILITY_WITH_AT_LEVEL = tuple(_kernel(lv.module, lv.mobility_with) if lv.correction else None for lv in LEVELS)
VELOCITY_WITH_AT_LEVEL = tuple(_kernel(lv.module, lv.velocity_with) if lv.correction else None for lv in LEVELS)


def check_level(level: int) -> None:
    """Raise ValueError naming the levels unless ``level`` is a level code."""
    if not 0 <= level < len(LEVELS):
        raise ValueError(_BAD_LEVEL)


def mobility_and_ambient(pos: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """Effective mobility (3N, 3N) and ambient bead velocity (3N,) at a hydrodynamic level."""
    check_level(level)
    return MOBILITY_AT_LEVEL[level](pos, walls, h, flow)


def bead_velocity(
    pos: np.ndarray, force: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray
) -> np.ndarray:
    """Velocities (N, 3) of beads at ``pos`` (N, 3) under internal forces ``force`` (N, 3)."""
    check_level(level)
    return VELOCITY_AT_LEVEL[level](pos, force, walls, h, flow)


# Levels that hold a correction between refreshes (`fibersim.levels.Level.correction`; `fibersim.integrate.stepper`
# carries the held one). For the other levels the held correction is an empty (0, 0) array and these entry points
# are their plain kernels.


def correction_at(pos: np.ndarray, level: int, walls: bool, h: float) -> np.ndarray:
    """The correction a level holds between refreshes, computed at ``pos`` ((0, 0) for a level without one)."""
    check_level(level)
    kernel = CORRECTION_AT_LEVEL[level]
    return np.zeros((0, 0)) if kernel is None else kernel(pos, walls, h)


def mobility_and_ambient_with(
    pos: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, corr: np.ndarray
) -> tuple:
    """`mobility_and_ambient` with the held correction ``corr`` (ignored by a level without one)."""
    check_level(level)
    if CORRECTION_AT_LEVEL[level] is None:
        return MOBILITY_AT_LEVEL[level](pos, walls, h, flow)
    return MOBILITY_WITH_AT_LEVEL[level](pos, walls, h, flow, corr)


def bead_velocity_with(
    pos: np.ndarray, force: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, corr: np.ndarray
) -> np.ndarray:
    """`bead_velocity` with the held correction ``corr`` (ignored by a level without one)."""
    check_level(level)
    if CORRECTION_AT_LEVEL[level] is None:
        return VELOCITY_AT_LEVEL[level](pos, force, walls, h, flow)
    return VELOCITY_WITH_AT_LEVEL[level](pos, force, walls, h, flow, corr)


# Their compiled forms (numba overloads): the level is a constant there, and only its kernel is compiled. A level
# that is no constant makes numba compile the caller again with it as one (`numba.literally`).


@nb.njit(nogil=True)
def _no_such_level(*args):
    raise ValueError(_BAD_LEVEL)


def _code(level) -> int | None:
    """The level code numba knows at compile time (-1: a constant that is no level), None when it is not known."""
    if not isinstance(level, types.IntegerLiteral):
        return None
    return level.literal_value if 0 <= level.literal_value < len(LEVELS) else -1


def _kernel_at(table: tuple, code: int):
    return _no_such_level if code < 0 else table[code]


@overload(mobility_and_ambient, prefer_literal=True)
def _mobility_and_ambient_overload(pos, level, walls, h, flow):
    if (code := _code(level)) is None:
        return lambda pos, level, walls, h, flow: nb.literally(level)
    kernel = _kernel_at(MOBILITY_AT_LEVEL, code)
    return lambda pos, level, walls, h, flow: kernel(pos, walls, h, flow)


@overload(bead_velocity, prefer_literal=True)
def _bead_velocity_overload(pos, force, level, walls, h, flow):
    if (code := _code(level)) is None:
        return lambda pos, force, level, walls, h, flow: nb.literally(level)
    kernel = _kernel_at(VELOCITY_AT_LEVEL, code)
    return lambda pos, force, level, walls, h, flow: kernel(pos, force, walls, h, flow)


@overload(correction_at, prefer_literal=True)
def _correction_at_overload(pos, level, walls, h):
    if (code := _code(level)) is None:
        return lambda pos, level, walls, h: nb.literally(level)
    if code >= 0 and CORRECTION_AT_LEVEL[code] is None:
        return lambda pos, level, walls, h: np.zeros((0, 0))
    kernel = _kernel_at(CORRECTION_AT_LEVEL, code)
    return lambda pos, level, walls, h: kernel(pos, walls, h)


@overload(mobility_and_ambient_with, prefer_literal=True)
def _mobility_and_ambient_with_overload(pos, level, walls, h, flow, corr):
    if (code := _code(level)) is None:
        return lambda pos, level, walls, h, flow, corr: nb.literally(level)
    if code >= 0 and CORRECTION_AT_LEVEL[code] is None:
        plain = MOBILITY_AT_LEVEL[code]
        return lambda pos, level, walls, h, flow, corr: plain(pos, walls, h, flow)
    kernel = _kernel_at(MOBILITY_WITH_AT_LEVEL, code)
    return lambda pos, level, walls, h, flow, corr: kernel(pos, walls, h, flow, corr)


@overload(bead_velocity_with, prefer_literal=True)
def _bead_velocity_with_overload(pos, force, level, walls, h, flow, corr):
    if (code := _code(level)) is None:
        return lambda pos, force, level, walls, h, flow, corr: nb.literally(level)
    if code >= 0 and CORRECTION_AT_LEVEL[code] is None:
        plain = VELOCITY_AT_LEVEL[code]
        return lambda pos, force, level, walls, h, flow, corr: plain(pos, force, walls, h, flow)
    kernel = _kernel_at(VELOCITY_WITH_AT_LEVEL, code)
    return lambda pos, force, level, walls, h, flow, corr: kernel(pos, force, walls, h, flow, corr)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def bead_stresslets(pos: np.ndarray, force: np.ndarray, flow: np.ndarray) -> np.ndarray:
    """Stresslets (N, 5) of rigid beads at the ``fts`` level, in the orthonormal 5-basis."""
    n = pos.shape[0]
    mus, mes = stresslet_matrices(pos)
    low = np.linalg.cholesky(-mes)
    rhs = bead_ambient_strain(pos, flow) - mus.T @ force.reshape(3 * n)
    return cholesky_solve(low, rhs.reshape((5 * n, 1))).reshape((n, 5))
