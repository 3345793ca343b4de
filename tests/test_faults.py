"""Forced numerical faults (docs/reliability.md §3): each is a named event or error with the time and the
last good state, and the trajectory so far is kept and savable.

How each fault is forced:

* **wall contact**: a real configuration, N = 10, A = 2 starting at z0 = 3: the tumbling fiber's end
  reaches the bottom wall during its first flip (t ≈ 352, fts).
* **non-finite state**: real configurations passed as ``positions``: two coincident neighbours (the
  bond direction is 0/0) or two coincident non-neighbours (the pair hydrodynamics is undefined).
* **step-size collapse**: real configurations: a simulation started at t = 1e12 (the step the time
  can still resolve, 1e-10·t, exceeds any step allowed) and one at t = 5e7 with ``max_step`` below
  1e-10·t, which collapses after an accepted step.
* ``fs.run`` and the CLI cannot be given a start time or positions, and at the far-field levels no parameter
  set within the documented ranges was found that faults from the straight initial fiber (at the near-field
  levels `BeadOverlap` does: tests/test_bead_overlap.py) (tried: z0 = ±1e5 without
  walls in h = 3.1 (shear rate ~8e4), k and A at 1e-6 and 1e6, tolerances 1e-12). For those two entry
  points the fault is injected one level below them: ``fibersim.integrate.advance`` (the numba
  stepper, called through the module attribute) is wrapped in Python so that it really integrates up
  to a chosen time and then reports NONFINITE or COLLAPSE, exactly as the stepper does.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import fibersim as fs
from fibersim import integrate as ig
from fibersim.cli import main
from fibersim.units import BEAD_RADIUS

pytestmark = pytest.mark.timeout(120)


# ---------------------------------------------------------------------------
# wall contact (a real configuration)


@pytest.fixture(scope="module")
def contact_run():
    return fs.run(fs.FiberModel(N=10, A=2.0, z0=3.0), 1000.0, dt_out=1.0)


def test_wall_contact_is_a_named_event_with_time_bead_and_wall(contact_run):
    ds = contact_run
    assert ds.attrs["event"] == "wall_contact"
    assert 300.0 < ds.attrs["event_time"] < 400.0
    assert ds.attrs["event_wall"] == "bottom"
    assert ds.attrs["event_bead"] in (1, 10)  # an end bead touches first
    assert ds.attrs["t_final"] == ds.attrs["event_time"]


def test_wall_contact_keeps_the_trajectory_up_to_the_contact_state(contact_run):
    ds = contact_run
    t = ds.time.values
    t_c = ds.attrs["event_time"]
    # every sample of the grid up to the contact, then the contact state itself
    np.testing.assert_allclose(t[:-1], np.arange(0.0, math.floor(t_c) + 1.0))
    assert t[-1] == t_c
    z = ds.positions.values[..., 2]
    assert np.all(np.isfinite(ds.positions.values))
    assert np.all(z[:-1] > BEAD_RADIUS)  # before the contact every bead is off the wall
    bead = ds.attrs["event_bead"] - 1
    assert z[-1, bead] == pytest.approx(BEAD_RADIUS, abs=1e-9)  # the contact state lies on the wall
    assert z[-1].min() == pytest.approx(BEAD_RADIUS, abs=1e-9)


def test_wall_contact_trajectory_is_savable_and_round_trips(contact_run, tmp_path):
    path = fs.save(contact_run, tmp_path / "contact.nc")
    back = fs.load(path)
    np.testing.assert_array_equal(back.positions.values, contact_run.positions.values)
    for key in ("event", "event_time", "event_bead", "event_wall", "fibersim_version", "N", "A", "z0"):
        assert back.attrs[key] == contact_run.attrs[key], key
    assert not list(tmp_path.glob(".*.tmp"))  # the atomic write left no temporary file


def test_a_stopped_simulation_stays_stopped_at_the_contact():
    sim = fs.Simulation(fs.FiberModel(N=10, A=2.0, z0=3.0))
    sim.advance(1000.0, 10.0)
    assert sim.stopped and isinstance(sim.event, fs.WallContact)
    assert "bottom wall" in str(sim.event) and f"bead {sim.event.bead}" in str(sim.event)
    t_c, pos = sim.time, sim.positions
    assert t_c == sim.event.time
    np.testing.assert_array_equal(pos, sim.event.positions)
    times, frames = sim.advance(2000.0, 10.0)  # asking for more changes nothing
    assert len(times) == 0 and frames.shape == (0, 10, 3)
    assert sim.time == t_c
    np.testing.assert_array_equal(sim.positions, pos)


def test_cli_reports_the_wall_contact_and_saves_the_trajectory(tmp_path, capsys):
    out = tmp_path / "contact.nc"
    args = ["run", "--N", "10", "--A", "2", "--z0", "3", "--t-end", "1000", "--dt-out", "5", "--quiet"]
    code = main([*args, "--json", "--out", str(out)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["event"] == "wall_contact" and 300 < data["event_time"] < 400
    ds = fs.load(out)
    assert ds.attrs["event"] == "wall_contact" and ds.time.values[-1] == ds.attrs["event_time"]
    code = main([*args])
    text = capsys.readouterr().out
    assert code == 0 and "touched the bottom wall" in text


# ---------------------------------------------------------------------------
# non-finite states (real configurations)


@pytest.mark.parametrize("hydro", ["none", "rpy", "fts"])
def test_coincident_neighbours_raise_non_finite_state_with_the_last_good_state(hydro):
    model = fs.FiberModel(N=5, A=1.0, z0=10.0, hydrodynamics=hydro)
    pos = model.initial_positions()
    pos[2] = pos[1]
    sim = fs.Simulation(model, positions=pos)
    with pytest.raises(fs.NonFiniteState) as err:
        sim.advance(10.0, 1.0)
    exc = err.value
    assert isinstance(exc, fs.SimulationError) and "non-finite" in str(exc)
    assert exc.time == 0.0 and sim.time == 0.0
    np.testing.assert_allclose(exc.positions, pos, rtol=0, atol=1e-12)  # the last good state: the one given


def test_coincident_non_neighbours_raise_non_finite_state():
    model = fs.FiberModel(N=6, A=1.0, z0=10.0, hydrodynamics="fts")
    pos = model.initial_positions()
    pos[4] = pos[1] + [0.0, 0.0, 0.0]  # beads 2 and 5 at the same point; every bond stays finite
    pos[3] = 0.5 * (pos[2] + pos[4]) + [0.0, 0.8, 0.0]
    with pytest.raises(fs.NonFiniteState) as err:
        fs.Simulation(model, positions=pos).advance(5.0, 1.0)
    assert err.value.time == 0.0
    np.testing.assert_allclose(err.value.positions, pos, rtol=0, atol=1e-12)


def test_non_finite_positions_are_refused_up_front():
    model = fs.FiberModel(N=4, A=1.0, z0=10.0)
    pos = model.initial_positions()
    pos[1, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        fs.Simulation(model, positions=pos)
    with pytest.raises(ValueError, match="shape"):
        fs.Simulation(model, positions=pos[:3])


# ---------------------------------------------------------------------------
# step-size collapse (real configurations)


def test_step_size_collapse_where_the_time_cannot_resolve_a_step():
    model = fs.FiberModel(N=5, A=1.0, z0=10.0)
    sim = fs.Simulation(model, time=1e12)
    with pytest.raises(fs.StepSizeCollapse) as err:
        sim.advance(1e12 + 100.0, 10.0)
    exc = err.value
    assert "step size collapsed" in str(exc)
    assert exc.time == 1e12 and sim.time == 1e12
    np.testing.assert_allclose(exc.positions, model.initial_positions(), atol=1e-12)


def test_step_size_collapse_after_an_accepted_step_keeps_the_state_reached():
    t0 = 5e7  # the stepper gives up below dt = 1e-10·t = 5e-3 ...
    model = fs.FiberModel(N=5, A=1.0, z0=10.0, tilt=10.0, max_step=4e-3)  # ... and may not exceed 4e-3
    sim = fs.Simulation(model, time=t0)
    with pytest.raises(fs.StepSizeCollapse) as err:
        sim.advance(t0 + 10.0, 1.0)
    exc = err.value
    assert t0 < exc.time < t0 + 0.1  # one step was taken (the first try is dt = 1e-2)
    assert sim.time == exc.time
    np.testing.assert_array_equal(exc.positions, sim.positions)
    assert np.all(np.isfinite(exc.positions))
    assert np.abs(exc.positions - model.initial_positions()).max() > 1e-6  # the fiber did move


# ---------------------------------------------------------------------------
# faults inside `fs.run` and the CLI (injected at the stepper's status, see the module docstring)


def make_faulty_advance(status: int, t_fault: float):
    """A stand-in for `ig.advance` that integrates for real up to ``t_fault`` and then reports ``status``."""
    real = ig.advance

    def advance(y, t, dt, t_stop, *rest):
        res = real(y, t, dt, min(t_stop, t_fault), *rest)
        if res[1] >= t_fault - 1e-12 and res[0] in (ig.DONE, ig.FLIP):
            res = (status, *res[1:])
        return res

    return advance


@pytest.mark.parametrize("status, cls", [(ig.NONFINITE, fs.NonFiniteState), (ig.COLLAPSE, fs.StepSizeCollapse)])
def test_run_raises_the_named_error_with_time_state_and_partial_trajectory(monkeypatch, tmp_path, status, cls):
    monkeypatch.setattr(ig, "advance", make_faulty_advance(status, 151.3))
    model = fs.FiberModel(N=8, A=1.0, z0=12.0)
    with pytest.raises(cls) as err:
        fs.run(model, 400.0, dt_out=1.0)
    exc = err.value
    assert exc.time == pytest.approx(151.3)
    assert exc.positions.shape == (8, 3) and np.all(np.isfinite(exc.positions))
    ds = exc.trajectory
    assert ds is not None
    assert ds.attrs["event"] == "error" and ds.attrs["event_time"] == pytest.approx(151.3)
    assert cls.__name__ in ds.attrs["error"]
    assert ds.attrs["fibersim_version"] == fs.__version__ and ds.attrs["N"] == 8
    t = ds.time.values
    assert len(t) > 100 and np.all(np.diff(t) > 0) and t[-1] <= exc.time
    back = fs.load(fs.save(ds, tmp_path / "partial.nc"))
    np.testing.assert_array_equal(back.positions.values, ds.positions.values)
    assert back.attrs["event"] == "error"


def test_partial_trajectory_holds_every_sample_up_to_the_fault(monkeypatch):
    """The samples of the chunk in which the fault happens are kept too (they once were dropped)."""
    monkeypatch.setattr(ig, "advance", make_faulty_advance(ig.NONFINITE, 151.3))
    with pytest.raises(fs.NonFiniteState) as err:
        fs.run(fs.FiberModel(N=8, A=1.0, z0=12.0), 400.0, dt_out=1.0)
    t = err.value.trajectory.time.values
    np.testing.assert_allclose(t[:152], np.arange(152.0))  # the grid up to the fault, nothing dropped


CLI_WITH_FAULT = textwrap.dedent(
    """
    import sys
    from fibersim import integrate as ig
    real = ig.advance
    def advance(y, t, dt, t_stop, *rest):
        res = real(y, t, dt, min(t_stop, 151.3), *rest)
        if res[1] >= 151.3 - 1e-12 and res[0] in (ig.DONE, ig.FLIP):
            res = (ig.{status}, *res[1:])
        return res
    ig.advance = advance
    from fibersim.cli import main
    sys.exit(main(sys.argv[1:]))
    """
)


@pytest.mark.parametrize("status, name", [("NONFINITE", "NonFiniteState"), ("COLLAPSE", "StepSizeCollapse")])
def test_cli_exits_3_with_one_line_and_the_trajectory_saved(tmp_path, status, name):
    out = tmp_path / "fault.nc"
    args = ["run", "--N", "8", "--A", "1", "--z0", "12", "--t-end", "400", "--dt-out", "1", "--out", str(out)]
    proc = subprocess.run(
        [sys.executable, "-c", CLI_WITH_FAULT.format(status=status), *args, "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"error: {name}:") and "151.3" in lines[0], lines
    ds = fs.load(out)
    assert ds.attrs["event"] == "error" and name in ds.attrs["error"]
    assert ds.attrs["event_time"] == pytest.approx(151.3)
    assert len(ds.time) > 100
    assert "trajectory written to" in proc.stdout


@pytest.mark.parametrize("t_end, dt_out", [(10.0, 0.1), (10.0, 0.2), (30.0, 0.1), (30.0, 0.2)])
def test_reaching_t_end_is_not_a_step_size_collapse(t_end, dt_out):
    """Rounding may leave t one ulp short of t_stop; that must not read as a collapsed step (it once did)."""
    ds = fs.run(fs.FiberModel(N=5, A=1.0, z0=12.0), t_end, dt_out=dt_out)
    assert ds.attrs["event"] == "t_end" and ds.attrs["t_final"] == t_end
