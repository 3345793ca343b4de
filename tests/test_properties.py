"""Property-based tests (hypothesis) of the hydrodynamic and elastic kernels (docs/reliability.md §2).

Configurations are random bent chains: N beads, bonds of length 0.95-1.3 (so
neighbours may overlap slightly, which the RPY regularisation must handle),
turning angles up to 90° between consecutive bonds (no folding back), every
bead at least 0.8 from either wall. The properties:

* the mobility M is symmetric and positive definite at every level, with and
  without walls, in channels h >= 15 (FiberModel refuses narrower ones, where it fails);
* M and the ambient velocity are invariant under translations parallel to
  the walls, and (no walls, flow off) under any translation;
* rotations about the z axis (the walls' normal) rotate M (flow off);
* mirroring z -> h - z between the two walls mirrors M and the ambient
  velocity of the (symmetric) Poiseuille flow; y -> -y is a symmetry too;
* relabelling the beads permutes M;
* ``bead_velocity`` is ``U_amb + M F``;
* the elastic forces are internal: no net force, no net torque, and they
  are invariant under rigid motions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from fibersim.flow import poiseuille
from fibersim.forces import elastic_force
from fibersim.hydro.velocity import bead_velocity, mobility_and_ambient

MARGIN = 0.8  # every bead centre at least this far from a wall
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FEW = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
NO_FLOW = np.zeros(3)
LEVELS = [0, 1, 2, 3]  # none, rpy, fts, sd

finite = {"allow_nan": False, "allow_infinity": False}


@st.composite
def chains(draw, n_min: int = 2, n_max: int = 10, h_min: float = 15.0, h_max: float = 100.0):
    """(positions (N, 3), h): a random bent chain lying inside the channel with MARGIN to spare."""
    n = draw(st.integers(n_min, n_max))
    h = draw(st.floats(h_min, h_max, **finite))
    pos = np.zeros((n, 3))
    d = np.array([1.0, 0.0, 0.0])
    first = True
    for i in range(1, n):
        length = draw(st.floats(0.95, 1.3, **finite))
        polar = draw(st.floats(0.0, math.pi, **finite))
        azim = draw(st.floats(0.0, 2 * math.pi, **finite))
        trial = np.array([math.sin(polar) * math.cos(azim), math.sin(polar) * math.sin(azim), math.cos(polar)])
        if not first:
            # keep the turning angle below 90°: flip the part that would fold back
            if trial @ d < 0:
                trial = trial - 2 * (trial @ d) * d
        d, first = trial, False
        pos[i] = pos[i - 1] + length * d
    span = pos[:, 2].max() - pos[:, 2].min()
    room = h - 2 * MARGIN - span
    assume(room > 0)
    frac = draw(st.floats(0.0, 1.0, **finite))
    pos[:, 2] += MARGIN - pos[:, 2].min() + frac * room
    pos[:, 0] += draw(st.floats(-50.0, 50.0, **finite))
    pos[:, 1] += draw(st.floats(-50.0, 50.0, **finite))
    return pos, h


def blocks(rot: np.ndarray, n: int) -> np.ndarray:
    """Block-diagonal (3N, 3N) with ``rot`` (3, 3) on the diagonal."""
    return np.kron(np.eye(n), rot)


def mobility(pos, level, walls, h, flow=NO_FLOW):
    return mobility_and_ambient(np.ascontiguousarray(pos, dtype=np.float64), level, walls, float(h), flow)


def assert_close(a, b, scale=None, rtol=1e-9):
    scale = max(np.abs(a).max(), np.abs(b).max(), 1e-300) if scale is None else scale
    err = np.abs(a - b).max()
    assert err <= rtol * scale, f"max deviation {err:.3g} > {rtol:g} × {scale:.3g}"


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("walls", [True, False])
@SETTINGS
@given(chain=chains())
def test_mobility_is_symmetric_positive_definite(chain, level, walls):
    pos, h = chain
    m, u = mobility(pos, level, walls, h, poiseuille(h).coefficients)
    assert np.all(np.isfinite(m)) and np.all(np.isfinite(u))
    assert_close(m, m.T, rtol=1e-12)
    lam = np.linalg.eigvalsh(0.5 * (m + m.T))
    assert lam.min() > 0.0, f"smallest eigenvalue {lam.min():.3g} (N = {len(pos)}, h = {h:.3g})"


@pytest.mark.parametrize("h", [4.0, 6.0, 10.0, 14.9])
def test_channels_where_the_two_wall_mobility_loses_definiteness_are_refused(h):
    """The two-wall superposition (model.md §3) is not positive definite in narrow channels: FiberModel(N=3,
    h=4, z0=0.8) once validated with smallest eigenvalues -0.020 (rpy) and -0.025 (fts), and random chains
    0.8 from the walls failed in ~40 % of cases at h = 6. The model now refuses h < 15."""
    import fibersim as fs

    with pytest.raises(fs.ParameterError, match="h"):
        fs.FiberModel(N=3, h=h, z0=h / 2).validate()


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("walls", [True, False])
@SETTINGS
@given(chain=chains(), dx=st.floats(-1e3, 1e3, **finite), dy=st.floats(-1e3, 1e3, **finite))
def test_translation_parallel_to_the_walls_changes_nothing(chain, dx, dy, level, walls):
    pos, h = chain
    flow = poiseuille(h).coefficients
    m0, u0 = mobility(pos, level, walls, h, flow)
    m1, u1 = mobility(pos + [dx, dy, 0.0], level, walls, h, flow)
    assert_close(m1, m0)
    assert_close(u1, u0, scale=max(1.0, np.abs(u0).max()))


@pytest.mark.parametrize("level", LEVELS)
@FEW
@given(chain=chains(), dz=st.floats(-1e3, 1e3, **finite))
def test_without_walls_every_translation_changes_nothing_with_flow_off(chain, dz, level):
    pos, h = chain
    m0, _ = mobility(pos, level, False, h)
    m1, u1 = mobility(pos + [0.0, 0.0, dz], level, False, h)
    assert_close(m1, m0)
    assert np.abs(u1).max() == 0.0


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("walls", [True, False])
@SETTINGS
@given(chain=chains(), phi=st.floats(0.0, 2 * math.pi, **finite))
def test_rotation_about_the_wall_normal_rotates_the_mobility(chain, phi, level, walls):
    pos, h = chain
    c, s = math.cos(phi), math.sin(phi)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = np.array([pos[:, 0].mean(), pos[:, 1].mean(), 0.0])
    turned = (pos - centre) @ rot.T + centre
    m0, _ = mobility(pos, level, walls, h)
    m1, _ = mobility(turned, level, walls, h)
    big = blocks(rot, len(pos))
    assert_close(m1, big @ m0 @ big.T)


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("walls", [True, False])
@SETTINGS
@given(chain=chains())
def test_mirror_between_the_walls_mirrors_mobility_and_poiseuille_velocity(chain, level, walls):
    pos, h = chain
    flow = poiseuille(h).coefficients  # symmetric about h/2: v0(h - z) = v0(z)
    mirrored = pos * [1.0, 1.0, -1.0] + [0.0, 0.0, h]
    m0, u0 = mobility(pos, level, walls, h, flow)
    m1, u1 = mobility(mirrored, level, walls, h, flow)
    p = blocks(np.diag([1.0, 1.0, -1.0]), len(pos))
    assert_close(m1, p @ m0 @ p)
    assert_close(u1, p @ u0, scale=max(1.0, np.abs(u0).max()))


@pytest.mark.parametrize("level", LEVELS)
@FEW
@given(chain=chains())
def test_reflection_y_to_minus_y_is_a_symmetry_with_the_flow_on(chain, level):
    pos, h = chain
    flow = poiseuille(h).coefficients
    p = blocks(np.diag([1.0, -1.0, 1.0]), len(pos))
    m0, u0 = mobility(pos, level, True, h, flow)
    m1, u1 = mobility(pos * [1.0, -1.0, 1.0], level, True, h, flow)
    assert_close(m1, p @ m0 @ p)
    assert_close(u1, p @ u0, scale=max(1.0, np.abs(u0).max()))


@pytest.mark.parametrize("level", LEVELS)
@FEW
@given(chain=chains(n_min=3), data=st.data())
def test_relabelling_the_beads_permutes_the_mobility(chain, data, level):
    pos, h = chain
    perm = np.array(data.draw(st.permutations(range(len(pos)))))
    m0, u0 = mobility(pos, level, True, h, poiseuille(h).coefficients)
    m1, u1 = mobility(pos[perm], level, True, h, poiseuille(h).coefficients)
    idx = (3 * perm[:, None] + np.arange(3)).reshape(-1)
    assert_close(m1, m0[np.ix_(idx, idx)])
    assert_close(u1, u0[idx], scale=max(1.0, np.abs(u0).max()))


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("walls", [True, False])
@FEW
@given(chain=chains(), seed=st.integers(0, 2**32 - 1))
def test_bead_velocity_is_ambient_plus_mobility_times_force(chain, seed, level, walls):
    pos, h = chain
    flow = poiseuille(h).coefficients
    force = np.random.default_rng(seed).normal(size=pos.shape)
    m, u = mobility(pos, level, walls, h, flow)
    v = bead_velocity(np.ascontiguousarray(pos), force, level, walls, float(h), flow)
    assert_close(v.reshape(-1), u + m @ force.reshape(-1), scale=max(1.0, np.abs(v).max()))


@SETTINGS
@given(
    chain=chains(n_min=3, n_max=12),
    k=st.floats(1e-3, 1e4, **finite),
    A=st.floats(1e-3, 1e3, **finite),
    l0=st.floats(1.0, 1.3, **finite),
)
def test_elastic_forces_are_internal(chain, k, A, l0):
    pos, _ = chain
    f = elastic_force(pos, k, l0, A)
    scale = max(1.0, np.abs(f).max())
    assert_close(f.sum(axis=0), np.zeros(3), scale=scale * len(pos), rtol=1e-11)
    torque = np.cross(pos - pos.mean(axis=0), f).sum(axis=0)
    assert_close(torque, np.zeros(3), scale=scale * len(pos) * 10, rtol=1e-11)


@SETTINGS
@given(
    chain=chains(n_min=3, n_max=12),
    axis=st.tuples(*[st.floats(-1, 1, **finite)] * 3),
    angle=st.floats(0.0, 2 * math.pi, **finite),
    shift=st.tuples(*[st.floats(-100, 100, **finite)] * 3),
)
def test_elastic_forces_follow_rigid_motions(chain, axis, angle, shift):
    pos, _ = chain
    ax = np.array(axis)
    assume(np.linalg.norm(ax) > 1e-3)
    ax /= np.linalg.norm(ax)
    kx = np.array([[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]])
    rot = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx
    f0 = elastic_force(pos, 80.0, 1.01, 0.2)
    f1 = elastic_force(pos @ rot.T + np.array(shift), 80.0, 1.01, 0.2)
    assert_close(f1, f0 @ rot.T, scale=max(1.0, np.abs(f0).max()), rtol=1e-9)
