"""Where a step of the ROS34PW2 stepper spends its time (benchmark d).

Each piece of work that ``fibersim.integrate.advance`` does per accepted step
is timed on its own inside a numba loop (no Python dispatch in the timing),
on a slightly bent fiber near the bottom wall:

* 3 stage right-hand sides ``rhs`` (elastic force, monopole mobility,
  stresslet matrices, Cholesky factorisation, one solve, the mat-vecs),
* 1 ``rhs_and_jacobian`` at the new point (the effective mobility with the
  stresslets eliminated for all 3N force columns, the elastic stiffness by
  central differences, the product ``M K``),
* 1 inverse ``(I - γ dt J)⁻¹`` and the 8 stage mat-vecs.

The sum is compared with the measured time per step of a real run.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from fibersim import integrate as ig
from fibersim.forces import elastic_force, elastic_stiffness
from fibersim.hydro.rpy import translational_mobility
from fibersim.hydro.stresslets import cholesky_solve, stresslet_matrices
from fibersim.hydro.velocity import mobility_and_ambient

from .timing import best_times


@nb.njit(cache=True)
def _loop_rhs(reps, y, level, walls, h, flow, el):
    s = 0.0
    for _ in range(reps):
        s += ig.rhs(y, level, walls, h, flow, el)[0]
    return s


@nb.njit(cache=True)
def _loop_rhs_jac(reps, y, level, walls, h, flow, el):
    s = 0.0
    for _ in range(reps):
        f, j = ig.rhs_and_jacobian(y, level, walls, h, flow, el)
        s += f[0] + j[0, 0]
    return s


@nb.njit(cache=True)
def _loop_elastic_force(reps, pos, el):
    s = 0.0
    for _ in range(reps):
        s += elastic_force(pos, el[0], el[1], el[2])[0, 0]
    return s


@nb.njit(cache=True)
def _loop_stiffness(reps, pos, el):
    s = 0.0
    for _ in range(reps):
        s += elastic_stiffness(pos, el[0], el[1], el[2])[0, 0]
    return s


@nb.njit(cache=True)
def _loop_mobility(reps, pos, walls, h):
    s = 0.0
    for _ in range(reps):
        s += translational_mobility(pos, walls, h)[0, 0]
    return s


@nb.njit(cache=True)
def _loop_stresslet_matrices(reps, pos):
    s = 0.0
    for _ in range(reps):
        mus, mes = stresslet_matrices(pos)
        s += mus[0, 5] + mes[0, 0]
    return s


@nb.njit(cache=True)
def _loop_cholesky(reps, a):
    s = 0.0
    for _ in range(reps):
        s += np.linalg.cholesky(a)[0, 0]
    return s


@nb.njit(cache=True)
def _loop_cholesky_solve(reps, low, b):
    s = 0.0
    for _ in range(reps):
        s += cholesky_solve(low, b)[0, 0]
    return s


@nb.njit(cache=True)
def _loop_mob_amb(reps, pos, level, walls, h, flow):
    s = 0.0
    for _ in range(reps):
        m, u = mobility_and_ambient(pos, level, walls, h, flow)
        s += m[0, 0] + u[0]
    return s


@nb.njit(cache=True)
def _loop_matmul(reps, a, b):
    s = 0.0
    for _ in range(reps):
        s += (a @ b)[0, 0]
    return s


@nb.njit(cache=True)
def _loop_inv(reps, a):
    s = 0.0
    for _ in range(reps):
        s += np.linalg.inv(a)[0, 0]
    return s


@nb.njit(cache=True)
def _loop_matvec(reps, a, x):
    s = 0.0
    for _ in range(reps):
        s += (a @ x)[0]
    return s


def test_state(n: int, z_low: float = 1.5, seed: int = 0) -> np.ndarray:
    """A slightly bent fiber (bonds 0.98..1.04, kinks of a few degrees) whose lowest bead is at ``z_low``."""
    rng = np.random.default_rng(seed)
    d = np.array([1.0, 0.0, 0.15])
    pos = np.zeros((n, 3))
    for i in range(1, n):
        d = d + 0.05 * rng.standard_normal(3)
        d /= np.linalg.norm(d)
        pos[i] = pos[i - 1] + rng.uniform(0.98, 1.04) * d
    pos[:, 2] += z_low - pos[:, 2].min()
    return pos


def component_times(
    n: int, level: int = 2, walls: bool = True, h: float = 50.0, budget: float = 0.03, repeats: int = 9
) -> dict:
    """Time per call (s, min over interleaved rounds) of every piece of a step, for a fiber of n beads."""
    from fibersim.flow import poiseuille

    flow = poiseuille(h).coefficients
    el = np.array([80.0, 1.01, 2.0])
    pos = test_state(n)
    y = pos.reshape(-1).copy()
    n3 = 3 * n
    f, jac = ig.rhs_and_jacobian(y, level, walls, h, flow, el)
    mus, mes = stresslet_matrices(pos)
    low = np.linalg.cholesky(-mes)
    w = np.eye(n3) - ig.GAMMA * 1.0 * jac
    m = translational_mobility(pos, walls, h)
    kmat = elastic_stiffness(pos, el[0], el[1], el[2])
    t = {}
    t["rhs"] = lambda r: _loop_rhs(r, y, level, walls, h, flow, el)
    t["rhs: elastic force"] = lambda r: _loop_elastic_force(r, pos, el)
    t["rhs: monopole mobility M^UF (RPY + walls)"] = lambda r: _loop_mobility(r, pos, walls, h)
    t["rhs_and_jacobian"] = lambda r: _loop_rhs_jac(r, y, level, walls, h, flow, el)
    t["jac: mobility_and_ambient"] = lambda r: _loop_mob_amb(r, pos, level, walls, h, flow)
    t["jac: elastic stiffness K (central differences)"] = lambda r: _loop_stiffness(r, pos, el)
    t["jac: product M K"] = lambda r: _loop_matmul(r, m, kmat)
    t["inverse (I - γ dt J)^-1"] = lambda r: _loop_inv(r, w)
    t["stage mat-vec (3N)"] = lambda r: _loop_matvec(r, w, f)
    if level == 2:
        b1 = np.ascontiguousarray(mus.T[:, :1])
        b3 = np.ascontiguousarray(mus.T)
        t["rhs: stresslet matrices M^US, M^ES"] = lambda r: _loop_stresslet_matrices(r, pos)
        neg_mes = -mes
        t["rhs: Cholesky of -M^ES (5N)"] = lambda r: _loop_cholesky(r, neg_mes)
        t["rhs: cholesky_solve, 1 column"] = lambda r: _loop_cholesky_solve(r, low, b1)
        t["jac: cholesky_solve, 3N columns"] = lambda r: _loop_cholesky_solve(r, low, b3)
        t["jac: product M^US X (3N x 5N x 3N)"] = lambda r: _loop_matmul(r, mus, b3)
    return best_times(t, budget, repeats)


def step_breakdown(t: dict) -> dict:
    """Per-step cost (s) of each part of a ROS34PW2 step, from the component times."""
    parts = {
        "3 stage rhs": 3 * t["rhs"],
        "rhs_and_jacobian (new point)": t["rhs_and_jacobian"],
        "inverse (I - γ dt J)^-1": t["inverse (I - γ dt J)^-1"],
        "8 stage mat-vecs": 8 * t["stage mat-vec (3N)"],
    }
    return parts
