"""The rigid-chain Jeffery analysis of `scripts/chain_tumbling.py` (docs/results.md §7): its
instantaneous rigid-body solve must agree with the flip time the integrator gives a nearly rigid fiber, and
obey what a body of revolution must."""

from __future__ import annotations

import numpy as np
import pytest

import fibersim as fs

ct = pytest.importorskip("scripts.chain_tumbling")

L0 = 1.01


@pytest.mark.parametrize("level", ["fts", "sd"])
def test_rotation_rates_across_and_along_the_flow_add_up_to_the_shear_rate(level):
    """A body of revolution in shear: Ω(0) + Ω(π/2) = γ̇ exactly (Bretherton), and Ω(φ) follows Jeffery's
    r_e² sin²φ + cos²φ at any other angle."""
    resp = ct.package_response(level)
    w0 = abs(ct.rigid_rotation(ct.straight_chain(10, L0, 0.0), resp)[1])
    w90 = abs(ct.rigid_rotation(ct.straight_chain(10, L0, np.pi / 2), resp)[1])
    assert w0 + w90 == pytest.approx(1.0, abs=1e-9)
    r2 = w90 / w0
    for phi in (0.3, 1.0):
        w = abs(ct.rigid_rotation(ct.straight_chain(10, L0, phi), resp)[1])
        assert w == pytest.approx((r2 * np.sin(phi) ** 2 + np.cos(phi) ** 2) / (r2 + 1), rel=1e-6)


def test_a_chain_turns_about_its_centre_without_translating():
    """A symmetric chain centred on the zero-velocity plane of the shear: no translation, rotation about y only."""
    resp = ct.package_response("sd")
    pos = ct.straight_chain(10, L0, 0.7)
    omega = ct.rigid_rotation(pos, resp)
    assert abs(omega[0]) < 1e-12 and abs(omega[2]) < 1e-12 and abs(omega[1]) > 0.1


@pytest.mark.parametrize("level", ["fts", "sd"])
def test_rigid_chain_half_period_matches_a_stiff_fiber_flipping_in_simple_shear(level):
    """The half period π(r_e + 1/r_e)/γ̇ of the rigid-body solve = the time between two flips of an N = 10
    fiber with A = 50, k = 800 in free simple shear integrated by the package (nearly rigid: measured 2e-4
    apart at fts, 2e-5 at sd)."""
    tau_rigid = ct.jeffery(10, L0, ct.package_response(level))["tau"] / 0.05
    m = fs.FiberModel(N=10, A=50.0, k=800.0, z0=0.0, walls=False, ambient="simple_shear", hydrodynamics=level)
    m.shear_rate = 0.05
    start = ct.straight_chain(10, L0, 0.05)  # a small tilt so the first flip comes within one period
    sim = fs.Simulation(m, positions=start)
    sim.advance(2.2 * tau_rigid, 10.0)
    t_f = np.array([f.time for f in sim.flips])
    assert len(t_f) >= 2
    assert np.diff(t_f)[-1] == pytest.approx(tau_rigid, rel=1e-3)


def test_many_body_hydrodynamics_slows_the_rigid_chain_less_as_the_shells_are_refined():
    """MB-SD's tumbling slow-down over `sd` shrinks from 12 to 42 blobs; the package's `mbsd` is the reference
    with the sphere-fitted 12-blob shell, which slows the chain less than 42 touching blobs do
    (docs/results.md §7: 642 blobs less again)."""
    sd = ct.jeffery(10, L0, ct.package_response("sd"))["tau"]
    lv = ct.jeffery(10, L0, ct.package_response("mbsd"))["tau"]
    r12 = ct.jeffery(10, L0, ct.reference_response(12))["tau"]
    r12s = ct.jeffery(10, L0, ct.reference_response(ct.mb.FITTED))["tau"]
    r42 = ct.jeffery(10, L0, ct.reference_response(42))["tau"]
    assert lv == pytest.approx(r12s, rel=1e-9)
    assert sd < r12s < r42 < r12


def test_the_mbsd42_level_is_the_reference_with_the_fitted_42_blob_shell():
    """`mbsd42` (compiled) = the reference MB-SD with the sphere-fitted 42-blob shell; it slows the rigid chain
    less than `mbsd`'s fitted 12 blobs do (measured many-body part of τ/τ_J: 0.115 against 0.130)."""
    sd = ct.jeffery(10, L0, ct.package_response("sd"))["tau"]
    lv12 = ct.jeffery(10, L0, ct.package_response("mbsd"))["tau"]
    lv42 = ct.jeffery(10, L0, ct.package_response("mbsd42"))["tau"]
    assert lv42 == pytest.approx(ct.jeffery(10, L0, ct.reference_response(ct.mb.FITTED_42))["tau"], rel=1e-9)
    assert sd < lv42 < lv12
