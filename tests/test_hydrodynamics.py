"""Hydrodynamic kernels (docs/model.md §3, docs/derivations/fts-couplings.md): limits, symmetries, literature values."""

import numpy as np
import pytest

from fibersim.flow import QuadraticFlow, poiseuille
from fibersim.hydro.lubrication import STRAIN_BASIS
from fibersim.hydro.rpy import rpy_pair, translational_mobility
from fibersim.hydro.stresslets import stresslet_coefficients, stresslet_pair
from fibersim.hydro.velocity import bead_velocity, mobility_and_ambient
from fibersim.units import BEAD_RADIUS as a

H = 50.0
FLOW = poiseuille(H).coefficients
LEVELS = {"none": 0, "rpy": 1, "fts": 2}


def fiber_like(n: int, seed: int, overlap: float = 0.0, z0: float = 10.0) -> np.ndarray:
    """A random bent chain with bonds drawn in [1 - overlap, 1.3]."""
    rng = np.random.default_rng(seed)
    pos = np.zeros((n, 3))
    pos[0] = (0.0, 0.0, z0)
    for i in range(1, n):
        d = rng.standard_normal(3)
        d /= np.linalg.norm(d)
        if i > 1:  # avoid folding back onto bead i-2
            d = d + 1.5 * (pos[i - 1] - pos[i - 2])
            d /= np.linalg.norm(d)
        pos[i] = pos[i - 1] + rng.uniform(1.0 - overlap, 1.3) * d
    return pos


def test_single_bead_mobility_is_one_third():
    m, _ = mobility_and_ambient(np.array([[0.0, 0.0, 25.0]]), 1, False, H, FLOW)
    np.testing.assert_allclose(m, np.eye(3) / 3.0, atol=1e-15)


@pytest.mark.parametrize("level", ["rpy", "fts"])
def test_lone_force_free_bead_moves_with_faxen_corrected_flow(level):
    z = 13.0
    u = bead_velocity(np.array([[1.0, 2.0, z]]), np.zeros((1, 3)), LEVELS[level], False, H, FLOW)
    v0 = 4 * z * (H - z) / H**2
    lap = -8.0 / H**2
    np.testing.assert_allclose(u[0], [v0 + a * a / 6 * lap, 0.0, 0.0], atol=1e-14)


def test_free_draining_level_has_no_faxen_and_no_interactions():
    pos = np.array([[0.0, 0, 10.0], [1.01, 0, 10.0]])
    f = np.array([[1.0, 0, 0], [0, 0, 0]])
    u = bead_velocity(pos, f, 0, True, H, FLOW)
    v0 = 4 * 10 * 40 / H**2
    np.testing.assert_allclose(u, [[v0 + 1 / 3, 0, 0], [v0, 0, 0]], atol=1e-15)


def test_rpy_tensor_is_continuous_at_contact():
    lo, hi = np.zeros((3, 3)), np.zeros((3, 3))
    e = np.array([0.3, -0.4, np.sqrt(1 - 0.25)])
    rpy_pair(*(e * (2 * a - 1e-10)), lo)
    rpy_pair(*(e * (2 * a + 1e-10)), hi)
    np.testing.assert_allclose(lo, hi, atol=1e-9)


def test_stresslet_couplings_are_continuous_at_contact():
    np.testing.assert_allclose(
        stresslet_coefficients(2 * a - 1e-10), stresslet_coefficients(2 * a + 1e-10), rtol=1e-8, atol=1e-8
    )


def test_pair_blocks_are_symmetric_and_have_the_right_parity():
    r = np.array([0.7, -0.2, 1.1])
    m1, m2 = np.zeros((3, 3)), np.zeros((3, 3))
    rpy_pair(*r, m1)
    rpy_pair(*(-r), m2)
    np.testing.assert_allclose(m1, m1.T)
    np.testing.assert_allclose(m1, m2)
    us1, es1, us2, es2 = np.zeros((3, 5)), np.zeros((5, 5)), np.zeros((3, 5)), np.zeros((5, 5))
    stresslet_pair(*r, us1, es1)
    stresslet_pair(*(-r), us2, es2)
    np.testing.assert_allclose(us1, -us2)  # odd in r
    np.testing.assert_allclose(es1, es2)  # even in r
    np.testing.assert_allclose(es1, es1.T)


def test_strain_from_force_is_the_sheet_formula():
    # E_i = 1/(8πη r²)[-(3-8ε)(e·F)ee - (8ε/5)(Fe + eF) + (1 - 8ε/5)(e·F) I], projected on the basis
    from fibersim.units import VISCOSITY as eta

    r = np.array([1.3, 0.4, -0.9])
    rr = np.linalg.norm(r)
    e, eps = r / rr, a * a / rr**2
    F = np.array([0.3, -1.2, 0.7])
    E = (
        -(3 - 8 * eps) * (e @ F) * np.outer(e, e)
        - 8 * eps / 5 * (np.outer(F, e) + np.outer(e, F))
        + (1 - 8 * eps / 5) * (e @ F) * np.eye(3)
    ) / (8 * np.pi * eta * rr**2)
    us, es = np.zeros((3, 5)), np.zeros((5, 5))
    stresslet_pair(*r, us, es)
    np.testing.assert_allclose(np.einsum("mij,ij->m", STRAIN_BASIS, E), us.T @ F, atol=1e-14)


@pytest.mark.parametrize("walls", [False, True])
@pytest.mark.parametrize("level", ["rpy", "fts"])
@pytest.mark.parametrize("seed", range(6))
def test_mobility_is_symmetric_positive_definite_with_slight_overlaps(walls, level, seed):
    pos = fiber_like(10, seed, overlap=0.05, z0=3.0 + 3 * seed)
    pos[:, 2] = np.clip(pos[:, 2], 0.8, H - 0.8)
    m, _ = mobility_and_ambient(pos, LEVELS[level], walls, H, FLOW)
    np.testing.assert_allclose(m, m.T, atol=1e-13)
    assert np.linalg.eigvalsh(m).min() > 0


def test_wall_self_mobility_is_the_series_and_tends_to_one_third():
    z = np.array([0.6, 1.0, 2.0, 5.0])
    for zi in z:
        m = translational_mobility(np.array([[0.0, 0.0, zi]]), True, 1e7)
        xi = a / zi
        par = (1 - 9 / 16 * xi + xi**3 / 8 - xi**5 / 16) / 3
        perp = (1 - 9 / 8 * xi + xi**3 / 2 - xi**5 / 8) / 3
        np.testing.assert_allclose(np.diag(m), [par, par, perp], rtol=1e-6)
    far = translational_mobility(np.array([[0.0, 0.0, 5e4]]), True, 1e5)
    np.testing.assert_allclose(far, np.eye(3) / 3, atol=1e-5)


def test_two_walls_superpose_their_self_corrections():
    z, h = 3.0, 10.0
    m = translational_mobility(np.array([[0.0, 0.0, z]]), True, h)
    par = lambda s: -(9 / 16 * (a / s) - (a / s) ** 3 / 8 + (a / s) ** 5 / 16) / 3
    assert m[0, 0] == pytest.approx(1 / 3 + par(z) + par(h - z), rel=1e-12)


@pytest.mark.parametrize("level", ["rpy", "fts"])
def test_mirroring_between_the_walls_mirrors_the_velocities(level):
    pos = fiber_like(8, 11, z0=8.0)
    f = np.random.default_rng(2).standard_normal(pos.shape)
    f -= f.mean(axis=0)
    mirror = np.array([1.0, 1.0, -1.0])
    pos_m = pos * mirror + np.array([0, 0, H])
    u = bead_velocity(pos, f, LEVELS[level], True, H, FLOW)
    u_m = bead_velocity(pos_m, f * mirror, LEVELS[level], True, H, FLOW)
    np.testing.assert_allclose(u_m, u * mirror, atol=1e-13)


def test_wall_corrections_vanish_far_from_the_walls():
    pos = fiber_like(6, 4, z0=5e3)
    free, _ = mobility_and_ambient(pos, 1, False, 1e4, FLOW)
    wall, _ = mobility_and_ambient(pos, 1, True, 1e4, FLOW)
    np.testing.assert_allclose(wall, free, atol=2e-4)


def test_translation_parallel_to_walls_changes_nothing():
    pos = fiber_like(7, 5, z0=6.0)
    f = np.random.default_rng(3).standard_normal(pos.shape)
    u1 = bead_velocity(pos, f, 2, True, H, FLOW)
    u2 = bead_velocity(pos + np.array([13.0, -4.0, 0.0]), f, 2, True, H, FLOW)
    np.testing.assert_allclose(u1, u2, atol=1e-13)


def relative_strain_functions(rho: float, level: int) -> tuple[float, float]:
    """A(ρ), B(ρ) of two force-free spheres in the pure strain of a simple shear (rotation removed)."""
    g = 1.0
    shear = QuadraticFlow(0.0, g, 0.0).coefficients
    strain = np.array([[0, 0, g / 2], [0, 0, 0], [g / 2, 0, 0]])
    rotation = np.array([[0, 0, g / 2], [0, 0, 0], [-g / 2, 0, 0]])
    out = []
    for e in (np.array([1.0, 0, 1.0]) / np.sqrt(2), np.array([1.0, 0, 0])):
        pos = np.array([e, -e]) * rho * a / 2
        u = bead_velocity(pos, np.zeros((2, 3)), level, False, 1.0, shear)
        r = pos[0] - pos[1]
        v = u[0] - u[1] - rotation @ r
        er = strain @ r
        if e[2] != 0:  # along the line of centres: (1 - A) e·E·r
            out.append(1 - (v @ e) / (e @ er))
        else:  # E·r ⟂ e: (1 - B) E·r
            out.append(1 - (v @ er) / (er @ er))
    return out[0], out[1]


@pytest.mark.parametrize("rho", [2.5, 4.0, 8.0])
def test_fts_two_sphere_strain_functions_are_the_exact_fts_solution(rho):
    A, B = relative_strain_functions(rho, 2)
    assert A == pytest.approx((5 * rho**2 - 8) / (rho**5 - 5 * rho**2 + 12), rel=1e-10)
    assert B == pytest.approx(32 / (3 * (2 * rho**5 + 5 * rho**2 - 16)), rel=1e-10)


def test_fts_agrees_with_batchelor_green_through_order_rho_minus_6():
    # Batchelor & Green (1972), far field: A = 5/ρ³ - 8/ρ⁵ + 25/ρ⁶ + O(ρ⁻⁸), B = 16/(3ρ⁵) + O(ρ⁻⁸)
    for rho in (10.0, 20.0, 40.0):
        A, B = relative_strain_functions(rho, 2)
        assert abs(A - (5 / rho**3 - 8 / rho**5 + 25 / rho**6)) * rho**8 < 150
        assert abs(B - 16 / (3 * rho**5)) * rho**8 < 20


def test_rpy_level_has_no_strain_disturbance():
    A, B = relative_strain_functions(3.0, 1)
    assert abs(A) < 1e-13 and abs(B) < 1e-13


def test_stresslet_couplings_have_continuous_slopes_at_contact():
    d = 1e-6
    lo = (np.array(stresslet_coefficients(2 * a - d)) - np.array(stresslet_coefficients(2 * a - 2 * d))) / d
    hi = (np.array(stresslet_coefficients(2 * a + 2 * d)) - np.array(stresslet_coefficients(2 * a + d))) / d
    np.testing.assert_allclose(lo, hi, atol=1e-4)


def test_overlapping_stresslet_coupling_tends_to_the_self_term():
    from fibersim.hydro.stresslets import ES_SELF

    c = stresslet_coefficients(1e-9)
    np.testing.assert_allclose(c, [0, 0, 0, 0, ES_SELF], atol=1e-7)


@pytest.mark.parametrize("r", [0.3, 0.8, 0.97, 1.0, 1.3, 4.0])
def test_kernels_match_the_symbolic_reference_blocks(r):
    from references.fts_pair import pair_blocks

    from fibersim.units import VISCOSITY

    rng = np.random.default_rng(int(r * 100))
    e = rng.standard_normal(3)
    rv = r * e / np.linalg.norm(e)
    m_uf, m_us, m_ef, m_es = pair_blocks(rv, a, VISCOSITY)
    uf, us, es = np.zeros((3, 3)), np.zeros((3, 5)), np.zeros((5, 5))
    rpy_pair(*rv, uf)
    stresslet_pair(*rv, us, es)
    np.testing.assert_allclose(uf, m_uf, atol=1e-13)
    np.testing.assert_allclose(us, m_us, atol=1e-13)
    np.testing.assert_allclose(us.T, m_ef, atol=1e-13)
    np.testing.assert_allclose(es, m_es, atol=1e-13)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_blake_pair_correction_is_reciprocal_so_each_pair_is_computed_once(seed):
    """ΔM_ji = ΔM_ijᵀ for each wall (Lorentz reciprocity): what lets `translational_mobility` skip half the pairs."""
    from fibersim.hydro.rpy import wall_pair_correction

    rng = np.random.default_rng(seed)
    h = 50.0
    for _ in range(20):
        ri, rj = rng.uniform([-8, -8, 0.6], [8, 8, 12.0], (2, 3))
        for zi, zj, sign in [(ri[2], rj[2], 1.0), (h - ri[2], h - rj[2], -1.0)]:
            ij, ji = np.zeros((3, 3)), np.zeros((3, 3))
            wall_pair_correction(ri[0], ri[1], zi, rj[0], rj[1], zj, sign, ij)
            wall_pair_correction(rj[0], rj[1], zj, ri[0], ri[1], zi, sign, ji)
            np.testing.assert_allclose(ji, ij.T, rtol=1e-12, atol=1e-14 * np.abs(ij).max())
    pos = rng.uniform([-8, -8, 0.6], [8, 8, 12.0], (6, 3))
    m = translational_mobility(pos, True, h)
    blk = np.zeros((3, 3))
    wall_pair_correction(pos[4, 0], pos[4, 1], pos[4, 2], pos[1, 0], pos[1, 1], pos[1, 2], 1.0, blk)
    wall_pair_correction(pos[4, 0], pos[4, 1], h - pos[4, 2], pos[1, 0], pos[1, 1], h - pos[1, 2], -1.0, blk)
    free = np.zeros((3, 3))
    rpy_pair(*(pos[4] - pos[1]), free)
    np.testing.assert_allclose(m[12:15, 3:6], free + blk, rtol=1e-12)  # the lower triangle from the upper's transpose
