"""Time integration of ``dr/dt = U_amb(r) + M(r)·F(r)`` (model.md §4).

The springs make the system stiff (relaxation rate ≈ 2kμ0 ≈ 53) while the
physics is slow, so the stepper is the Rosenbrock-W method ROS34PW2 of Rang &
Angermann (2005): 4 stages, order 3, L-stable, with an embedded order-2
solution for error control. A W-method keeps its order with any Jacobian
approximation; we use ``J = M(r_n)·K(r_n) + ∂v0/∂r`` with the mobility frozen
over the step and ``K = ∂F/∂r`` the elastic stiffness, which captures all the
stiffness. Each stage is ``(I - γhJ) k_i = f(y + hΣα_ij k_j) + hJ Σγ_ij k_j``.

Dense output is the cubic Hermite interpolant through (y_n, f_n, y_{n+1},
f_{n+1}); flips (sign change of x_N - x_1) and wall contacts (a bead centre
reaching z = a or z = h - a) are located by bisection on it. At the near-field
levels (``sd`` and above) the force includes the contact repulsion between
non-bonded beads (`fibersim.forces.contact_force`, model.md §2), since their
lubrication is evaluated at its smallest gap for closer beads and cannot keep
pressed beads apart alone; a step that would make two beads overlap by more
than ``OVERLAP_LIMIT`` (0.1 d) ends the run (``OVERLAP``).

A level that holds a correction between refreshes (``mbsd-mr``: `fibersim.levels.Level.correction`) has it
computed when `stepper` starts and again after an accepted step that leaves a bead more than ``Level.refresh``
from where it was at the last refresh (`moved`); over the stages and steps in between it is extrapolated along
the last move between refreshes (`held_correction`). The other levels carry an empty one and evaluate exactly
what `rhs` and `rhs_and_jacobian` do.

The stepping loop (`stepper`) runs in numba and returns to Python only at
output-buffer limits, events and the end time; each hydrodynamic level has its
own compiled copy (`STEPPER_AT_LEVEL`), so a level's first use compiles only its
kernels. `advance` is the Python entry.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from .forces import CONTACT_RANGE, CONTACT_STRENGTH, contact_force, contact_stiffness, elastic_force, elastic_stiffness
from .hydro.velocity import (
    bead_velocity,
    bead_velocity_with,
    check_level,
    correction_at,
    mobility_and_ambient,
    mobility_and_ambient_with,
)
from .levels import LEVELS, Level
from .units import BEAD_RADIUS

# ROS34PW2 (Rang & Angermann, BIT 45, 761, 2005), untransformed coefficients.
GAMMA = 0.435866521508459
ALPHA = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [0.87173304301691801, 0.0, 0.0, 0.0],
        [0.84457060015369423, -0.11299064236484185, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]
)
GAMMAS = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [-0.87173304301691801, 0.0, 0.0, 0.0],
        [-0.90338057013044082, 0.054180672388095326, 0.0, 0.0],
        [0.24212380706095346, -1.2232505839045147, 0.54526025533510214, 0.0],
    ]
)
B = np.array([0.24212380706095346, -1.2232505839045147, 1.5452602553351020, 0.435866521508459])
B_EMBEDDED = np.array([0.37810903145819369, -0.096042292212423178, 0.5, 0.21793326075422950])

# status codes returned by `advance`
DONE, FLIP, WALL, NONFINITE, COLLAPSE, BUFFER_FULL, OVERLAP = 0, 1, 2, 3, 4, 5, 6
#: by level code: whether the level has pair lubrication, evaluated at its smallest gap for closer or overlapping
#: beads (`fibersim.levels.Level.near_field`)
NEAR_FIELD_AT_LEVEL = tuple(level.near_field for level in LEVELS)
#: deepest overlap (gap, d) those levels run with: ten rest gaps, far outside the near-field model
OVERLAP_LIMIT = -0.1
#: by level code: the bead displacement (d) after which the stepper refreshes the correction the level holds
#: (`fibersim.levels.Level.refresh`; 0 for a level without one)
REFRESH_AT_LEVEL = tuple(float(level.refresh) if level.correction else 0.0 for level in LEVELS)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _force(pos: np.ndarray, level: int, elastic: np.ndarray) -> np.ndarray:
    """The beads' elastic force (N, 3), elastic = (k, l0, A), with the contact repulsion at the near-field levels."""
    force = elastic_force(pos, elastic[0], elastic[1], elastic[2])
    if NEAR_FIELD_AT_LEVEL[level]:
        contact_force(pos, CONTACT_RANGE, CONTACT_STRENGTH, force)
    return force


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _velocity_and_jacobian(
    pos: np.ndarray, m: np.ndarray, u_amb: np.ndarray, level: int, flow: np.ndarray, elastic: np.ndarray
) -> tuple:
    """f = u_amb + M F (3N,) and the W-method Jacobian ``M K + ∂v0/∂r`` (3N, 3N) for mobility ``m`` (3N, 3N) and
    ambient velocity ``u_amb`` (3N,); K includes the contact stiffness at the near-field levels."""
    n = pos.shape[0]
    kmat = elastic_stiffness(pos, elastic[0], elastic[1], elastic[2])
    if NEAR_FIELD_AT_LEVEL[level]:
        contact_stiffness(pos, CONTACT_RANGE, CONTACT_STRENGTH, kmat)
    f = u_amb + m @ _force(pos, level, elastic).reshape(3 * n)
    jac = m @ kmat
    for i in range(n):
        jac[3 * i, 3 * i + 2] += flow[1] + 2.0 * flow[2] * pos[i, 2]
    return f, jac


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _rhs(y: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, elastic: np.ndarray) -> np.ndarray:
    """`rhs`, compiled for a constant level."""
    n = y.shape[0] // 3
    pos = y.reshape((n, 3))
    return bead_velocity(pos, _force(pos, level, elastic), level, walls, h, flow).reshape(3 * n)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _rhs_and_jacobian(y: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, elastic: np.ndarray) -> tuple:
    """`rhs_and_jacobian`, compiled for a constant level."""
    pos = y.reshape((y.shape[0] // 3, 3))
    m, u_amb = mobility_and_ambient(pos, level, walls, h, flow)
    return _velocity_and_jacobian(pos, m, u_amb, level, flow, elastic)


def _at_level(fn, level: Level):
    """``fn(y, level, walls, h, flow, elastic)`` compiled for one level: the same arguments less ``level``."""
    code = level.code

    def at_level(y, walls, h, flow, elastic):
        return fn(y, code, walls, h, flow, elastic)

    at_level.__name__ = at_level.__qualname__ = f"{fn.__name__.lstrip('_')}_{level.name}"  # its own cache index
    return nb.njit(cache=True, nogil=True, error_model="numpy")(at_level)


#: by level code: `rhs` and `rhs_and_jacobian` compiled for that level (the level a constant, as in the steppers)
RHS_AT_LEVEL = tuple(_at_level(_rhs, level) for level in LEVELS)
RHS_AND_JACOBIAN_AT_LEVEL = tuple(_at_level(_rhs_and_jacobian, level) for level in LEVELS)


def rhs(y: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, elastic: np.ndarray) -> np.ndarray:
    """Right-hand side f(y) (3N,) for flattened positions y (3N,); elastic = (k, l0, A); at the near-field levels
    the force includes the contact repulsion (`fibersim.forces.contact_force`). Compiles only ``level``."""
    check_level(level)
    return RHS_AT_LEVEL[level](y, walls, h, flow, elastic)


def rhs_and_jacobian(y: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, elastic: np.ndarray) -> tuple:
    """f(y) (3N,) and the W-method Jacobian ``M K + ∂v0/∂r`` (3N, 3N); K includes the contact stiffness at the
    near-field levels. Compiles only ``level``."""
    check_level(level)
    return RHS_AND_JACOBIAN_AT_LEVEL[level](y, walls, h, flow, elastic)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rhs_with(
    y: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, elastic: np.ndarray, held: tuple
) -> np.ndarray:
    """`rhs` with the correction the level holds (``held``, `held_correction`;
    `fibersim.hydro.velocity.bead_velocity_with`; a level without one ignores it): what the stepper evaluates."""
    n = y.shape[0] // 3
    pos = y.reshape((n, 3))
    corr = held_correction(y, level, held)
    return bead_velocity_with(pos, _force(pos, level, elastic), level, walls, h, flow, corr).reshape(3 * n)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rhs_and_jacobian_with(
    y: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, elastic: np.ndarray, held: tuple
) -> tuple:
    """`rhs_and_jacobian` with the correction the level holds (``held``, `held_correction`; ignored by a level
    without one)."""
    pos = y.reshape((y.shape[0] // 3, 3))
    m, u_amb = mobility_and_ambient_with(pos, level, walls, h, flow, held_correction(y, level, held))
    return _velocity_and_jacobian(pos, m, u_amb, level, flow, elastic)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _relative_move(y: np.ndarray, y_ref: np.ndarray) -> np.ndarray:
    """y − y_ref (3N,) with the mean x, y translation removed (the held corrections do not change under it)."""
    n = y.shape[0] // 3
    d = y - y_ref
    sx = sy = 0.0
    for i in range(n):
        sx += d[3 * i] / n
        sy += d[3 * i + 1] / n
    for i in range(n):
        d[3 * i] -= sx
        d[3 * i + 1] -= sy
    return d


@nb.njit(cache=True, nogil=True, error_model="numpy")
def held_correction(y: np.ndarray, level: int, held: tuple) -> np.ndarray:
    """The correction a level holds, at positions y (3N,): ``C + s ΔC`` (secant extrapolation).

    ``held = (C, ΔC, y_ref, Δy)``: the correction C computed at the last refresh y_ref, its change ΔC since the
    refresh before and the move Δy between the two (`_relative_move`); s = (y − y_ref)·Δy / |Δy|², clipped to
    [−1, 2], the progress along the last move. At a refresh (y = y_ref) it is C itself. A level without a
    correction gets its empty C.
    """
    corr, dcorr, y_ref, dy = held
    if REFRESH_AT_LEVEL[level] == 0.0:
        return corr
    d = _relative_move(y, y_ref)
    den = 0.0
    num = 0.0
    for k in range(dy.shape[0]):
        den += dy[k] * dy[k]
        num += d[k] * dy[k]
    if den == 0.0:
        return corr
    return corr + min(2.0, max(-1.0, num / den)) * dcorr


@nb.njit(cache=True, nogil=True, error_model="numpy")
def moved(y: np.ndarray, y_ref: np.ndarray) -> float:
    """Largest bead displacement (d) from y_ref to y (3N,), the mean x, y translation removed."""
    n = y.shape[0] // 3
    sx = sy = 0.0
    for i in range(n):
        sx += (y[3 * i] - y_ref[3 * i]) / n
        sy += (y[3 * i + 1] - y_ref[3 * i + 1]) / n
    big = 0.0
    for i in range(n):
        dx = y[3 * i] - y_ref[3 * i] - sx
        dy = y[3 * i + 1] - y_ref[3 * i + 1] - sy
        dz = y[3 * i + 2] - y_ref[3 * i + 2]
        big = max(big, dx * dx + dy * dy + dz * dz)
    return np.sqrt(big)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def hermite(y0: np.ndarray, f0: np.ndarray, y1: np.ndarray, f1: np.ndarray, dt: float, theta: float) -> np.ndarray:
    """Cubic Hermite interpolant at fraction ``theta`` of a step of length ``dt``."""
    t2 = theta * theta
    t3 = t2 * theta
    return (
        (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + theta) * dt * f0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * dt * f1
    )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def flip_function(y: np.ndarray) -> float:
    """End-to-end x component ``x_N - x_1`` (zero at a flip)."""
    return y[y.shape[0] - 3] - y[0]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def wall_gap(y: np.ndarray, h: float) -> float:
    """Smallest distance of a bead centre from its contact height (a or h - a); ≤ 0 is contact."""
    g = 1e300
    for i in range(y.shape[0] // 3):
        z = y[3 * i + 2]
        g = min(g, z - BEAD_RADIUS, h - BEAD_RADIUS - z)
    return g


@nb.njit(cache=True, nogil=True, error_model="numpy")
def closest_pair(y: np.ndarray) -> tuple:
    """The closest two beads of flattened positions y (3N,): ``(gap, i, j)``, gap = centre distance − 2a (d)."""
    n = y.shape[0] // 3
    best, bi, bj = 1e300, 0, 1
    for i in range(n):
        for j in range(i + 1, n):
            dx = y[3 * j] - y[3 * i]
            dy = y[3 * j + 1] - y[3 * i + 1]
            dz = y[3 * j + 2] - y[3 * i + 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < best:
                best, bi, bj = r2, i, j
    return np.sqrt(best) - 2.0 * BEAD_RADIUS, bi, bj


@nb.njit(cache=True, nogil=True, error_model="numpy")
def locate(y0: np.ndarray, f0: np.ndarray, y1: np.ndarray, f1: np.ndarray, dt: float, kind: int, h: float) -> float:
    """Fraction θ ∈ [0, 1] of the step where the event function (FLIP or WALL) changes sign."""
    lo, hi = 0.0, 1.0
    if kind == FLIP:
        glo = flip_function(y0)
    else:
        glo = wall_gap(y0, h)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ym = hermite(y0, f0, y1, f1, dt, mid)
        gm = flip_function(ym) if kind == FLIP else wall_gap(ym, h)
        if (gm > 0.0) == (glo > 0.0):
            lo, glo = mid, gm
        else:
            hi = mid
    return 0.5 * (lo + hi)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _error_norm(err: np.ndarray, y0: np.ndarray, y1: np.ndarray, rtol: float, atol: float) -> float:
    n = y0.shape[0] // 3
    cen = np.zeros(3)
    for i in range(n):
        for d in range(3):
            cen[d] += y0[3 * i + d] / n
    s = 0.0
    for i in range(n):
        for d in range(3):
            j = 3 * i + d
            size = max(abs(y0[j] - cen[d]), abs(y1[j] - cen[d]))
            if d == 2:
                size = max(size, abs(y0[j]))
            sc = atol + rtol * size
            s += (err[j] / sc) ** 2
    return np.sqrt(s / (3 * n))


class Stepped(NamedTuple):
    """What `stepper` returns: how it stopped, the state reached, the last accepted step, and the counts."""

    status: int  #: DONE, FLIP, WALL, NONFINITE, COLLAPSE, BUFFER_FULL or OVERLAP
    t: float  #: the time reached (t0)
    y: np.ndarray  #: positions at ``t`` (3N,)
    dt: float  #: the step to try next (t0)
    n_samples: int  #: samples written into the buffers
    t_sample: float  #: the next sample time (t0)
    t_prev: float  #: start of the last accepted step (t0)
    y_prev: np.ndarray  #: positions at ``t_prev`` (3N,)
    f_prev: np.ndarray  #: f(y_prev) (3N,)
    f: np.ndarray  #: f(y) (3N,)
    n_steps: int  #: accepted steps
    n_rejected: int  #: rejected tries


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _due(t_sample: float, t: float) -> bool:
    """Whether the sample time ``t_sample`` is reached at ``t`` (to 1e-12 relative: sample times are never summed)."""
    return t_sample <= t + 1e-12 * max(1.0, abs(t))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _write_samples(
    samples: np.ndarray, sample_times: np.ndarray, n: int, k_sample: int, dt_sample: float,
    t_prev: float, y_prev: np.ndarray, f_prev: np.ndarray, t: float, y: np.ndarray, f: np.ndarray,
) -> tuple:  # fmt: skip
    """Write the state at each sample time k·dt_sample the step t_prev → t reached (its dense output; at the
    start, t_prev = t, the state y itself) into the buffers; return (samples written, next k)."""
    dt_used = t - t_prev
    t_sample = k_sample * dt_sample
    while _due(t_sample, t) and n < samples.shape[0]:
        if dt_used == 0.0:
            samples[n] = y
        else:
            samples[n] = hermite(y_prev, f_prev, y, f, dt_used, (t_sample - t_prev) / dt_used)
        sample_times[n] = t_sample
        n += 1
        k_sample += 1
        t_sample = k_sample * dt_sample
    return n, k_sample


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _stages(
    y: np.ndarray, f: np.ndarray, jac: np.ndarray, dt: float, level: int, walls: bool, h: float, flow: np.ndarray,
    elastic: np.ndarray, held: tuple,
) -> tuple:  # fmt: skip
    """The four ROS34PW2 stages k_i (4, 3N) of a step ``dt`` from y (f = f(y)); False once one is not finite.
    ``held``: the correction the level holds (`held_correction`)."""
    n3 = y.shape[0]
    winv = np.linalg.inv(np.eye(n3) - GAMMA * dt * jac)
    ks = np.zeros((4, n3))
    for i in range(4):
        arg = y.copy()
        corr = np.zeros(n3)
        for j in range(i):
            arg += dt * ALPHA[i, j] * ks[j]
            corr += GAMMAS[i, j] * ks[j]
        fi = f if i == 0 else rhs_with(arg, level, walls, h, flow, elastic, held)
        ks[i] = winv @ (fi + dt * (jac @ corr))
        if not np.all(np.isfinite(ks[i])):
            return ks, False
    return ks, True


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _try_step(
    y: np.ndarray, f: np.ndarray, jac: np.ndarray, dt: float, level: int, walls: bool, h: float, flow: np.ndarray,
    elastic: np.ndarray, rtol: float, atol: float, held: tuple,
) -> tuple:  # fmt: skip
    """One ROS34PW2 step ``dt`` from y: the new positions (3N,) and the error norm (inf on a non-finite stage)."""
    ks, ok = _stages(y, f, jac, dt, level, walls, h, flow, elastic, held)
    if not ok:
        return y, np.inf
    y_new = y.copy()
    err = np.zeros(y.shape[0])
    for i in range(4):
        y_new += dt * B[i] * ks[i]
        err += dt * (B[i] - B_EMBEDDED[i]) * ks[i]
    return y_new, _error_norm(err, y, y_new, rtol, atol)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _shrunk(dt: float, en: float) -> float:
    """The step to retry after a rejected one of error norm ``en``: a quarter if the step failed outright."""
    if not np.isfinite(en):
        return dt * 0.25
    return dt * max(0.2, 0.9 * en ** (-1.0 / 3.0))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _grown(dt: float, en: float, after_rejection: bool, dt_max: float) -> float:
    """The next step after an accepted one of error norm ``en``; no growth right after a rejection (Hairer–Wanner)."""
    fac = 5.0 if en < 1e-12 else min(5.0, max(0.2, 0.9 * en ** (-1.0 / 3.0)))
    if after_rejection:
        fac = min(fac, 1.0)
    return min(dt * fac, dt_max)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def stepper(
    y: np.ndarray, t: float, dt: float, t_stop: float, t_sample: float, dt_sample: float, samples: np.ndarray,
    sample_times: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, elastic: np.ndarray,
    rtol: float, atol: float, dt_max: float,
) -> Stepped:  # fmt: skip
    """Step from (t, y) towards ``t_stop`` with error control, sampling every ``dt_sample``.

    Returns a `Stepped`; on FLIP or WALL the last step (t_prev → t) holds the event, on NONFINITE, COLLAPSE
    or OVERLAP ``y`` is the last good state (for OVERLAP the one before the step that would have overlapped
    two beads too far).
    """
    refresh = REFRESH_AT_LEVEL[level]
    corr = correction_at(y.reshape((y.shape[0] // 3, 3)), level, walls, h)  # (0, 0) for a level without one
    held = (corr, np.zeros_like(corr), y.copy(), np.zeros_like(y))  # `held_correction`: no previous refresh yet
    f, jac = rhs_and_jacobian_with(y, level, walls, h, flow, elastic, held)
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(jac))):
        return Stepped(NONFINITE, t, y, dt, 0, t_sample, t, y, f, f, 0, 0)
    t_prev, y_prev, f_prev = t, y.copy(), f.copy()
    n_steps = n_rejected = 0
    after_rejection = False
    k_sample = np.int64(np.round(t_sample / dt_sample))
    n_samples, k_sample = _write_samples(samples, sample_times, 0, k_sample, dt_sample, t, y, f, t, y, f)
    status = DONE
    while t < t_stop:
        if t_stop - t <= 1e-12 * max(1.0, abs(t_stop)):
            t = t_stop  # rounding left t an ulp short of t_stop: that is arrival, not a collapse
            break
        if n_samples >= samples.shape[0]:
            status = BUFFER_FULL
            break
        if t + dt > t_stop:
            dt = t_stop - t
        if dt < 1e-10 * max(1.0, abs(t)):
            status = COLLAPSE
            break
        y_new, en = _try_step(y, f, jac, dt, level, walls, h, flow, elastic, rtol, atol, held)
        if not np.isfinite(en) or en > 1.0:
            n_rejected += 1
            after_rejection = True
            dt = _shrunk(dt, en)
            continue
        if NEAR_FIELD_AT_LEVEL[level] and closest_pair(y_new)[0] < OVERLAP_LIMIT:
            status = OVERLAP
            break
        held_new = held
        if refresh > 0.0 and moved(y_new, held[2]) > refresh:
            c_new = correction_at(y_new.reshape((y_new.shape[0] // 3, 3)), level, walls, h)
            held_new = (c_new, c_new - held[0], y_new, _relative_move(y_new, held[2]))
        f_new, jac_new = rhs_and_jacobian_with(y_new, level, walls, h, flow, elastic, held_new)
        if not np.all(np.isfinite(f_new)):
            n_rejected += 1
            after_rejection = True
            dt *= 0.25
            continue
        n_steps += 1
        t_prev, y_prev, f_prev = t, y, f
        t, y, f, jac = t + dt, y_new, f_new, jac_new
        held = held_new
        dt = _grown(dt, en, after_rejection, dt_max)
        after_rejection = False
        if walls and wall_gap(y, h) <= 0.0:
            status = WALL
            break
        n_samples, k_sample = _write_samples(
            samples, sample_times, n_samples, k_sample, dt_sample, t_prev, y_prev, f_prev, t, y, f
        )
        if (flip_function(y) > 0.0) != (flip_function(y_prev) > 0.0):
            status = FLIP
            break
    return Stepped(status, t, y, dt, n_samples, k_sample * dt_sample, t_prev, y_prev, f_prev, f, n_steps, n_rejected)


# One stepper per hydrodynamic level, each compiled (and cached) alone: the level reaches `stepper` as a
# compile-time constant (the closure's cell, which numba freezes as a literal and keys its cache on), so
# `fibersim.hydro.velocity` compiles only that level's kernels. Made from the registry `fibersim.levels.LEVELS`.


def _level_stepper(level: Level):
    """`stepper` compiled for one level: the same arguments less ``level``."""
    code = level.code

    def level_stepper(
        y, t, dt, t_stop, t_sample, dt_sample, samples, sample_times, walls, h, flow, elastic, rtol, atol, dt_max
    ):
        return stepper(
            y, t, dt, t_stop, t_sample, dt_sample, samples, sample_times, code, walls, h, flow, elastic, rtol, atol,
            dt_max,
        )  # fmt: skip

    level_stepper.__name__ = level_stepper.__qualname__ = f"stepper_{level.name}"  # its own numba cache index
    level_stepper.__doc__ = f"`stepper` at the ``{level.name}`` level."
    return nb.njit(cache=True, nogil=True, error_model="numpy")(level_stepper)


#: the compiled stepper of each level, indexed by its code
STEPPER_AT_LEVEL = tuple(_level_stepper(level) for level in LEVELS)


def advance(
    y: np.ndarray, t: float, dt: float, t_stop: float, t_sample: float, dt_sample: float, samples: np.ndarray,
    sample_times: np.ndarray, level: int, walls: bool, h: float, flow: np.ndarray, elastic: np.ndarray,
    rtol: float, atol: float, dt_max: float,
) -> Stepped:  # fmt: skip
    """`stepper` through the compiled stepper of ``level`` (`STEPPER_AT_LEVEL`): what `Simulation` calls."""
    return STEPPER_AT_LEVEL[level](
        y, t, dt, t_stop, t_sample, dt_sample, samples, sample_times, walls, h, flow, elastic, rtol, atol, dt_max
    )
