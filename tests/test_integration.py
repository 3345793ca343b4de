"""Time integration, events and runs."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fibersim as fs
from fibersim import integrate as ig


@pytest.mark.parametrize("level", ["none", "rpy", "fts", "sd"])
def test_stepper_agrees_with_scipy_radau(level):
    """Each level's own compiled stepper (integrate.STEPPER_AT_LEVEL) against scipy on the run-time-dispatched rhs."""
    m = fs.FiberModel(N=5, A=2.0, z0=10.0, tilt=20.0, rtol=1e-9, atol=1e-9, hydrodynamics=level)
    sim = fs.Simulation(m)
    sim.advance(150.0, 150.0)
    level, walls, h, flow, elastic = sim._args[:5]
    y0 = m.initial_positions().ravel()
    sol = solve_ivp(
        lambda t, y: ig.rhs(np.ascontiguousarray(y), level, walls, h, flow, elastic),
        (0, 150.0),
        y0,
        method="Radau",
        rtol=1e-10,
        atol=1e-10,
    )
    np.testing.assert_allclose(sim.positions.ravel(), sol.y[:, -1], atol=2e-6)


def test_tighter_tolerance_converges_flip_times():
    times = []
    for tol in (1e-5, 1e-7, 1e-9):
        sim = fs.Simulation(fs.FiberModel(N=10, A=2.0, z0=12.0, rtol=tol, atol=tol))
        sim.advance(1200.0, 50.0)
        times.append(sim.flips[0].time)
    assert abs(times[1] - times[2]) < abs(times[0] - times[2]) + 1e-9
    assert abs(times[1] - times[2]) / times[2] < 1e-4


def test_flips_are_located_on_the_dense_output():
    sim = fs.Simulation(fs.FiberModel(N=10, A=2.0, z0=12.0))
    times, pos = sim.advance(2000.0, 0.25)
    from fibersim.observables import flip_times_from_samples

    np.testing.assert_allclose([f.time for f in sim.flips], flip_times_from_samples(times, pos), atol=0.05)
    for f in sim.flips:  # at a flip the end-to-end vector is perpendicular to the flow
        assert abs(f.positions[-1, 0] - f.positions[0, 0]) < 1e-6


def test_rpy_aligned_fiber_stays_aligned_but_fts_tumbles():
    rpy = fs.Simulation(fs.FiberModel(N=10, A=2.0, z0=12.0, hydrodynamics="rpy"))
    rpy.advance(1000.0, 1000.0)
    assert np.ptp(rpy.positions[:, 2]) < 1e-8 and not rpy.flips
    fts = fs.Simulation(fs.FiberModel(N=10, A=2.0, z0=12.0, hydrodynamics="fts"))
    fts.advance(100.0, 100.0)
    assert np.ptp(fts.positions[:, 2]) > 1e-3


def test_exact_scaling_doubling_shear_and_elasticity_halves_the_flip_times():
    def flip_times(rate, scale):
        m = fs.FiberModel(N=6, A=1.0 * scale, k=80.0 * scale, z0=0.0, walls=False, ambient="simple_shear")
        m.shear_rate = rate
        sim = fs.Simulation(m)
        sim.advance(1400.0 / rate * 0.05, 10.0)
        return np.array([f.time for f in sim.flips])

    t1, t2 = flip_times(0.05, 1.0), flip_times(0.1, 2.0)
    n = min(len(t1), len(t2))
    assert n >= 2
    np.testing.assert_allclose(t2[:n], t1[:n] / 2, rtol=1e-5)


def test_same_inputs_give_bit_identical_trajectories():
    m = fs.FiberModel(N=8, A=0.5, z0=15.0)
    a, b = fs.run(m, 800.0, dt_out=2.0), fs.run(m, 800.0, dt_out=2.0)
    assert np.array_equal(a.positions.values, b.positions.values)
    assert np.array_equal(a.t_f.values, b.t_f.values)


def test_wall_contact_stops_the_run_with_a_named_event():
    traj = fs.run(fs.FiberModel(N=10, A=2.0, z0=3.0), 3000.0, dt_out=1.0)
    assert traj.attrs["event"] == "wall_contact"
    assert traj.attrs["event_wall"] == "bottom"
    assert 1 <= traj.attrs["event_bead"] <= 10
    t_c = traj.attrs["event_time"]
    assert 0 < t_c < 3000 and traj.time.values[-1] == pytest.approx(t_c)
    assert np.all(np.isfinite(traj.positions.values))
    assert traj.positions.values[-1, :, 2].min() == pytest.approx(0.5, abs=1e-6)


def test_non_finite_state_raises_with_last_good_state():
    m = fs.FiberModel(N=4, A=1.0, z0=10.0)
    pos = m.initial_positions()
    pos[2] = pos[1]  # two coincident beads: the hydrodynamics is undefined
    with pytest.raises(fs.SimulationError) as err:
        fs.Simulation(m, positions=pos).advance(10.0, 1.0)
    assert err.value.time == 0.0
    assert err.value.positions.shape == (4, 3)


def test_trajectory_round_trips_through_netcdf(tmp_path):
    m = fs.FiberModel(N=6, A=1.0, z0=12.0)
    traj = fs.run(m, 600.0, dt_out=5.0)
    path = fs.save(traj, tmp_path / "run.nc")
    back = fs.load(path)
    np.testing.assert_array_equal(back.positions.values, traj.positions.values)
    assert back.attrs["N"] == 6 and back.attrs["fibersim_version"] == fs.__version__
    assert back.attrs["hydrodynamics"] == "fts" and back.attrs["walls"] == 1
    np.testing.assert_allclose(back.positions_f.values[:, -1, 0] - back.positions_f.values[:, 0, 0], 0.0, atol=1e-6)
    assert not list(tmp_path.glob(".*tmp"))


def test_a_resumed_trajectory_goes_on_as_the_unbroken_run(tmp_path):
    m = fs.FiberModel(N=6, A=0.5, z0=12.0)
    whole = fs.Simulation(m)
    whole.advance(1500.0, 5.0)
    saved = fs.load(fs.save(fs.run(m, 700.0, dt_out=5.0), tmp_path / "run.nc"))
    sim, error = fs.resume(saved, m)
    assert error is None and sim.time == 700.0 and len(saved["t_f"]) > 0
    assert [f.time for f in sim.flips] == list(saved["t_f"].values)  # the file's flips, carried on
    np.testing.assert_array_equal(sim.positions, saved["positions"].values[-1])
    sim.advance(1500.0, 5.0)
    assert len(sim.flips) == len(whole.flips) > 0
    # the stepper restarts at t = 700 (its step sizes anew): the runs part by ~2e-4 d, a lost state by O(1)
    np.testing.assert_allclose(sim.positions, whole.positions, atol=2e-3)


def test_resume_refuses_another_model_and_keeps_a_wall_contact(tmp_path):
    traj = fs.run(fs.FiberModel(N=5, A=1.0, z0=12.0), 100.0, dt_out=10.0)
    with pytest.raises(ValueError, match=r"A = 1\.0, the model 2\.0"):
        fs.resume(traj, fs.FiberModel(N=5, A=2.0, z0=12.0))
    stopped = traj.copy()
    stopped.attrs.update(event="wall_contact", event_time=100.0, event_bead=1, event_wall="lower")
    sim, _ = fs.resume(stopped, fs.FiberModel(N=5, A=1.0, z0=12.0))
    assert sim.stopped and sim.event.wall == "lower"
    sim.advance(200.0, 10.0)
    assert sim.time == 100.0  # a run that met the wall does not go on


def test_stream_yields_frames_at_the_interval():
    frames = []
    for fr in fs.stream(fs.FiberModel(N=5, A=1.0, z0=10.0), interval=7.5, t_end=30.0):
        frames.append(fr.time)
    np.testing.assert_allclose(frames, [0, 7.5, 15, 22.5, 30])


def test_bad_times_are_rejected():
    with pytest.raises(fs.ParameterError, match="t_end"):
        fs.run(fs.FiberModel(), -1.0)
    with pytest.raises(fs.ParameterError, match="t_end"):
        fs.run(fs.FiberModel(), float("nan"))


def test_step_size_control():
    """A rejected step retries at most 5× shorter (a quarter when it failed outright); an accepted one grows at
    most 5×, not at all right after a rejection, and never past max_step."""
    assert ig._shrunk(1.0, np.inf) == ig._shrunk(1.0, np.nan) == 0.25
    assert ig._shrunk(1.0, 1e6) == 0.2 and ig._shrunk(1.0, 8.0) == pytest.approx(0.9 / 2.0)
    assert ig._grown(1.0, 0.0, False, 10.0) == 5.0
    assert ig._grown(1.0, 0.0, True, 10.0) == 1.0 and ig._grown(1.0, 0.5, True, 10.0) == 1.0
    assert ig._grown(1.0, 1e-3, False, 2.0) == 2.0
    assert ig._grown(1.0, 1.0, False, 10.0) == pytest.approx(0.9)


def test_the_stepper_reports_by_name_and_samples_on_the_grid():
    m = fs.FiberModel(N=5, A=2.0, z0=10.0, hydrodynamics="none")
    sim = fs.Simulation(m)
    y = sim._y.copy()
    buf, tbuf = np.empty((20, y.size)), np.empty(20)
    res = ig.advance(y, 0.0, 1e-2, 7.5, 0.0, 0.5, buf, tbuf, *sim._args)
    assert res.status == ig.DONE and res.t == 7.5 and res.n_samples == 16 and res.t_sample == 8.0
    np.testing.assert_array_equal(tbuf[: res.n_samples], 0.5 * np.arange(16))
    np.testing.assert_array_equal(buf[0], y)  # the first sample is the start itself
    assert res.n_steps > 0 and res.y.shape == y.shape and res.f.shape == y.shape
