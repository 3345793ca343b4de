"""The numba kernels agree with the independent NumPy reference (benchmarks/reference_numpy.py) to 1e-12.

Configurations are fiber-like chains (bonds 1.01 ± 0.05, so many neighbours
overlap slightly, r < 2a = 1) near the bottom wall, in mid-channel and near
the top wall. Errors are relative to the largest entry of the reference
quantity: the velocities under random forces, the effective mobility, and the
stresslet-induced part of the ambient velocity (which the full velocity would
hide under v0).

The reference itself is checked against the documents first: its wall self
term against model.md's series, its coupled FTS solve against the sheet's
two-sphere closed forms, its reciprocity, and its overlap forms' continuity.
"""

import numpy as np
import pytest

from benchmarks import reference_numpy as ref
from fibersim.flow import QuadraticFlow, poiseuille
from fibersim.hydro.velocity import bead_velocity, mobility_and_ambient

H = 50.0
FLOW = poiseuille(H).coefficients
TOL = 1e-12


def fiber_like(n: int, seed: int, where: str, bonds: tuple = (0.96, 1.06)) -> np.ndarray:
    """A smoothly bent random chain with bond lengths uniform in ``bonds``, kept inside the channel."""
    rng = np.random.default_rng(seed)
    d = np.array([1.0, 0.0, 0.0])
    pos = np.zeros((n, 3))
    lengths = rng.uniform(*bonds, size=n - 1)
    if bonds[0] < 1.0:
        lengths[n // 2 - 1] = bonds[0] + 0.005  # at least one overlapping pair
    for i in range(1, n):
        d = d + 0.35 * rng.standard_normal(3)
        d /= np.linalg.norm(d)
        pos[i] = pos[i - 1] + lengths[i - 1] * d
    pos -= pos.mean(axis=0)
    span = pos[:, 2].max() - pos[:, 2].min()
    lo = pos[:, 2].min()
    if where == "bottom":  # lowest bead 0.2..0.8 above contact
        pos[:, 2] += 0.7 + rng.uniform(0.0, 0.6) - lo
    elif where == "top":
        pos[:, 2] += H - 0.7 - rng.uniform(0.0, 0.6) - span - lo
    else:
        pos[:, 2] += H / 2 - lo - span / 2
    pos[:, 0] += rng.uniform(-100, 100)
    assert pos[:, 2].min() > 0.5 and pos[:, 2].max() < H - 0.5
    return pos


CASES = [(n, seed, where) for n in (5, 10, 20) for seed, where in enumerate(("bottom", "middle", "top"))]


def rel_err(x: np.ndarray, x_ref: np.ndarray) -> float:
    return float(np.max(np.abs(x - x_ref)) / np.max(np.abs(x_ref)))


def compare(pos: np.ndarray, level: int, walls: bool, overlap: str = "consistent") -> dict:
    """Relative errors of the kernels against the reference: velocity, mobility, stresslet part of U_amb."""
    n = pos.shape[0]
    force = np.random.default_rng(n).standard_normal((n, 3))
    out = {
        "velocity": rel_err(
            bead_velocity(pos, force, level, walls, H, FLOW), ref.velocity(pos, force, level, walls, H, FLOW, overlap)
        )
    }
    m, u_amb = mobility_and_ambient(pos, level, walls, H, FLOW)
    out["mobility"] = rel_err(m, ref.effective_mobility(pos, level, walls, H, overlap))
    if level == 2:
        v0, faxen, _ = ref.ambient(pos, FLOW)
        zero = np.zeros((n, 3))
        disturbance_ref = ref.velocity(pos, zero, 2, walls, H, FLOW, overlap) - v0 - faxen
        out["stresslet ambient"] = rel_err(u_amb.reshape(n, 3) - v0 - faxen, disturbance_ref)
    return out


# ---------------------------------------------------------------- the reference against the documents
def test_reference_wall_self_term_is_model_md_series():
    for z in (0.55, 0.8, 1.5, 4.0, 20.0):
        corr = np.diag(ref.blake_correction(np.array([[0.3, -0.2, z]])))
        xi = ref.A / z
        par = -ref.MU0 * (9 / 16 * xi - xi**3 / 8 + xi**5 / 16)
        perp = -ref.MU0 * (9 / 8 * xi - xi**3 / 2 + xi**5 / 8)
        np.testing.assert_allclose(corr, [par, par, perp], rtol=1e-13)


def test_reference_pair_wall_term_tends_to_self_term_and_is_reciprocal():
    pos = np.array([[0.0, 0.0, 1.3], [1e-6, -2e-6, 1.3 + 1e-6], [0.9, 0.4, 2.2]])
    m = ref.blake_correction(pos)
    np.testing.assert_allclose(m[0:3, 3:6], m[0:3, 0:3], atol=1e-6)
    np.testing.assert_allclose(m, m.T, atol=1e-15)  # Lorentz reciprocity of the image system


@pytest.mark.parametrize("rho", [2.0, 2.5, 4.0, 8.0])
def test_reference_fts_solve_is_the_sheets_two_sphere_closed_form(rho):
    shear = QuadraticFlow(0.0, 1.0, 0.0).coefficients
    strain = np.array([[0, 0, 0.5], [0, 0, 0], [0.5, 0, 0]])
    rotation = np.array([[0, 0, 0.5], [0, 0, 0], [-0.5, 0, 0]])
    got = []
    for e in (np.array([1.0, 0, 1.0]) / np.sqrt(2), np.array([1.0, 0, 0])):
        pos = np.array([e, -e]) * rho * ref.A / 2
        u = ref.velocity(pos, np.zeros((2, 3)), 2, False, 1.0, shear)
        r = pos[0] - pos[1]
        v = u[0] - u[1] - rotation @ r
        er = strain @ r
        got.append(1 - (v @ e) / (e @ er) if e[2] else 1 - (v @ er) / (er @ er))
    assert got[0] == pytest.approx((5 * rho**2 - 8) / (rho**5 - 5 * rho**2 + 12), rel=1e-12)
    assert got[1] == pytest.approx(32 / (3 * (2 * rho**5 + 5 * rho**2 - 16)), rel=1e-12)


@pytest.mark.parametrize("overlap", ["consistent", "contact"])
def test_reference_couplings_are_reciprocal_and_continuous_at_contact(overlap):
    pos = fiber_like(6, 3, "middle")
    mus, mef, mes = ref.stresslet_couplings(pos, overlap)
    np.testing.assert_allclose(mef, -mus.T, atol=1e-15)  # S : M^EF_ij F = -F · M^US_ji S
    np.testing.assert_allclose(mes, mes.T, atol=1e-15)
    e = np.array([0.48, -0.6, 0.64])
    lo = ref.stresslet_couplings(np.array([e * (2 * ref.A - 1e-9), 0 * e]), overlap)
    hi = ref.stresslet_couplings(np.array([e * (2 * ref.A + 1e-9), 0 * e]), overlap)
    for x, y in zip(lo, hi, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-7)


# ---------------------------------------------------------------- the kernels against the reference
@pytest.mark.parametrize("walls", [False, True], ids=["free", "walls"])
@pytest.mark.parametrize("n, seed, where", CASES)
def test_rpy_and_free_draining_kernels_match_reference(n, seed, where, walls):
    pos = fiber_like(n, seed, where)
    assert np.any(np.linalg.norm(np.diff(pos, axis=0), axis=1) < 2 * ref.A)  # some overlaps
    for level in (0, 1):
        errs = compare(pos, level, walls)
        assert max(errs.values()) < TOL, (level, errs)


@pytest.mark.parametrize("walls", [False, True], ids=["free", "walls"])
@pytest.mark.parametrize("n, seed, where", CASES)
def test_fts_kernels_match_reference_without_overlaps(n, seed, where, walls):
    pos = fiber_like(n, seed, where, bonds=(1.005, 1.06))
    errs = compare(pos, 2, walls)
    assert max(errs.values()) < TOL, errs


@pytest.mark.parametrize("walls", [False, True], ids=["free", "walls"])
@pytest.mark.parametrize("n, seed, where", CASES)
def test_fts_kernels_match_reference_with_slight_overlaps(n, seed, where, walls):
    """With overlaps the couplings are the consistent (generalised RPY) forms of docs/derivations/fts_overlap.md."""
    pos = fiber_like(n, seed, where)
    errs = compare(pos, 2, walls, "consistent")
    if max(errs.values()) < TOL:
        return
    hint = ""
    if max(compare(pos, 2, walls, "contact").values()) < TOL:
        hint = (
            " The kernels match the old continuation from contact (before commit 6cd16eb) instead: a stale numba "
            "cache? `cache=True` does not see edits of callees in other files (stresslets.py called from "
            "velocity.py); delete fibersim/hydro/__pycache__/*.nb[ic] or run with a fresh NUMBA_CACHE_DIR."
        )
    pytest.fail(f"fts kernels differ from the reference with overlaps: {errs}.{hint}")
