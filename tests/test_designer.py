"""The fiber-sorting designer: SI ↔ reduced mapping, table look-up and interpolation, cache, migration, CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fibersim.cli import main as cli_main
from fibersim.designer import PRESET_CHANNELS, PRESETS, Channel, DesignError, Fiber, design, lookup, migration
from fibersim.designer.core import warnings_for
from fibersim.designer.units import L0, length_of_beads, reduce, to_physical
from fibersim.planes.runs import SyntheticMap
from fibersim.planes.shipped import load_planes

ROOT = Path(__file__).resolve().parents[1]
D, ETA, H = 10e-6, 1.41, 500e-6  # a 10 µm fiber in glycerol, 500 µm channel: h = 50


def fiber_for(N: int, A: float, v: float = 0.3, name: str = "f", **kw) -> Fiber:
    """The fiber that maps to (N, A) at speed v in the (H, ETA) channel."""
    L, EI, _ = to_physical(N, A, H / D, D, v, ETA)
    return Fiber(name, L, D, bending_rigidity=EI, **kw)


CHANNEL = Channel(H, max_speed=0.3, viscosity=ETA, density=1261.0)


def table_z(N: int, A: float, walls: bool = True) -> list[float]:
    df = load_planes()
    rows = df[(df.N == N) & np.isclose(df.A, A) & (df.walls == int(walls)) & (df.stability == "stable")]
    return sorted(rows.z_c.tolist())


# -- the mapping ---------------------------------------------------------------


@pytest.mark.parametrize("N, A", [(5, 0.025), (10, 0.5), (20, 2.0), (37, 13.7)])
def test_mapping_round_trip(N, A):
    f = fiber_for(N, A)
    r = reduce(f, CHANNEL)
    assert (r.N, r.h) == (N, pytest.approx(50.0))
    assert r.A == pytest.approx(A, rel=1e-12)
    L, EI, width = to_physical(r.N, r.A, r.h, D, CHANNEL.v_max, ETA)
    assert (L, EI, width) == (pytest.approx(f.length), pytest.approx(f.EI), pytest.approx(H))


def test_A_scales_as_EI_over_eta_v_d3():
    f = Fiber("f", 100e-6, D, bending_rigidity=1e-15)
    a = reduce(f, CHANNEL).A
    assert a == pytest.approx(1e-15 / (math.pi * ETA * CHANNEL.v_max * D**3))
    assert reduce(f, Channel(H, max_speed=0.6, viscosity=ETA)).A == pytest.approx(a / 2)
    assert reduce(f, Channel(H, max_speed=0.3, viscosity=2 * ETA)).A == pytest.approx(a / 2)
    thick = Fiber("g", 200e-6, 2 * D, bending_rigidity=1e-15)
    assert reduce(thick, Channel(2 * H, max_speed=0.3, viscosity=ETA)).A == pytest.approx(a / 8)
    # from Young's modulus: EI = E π d⁴ / 64, so at fixed E, A grows as d
    e1 = Fiber("e", 100e-6, D, youngs_modulus=1e6)
    assert e1.EI == pytest.approx(1e6 * math.pi * D**4 / 64)
    e2 = Fiber("e", 200e-6, 2 * D, youngs_modulus=1e6)
    assert reduce(e2, Channel(2 * H, max_speed=0.3, viscosity=ETA)).A == pytest.approx(2 * reduce(e1, CHANNEL).A)


def test_mean_speed_is_two_thirds_of_max():
    assert Channel(H, mean_speed=0.2).max_speed == pytest.approx(0.3)


def test_N_from_the_length_and_the_rounding_note():
    for N in (3, 10, 37):
        assert reduce(Fiber("f", length_of_beads(N, L0) * D, D, bending_rigidity=1e-15), CHANNEL).N == N
    # 10 % longer than 10 beads: still rounds to 11, and the note says by how much
    f = Fiber("f", 1.1 * length_of_beads(10) * D, D, bending_rigidity=1e-15)
    r = reduce(f, CHANNEL)
    assert r.N == 11
    ok = Fiber("g", length_of_beads(10) * D, D, bending_rigidity=1e-15)
    assert not any("beads model" in w for w in warnings_for(ok, CHANNEL, reduce(ok, CHANNEL), "fts"))
    f = Fiber("f", 5.5 * D, D, bending_rigidity=1e-15)  # N = 5.46 → 5 beads: the model fiber is 8 % shorter
    assert any("N = 5 beads" in w and "-8.4 %" in w for w in warnings_for(f, CHANNEL, reduce(f, CHANNEL), "fts"))


def test_reynolds_number_and_its_warning():
    assert CHANNEL.reynolds == pytest.approx(1261 * 0.3 * H / ETA)
    fast = Channel(H, max_speed=5.0, viscosity=1e-3)
    f = Fiber("f", length_of_beads(10) * D, D, bending_rigidity=1e-12)
    r = reduce(f, fast)
    assert r.reynolds == pytest.approx(1000 * 5.0 * H / 1e-3)
    assert any("Reynolds" in w for w in warnings_for(f, fast, r, "fts"))
    assert not any("Reynolds" in w for w in warnings_for(f, CHANNEL, reduce(f, CHANNEL), "fts"))


def test_brownian_warning_for_actin_not_for_pdms():
    water = Channel(10e-6, max_speed=1e-3, viscosity=1e-3)
    actin = PRESETS["actin"]
    assert any("Brownian" in w for w in warnings_for(actin, water, reduce(actin, water), "fts"))
    pdms = PRESETS["pdms-10um"]
    glyc = PRESET_CHANNELS["glycerol-500um"]
    assert not any("Brownian" in w for w in warnings_for(pdms, glyc, reduce(pdms, glyc), "fts"))


def test_presets_name_their_sources():
    assert 2 <= len(PRESETS) <= 3
    for f in list(PRESETS.values()) + list(PRESET_CHANNELS.values()):
        assert len(f.source) > 30


# -- bad input ----------------------------------------------------------------


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: Fiber("f", -1e-4, D, bending_rigidity=1e-15), ["length", "> 0"]),
        (lambda: Fiber("f", 1e-4, float("nan"), bending_rigidity=1e-15), ["diameter", "not finite"]),
        (lambda: Fiber("f", 100.0, D, bending_rigidity=1e-15), ["length = 100 m", "1e-09 … 0.01 m"]),
        (lambda: Fiber("f", 1e-4, D, bending_rigidity=0.0), ["bending_rigidity", "> 0"]),
        (lambda: Fiber("f", 1e-4, D), ["exactly one of bending_rigidity"]),
        (lambda: Fiber("f", 1e-4, D, bending_rigidity=1e-15, youngs_modulus=1e6), ["exactly one"]),
        (lambda: Fiber("f", 1e-4, D, bending_rigidity=1e-15, length_spread=2e-4), ["length_spread"]),
        (lambda: Fiber("", 1e-4, D, bending_rigidity=1e-15), ["name"]),
        (lambda: Channel(0.0, max_speed=0.3), ["width", "> 0"]),
        (lambda: Channel(H, max_speed=0.3, mean_speed=0.2), ["exactly one of max_speed"]),
        (lambda: Channel(H, max_speed=float("inf")), ["max_speed", "not finite"]),
        (lambda: Channel(H, max_speed=0.3, viscosity=-1.0), ["viscosity", "> 0"]),
        (
            lambda: reduce(Fiber("f", 5e-3, 1e-3, bending_rigidity=1e-15), Channel(5e-4, max_speed=0.3)),
            ["not narrower than the channel"],
        ),
        (lambda: reduce(Fiber("f", 1e-4, 5e-5, bending_rigidity=1e-15), CHANNEL), ["h = H/d = 10", "15"]),
        (lambda: reduce(Fiber("f", 2.2 * D, D, bending_rigidity=1e-15), CHANNEL), ["N = 2", "3 ≤ N ≤ 200"]),
        (
            lambda: reduce(Fiber("f", 4e-4, D, bending_rigidity=1e-15), Channel(3e-4, max_speed=0.3)),
            ["N = 40", "does not fit"],
        ),
        (lambda: reduce(Fiber("f", 1e-4, D, bending_rigidity=1e-22), CHANNEL), ["A = ", "0.001 ≤ A"]),
        (lambda: design(fiber_for(10, 0.5), CHANNEL, inlet=(0.0, 0.5)), ["inlet", "0 < lo ≤ hi ≤ 0.5"]),
        (lambda: design(fiber_for(10, 0.5), CHANNEL, fraction=1.5), ["fraction", "≤ 1"]),
        (lambda: design(fiber_for(10, 0.5), CHANNEL, tolerance=0.0), ["tolerance"]),
        (lambda: design(fiber_for(10, 0.5), CHANNEL, n_inlets=0), ["n_inlets", "1 … 200"]),
        (lambda: design(fiber_for(10, 0.5), CHANNEL, t_end=float("nan")), ["t_end"]),
        (lambda: design(fiber_for(10, 0.5), CHANNEL, hydro="stokes"), ["hydro", "fts"]),
        (lambda: design(fiber_for(10, 0.5), CHANNEL, split_height=1.0), ["split_height", "H/2"]),
        (lambda: design([fiber_for(10, 0.5), fiber_for(20, 0.5)], CHANNEL), ["names must differ"]),
    ],
)
def test_bad_input_names_the_quantity_and_range(make, words):
    with pytest.raises(DesignError) as info:
        make()
    assert isinstance(info.value, ValueError)
    for w in words:
        assert w in str(info.value)


# -- planes ----------------------------------------------------------------------


def test_interpolated_plane_equals_the_table_at_the_cells():
    for N in (5, 10, 20):
        cells = lookup.table_cells(N, True, "fts")
        As = sorted(cells)
        for i, a in enumerate(As):
            planes, source, _ = lookup.table_planes(N, a, 50.0, True, "fts")
            assert source == "table" and [p["z_c"] for p in planes] == table_z(N, a)
            for side, nb in ((1 + 1e-5, i + 1), (1 - 1e-5, i - 1)):  # just inside the interval: continuous
                if not 0 <= nb < len(As):
                    continue
                got = lookup.table_planes(N, a * side, 50.0, True, "fts")
                if got is None:  # a mode change or another number of planes: no interpolation there
                    assert lookup.signature(cells[a]) != lookup.signature(cells[As[nb]])
                    continue
                assert got[1] == "interpolated"
                assert [p["z_c"] for p in got[0]] == pytest.approx(table_z(N, a), abs=1e-3)


def test_no_interpolation_across_a_mode_change():
    # N = 10 with walls: A = 0.25 is mode 2, A = 0.3 mode 1
    assert lookup.table_planes(10, 0.27, 50.0, True, "fts") is None
    assert lookup.table_planes(10, 0.27, 50.0, True, "fts") is None
    assert lookup.table_planes(10, 0.22, 50.0, True, "fts")[1] == "interpolated"
    assert lookup.table_planes(10, 0.22, 49.0, True, "fts") is None  # another h: not the tables'
    assert lookup.table_planes(10, 5.0, 50.0, True, "fts") is None  # beyond the computed A


def test_measured_interpolation_error_is_reported():
    data = json.loads((ROOT / "docs" / "data" / "designer_interpolation_error.json").read_text())
    assert lookup.INTERPOLATION_ERROR[(10, True)] == pytest.approx(data["held_out"]["max_abs_error"])
    for v in data["leave_one_out"].values():
        if v["max_abs_error"] is not None and (v["N"], v["walls"]) != (10, True):
            assert lookup.INTERPOLATION_ERROR[(v["N"], v["walls"])] == pytest.approx(v["max_abs_error"])
    err = lookup.interpolation_error(10, True)
    planes, _, _ = lookup.table_planes(10, 0.22, 50.0, True, "fts")
    assert planes[0]["interpolation_error"] == err > 0
    f = fiber_for(10, 0.22)
    pl = design(f, CHANNEL, migrate=False).populations[0].planes[0]
    assert pl.source == "interpolated" and pl.error == pytest.approx(math.hypot(planes[0]["error"], err))


def test_designer_gives_the_shipped_z_c_for_two_table_covered_populations(tmp_path):
    short, long_ = fiber_for(10, 0.5, name="short"), fiber_for(20, 0.5, name="long")
    d = design([short, long_], CHANNEL, migrate=False, cache_dir=tmp_path)
    p, q = d.populations
    assert (p.N, q.N) == (10, 20) and p.A == pytest.approx(0.5) and p.h == pytest.approx(50)
    assert [pl.z_c for pl in p.planes] == pytest.approx(table_z(10, 0.5))
    assert [pl.z_c for pl in q.planes] == pytest.approx(table_z(20, 0.5))
    assert all(pl.source == "table" for pl in p.planes + q.planes)
    assert p.planes[0].z_c_um == pytest.approx(p.planes[0].z_c * D * 1e6)
    assert p.planes[0].fraction_of_H == pytest.approx(p.planes[0].z_c / 50)
    (s,) = d.separations
    assert s.gap_um == pytest.approx(abs(table_z(20, 0.5)[0] - table_z(10, 0.5)[0]) * 10, rel=1e-6)
    assert s.separable and s.purity > 0.99 and table_z(10, 0.5)[0] * 10 < s.split_height_um < table_z(20, 0.5)[0] * 10
    assert "separate" in d.verdict and not list(tmp_path.iterdir())  # no finder ran, nothing cached


def test_the_same_population_twice_does_not_separate(tmp_path):
    d = design([fiber_for(10, 0.5, name="a"), fiber_for(10, 0.5, name="b")], CHANNEL, migrate=False)
    (s,) = d.separations
    assert s.gap_um == 0 and not s.separable and s.purity == pytest.approx(0.5, abs=0.01)
    assert "do not separate" in d.verdict


def test_planes_move_to_the_wall_as_the_fiber_stiffens():
    # N = 10 with walls, one stable plane for 0.025 ≤ A ≤ 3: z_c falls as A grows (slower flow, same fiber)
    f = fiber_for(10, 0.5)
    zs = [design(f, Channel(H, max_speed=v, viscosity=ETA), migrate=False).populations[0].planes[0].z_c
          for v in (3.0, 1.0, 0.5, 0.3, 0.15, 0.075)]  # fmt: skip
    assert all(a > b for a, b in zip(zs, zs[1:], strict=False))


def test_finder_result_is_cached(tmp_path, monkeypatch):
    synthetic = SyntheticMap(lambda z: 0.05 * (12.0 - z), tau=100.0)
    monkeypatch.setattr(lookup, "execute_run", synthetic)
    f = fiber_for(7, 0.3)  # N = 7: not in the tables
    d1 = design(f, CHANNEL, migrate=False, budget="quick", cache_dir=tmp_path)
    assert synthetic.calls > 0 and d1.populations[0].planes[0].source == "finder"
    assert d1.populations[0].planes[0].z_c == pytest.approx(12.0, abs=2.0)

    def refuse(spec):
        raise AssertionError("the finder ran again")

    monkeypatch.setattr(lookup, "execute_run", refuse)
    d2 = design(f, CHANNEL, migrate=False, budget="quick", cache_dir=tmp_path)
    assert d2.populations[0].planes[0].z_c == d1.populations[0].planes[0].z_c
    monkeypatch.setenv(lookup.CACHE_ENV, str(tmp_path))
    assert lookup.cache_dir() == tmp_path
    d3 = design(f, CHANNEL, migrate=False, budget="quick")
    assert d3.populations[0].planes[0].z_c == d1.populations[0].planes[0].z_c


# -- migration -------------------------------------------------------------------


def test_arrival_and_quantile():
    t = np.arange(6.0)
    z = np.array([1.0, 3.0, 4.9, 5.2, 4.95, 5.05])
    assert migration.arrival(t, z, [5.0], 0.1) == (4.0, 0)
    assert migration.arrival(t, z, [5.0, 20.0], 0.5) == (2.0, 0)
    assert migration.arrival(t, np.array([1, 2, 3, 4, 5, 9.0]), [5.0], 0.1) == (None, None)
    assert migration.quantile_arrival([1.0, 3.0, None, 2.0], 0.75) == 3.0
    assert migration.quantile_arrival([1.0, None, None, 2.0], 0.75) is None


def test_migration_estimate_with_short_runs(tmp_path):
    f = fiber_for(10, 0.5)
    zc = table_z(10, 0.5)[0]
    t0 = D / CHANNEL.v_max
    # one start on the plane arrives at once, one near the wall does not get there in 300 t0;
    # the two starts are the midpoints of the inlet range's halves: 0.06 H and z_c
    inlet = (0.06 - (zc / 50 - 0.06) / 2, zc / 50 + (zc / 50 - 0.06) / 2)
    d = design(f, CHANNEL, inlet=inlet, n_inlets=2, t_end=300 * t0, fraction=0.5, cache_dir=tmp_path)
    assert d.populations[0].migration.inlets_um == pytest.approx([0.06 * 500, zc * 10])
    m = d.populations[0].migration
    assert m.z_um.shape == (2, migration.KEPT_SAMPLES) and m.t_s[-1] == pytest.approx(300 * t0)
    assert m.arrivals_s[1] == 0.0 and m.arrivals_s[0] is None
    assert m.arrival_time_s == 0.0 and m.arrival_length_mm == 0.0 and m.arrived_fraction == 0.5
    assert np.nanmax(m.x_mm[0]) > 0  # the fiber is carried downstream
    d2 = design(f, CHANNEL, inlet=inlet, n_inlets=2, t_end=300 * t0, fraction=1.0, cache_dir=tmp_path)
    assert d2.populations[0].migration.arrival_time_s is None  # not reached: said, not guessed
    assert np.array_equal(d2.populations[0].migration.z_um, m.z_um, equal_nan=True)  # the runs came from the cache
    out = d.to_dict()
    json.dumps(out)
    assert out["populations"][0]["migration"]["arrival_length_mm"] == 0.0
    df = d.to_dataframe()
    assert list(df["z_c"]) == pytest.approx([zc])


# -- command line ----------------------------------------------------------------


def test_cli_json_shape(capsys, tmp_path):
    a, b = fiber_for(10, 0.5, name="short"), fiber_for(20, 0.5, name="long")
    argv = ["design", "--channel", str(H), "0.3", str(ETA), "--no-migration", "--json", "--cache-dir", str(tmp_path)]
    for f in (a, b):
        argv += ["--fiber", f.name, repr(f.length), repr(f.diameter), repr(f.EI)]
    assert cli_main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert [p["name"] for p in out["populations"]] == ["short", "long"]
    for p, N in zip(out["populations"], (10, 20), strict=True):
        assert p["N"] == N and p["A"] == pytest.approx(0.5) and p["h"] == pytest.approx(50)
        assert {"z_c", "z_c_um", "error", "mode"} <= set(p["planes"][0])
        assert [pl["z_c"] for pl in p["planes"]] == pytest.approx(table_z(N, 0.5), abs=1e-5)
        assert p["migration"] is None
    assert out["separations"][0]["separable"] and isinstance(out["verdict"], str)


def test_cli_presets_and_table(capsys, tmp_path):
    argv = ["design", "--fiber", "pdms-10um", "--fiber", "pdms-10um", "202e-6", "--channel", "glycerol-500um",
            "--no-migration", "--cache-dir", str(tmp_path)]  # fmt: skip
    assert cli_main(argv) == 0
    text = capsys.readouterr().out
    assert "pdms-10um-202um" in text and "interpolated" in text and "separate" in text


@pytest.mark.parametrize(
    "args, words",
    [
        (["--fiber", "a", "100", "1e-5", "1e-15"], ["length = 100 m"]),
        (["--fiber", "a", "1e-4", "1e-5", "E=-3"], ["youngs_modulus", "> 0"]),
        (["--fiber", "a", "1e-4", "x", "1e-15"], ["diameter", "not a number"]),
        (["--fiber", "a", "1e-4"], ["expected NAME L d EI"]),
        (["--fiber", "pdms-10um", "4e-4", "--channel", "3e-4", "0.3", "1.41"], ["does not fit"]),
        (["--fiber", "pdms-10um", "--channel", "1e-4", "0.3", "1.41"], ["h = H/d = 10", "15"]),
        (["--fiber", "pdms-10um", "--channel", "nochannel"], ["not a preset"]),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(capsys, args, words):
    assert cli_main(["design", *args, "--no-migration"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error:")
    for w in words:
        assert w in err
