"""The one driver loop, `Simulation.run_to`, and its observers (`fibersim.observers`)."""

from __future__ import annotations

import numpy as np
import pytest

import fibersim as fs
from fibersim.observers import FlipLimit, Sampler
from fibersim.planes.runs import LeftRange, RunSpec, execute_run

MODEL = dict(N=8, A=1.0, z0=12.0)


def test_run_to_hands_each_chunk_to_the_observers_as_advance_returns_it():
    sim, ref = fs.Simulation(fs.FiberModel(**MODEL)), fs.Simulation(fs.FiberModel(**MODEL))
    chunks = []
    reason = sim.run_to(300.0, 2.0, [lambda s, t, p: chunks.append((s.time, t, p))], chunk=100.0)
    assert reason == "t_end" and sim.time == 300.0
    assert [c[0] for c in chunks] == [100.0, 200.0, 300.0]
    for t_end, times, pos in chunks:  # the same calls of `advance`, so the same samples to the last bit
        t_ref, p_ref = ref.advance(t_end, 2.0)
        np.testing.assert_array_equal(times, t_ref)
        np.testing.assert_array_equal(pos, p_ref)
    np.testing.assert_array_equal(sim.positions, ref.positions)


def test_an_observer_stops_the_run_with_its_reason():
    sim = fs.Simulation(fs.FiberModel(**MODEL))
    reason = sim.run_to(1e5, 50.0, [FlipLimit(2)], chunk=50.0)
    assert reason == "flips" and len(sim.flips) == 2
    assert sim.flips[-1].time <= sim.time < sim.flips[-1].time + 50.0 + 1e-9  # stopped at the chunk after it


def test_the_sampler_keeps_the_regular_grid_across_chunks():
    sim, sampler = fs.Simulation(fs.FiberModel(**MODEL)), Sampler(8)
    sim.run_to(97.0, 1.0, [sampler], chunk=7.0)
    np.testing.assert_allclose(sampler.times, np.arange(98.0))
    assert sampler.positions.shape == (98, 8, 3)
    np.testing.assert_array_equal(sampler.positions[-1], sim.positions)


def test_a_wall_contact_ends_the_loop_with_its_reason():
    sim = fs.Simulation(fs.FiberModel(N=10, A=2.0, z0=3.0))
    assert sim.run_to(1000.0, 1.0, chunk=100.0) == "wall_contact"
    assert sim.stopped and sim.time == sim.event.time < 1000.0
    assert sim.run_to(2000.0, 1.0) == "wall_contact" and sim.time == sim.event.time  # stays stopped


def test_a_fault_hands_its_samples_to_the_observers_before_it_is_raised(monkeypatch):
    from test_faults import make_faulty_advance

    from fibersim import integrate as ig

    monkeypatch.setattr(ig, "advance", make_faulty_advance(ig.NONFINITE, 151.3))
    sim, sampler = fs.Simulation(fs.FiberModel(**MODEL)), Sampler(8)
    with pytest.raises(fs.NonFiniteState):
        sim.run_to(400.0, 1.0, [sampler], chunk=100.0)
    np.testing.assert_allclose(sampler.times, np.arange(152.0))  # both chunks, the faulty one included


def test_left_range_stops_a_fiber_that_leaves_a_channel_without_walls():
    res = execute_run(RunSpec(N=10, A=1.0, walls=False, z0=3.0, n_flips=30, t_max=200000))
    assert res.event == "out" and res.positions is None and len(res.t_f) < 30
    sim = fs.Simulation(fs.FiberModel(N=10, A=1.0, z0=3.0, walls=False))
    assert LeftRange(50.0)(sim, np.empty(0), np.empty((0, 10, 3))) is None  # at the start: still inside
