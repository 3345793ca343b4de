"""Near-field level `sd`: reduces to fts far apart, exact two-sphere limit, walls."""

import numpy as np
import pytest

import fibersim as fs
from fibersim.flow import poiseuille
from fibersim.hydro import lubrication as lub
from fibersim.hydro import pair_lubrication as plub
from fibersim.hydro.stokesian import grand_mobility, sd_mobility_and_ambient
from fibersim.hydro.velocity import mobility_and_ambient
from fibersim.units import BEAD_RADIUS as a
from fibersim.units import VISCOSITY as eta

H = 50.0
FLOW = poiseuille(H).coefficients


def test_grand_mobility_is_symmetric_positive_definite_with_overlaps():
    rng = np.random.default_rng(1)
    for _ in range(5):
        pos = np.cumsum(rng.normal(size=(8, 3)), axis=0)
        pos *= rng.uniform(0.8, 1.2) / np.linalg.norm(np.diff(pos, axis=0), axis=1).mean()
        pos[:, 2] += 20.0
        g = grand_mobility(pos, True, H)
        np.testing.assert_allclose(g, g.T, atol=1e-14)
        assert np.linalg.eigvalsh(g).min() > 0


FAR_APART = np.array([[0.0, 0, 10.0], [3.5, 0, 11.0], [7.0, 0.5, 12.0], [10.5, 0.0, 10.0]])


def test_sd_equals_fts_when_beads_are_far_apart_without_walls():
    m_sd, u_sd = sd_mobility_and_ambient(FAR_APART, False, H, FLOW)
    m_fts, u_fts = mobility_and_ambient(FAR_APART, 2, False, H, FLOW)
    np.testing.assert_allclose(m_sd, m_fts, atol=1e-14)
    np.testing.assert_allclose(u_sd, u_fts, atol=1e-14)


def test_sd_far_from_contact_is_the_far_field_level_with_every_wall_image():
    """With walls the sd level's far field has the images of all couplings; fts has the monopole's only."""
    pos = FAR_APART
    n = len(pos)
    m_sd, u_sd = sd_mobility_and_ambient(pos, True, H, FLOW)
    g = grand_mobility(pos, True, H)
    u_idx = np.array([11 * i + p for i in range(n) for p in range(3)])
    e_idx = np.array([11 * i + 6 + m for i in range(n) for m in range(5)])
    g_es_inv = np.linalg.inv(g[np.ix_(e_idx, e_idx)])
    m_far = g[np.ix_(u_idx, u_idx)] - g[np.ix_(u_idx, e_idx)] @ g_es_inv @ g[np.ix_(e_idx, u_idx)]
    e_inf = np.zeros(5 * n)
    e_inf[3::5] = (FLOW[1] + 2 * FLOW[2] * pos[:, 2]) / np.sqrt(2)
    u_inf = np.zeros(3 * n)
    u_inf[0::3] = FLOW[0] + FLOW[1] * pos[:, 2] + FLOW[2] * pos[:, 2] ** 2 + a**2 / 3 * FLOW[2]
    np.testing.assert_allclose(m_sd, m_far, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(u_sd, u_inf + g[np.ix_(u_idx, e_idx)] @ g_es_inv @ e_inf, rtol=1e-10, atol=1e-13)
    # and the stresslet images matter here: fts differs from it at the 1e-4 level
    m_fts, _ = mobility_and_ambient(pos, 2, True, H, FLOW)
    assert 1e-6 < np.abs(m_fts - m_sd).max() / np.abs(m_sd).max() < 1e-2


@pytest.mark.parametrize("xi", [0.02, 0.1, 0.5])
def test_two_close_spheres_have_the_exact_squeeze_mobility(xi):
    r = (2 + xi) * a
    pos = np.array([[0.0, 0.0, 0.0], [r, 0.0, 0.0]])
    m, _ = sd_mobility_and_ambient(pos, False, 1.0, np.zeros(3))
    f = lub.resistance_scalars(xi)
    x11, x12 = f[lub.SCALAR_NAMES.index("X11A")], f[lub.SCALAR_NAMES.index("X12A")]
    # equal and opposite forces along the line of centres: U = F / (6πηa (X11A - X12A))
    u = m @ np.array([-1.0, 0, 0, 1.0, 0, 0])
    assert u[3] - u[0] == pytest.approx(2.0 / (6 * np.pi * eta * a * (x11 - x12)), rel=1e-6)


def test_sd_mobility_of_a_fiber_is_spd_and_slower_than_fts():
    pos = fs.FiberModel(N=10, z0=10.0).initial_positions()
    m_sd, _ = sd_mobility_and_ambient(pos, True, H, FLOW)
    m_fts, _ = mobility_and_ambient(pos, 2, True, H, FLOW)
    np.testing.assert_allclose(m_sd, m_sd.T, atol=1e-14)
    assert np.linalg.eigvalsh(m_sd).min() > 0
    assert np.linalg.eigvalsh(m_fts - m_sd).min() > -1e-12  # lubrication only adds resistance


def test_a_bead_pushed_at_the_wall_slows_down_like_the_gap():
    zs = np.array([0.52, 0.55, 0.6])
    vz = []
    for z in zs:
        m, _ = sd_mobility_and_ambient(np.array([[0.0, 0.0, z]]), True, H, np.zeros(3))
        vz.append(m[2, 2])
    vz = np.array(vz)
    gaps = zs - a
    ratio = vz / gaps  # perpendicular mobility ∝ gap near contact (Brenner)
    assert ratio.max() / ratio.min() < 1.3
    assert vz[0] < 0.05 * (1 / 3)


def test_fiber_started_near_the_wall_flips_without_touching_it():
    # at fts the end bead of this fiber reaches the wall during its first flip (t ≈ 352)
    traj = fs.run(fs.FiberModel(N=10, A=2.0, z0=3.0, hydrodynamics="sd"), 700.0, dt_out=1.0)
    assert traj.attrs["event"] == "t_end"
    assert len(traj.t_f) >= 1
    assert traj.positions.values[..., 2].min() > a


@pytest.mark.parametrize("spacing", [0.8, 0.97, 1.01, 1.6, 3.0])
def test_grand_mobility_matches_the_symbolic_reference(spacing):
    from references.fts_pair import grand_matrix_11

    rng = np.random.default_rng(int(spacing * 100))
    pos = np.cumsum(rng.normal(size=(5, 3)), axis=0)
    pos *= spacing / np.linalg.norm(np.diff(pos, axis=0), axis=1).mean()
    ref = grand_matrix_11(pos, a, eta)  # ordered [F(3N); T(3N); S(5N)], rows [U; Ω; -E]
    n = len(pos)
    order = np.concatenate(
        [
            np.r_[3 * i : 3 * i + 3, 3 * n + 3 * i : 3 * n + 3 * i + 3, 6 * n + 5 * i : 6 * n + 5 * i + 5]
            for i in range(n)
        ]
    )
    np.testing.assert_allclose(grand_mobility(pos, False, H), ref[np.ix_(order, order)], atol=1e-12)


def test_pair_far_field_series_is_the_inverse_of_the_pair_grand_mobility():
    """The tabulated R_2B,∞ (22 scalars of r, Chebyshev series) against direct inverses, any orientation."""
    from fibersim.hydro import pair_far_field as pff
    from fibersim.hydro.stokesian import pair_far_field_resistance

    assert pff.HAVE_TABLE and pff.COEFFICIENTS.shape[0] == 22
    rng = np.random.default_rng(7)
    f, blk = np.empty(22), np.empty((22, 22))
    for r in np.r_[pff.R_MIN, pff.R_MAX, rng.uniform(pff.R_MIN, pff.R_MAX, 30)]:
        d = rng.normal(size=3)
        rv = r * d / np.linalg.norm(d)
        direct = np.empty((22, 22))
        pair_far_field_resistance(rv, direct)
        pff.far_field_pair_scalars(r, pff.COEFFICIENTS, f)
        plub._pair_matrix(rv, f, a, eta, True, blk)
        np.testing.assert_allclose(blk, direct, rtol=0, atol=1e-12 * np.abs(direct).max())


def test_sd_mobility_is_continuous_where_the_pair_series_hands_over_to_direct_inverses():
    """At contact (r = 2a) the series gives way to the direct inverse (overlaps): no jump in the mobility."""
    pos = lambda r: np.array([[0.0, 0.0, 10.0], [r * 0.6, 0.0, 10.0 + r * 0.8], [0.0, 1.7, 11.0]])  # noqa: E731
    flow = poiseuille(50.0).coefficients
    m_below, _ = sd_mobility_and_ambient(pos(2 * a * (1 - 1e-9)), True, 50.0, flow)
    m_above, _ = sd_mobility_and_ambient(pos(2 * a * (1 + 1e-9)), True, 50.0, flow)
    np.testing.assert_allclose(m_below, m_above, rtol=0, atol=1e-6 * np.abs(m_above).max())


@pytest.mark.parametrize("walls", [True, False])
def test_sd_velocity_from_one_solve_equals_mobility_times_force(walls):
    """`stokesian.sd_velocity` (one mixed solve, the integrator's stages) = U_amb + M F of the SD mobility, and
    that mobility (one LU, the Jacobian's) = the direct one from R_SD, for bent fibers near a wall, overlapping
    neighbours and a bead within lubrication range of the wall."""
    from fibersim.hydro.stokesian import sd_mobility_from_resistance, sd_velocity

    rng = np.random.default_rng(11)
    flow = poiseuille(50.0).coefficients
    for z0 in (1.2, 3.0, 9.0, 25.0):
        m = fs.FiberModel(N=8, A=0.5, z0=max(z0, 1.0), hydrodynamics="sd")
        pos = m.initial_positions() + rng.normal(scale=0.04, size=(8, 3))
        pos[:, 2] += 0.6 * np.sin(np.linspace(0.0, 3.0, 8))
        pos[3] = pos[2] + [0.97, 0.0, 0.0]  # an overlapping bond (r < 2a): the direct-inverse path
        pos[:, 2] = np.maximum(pos[:, 2], 0.52)
        force = rng.normal(size=(8, 3))
        mob, u_amb = sd_mobility_and_ambient(pos, walls, 50.0, flow)
        expected = (u_amb + mob @ force.reshape(-1)).reshape(8, 3)
        # both are exact up to round-off amplified by the mobility's conditioning (~1e6: gaps of 0.01 d)
        tol = 1e-15 * np.linalg.cond(mob) * np.abs(expected).max()
        np.testing.assert_allclose(sd_velocity(pos, force, walls, 50.0, flow), expected, rtol=0, atol=tol)
        # and the one-LU mobility is the direct one (R_SD formed, R_VV inverted)
        mob_ref, u_ref = sd_mobility_from_resistance(pos, walls, 50.0, flow)
        np.testing.assert_allclose(mob, mob_ref, rtol=0, atol=1e-15 * np.linalg.cond(mob) * np.abs(mob_ref).max())
        np.testing.assert_allclose(u_amb, u_ref, rtol=0, atol=1e-15 * np.linalg.cond(mob) * np.abs(u_ref).max())
