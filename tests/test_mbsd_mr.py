"""Level ``mbsd-mr`` (`fibersim.hydro.multirate`): ``mbsd`` with its many-body correction held between refreshes.

At a refresh it is ``mbsd`` (to round-off); with a correction held from a nearby configuration its mobility stays
symmetric positive definite and close to ``mbsd``'s; a short run follows ``mbsd``'s. First use compiles the
``mbsd`` kernels and both levels' steppers (508 s at load ~5 on the shared 2-core machine); cached, the tests take
~25 s.
"""

from __future__ import annotations

import numpy as np
import pytest

import fibersim as fs
from fibersim import integrate as ig
from fibersim.hydro import multiblob as mb
from fibersim.hydro import multirate as mr
from fibersim.levels import level

H = 50.0
FLOW = np.array([0.0, 4.0 / H, -4.0 / H**2])


def bent_chain(n: int = 6, seed: int = 3, z: float = 3.0) -> np.ndarray:
    """A bent chain of n beads at bond length ≈ 1.01 around height z (near the wall: its many-body part matters)."""
    rng = np.random.default_rng(seed)
    pos = np.zeros((n, 3))
    direction = np.array([1.0, 0.0, 0.0])
    for i in range(1, n):
        direction = direction + rng.normal(0.0, 0.25, 3)
        direction /= np.linalg.norm(direction)
        pos[i] = pos[i - 1] + 1.01 * direction
    return pos - pos.mean(axis=0) + [0.0, 0.0, z]


def test_it_is_a_near_field_level_that_refreshes_and_runs_live():
    lv = level("mbsd-mr")
    assert lv.near_field and lv.live and lv.refresh > 0.0
    assert ig.REFRESH_AT_LEVEL[lv.code] == lv.refresh
    assert all(ig.REFRESH_AT_LEVEL[other.code] == 0.0 for other in fs.levels.LEVELS if other is not lv)


@pytest.mark.parametrize("walls", [True, False])
def test_at_a_refresh_it_is_mbsd(walls):
    """The correction computed at the state itself gives mbsd's velocities and mobility (sd route, round-off)."""
    pos = bent_chain()
    force = np.random.default_rng(1).normal(size=pos.shape)
    u_mb = mb.mbsd_velocity(pos, force, walls, H, FLOW)
    corr = mr.mbsd_correction(pos, walls, H)
    u_mr = mr.mbsd_mr_velocity_with(pos, force, walls, H, FLOW, corr)
    np.testing.assert_allclose(u_mr, u_mb, rtol=1e-9, atol=1e-12 * np.abs(u_mb).max())
    m_mb, a_mb = mb.mbsd_mobility_and_ambient(pos, walls, H, FLOW)
    m_mr, a_mr = mr.mbsd_mr_mobility_and_ambient(pos, walls, H, FLOW)
    np.testing.assert_allclose(m_mr, m_mb, rtol=0, atol=1e-10 * np.abs(m_mb).max())
    np.testing.assert_allclose(a_mr, a_mb, rtol=0, atol=1e-10 * np.abs(a_mb).max())
    # and mbsd is not sd here: the correction is not negligible, so the checks above are not vacuous
    sd_m, _ = fs.hydro.stokesian.sd_mobility_and_ambient(pos, walls, H, FLOW)
    assert np.abs(sd_m - m_mb).max() > 1e-3 * np.abs(m_mb).max()


def _rotated(pos: np.ndarray, largest_move: float) -> np.ndarray:
    """pos turned rigidly about the y axis through its centre, the farthest bead moving by ``largest_move``."""
    c = pos.mean(axis=0)
    th = largest_move / np.linalg.norm((pos - c)[:, [0, 2]], axis=1).max()
    rot = np.array([[np.cos(th), 0.0, np.sin(th)], [0.0, 1.0, 0.0], [-np.sin(th), 0.0, np.cos(th)]])
    return c + (pos - c) @ rot.T


def test_with_a_held_correction_the_mobility_is_spd_and_close_to_mbsd():
    """The correction held from a configuration every bead is within the refresh distance of: a turn of the fiber
    (how it moves) errs by < 1 % of what the correction adds; any displacement keeps the mobility SPD."""
    pos_ref = bent_chain()
    corr = mr.mbsd_correction(pos_ref, True, H)
    tol = level("mbsd-mr").refresh
    pos = _rotated(pos_ref, tol)
    m, _ = mr.mbsd_mr_mobility_and_ambient_with(pos, True, H, FLOW, corr)
    assert np.array_equal(m, m.T)
    m_mb, _ = mb.mbsd_mobility_and_ambient(pos, True, H, FLOW)
    sd_m, _ = fs.hydro.stokesian.sd_mobility_and_ambient(pos, True, H, FLOW)
    held_error = np.abs(m - m_mb).max()
    assert held_error < 0.01 * np.abs(sd_m - m_mb).max()  # measured 0.7 %
    assert held_error < 2e-4 * np.abs(m_mb).max()  # measured 1e-4
    step = np.random.default_rng(7).normal(size=pos_ref.shape)  # random moves change the 0.01 d bond gaps
    step *= tol / np.linalg.norm(step, axis=1).max()
    m, _ = mr.mbsd_mr_mobility_and_ambient_with(pos_ref + step, True, H, FLOW, corr)
    assert np.array_equal(m, m.T) and np.linalg.eigvalsh(m).min() > 0.0


def test_a_short_run_follows_mbsd():
    """N = 6 near the wall, 30 t0 (about a hundred steps and many refreshes): the positions to 2e-4 d."""
    kw = dict(N=6, A=0.5, z0=3.0, tilt=30.0)
    runs = {}
    for name in ("mbsd", "mbsd-mr"):
        sim = fs.Simulation(fs.FiberModel(**kw, hydrodynamics=name))
        sim.advance(30.0, 30.0)
        runs[name] = sim.positions
    moved_by = np.abs(runs["mbsd"] - fs.Simulation(fs.FiberModel(**kw, hydrodynamics="mbsd")).positions).max()
    assert moved_by > 0.1  # the fiber moved and turned: the refreshes were exercised
    np.testing.assert_allclose(runs["mbsd-mr"], runs["mbsd"], rtol=0, atol=2e-4)


def test_between_refreshes_the_correction_is_extrapolated_along_the_last_move():
    """C at the refresh itself, C + ΔC one more such move on, unchanged by a translation along x, y; a level
    without a correction gets its empty one."""
    rng = np.random.default_rng(5)
    n = 4
    c, dc = rng.normal(size=(6 * n, 11 * n)), rng.normal(size=(6 * n, 11 * n))
    y_ref = rng.normal(size=3 * n)
    dy = rng.normal(size=(n, 3))
    dy[:, :2] -= dy[:, :2].mean(axis=0)  # a move with no net x, y translation, as the stepper stores it
    dy = dy.reshape(-1)
    held = (c, dc, y_ref, dy)
    code = level("mbsd-mr").code
    shift = np.tile([3.0, -2.0, 0.0], n)
    assert np.array_equal(ig.held_correction(y_ref, code, held), c)
    np.testing.assert_allclose(ig.held_correction(y_ref + dy + shift, code, held), c + dc, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ig.held_correction(y_ref + 0.5 * dy, code, held), c + 0.5 * dc, rtol=1e-12)
    np.testing.assert_allclose(ig.held_correction(y_ref + 10 * dy, code, held), c + 2.0 * dc, rtol=1e-12)  # clip
    empty = np.zeros((0, 0))
    none = (empty, empty, y_ref, np.zeros_like(y_ref))
    assert ig.held_correction(y_ref + dy, level("sd").code, none).shape == (0, 0)
