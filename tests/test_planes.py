"""Plane finder (flip-to-flip map), modes, Γ thresholds, table layout, the zc CLI and the shipped data."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from fibersim.cli import main
from fibersim.model import ParameterError
from fibersim.planes.finder import accumulation_planes, find_zeros
from fibersim.planes.results import estimate_thresholds
from fibersim.planes.runs import BUDGETS, Z_OUT, RunSpec, SyntheticMap, execute_run, get_budget
from fibersim.planes.tables import (
    COLUMNS,
    RESULT_COLUMNS,
    assign_modes,
    compare_with_paper,
    format_cell,
    format_value,
    paper_layout,
)
from fibersim.planes.tumbling import IRREGULARITY_THRESHOLD, irregularity, tumbling_period


def two_planes(z):
    """Stable zeros at 10 and 22, unstable at 16 (the paper's N = 10, A = 0.05 situation)."""
    return -0.01 * (z - 10.0) * (z - 16.0) * (z - 22.0) / 20.0


# -- the map and its zeros ---------------------------------------------------


def test_find_zeros_classifies_stability():
    z = np.linspace(5, 24, 12)
    zeros = find_zeros(z, [two_planes(x) for x in z])
    assert [r["stability"] for r in zeros] == ["stable", "unstable", "stable"]
    assert [round(r["z"]) for r in zeros] == [10, 16, 22]
    assert all(r["lo"] <= r["z"] <= r["hi"] for r in zeros)
    # a noise blip (two close zeros of opposite stability) cancels when merging
    d = np.array([0.1, 0.05, -0.001, 0.002, -0.05, -0.1])
    zs = np.array([1.0, 2.0, 3.0, 3.1, 4.0, 5.0])
    assert len(find_zeros(zs, d)) == 3
    cancelled = []
    merged = find_zeros(zs, d, merge=0.3, cancelled=cancelled)
    assert len(merged) == 1 and merged[0]["stability"] == "stable"
    assert [[r["stability"] for r in pair] for pair in cancelled] == [["stable", "unstable"]]


def test_finder_on_synthetic_map_finds_both_stable_planes():
    runner = SyntheticMap(two_planes)
    res = accumulation_planes(10, 0.05, budget="standard", runner=runner)
    assert res.status == "ok"
    stable = sorted(p.z_c for p in res.stable)
    assert len(stable) == 2
    for zc, true in zip(stable, (10.0, 22.0), strict=True):
        assert abs(zc - true) < 0.1
    unstable = [p for p in res.planes if p.stability == "unstable"]
    assert len(unstable) == 1 and abs(unstable[0].z_c - 16.0) < 0.5
    for p in res.stable:
        assert p.converged and p.error <= BUDGETS["standard"].tol + 1e-12
        assert abs(p.z_c - (10.0 if p.z_c < 16 else 22.0)) <= p.error + 0.01  # the error bar covers the truth
        assert p.gamma == pytest.approx((25.0 - p.z_c) / 0.05)
        assert p.mode == 2  # same drift without walls -> a matching no-wall plane
    rows = res.rows()
    assert [r["stability"] for r in rows] == ["stable", "unstable", "stable"]  # highest z_c first


def test_finder_reports_out_when_fibers_leave_the_channel():
    res = accumulation_planes(10, 1.0, walls=False, budget="quick", runner=SyntheticMap(lambda z: -0.5, out=Z_OUT))
    assert res.status == "out"
    assert "leave the channel" in res.message
    (row,) = res.rows()
    assert row["status"] == "out" and math.isnan(row["z_c"])


def test_mode_1_when_no_plane_without_walls():
    wall_drift = lambda z: -0.02 * (z - 7.0)  # noqa: E731
    res = accumulation_planes(
        10, 2.0, budget="standard", runner=SyntheticMap(wall_drift, drift_no_walls=lambda z: -0.05)
    )
    (p,) = res.stable
    assert abs(p.z_c - 7.0) < 0.1
    assert p.no_wall_match is False and p.mode == 1


def test_mode_3_for_irregular_tumbling():
    res = accumulation_planes(10, 0.05, budget="standard", runner=SyntheticMap(lambda z: -0.03 * (z - 12.0), noise=0.3))
    (p,) = res.stable
    assert p.irregularity > IRREGULARITY_THRESHOLD and p.mode == 3


def test_irregularity_index():
    n = np.arange(14)
    regular = irregularity(1000.0 * n, 12 + 0.01 * n, np.full(14, 0.4))
    assert regular["index"] < 1e-6
    rng = np.random.default_rng(1)
    t = np.cumsum(1000 * (1 + 0.3 * rng.uniform(-1, 1, 14)))
    irregular = irregularity(t, 12 + 0.1 * rng.normal(size=14), 0.4 * (1 + 0.3 * rng.uniform(-1, 1, 14)))
    assert irregular["index"] > IRREGULARITY_THRESHOLD
    assert math.isnan(irregularity(np.arange(3.0), np.arange(3.0), np.ones(3))["index"])
    # a nearly straight fiber: tiny κ_f with relative noise is not irregular tumbling
    straight = irregularity(1000.0 * n, 12 + 0.01 * n, 1e-3 * (1 + 0.3 * rng.uniform(-1, 1, 14)))
    assert straight["index"] < IRREGULARITY_THRESHOLD
    # a fast but regular approach to the plane (geometric in the flip number) is not irregular either
    fast = irregularity(1000.0 * n, 15.0 - 1.5 * 0.6**n, np.full(14, 0.01))
    assert fast["index"] < IRREGULARITY_THRESHOLD


# τ and κ_f of the period-4 orbit an `sd` run settles into at A = 0.05 from z0 = 9 (z_f ≈ 9.39)
_TAU4, _KAPPA4 = np.array([644.0, 418.0, 635.0, 669.0]), np.array([0.716, 0.418, 0.427, 0.433])


def test_a_periodic_orbit_is_regular_and_reports_its_period():
    rng = np.random.default_rng(3)
    n = np.arange(13)
    wobble = lambda: 1 + 1e-3 * rng.uniform(-1, 1, 13)  # noqa: E731
    t = np.concatenate([[0.0], np.cumsum(np.resize(_TAU4, 12) * wobble()[:12])])
    four = irregularity(t, 9.39 + 0.001 * n[:12], np.resize(_KAPPA4, 12) * wobble()[:12])
    assert four["period"] == 4 and four["index"] < IRREGULARITY_THRESHOLD
    two = irregularity(np.cumsum(np.resize([700.0, 450.0], 13)), np.full(12, 9.0), np.resize([0.7, 0.4], 12))
    assert two["period"] == 2 and two["index"] < 1e-9
    # the irregular attractor above it alternates too, but loosely: lag-2 differences are ~0.4 of random ones
    alt = np.resize([1.0, 0.72], 13) * (1 + 0.1 * rng.uniform(-1, 1, 13))
    loose = irregularity(np.cumsum(670.0 * alt), 10.37 + 0.1 * rng.normal(size=12), 0.6 * alt[:12])
    assert loose["period"] == 1 and loose["index"] > IRREGULARITY_THRESHOLD
    # three periods are needed: 8 flips of a period-4 pattern are not called periodic
    assert tumbling_period(np.resize(_TAU4, 8), np.resize(_KAPPA4, 8)) == 1
    assert tumbling_period(np.resize(_TAU4, 12), np.resize(_KAPPA4, 12)) == 4


def test_the_finder_calls_a_period_4_plane_regular_and_a_noisy_one_irregular():
    drift = lambda z: -0.03 * (z - 12.0)  # noqa: E731
    (p,) = accumulation_planes(10, 0.05, runner=SyntheticMap(drift, cycle=_TAU4 / _TAU4.mean())).stable
    assert p.period == 4 and p.irregularity < IRREGULARITY_THRESHOLD and p.mode in (1, 2)
    assert type(p).__name__ == "Plane" and p.to_dict()["period"] == 4
    (q,) = accumulation_planes(10, 0.05, runner=SyntheticMap(drift, cycle=_TAU4 / _TAU4.mean(), noise=0.3)).stable
    assert q.period == 1 and q.mode == 3


def test_a_periodic_planes_sides_are_their_last_periods_mean():
    """Over a period-4 orbit z_f takes four values; z_c averages the last period, not the phase a side ends in."""
    offsets = np.array([-0.033, -0.023, -0.031, 0.086])  # the sd orbit's z_f about its mean 9.389
    runner = SyntheticMap(lambda z: -0.3 * (z - 12.0), cycle=_TAU4 / _TAU4.mean(), z_cycle=offsets)
    (p,) = accumulation_planes(10, 0.05, runner=runner).stable
    assert p.period == 4
    assert p.z_c == pytest.approx(12.0 + offsets.mean(), abs=0.005)
    assert min(abs(p.z_c - 12.0 - offsets)) > 0.02  # not where any one flip of the orbit lies


def test_two_sides_drifting_the_same_way_are_not_converged_where_they_pass():
    """Both bracket ends above a weakly attracting plane (each start first climbs): their closeness is no verdict."""
    runner = SyntheticMap(lambda z: -0.01 * np.tanh((z - 12.0) / 0.3), transient=0.02, transient_flips=3)
    res = accumulation_planes(10, 0.05, runner=runner, map_range=(10.5, 13.5))
    (p,) = res.stable
    sides = [r for r in res.runs if r["purpose"] == "confirm"]
    assert all(r["z0"] > 12.0 for r in sides)  # the case: both sides come down from above
    assert abs(p.z_c - 12.0) < 0.1  # confirmation went on past where the sides first came close (12.30)
    assert not (p.converged and abs(p.z_c - 12.0) > p.error)


def test_bad_budget_and_level_are_parameter_errors():
    with pytest.raises(ParameterError, match="budget"):
        accumulation_planes(10, 0.2, budget="huge")
    with pytest.raises(ParameterError, match="hydrodynamics"):
        accumulation_planes(10, 0.2, hydrodynamics="lbm", runner=SyntheticMap(two_planes))


def test_estimate_thresholds_brackets():
    rows = [
        {"gamma": 10.0, "mode": 1, "stability": "stable"},
        {"gamma": 36.0, "mode": 1, "stability": "stable"},
        {"gamma": 42.0, "mode": 2, "stability": "stable"},
        {"gamma": 150.0, "mode": 2, "stability": "stable"},
        {"gamma": 260.0, "mode": 2, "stability": "stable"},
        {"gamma": 300.0, "mode": 3, "stability": "stable"},
        {"gamma": 999.0, "mode": None, "stability": "unstable"},
    ]
    thr = estimate_thresholds(rows)
    assert (thr["gamma0"]["lo"], thr["gamma0"]["hi"]) == (36.0, 42.0)
    assert (thr["gamma1"]["lo"], thr["gamma1"]["hi"]) == (260.0, 300.0)
    assert thr["gamma0"]["estimate"] == 39.0


# -- real physics, a few flips -----------------------------------------------


def test_real_drift_direction_stiff_vs_flexible():
    """At z = 12.5 a stiff N = 10 fiber drifts towards the wall, a flexible one away from it (model.md §5 modes)."""
    drifts = {}
    for A in (2.0, 0.2):
        res = execute_run(RunSpec(N=10, A=A, walls=True, z0=12.5, n_flips=4, t_max=8000.0))
        assert res.event == "flips" and len(res.z_f) == 4
        tau = np.diff(res.t_f)
        assert np.all((tau > 500) & (tau < 3000))
        drifts[A] = (res.z_f[-1] - res.z_f[1]) / 2
    assert drifts[2.0] < -0.03
    assert drifts[0.2] > 0.02


def test_continuation_resumes_the_same_trajectory():
    first = execute_run(RunSpec(N=5, A=1.0, walls=True, z0=10.0, n_flips=2, t_max=5000.0))
    assert first.alive
    spec = RunSpec(
        N=5, A=1.0, walls=True, z0=10.0, n_flips=1, t_max=5000.0, positions=first.positions, time=first.t_final
    )
    nxt = execute_run(spec)
    assert nxt.t_f[0] > first.t_f[-1]
    assert abs(nxt.z_f[0] - first.z_f[-1]) < 0.05
    assert 0.5 < (nxt.t_f[0] - first.t_f[-1]) / (first.t_f[1] - first.t_f[0]) < 1.5


# -- the zc command ----------------------------------------------------------


def test_zc_json_schema(capsys):
    assert main(["zc", "--N", "5", "--A", "2", "--budget", "quick", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"N", "A", "walls", "hydrodynamics", "status", "message", "planes", "runs", "map_points", "tumbling"} <= set(
        out
    )
    assert out["N"] == 5 and out["A"] == 2.0 and out["walls"] is True and out["budget"] == "quick"
    assert out["status"] in ("ok", "out", "none")
    for p in out["planes"]:
        assert {"z_c", "error", "stability", "mode", "gamma", "runs"} <= set(p)
        assert p["stability"] in ("stable", "unstable")
        assert p["mode"] in (None, 1, 2, 3)
        assert all(isinstance(i, int) for i in p["runs"])
    ids = {r["id"] for r in out["runs"]}
    assert all(i in ids for p in out["planes"] for i in p["runs"])
    for r in out["runs"]:
        assert {"z0", "purpose", "n_flips", "event", "z_last", "drift", "sim_time"} <= set(r)
        assert r["event"] in ("flips", "t_max", "wall_contact", "out", "error")
    for _z, f, j in out["tumbling"]:
        assert f > 0 and j > 0 and 0.3 < f / j < 3  # tumbling close to Jeffery's rate


def test_zc_bad_input_exit_2(capsys):
    assert main(["zc", "--N", "1", "--A", "0.2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "N" in err


# -- table layout ------------------------------------------------------------


def _toy_frame():
    cols = ["N", "A", "walls", "z_c", "error", "stability", "mode", "gamma", "status"]
    rows = [
        (10, 0.05, 1, 22.0, 0.05, "stable", 2, 60, "ok"),
        (10, 0.05, 1, 15.0, 0.5, "unstable", None, 200, "ok"),
        (10, 0.05, 1, 10.3, 0.1, "stable", 3, 294, "ok"),
        (10, 2.0, 1, 6.5, 0.1, "stable", 2, 9.3, "ok"),
        (10, 2.0, 0, None, None, "", None, None, "out"),
        (10, 0.05, 0, 21.8, 0.1, "stable", 2, 64, "ok"),
    ]
    df = pd.DataFrame([dict(zip(cols, r, strict=True), hydrodynamics="fts") for r in rows])[RESULT_COLUMNS]
    df["mode"] = pd.to_numeric(df["mode"]).astype("Int64")
    return df


def test_paper_layout_and_cells():
    df = _toy_frame()
    t1 = paper_layout(df, walls=True)
    assert list(t1.columns) == ["0.05", "2"] and list(t1.index) == [10]
    assert t1.loc[10, "0.05"] == "22.00 ± 0.05 (2), 10.3 ± 0.1 (3)"
    assert format_value(7.81101, 0.00004) == "7.811 ± 0.001" and format_value(13.64, 0.0094) == "13.64 ± 0.01"
    t2 = paper_layout(df, walls=False)
    assert t2.loc[10, "2"] == "out"
    assert format_cell(df.iloc[0:0]) == ""


def test_assign_modes_uses_no_wall_partner():
    df = assign_modes(_toy_frame())
    wall = df[df["walls"] == 1].set_index("z_c")
    assert wall.loc[22.0, "mode"] == 2  # matching no-wall plane at 21.8
    assert wall.loc[10.3, "mode"] == 3  # irregular stays mode 3
    assert wall.loc[6.5, "mode"] == 1  # no-wall fibers leave: wall-induced


def test_compare_with_paper_relative_errors():
    cmp = compare_with_paper(_toy_frame())
    assert len(cmp) == 10  # nine A values, two planes at A = 0.05
    row = cmp[(cmp["A"] == 0.05) & (cmp["paper"] == 22.2)].iloc[0]
    assert row["ours"] == 22.0 and row["rel_error"] == pytest.approx(-0.2 / 22.2)
    assert bool(row["within"])  # 0.9 % < 3 %
    low = cmp[(cmp["A"] == 0.05) & (cmp["paper"] == 10.1)].iloc[0]
    assert low["ours"] == 10.3
    one = _toy_frame()
    one = one[~((one["z_c"] == 10.3) & (one["walls"] == 1))]
    low = compare_with_paper(one).query("paper == 10.1").iloc[0]  # our one plane is not used twice
    assert math.isnan(low["ours"]) and low["status"] == "no matching plane"
    assert cmp[cmp["A"] == 0.2].iloc[0]["status"] == "not computed"


# -- the shipped data --------------------------------------------------------


def test_shipped_planes_table():
    from fibersim.planes.shipped import load_planes

    df = load_planes()
    assert list(df.columns) == COLUMNS
    # every row says what it was computed with (a table is never a mix of settings)
    assert df["fibersim_version"].notna().all() and df["budget"].notna().all()
    assert (df[["h", "k", "l0", "rtol", "atol"]].to_numpy() == [50.0, 80.0, 1.01, 1e-6, 1e-6]).all()
    assert set(df["status"]) <= {"ok", "out", "none"}
    assert set(df["walls"]) <= {0, 1}
    ok = df[df["status"] == "ok"]
    assert ok["z_c"].between(0, 25).all() and (ok["error"] >= 0).all()
    assert set(ok["stability"]) <= {"stable", "unstable"}
    g = (25.0 - ok["z_c"]) / ok["A"]
    assert np.allclose(g, ok["gamma"], atol=0.01)
    n10 = df[(df["N"] == 10) & (df["walls"] == 1)]
    assert len(n10) >= 1


def _close_band(z):
    """Stable planes at 9.4 and 10.4 with separatrices at 9.9 and 11.0 between map points 3 d apart, and 22."""
    return -0.03 * np.tanh((z - 9.4) * (z - 9.9) * (z - 10.4) * (z - 11.0) * (z - 22.0) / 10.0)


def test_a_narrowed_map_range_resolves_planes_the_full_map_steps_over():
    full = accumulation_planes(10, 0.05, budget="standard", runner=SyntheticMap(_close_band))
    assert [round(p.z_c) for p in full.stable] == [22] and full.map_range is None
    res = accumulation_planes(10, 0.05, budget="standard", runner=SyntheticMap(_close_band), map_range=(8.5, 12.0))
    assert res.map_range == (8.5, 12.0)
    assert [p.z_c for p in res.stable] == [pytest.approx(9.4, abs=0.1), pytest.approx(10.4, abs=0.1)]
    assert [p.stability for p in res.planes] == ["stable", "unstable", "stable", "unstable"]
    starts = [r["z0"] for r in res.runs if r["purpose"] in ("map", "refine")]
    assert min(starts) == 8.5 and max(starts) == 12.0
    assert not any(p.note for p in res.planes)  # a band below h/2 says nothing about the centreline
    back = type(res).from_dict(json.loads(json.dumps(res.to_dict())))
    assert back.map_range == (8.5, 12.0)


@pytest.mark.parametrize("bad", [(12.0, 8.0), (2.0, 8.0), (8.0, 30.0), (8.0,)])
def test_map_range_outside_the_full_range_is_a_parameter_error(bad):
    with pytest.raises(ParameterError, match="map_range"):
        accumulation_planes(10, 0.2, budget="quick", runner=SyntheticMap(two_planes), map_range=bad)


def test_zc_bad_map_range_exit_2(capsys):
    assert main(["zc", "--N", "10", "--A", "0.2", "--map-range", "12", "8", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "map_range" in err and "≤ lo < hi ≤" in err


def _steep_band(z):
    """Stable planes at 9.4 and 10.4, separatrices at 9.9 and 11.0 (and 22), the drift ±0.03 between them."""
    return -0.03 * np.tanh(2.0 * (z - 9.4) * (z - 9.9) * (z - 10.4) * (z - 11.0) * (z - 22.0))


def test_longer_map_runs_see_past_a_start_transient_that_hides_close_planes():
    runner = SyntheticMap(_steep_band, transient=0.04)  # each fresh start first climbs, as a straight fiber does
    short = accumulation_planes(10, 0.05, budget="standard", runner=runner, map_range=(8.5, 12.0))
    assert short.planes == []  # 6-flip maps measure mostly the transient: the drift looks positive throughout
    long = get_budget("standard").with_map_flips(24)
    assert long.map_flips == 24 and long.name == "standard, map_flips 24" and long.n_grid == 7
    res = accumulation_planes(10, 0.05, budget=long, runner=runner, map_range=(8.5, 12.0))
    assert [p.stability for p in res.planes] == ["stable", "unstable", "stable", "unstable"]
    assert [p.z_c for p in res.stable] == [pytest.approx(9.4, abs=0.05), pytest.approx(10.4, abs=0.05)]
    assert res.to_dict()["budget_fields"]["map_flips"] == 24


@pytest.mark.parametrize("bad", [1, 0, 1001, 2.5])
def test_map_flips_out_of_range_is_a_parameter_error(bad):
    with pytest.raises(ParameterError, match="map_flips"):
        get_budget("standard").with_map_flips(bad)


def test_zc_map_flips_reaches_the_finder_and_a_bad_one_exits_2(capsys, monkeypatch):
    import fibersim.planes.finder as planes

    seen = {}

    def fake(N, A, budget, **kw):
        seen["budget"] = budget
        return accumulation_planes(N, A, budget=budget, runner=SyntheticMap(two_planes), **kw)

    monkeypatch.setattr(planes, "accumulation_planes", fake)
    assert main(["zc", "--N", "10", "--A", "0.2", "--budget", "quick", "--map-flips", "9", "--quiet"]) == 0
    assert seen["budget"].map_flips == 9 and seen["budget"].name == "quick, map_flips 9"
    capsys.readouterr()
    assert main(["zc", "--N", "10", "--A", "0.2", "--map-flips", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "map_flips" in err and "2 … 1000" in err
    with pytest.raises(SystemExit) as exc:  # argparse's own exit, still one line and status 2
        main(["zc", "--N", "10", "--A", "0.2", "--map-flips", "many", "--quiet"])
    assert exc.value.code == 2 and "map_flips = 'many' is not an integer" in capsys.readouterr().err


def test_an_irregular_planes_sides_are_long_window_means():
    """On an irregular attractor z_f wanders slowly (the sd lower A = 0.05 plane: s.d. 0.18, lag-1 correlation
    0.9); two sides' last flips are two samples of it, the means of their last rounds a much better estimate."""
    errors = []
    for seed in range(30):
        runner = SyntheticMap(lambda z: -0.1 * (z - 10.4), noise=0.3, z_noise=0.18, z_corr=0.9, seed=seed)
        (p,) = accumulation_planes(10, 0.05, runner=runner, map_range=(8.5, 12.0)).stable
        assert p.mode == 3
        errors.append(p.z_c - 10.4)
    rms = float(np.sqrt(np.mean(np.square(errors))))
    assert rms < 0.09, rms  # the last flips alone: ≈ 0.13 (two samples of the attractor)


def _attractor_by_its_separatrix(z: float) -> float:
    """Drift per flip of a period-4-like plane at 9.45, a separatrix at 10.2 and an attractor at 10.4."""
    return -0.02 * (z - 9.45) * (z - 10.2) * (z - 10.4)


def test_an_irregular_plane_next_to_its_separatrix_is_not_cancelled_as_a_blip():
    """At sd's lower A = 0.05 cell the irregular plane (10.4) lies 0.2 above its separatrix, closer than the
    map's min_bracket (0.3): between irregular runs such a pair is confirmed, not cancelled as a blip; between
    regular runs it still cancels (the map cannot tell the two apart there, and noise blips are the commoner)."""
    irregular = accumulation_planes(
        10, 0.05, runner=SyntheticMap(_attractor_by_its_separatrix, noise=0.3), map_range=(8.5, 12.0)
    )
    stable = [p for p in irregular.stable if abs(p.z_c - 10.4) < 0.1]
    unstable = [p for p in irregular.planes if p.stability == "unstable" and abs(p.z_c - 10.2) < 0.1]
    assert len(stable) == 1 and stable[0].mode == 3 and stable[0].rescued
    assert len(unstable) == 1 and unstable[0].rescued
    assert any(abs(p.z_c - 9.45) < 0.1 and not p.rescued for p in irregular.stable)
    regular = accumulation_planes(10, 0.05, runner=SyntheticMap(_attractor_by_its_separatrix), map_range=(8.5, 12.0))
    assert [round(p.z_c, 1) for p in regular.planes] == [9.4]


def test_a_blip_next_to_a_plane_stays_cancelled_on_an_irregular_map():
    """One plane (9.45) and a noisy irregular map: the close pairs a blip makes next to it are confirmed, reach
    that plane and are dropped; no rescued plane comes out within min_bracket of another stable plane."""
    min_bracket, rescued = BUDGETS["standard"].min_bracket, 0
    for seed in range(20):
        runner = SyntheticMap(lambda z: -0.03 * (z - 9.45), noise=0.3, z_noise=0.05, z_corr=0.5, seed=seed)
        stable = accumulation_planes(10, 0.05, runner=runner, map_range=(8.5, 12.0)).stable
        for p in (p for p in stable if p.rescued):
            rescued += 1
            assert all(abs(q.z_c - p.z_c) >= min_bracket for q in stable if q is not p), (seed, p.z_c)
    assert rescued == 0  # every rescue here was a blip (4 of the 20 seeds make one next to the plane)


def test_the_full_budget_runs_an_irregular_planes_sides_to_the_end_of_its_rounds():
    """With a tighter tol the sides' means need more flips (their error falls as 1/√flips): under ``full``
    (tol 0.02) an irregular plane's sides run all 10 rounds, and its rms error over seeds falls below the
    standard budget's; stopping when two 40-flip means agree (the standard rule) gives ≈ 0.060 here."""
    from fibersim.planes.sides import irregular_window

    assert irregular_window(BUDGETS["standard"]) == 40 and irregular_window(BUDGETS["full"]) == 150
    assert irregular_window(BUDGETS["quick"]) == 40
    errors = []
    for seed in range(30):
        runner = SyntheticMap(lambda z: -0.1 * (z - 10.4), noise=0.3, z_noise=0.18, z_corr=0.9, seed=seed)
        result = accumulation_planes(10, 0.05, runner=runner, map_range=(8.5, 12.0), budget="full")
        (p,) = result.stable
        assert p.mode == 3
        sides = [r["n_flips"] for r in result.runs if r["purpose"] == "confirm"]
        assert min(sides) >= BUDGETS["full"].round_flips * BUDGETS["full"].max_rounds
        errors.append(p.z_c - 10.4)
    rms = float(np.sqrt(np.mean(np.square(errors))))
    assert rms < 0.052, rms  # 0.044; the standard budget gives 0.075
