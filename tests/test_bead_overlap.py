"""Beads pressed into each other at the near-field levels (docs/reliability.md §3, "Bead overlap").

``sd`` and above evaluate pair lubrication at its smallest gap (1e-6 a) for closer or overlapping beads, so
lubrication alone cannot keep pressed beads apart. Non-bonded beads (|i − j| ≥ 2) are kept apart by the contact
repulsion (model.md §2, `fibersim.forces.contact_force`): a strongly folded soft fiber with the paper's springs
(N = 10, A = 0.01 from z0 = 12.5), whose end bead used to press 0.3 d into a non-neighbour and stop at t ≈ 5500,
now runs with its gaps open. Bonded neighbours are left to the springs, and a step that would overlap two beads by
more than `OVERLAP_LIMIT` (0.1 d) still stops the run with `fibersim.BeadOverlap`: springs half the paper's
(N = 10, A = 2, k = 40 from z0 = 5.795, the finder's lowest map start) press neighbours through.
"""

from __future__ import annotations

import numpy as np
import pytest

import fibersim as fs
from fibersim import integrate as ig
from fibersim.cli import main
from fibersim.planes.runs import get_budget

pytestmark = pytest.mark.timeout(300)

SOFT = dict(N=10, A=2.0, k=40.0, z0=5.795, hydrodynamics="sd", rtol=1e-5, atol=1e-5)


def min_gap(positions: np.ndarray) -> float:
    """Smallest gap between any two beads of positions (..., N, 3), in diameters."""
    p = np.asarray(positions).reshape(-1, positions.shape[-2], 3)
    d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1)
    iu = np.triu_indices(p.shape[1], 1)
    return float(d[:, iu[0], iu[1]].min() - 1.0)


def test_closest_pair_finds_the_nearest_two_beads_adjacent_or_not():
    pos = np.array([[0.0, 0, 0], [1.2, 0, 0], [2.4, 0, 0], [1.0, 0.05, 1.03]])
    gap, i, j = ig.closest_pair(pos.reshape(-1))
    assert (i, j) == (1, 3)  # not neighbours along the chain
    assert gap == pytest.approx(np.linalg.norm(pos[3] - pos[1]) - 1.0, abs=1e-15)
    pos[3] = [1.2, 0.3, 0.0]  # now overlapping bead 2
    gap, i, j = ig.closest_pair(pos.reshape(-1))
    assert (i, j) == (1, 3) and gap == pytest.approx(-0.7)


@pytest.fixture(scope="module")
def soft_fault():
    with pytest.raises(fs.BeadOverlap) as err:
        fs.run(fs.FiberModel(**SOFT), t_end=12000.0, dt_out=2.0)
    return err.value


def test_soft_springs_at_sd_stop_with_a_named_bead_overlap(soft_fault):
    exc = soft_fault
    assert isinstance(exc, fs.SimulationError)
    assert 5000.0 < exc.time < 12000.0
    text = str(exc)
    assert "overlap by more than 0.1 d" in text and "k = 40" in text and "sd lubrication" in text
    assert f"t = {exc.time:.6g}" in text
    assert ig.OVERLAP_LIMIT <= min_gap(exc.positions) < 0.0  # the last good state: overlapping, within the limit


def test_the_bead_overlap_keeps_the_trajectory_up_to_the_last_good_state(soft_fault, tmp_path):
    ds = soft_fault.trajectory
    assert ds.attrs["event"] == "error" and "BeadOverlap" in ds.attrs["error"]
    assert ds.time.values[-1] <= soft_fault.time and len(ds.time) > 1000
    assert min_gap(ds.positions.values) >= ig.OVERLAP_LIMIT
    back = fs.load(fs.save(ds, tmp_path / "overlap.nc"))
    assert back.attrs["error"] == ds.attrs["error"]


def test_the_papers_springs_keep_a_stiff_fibers_gaps_open_at_sd():
    """The same fiber with k = 80 tumbles near the wall with its gaps open (smallest ≈ 0.002 d at a flip)."""
    ds = fs.run(fs.FiberModel(**dict(SOFT, k=80.0)), t_end=2000.0, dt_out=1.0)
    assert ds.attrs["event"] == "t_end" and len(ds.t_f) >= 2
    assert 0.0005 < min_gap(ds.positions.values) < 0.01


def nonbonded_gaps(positions: np.ndarray) -> np.ndarray:
    """Smallest gap (d) between beads i, j with |i − j| ≥ 2, for each frame of positions (T, N, 3)."""
    p = np.asarray(positions)
    d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1) - 1.0
    i, j = np.triu_indices(p.shape[1], 2)
    return d[:, i, j].min(axis=1)


def test_a_strongly_folded_soft_fiber_runs_past_where_it_used_to_overlap():
    """N = 10, A = 0.01 at sd stopped at t ≈ 5500 with an end bead 0.3 d into a non-neighbour; now the contact
    repulsion holds that gap open, inside its range, and the run goes on."""
    from fibersim.forces import CONTACT_RANGE

    model = fs.FiberModel(N=10, A=0.01, z0=12.5, hydrodynamics="sd", rtol=1e-5, atol=1e-5)
    ds = fs.run(model, t_end=6000.0, dt_out=0.5)
    assert ds.attrs["event"] == "t_end" and ds.time.values[-1] == 6000.0
    gaps = nonbonded_gaps(ds.positions.values)
    assert gaps.min() > 0.0  # no non-bonded overlap at any sample
    assert gaps.min() < CONTACT_RANGE  # the fold did press beads into the repulsion's range
    assert (gaps < CONTACT_RANGE).mean() > 0.01  # and held them there, not for an instant only
    assert min_gap(ds.positions.values) > 0.0  # bonded neighbours kept apart by the springs


@pytest.mark.slow
@pytest.mark.timeout(1800)
@pytest.mark.parametrize("n, a_bend", [(10, 0.01), (20, 0.05), (20, 0.01)])
def test_the_soft_fibers_run_two_times_ten_to_the_four_t0_at_sd(n, a_bend):
    """The soft fibers that overlapped 0.07–0.33 d run 2·10⁴ t0 with non-bonded overlaps far below the fault's."""
    model = fs.FiberModel(N=n, A=a_bend, z0=12.5, hydrodynamics="sd", rtol=1e-5, atol=1e-5)
    ds = fs.run(model, t_end=20000.0, dt_out=1.0)
    assert ds.attrs["event"] == "t_end" and ds.time.values[-1] == 20000.0
    assert nonbonded_gaps(ds.positions.values).min() > 0.1 * ig.OVERLAP_LIMIT  # within 0.01 d of contact at worst


def folded(model: fs.FiberModel, lift: float) -> np.ndarray:
    """The model's straight fiber with its last bead folded back above the first's neighbour."""
    pos = model.initial_positions()
    pos[-1] = pos[1] + [0.0, 0.0, lift]
    return pos


def test_a_start_overlapping_past_the_limit_is_refused_at_the_near_field_levels():
    model = fs.FiberModel(N=6, A=1.0, z0=10.0, hydrodynamics="sd")
    with pytest.raises(ValueError, match=r"positions: beads 2 and 6 overlap by 0.4 d; .* level sd"):
        fs.Simulation(model, positions=folded(model, 0.6))
    fs.Simulation(model, positions=folded(model, 0.95))  # 0.05 d: within the limit


def test_the_far_field_levels_let_beads_overlap():
    """``fts`` has no lubrication: its RPY overlap forms are the model there, and the run goes on."""
    model = fs.FiberModel(N=6, A=1.0, z0=10.0, hydrodynamics="fts")
    sim = fs.Simulation(model, positions=folded(model, 0.6))
    times, frames = sim.advance(2.0, 0.1)
    assert sim.time == 2.0 and times[0] == 0.0
    assert min_gap(frames[:5]) < -0.3  # overlapping for the first steps, and no fault


def test_cli_run_exits_3_with_the_overlap_named(tmp_path, capsys):
    out = tmp_path / "soft_springs.nc"
    args = ["run", "--N", "10", "--A", "2", "--k", "40", "--z0", "5.795", "--hydro", "sd", "--rtol", "1e-5"]
    code = main([*args, "--atol", "1e-5", "--t-end", "12000", "--quiet", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 3
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: BeadOverlap: beads ")
    assert fs.load(out).attrs["event"] == "error"


def test_the_plane_finder_says_which_runs_stopped_on_the_overlap():
    """Two map runs near the wall, long enough to reach the overlap: they fault, and the cell's message says so."""
    budget = get_budget("quick").scaled(name="two long maps", n_grid=2, map_flips=30, time_factor=2.0)
    kw = dict(k=40.0, rtol=1e-5, atol=1e-5, map_range=(5.8, 6.2))
    res = fs.accumulation_planes(10, 2.0, hydrodynamics="sd", budget=budget, **kw)
    faulted = [r for r in res.runs if r["event"] == "error"]
    assert faulted and all("BeadOverlap" in r["message"] for r in faulted)
    assert "stopped on a fault: BeadOverlap" in res.message
