"""The contact repulsion between non-bonded beads at the near-field levels (model.md §2, "Contact").

``U_c = Σ_{|i−j|≥2, g<δ} (F0 δ/3)(1 − g/δ)³`` with g the gap: its force is −∇U_c, vanishes with its derivative
at g = δ, is internal (Newton's third law, no net torque), leaves bonded neighbours to the springs, and its
stiffness is the closed-form Hessian the integrator's Jacobian uses. It acts at ``sd`` and above only.
"""

from __future__ import annotations

import numpy as np
import pytest

from fibersim import integrate as ig
from fibersim.forces import (
    CONTACT_RANGE,
    CONTACT_STRENGTH,
    contact_energy,
    contact_force,
    contact_stiffness,
    elastic_force,
)
from fibersim.levels import LEVELS

DELTA, F0 = CONTACT_RANGE, CONTACT_STRENGTH


def pair_force(pos: np.ndarray, delta: float = DELTA, f0: float = F0) -> np.ndarray:
    """The contact force (N, 3) of positions (N, 3)."""
    out = np.zeros_like(pos)
    contact_force(pos, delta, f0, out)
    return out


def fold(gap: float, n: int = 6, l0: float = 1.01, tilt: float = 0.3) -> np.ndarray:
    """A chain of n beads whose last bead sits at ``gap`` from bead 2, off the chain's axis (3D)."""
    pos = np.zeros((n, 3))
    pos[:, 0] = np.arange(n) * l0
    e = np.array([np.sin(tilt), 0.4, np.cos(tilt)])
    pos[-1] = pos[1] + (1.0 + gap) * e / np.linalg.norm(e)
    return pos


def test_the_constants_are_a_short_range_and_a_positive_strength():
    assert 1e-3 <= DELTA <= 1e-2 and F0 > 0.0


@pytest.mark.parametrize("gap", [-0.05, -0.5 * DELTA, 0.0, 0.3 * DELTA, 0.9 * DELTA])
def test_the_force_is_minus_the_gradient_of_the_energy(gap):
    pos = fold(gap)
    f = pair_force(pos)
    eps = 1e-7 * DELTA
    for i in range(pos.shape[0]):
        for d in range(3):
            p, m = pos.copy(), pos.copy()
            p[i, d] += eps
            m[i, d] -= eps
            num = -(contact_energy(p, DELTA, F0) - contact_energy(m, DELTA, F0)) / (2 * eps)
            assert f[i, d] == pytest.approx(num, rel=1e-6, abs=1e-6 * F0)
    assert np.abs(f).max() > 0.0


def test_the_force_has_the_stated_magnitude_and_pushes_the_beads_apart():
    for gap in (-0.02, 0.0, 0.5 * DELTA):
        pos = fold(gap)
        f = pair_force(pos)
        r = pos[-1] - pos[1]
        assert np.dot(f[-1], r) > 0.0 and np.dot(f[1], r) < 0.0
        assert np.linalg.norm(f[-1]) == pytest.approx(F0 * (1.0 - gap / DELTA) ** 2, rel=1e-9)
        assert np.abs(np.delete(f, [1, pos.shape[0] - 1], axis=0)).max() == 0.0


def test_it_is_zero_beyond_the_range_and_c1_at_it():
    assert np.all(pair_force(fold(1.0001 * DELTA)) == 0.0) and contact_energy(fold(1.0001 * DELTA), DELTA, F0) == 0.0
    # just inside δ the force and its slope vanish as (δ − g)² and (δ − g): C¹ at the cutoff
    for x in (1e-2, 1e-3):
        g = DELTA * (1.0 - x)
        mag = np.linalg.norm(pair_force(fold(g))[-1])
        assert mag == pytest.approx(F0 * x * x, rel=1e-6)
        slope = (np.linalg.norm(pair_force(fold(g + 1e-4 * x * DELTA))[-1]) - mag) / (1e-4 * x * DELTA)
        assert abs(slope) == pytest.approx(2.0 * F0 * x / DELTA, rel=1e-3)


def test_bonded_neighbours_are_left_to_the_springs():
    pos = np.zeros((4, 3))
    pos[:, 0] = np.arange(4) * 0.9  # every bond overlapping by 0.1 d, next neighbours 0.8 d apart
    assert np.all(pair_force(pos) == 0.0) and contact_energy(pos, DELTA, F0) == 0.0


def test_the_forces_are_internal_newtons_third_law_and_no_torque():
    rng = np.random.default_rng(3)
    pos = rng.uniform(0.0, 2.2, size=(12, 3))  # a random cluster: many pairs within range and overlapping
    f = pair_force(pos, delta=0.5, f0=1.7)
    assert np.abs(f).max() > 0.1
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(pos, f).sum(axis=0), 0.0, atol=1e-12)


@pytest.mark.parametrize("gap", [-0.03, 0.2 * DELTA, 0.8 * DELTA])
def test_the_stiffness_is_the_jacobian_of_the_force(gap):
    pos = fold(gap)
    n3 = pos.size
    kmat = np.zeros((n3, n3))
    contact_stiffness(pos, DELTA, F0, kmat)
    eps = 1e-6 * DELTA
    num = np.zeros((n3, n3))
    for c in range(n3):
        p, m = pos.reshape(-1).copy(), pos.reshape(-1).copy()
        p[c] += eps
        m[c] -= eps
        num[:, c] = (pair_force(p.reshape(-1, 3)) - pair_force(m.reshape(-1, 3))).reshape(-1) / (2 * eps)
    np.testing.assert_allclose(kmat, num, atol=1e-5 * np.abs(kmat).max())
    np.testing.assert_allclose(kmat, kmat.T, atol=1e-12 * np.abs(kmat).max())  # −∇∇U: symmetric


def test_it_acts_at_the_near_field_levels_only():
    """The rhs differs from the spring and bending forces alone by M·F_c at sd and above, by nothing below."""
    pos = fold(0.3 * DELTA, n=6) + [0.0, 0.0, 10.0]
    y = pos.reshape(-1)
    flow = np.array([0.0, 4.0 / 50.0, -4.0 / 2500.0])
    elastic = np.array([80.0, 1.01, 0.5])
    fc = pair_force(pos)
    assert [lv.name for lv in LEVELS if ig.NEAR_FIELD_AT_LEVEL[lv.code]] == ["sd", "mbsd", "mbsd42", "mbsd-mr"]
    for lv in LEVELS:
        if lv.name in ("mbsd", "mbsd42", "mbsd-mr"):
            continue  # compiling them costs minutes; they take sd's branch (the flag above)
        got = ig.rhs(y, lv.code, True, 50.0, flow, elastic)
        force = elastic_force(pos, *elastic) + (fc if lv.near_field else 0.0)
        want = ig.bead_velocity(pos, force, lv.code, True, 50.0, flow).reshape(-1)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
        f, _ = ig.rhs_and_jacobian(y, lv.code, True, 50.0, flow, elastic)
        np.testing.assert_allclose(f, got, rtol=1e-9, atol=1e-12)
