"""The Panel app without a browser: the Explorer's behaviour, its streams, errors, cleanup and cost per frame."""

from __future__ import annotations

import io
import re
import sys
import threading
import time
import weakref
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("panel")
pytest.importorskip("holoviews")

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bokeh.document import Document  # noqa: E402
from panel.io.state import set_curdoc  # noqa: E402

import fibersim as fs  # noqa: E402
from app import tables  # noqa: E402
from app.designer import Designer  # noqa: E402
from app.explorer import TRACE_LENGTH, Explorer  # noqa: E402
from app.presets import CUSTOM, PRESETS  # noqa: E402
from app.runner import HISTORY_LENGTH, Run, fmt, warm_up  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def _warm():
    warm_up()


@pytest.fixture
def explorer():
    ex = Explorer()
    yield ex
    ex.close()


def rendered(ex: Explorer) -> Document:
    """Render the explorer into a Document (as the server does), so that stream events reach Bokeh models."""
    doc = Document()
    doc.add_root(ex.panel().get_root(doc))
    ex.use_document(doc)
    return doc


class FakeSession:
    """Just enough of a Bokeh SessionContext for Panel to treat a Document as served."""

    id = "test-session"
    session = None
    server_context = None

    class request:
        arguments: dict = {}
        cookies: dict = {}
        headers: dict = {}


def beads_drawn(ex: Explorer, slot: int = 0) -> int:
    return len(ex._shape[slot].data["x"])


def test_builds_and_renders(explorer):
    doc = rendered(explorer)
    assert len(doc.models) > 100
    assert beads_drawn(explorer) == 10
    assert explorer.message == ""
    values = explorer.readout_values()
    assert values["beads"] == 10 and values["flips"] == 0 and values["t"] == 0.0
    assert values["system"] == "walls"


def test_changing_N_changes_the_shape(explorer):
    rendered(explorer)
    x10 = explorer._shape[0].data["x"].copy()
    explorer.N = 14
    assert beads_drawn(explorer) == 14
    assert explorer._runs[0].model.N == 14
    assert not np.array_equal(x10, explorer._shape[0].data["x"][:10])
    explorer.N = 3
    assert beads_drawn(explorer) == 3
    assert '<span class="fs-beads">3</span>' in explorer._readout.object


def test_step_advances_time(explorer):
    explorer.playing = True
    for _ in range(5):
        explorer.advance_frame()
    assert explorer.time > 0
    z = explorer._shape[0].data["z"]
    assert np.all(np.isfinite(z))
    explorer.advance_frame(full=True)
    assert len(explorer._zm[0].data["t"]) > 0
    assert explorer._zm[0].data["t"][-1] <= explorer.time + 1e-9


def test_worker_thread_and_tick(explorer):
    """The threaded path: the tick asks the worker for frames and draws them, off the calling thread."""
    rendered(explorer)
    explorer.request_step()
    deadline = time.time() + 20
    while explorer.time == 0.0 and time.time() < deadline:
        explorer._tick()
        time.sleep(0.02)
    assert explorer.time > 0
    assert explorer._worker is not None and explorer._worker.is_alive()
    assert explorer._worker is not threading.current_thread()
    explorer.close()
    assert not explorer.active


def test_bad_z0_gives_an_alert_not_an_exception(explorer):
    rendered(explorer)
    explorer.z0 = 0.2  # a bead in the wall
    assert explorer._alert.visible and explorer._alert.alert_type == "danger"
    assert "z0" in explorer.message
    assert explorer.runs == [] and beads_drawn(explorer) == 0
    explorer.start()  # nothing to play: no error, stays paused
    assert not explorer.playing
    explorer.advance_frame()
    assert "nan" not in explorer._readout.object.lower()
    explorer.z0 = 10.0
    assert not explorer._alert.visible and len(explorer.runs) == 1 and beads_drawn(explorer) == 10


@pytest.mark.parametrize("value", [float("nan"), -40.0, 1e9])
def test_other_bad_input(explorer, value):
    explorer.z0 = value
    assert explorer._alert.visible and "z0" in explorer.message


def test_wall_contact_is_a_clear_message(explorer):
    """Nothing keeps beads off the wall at the RPY levels: N = 10 from z0 = 3 touches it in its first flip."""
    rendered(explorer)
    explorer.param.update(N=10, A=1.0, z0=3.0, hydrodynamics="fts", tilt=0.0, speed=20000.0)
    explorer.playing = True
    for _ in range(400):
        explorer.advance_frame()
        if explorer._runs[0].done:
            break
    explorer.advance_frame(full=True)
    assert explorer._runs[0].sim.event is not None
    assert explorer._alert.visible and "wall contact" in explorer.message
    assert not explorer.playing or not explorer._wanted()
    assert "nan" not in explorer._readout.object.lower()
    explorer.restart()  # and the app stays usable
    assert not explorer._alert.visible and explorer.time == 0.0


def test_the_level_selector_offers_the_live_levels_only(explorer):
    """The app lists the levels that run live; `mbsd42` (~8 time units per second at N = 10) is refused by name."""
    assert explorer.param.hydrodynamics.objects == ["none", "rpy", "fts", "sd", "mbsd"]
    assert "mbsd42" in fs.units.HYDRO_LEVELS
    with pytest.raises(ValueError, match="mbsd42"):
        explorer.hydrodynamics = "mbsd42"


def test_the_model_controls_are_the_models_parameters(explorer):
    """N, A, z0, tilt, walls and the level are `FiberModel`'s declarations: its defaults, docs and bounds validate;
    the sliders span the narrower softbounds (N ≤ 30, 0.01 ≤ A ≤ 5, z0 inside the channel)."""
    for name in ("N", "A", "z0", "tilt", "walls", "hydrodynamics"):
        mine, model = explorer.param[name], fs.FiberModel.param[name]
        assert (mine.default, mine.doc) == (model.default, model.doc)
        assert getattr(mine, "bounds", None) == getattr(model, "bounds", None)
    assert explorer.param.N.get_soft_bounds() == (3, 30) and explorer.param.A.get_soft_bounds() == (0.01, 5.0)
    assert explorer.param.z0.get_soft_bounds() == (0.5, fs.FiberModel().h - 0.5)
    with pytest.raises(ValueError, match="N"):
        explorer.N = 201


@pytest.mark.parametrize("level", ["sd", "mbsd"])
def test_the_same_start_at_sd_flips_clear_of_the_wall(explorer, level):
    """The near-field levels in the app: the start that touches the wall at fts (above) flips without contact."""
    rendered(explorer)
    explorer.param.update(N=10, A=1.0, z0=3.0, hydrodynamics=level, tilt=0.0, speed=20000.0)
    explorer.playing = True
    run = explorer._runs[0]
    for _ in range(400 if level == "sd" else 4000):  # each frame has a compute budget: mbsd is ~12× slower
        explorer.advance_frame()
        if run.done or len(run.sim.flips) >= 1:
            break
    assert not run.done and run.sim.event is None and len(run.sim.flips) >= 1
    assert not explorer._alert.visible and "nan" not in explorer._readout.object.lower()


def test_presets_set_parameters_and_explain(explorer):
    rendered(explorer)
    for name, (values, text) in PRESETS.items():
        explorer.preset = name
        assert explorer._explain.object == text
        for key, value in values.items():
            assert getattr(explorer, key) == value, (name, key)
        assert explorer.message == "", (name, explorer.message)
    explorer.preset = "mode 1: stiff fiber gathers near the wall"
    explorer.N = 12  # leaving the preset
    assert explorer.preset == CUSTOM


def test_side_by_side_runs_both_systems(explorer):
    rendered(explorer)
    assert not explorer._twin.visible
    explorer.side_by_side = True
    assert explorer._twin.visible and explorer._twin_download.visible
    assert [r.walls for r in explorer.runs] == [True, False]
    assert beads_drawn(explorer, 1) == 10
    explorer.playing = True
    for _ in range(3):
        explorer.advance_frame()
    assert all(r.sim.time > 0 for r in explorer.runs)
    assert "no walls" in explorer._readout.object
    explorer.side_by_side = False
    assert len(explorer.runs) == 1 and not explorer._twin.visible


def test_netcdf_export(explorer):
    explorer.playing = True
    for _ in range(4):
        explorer.advance_frame()
    data = explorer.netcdf_bytes()
    assert isinstance(data, io.BytesIO) and data.getbuffer().nbytes > 1000
    path = Path(explorer.filename())
    assert path.suffix == ".nc" and "N10" in path.name
    xr = pytest.importorskip("xarray")
    ds = xr.open_dataset(data, engine="h5netcdf").load()
    assert ds.sizes["bead"] == 10 and ds.sizes["time"] >= 2
    assert ds.attrs["N"] == 10 and "app_note" in ds.attrs


def test_history_and_buffers_are_bounded():
    run = Run(fs.FiberModel(N=5))
    for k in range(5):
        t = np.arange(3000) + 3000.0 * k + 1
        run._keep(t, np.zeros((3000, 5, 3)))
    assert len(run.hist_t) <= HISTORY_LENGTH and run.hist_t[-1] == 15000.0
    assert np.all(np.diff(run.hist_t) > 0)
    ex = Explorer()
    assert all(b.length == TRACE_LENGTH for b in ex._zm + ex._kappa)
    ex.close()


def test_session_destroyed_stops_worker_and_callback():
    ctx = FakeSession()
    doc = Document()
    doc._session_context = weakref.ref(ctx)
    with set_curdoc(doc):
        ex = Explorer()
        doc.add_root(ex.panel().get_root(doc))
        assert ex._callback is not None
        ex.start()
        assert ex._worker is not None and ex._worker.is_alive()
        callbacks = list(doc.session_destroyed_callbacks)
        assert callbacks, "the explorer registers a session-destroyed callback"
        for cb in callbacks:
            cb(ctx)
    assert not ex.active
    assert not ex._worker.is_alive()
    assert ex.runs == []


def test_never_shows_nan():
    assert fmt(float("nan")) == "–" and fmt(None) == "–" and fmt(float("inf"), 3, "s") == "–"
    assert fmt(1.23456, 3, "s") == "1.23 s"
    ex = Explorer()
    html = ex._readout.object
    assert not re.search(r"\bnan\b", html, re.I)
    ex.close()


def test_mode_estimate_uses_thresholds():
    ex = Explorer()
    g0, g1 = ex.planes.gamma0, ex.planes.gamma1
    assert ex.mode_estimate(g0 / 2, True).startswith("1")
    assert ex.mode_estimate((g0 + g1) / 2, True).startswith("2")
    assert ex.mode_estimate(2 * g1, True).startswith("3")
    assert "no plane" in ex.mode_estimate(g0 / 2, False)
    ex.close()


def test_without_shipped_table(monkeypatch):
    """The app works without fibersim.planes_data: no z_c curves, and it says so."""
    import importlib

    real = importlib.import_module

    def fake(name, *a, **k):
        if name == "fibersim.planes_data":
            raise ImportError("missing")
        return real(name, *a, **k)

    monkeypatch.setattr(tables.importlib, "import_module", fake)
    monkeypatch.setitem(tables._cache, "value", None)
    planes = tables.load()
    assert not planes.available and "no shipped table" in planes.message
    assert planes.rows(10, "fts", True) is None and planes.z_c(10, 0.2, True, "fts") == []
    assert planes.gamma0 == pytest.approx(39.0) and planes.gamma1 == pytest.approx(279.0)
    monkeypatch.setitem(tables._cache, "value", None)


def test_paper_planes_lookup():
    assert tables.paper_z_c(10, 0.2, True) == [(14.45, 0.05)]
    assert tables.paper_z_c(10, 0.2, False) == [] and tables.paper_z_c(20, 0.2, True) == []


def test_frame_cost_n20():
    """CPU per frame (simulation + drawing) at N = 20, fts, walls, rendered as served: within a 50 ms frame.

    CPU time, not wall time, so that other work on the machine does not make it flaky;
    benchmarks/app_fps.py measures the served app in a browser.
    """
    ex = Explorer(N=20, z0=12.0)
    rendered(ex)
    ex.playing = True
    for _ in range(5):
        ex.advance_frame()
    cpu = []
    for _ in range(20):
        c0 = time.thread_time()
        ex.advance_frame()
        cpu.append(time.thread_time() - c0)
    ex.close()
    assert np.median(cpu) < 0.050, cpu


def test_displays_in_a_notebook():
    """``pn.extension(); Explorer()`` in Jupyter: the explorer renders itself (a panel Viewer)."""
    import panel as pn

    pn.extension()
    ex = Explorer()
    bundle, _meta = ex._repr_mimebundle_()
    assert "text/html" in bundle and "application/vnd.holoviews_exec.v0+json" in bundle
    assert ex.__panel__() is ex.panel()
    ex.close()


def test_document_models_stay_consistent():
    """Frames skip Bokeh's model-graph recompute (Explorer._batched): the document's registry must stay right."""
    ex = Explorer(N=10, A=0.2, z0=12.0, side_by_side=True)
    doc = rendered(ex)

    def consistent():
        known = set(doc.models._models)
        doc.models.recompute()
        return known == set(doc.models._models)

    ex.playing = True
    ex.advance_frame(full=True)
    assert consistent()
    for _ in range(30):
        ex.advance_frame()
    assert consistent()
    for n in (11, 20):  # N = 20 has shipped planes (new curves in the Γ diagram), N = 11 has none
        ex.N = n
        ex.playing = True
        ex._jobs_after = 0.0
        ex._job_last.clear()
        for _ in range(40):  # until the Γ diagram was refreshed inside a frame (its hook swaps the curves)
            ex.advance_frame()
            if ("live", 0) not in ex._dirty and ex.time > 0:
                break
        assert ("live", 0) not in ex._dirty
        assert consistent(), n
    ex.close()


def test_unstable_planes_are_not_accumulation_planes():
    import pandas as pd

    df = pd.DataFrame(
        {
            "N": [10, 10], "A": [0.025, 0.025], "walls": [1, 1], "hydrodynamics": ["fts", "fts"],
            "z_c": [11.5, 15.5], "error": [0.1, 0.2], "stability": ["stable", "unstable"], "status": ["ok", "ok"],
        }
    )  # fmt: skip
    planes = tables.Planes(frame=df)
    assert planes.z_c(10, 0.025, True, "fts") == [(11.5, 0.1)]
    assert list(tables.unstable(df)["z_c"]) == [15.5]


def test_other_levels_precompile_in_a_process_of_their_own_once(monkeypatch):
    from app import runner

    monkeypatch.setitem(runner._precompile, "proc", None)
    monkeypatch.setenv("FIBERSIM_PRECOMPILE", "0")
    assert runner.precompile_in_background(("none",)) is None  # turned off
    monkeypatch.delenv("FIBERSIM_PRECOMPILE")
    proc = runner.precompile_in_background(("none",))
    assert proc is not None and proc.args[-2:] == ["--hydro", "none"]
    assert runner.precompile_in_background(("none",)) is None  # once per process
    assert proc.wait(timeout=300) == 0


# ---------------------------------------------------------------------------------------- the sorting designer


def designed(d: Designer, timeout: float = 300.0) -> Designer:
    """Press Design and wait for the worker thread (the page itself never waits)."""
    thread = d.start()
    if thread is not None:
        thread.join(timeout)
        assert not thread.is_alive(), "the design did not finish"
    assert not d.busy
    return d


def shown_designer(**params) -> Designer:
    """A designer rendered into a Document, as served."""
    import panel as pn

    d = Designer(**params)
    Document().add_root(pn.panel(d).get_root(Document()))
    return d


@pytest.mark.parametrize(
    "target, name, value, expected",
    [
        (0, "length_um", 0.0, r"length = 0 m must be > 0; allowed: 1e-09 … 0\.01 m"),
        (0, "diameter_um", float("nan"), r"diameter = nan is not finite; allowed: 1e-10 … 0\.001 m"),
        (1, "length_um", -5.0, r"population 2: .*length = -5e-06 m must be > 0"),
        (0, "youngs_modulus_gpa", None, r"population 1: Young's modulus E \(GPa\) is empty: enter a number in GPa"),
        (None, "density_kg_m3", None, r"density ρ \(kg/m³\) is empty: enter a number in kg/m³; allowed: 1 … 1e\+05"),
        (None, "width_um", 8.0, r"diameter = 1e-05 m is not narrower than the channel width = 8e-06 m"),
        (None, "viscosity_mpa_s", 1.41e9, r"viscosity = 1\.41e\+06 Pa·s is outside 1e-05 … 10000 Pa·s"),
        (None, "max_speed_mm_s", 3e-5, r"A = EI/\(π η v_m d³\) = .* is outside .*max_speed"),
    ],
)
def test_designer_bad_input_shows_the_message(target, name, value, expected):
    """Zero, negative, NaN, empty, too narrow a channel, units off by 10⁶: the designer's message, on the page."""
    d = shown_designer(migrate=False)
    obj = d if target is None else d.fibers[target]
    good = getattr(obj, name)
    setattr(obj, name, value)
    designed(d)
    assert d.message.startswith("**Cannot design:**") and re.search(expected, d.message), d.message
    assert d.result is None and d.verdict == "" and "Fix the input" in d.status
    setattr(obj, name, good)
    designed(d)
    assert d.message == "" and d.result is not None  # fixed: the error goes, the design is shown


def test_designer_preset_shows_planes():
    """Two PDMS fibers (101 and 202 µm) in glycerol: both mapped cells from the tables, planes drawn and tabled."""
    d = shown_designer(migrate=False, channel_preset="glycerol-500um")
    assert (d.width_um, d.max_speed_mm_s, d.viscosity_mpa_s) == (500.0, 300.0, 1410.0)
    assert [f.preset for f in d.fibers[:2]] == ["pdms-10um", "custom"]
    designed(d)
    r = d.result
    assert d.message == "" and [p.name for p in r.populations] == ["pdms-10um", "pdms-long"]
    assert [p.N for p in r.populations] == [10, 20] and all(p.h == pytest.approx(50.0) for p in r.populations)
    assert all(p.planes for p in r.populations)
    assert d.verdict == f"**Verdict.** {r.verdict}" and "separate" in r.verdict
    table = d._table.object
    z_um = [pl.z_c_um for p in r.populations for pl in p.planes]
    assert list(table["z_c_um"]) == pytest.approx(z_um) and d._table.visible
    assert d._plot.visible and d._plot.object is not None
    assert "Sylgard 184" in d._sources.object  # the preset's source is shown
    assert d.status.startswith("Done in")


def test_designer_shows_the_warnings():
    """The same A as in glycerol at 100× the speed and 1/100 the viscosity: Re ≈ 1300, warned on the page."""
    d = shown_designer(migrate=False, channel_preset="glycerol-500um", n_fibers=1)
    d.param.update(max_speed_mm_s=30_000.0, viscosity_mpa_s=14.1)
    designed(d)
    assert d.result.populations[0].planes and d._warnings.visible
    assert re.search(r"\*\*pdms-10um\*\*: Reynolds number ρ v_m H / η = 1\.34e\+03 > 1", d._warnings.object)


def test_designer_preset_fills_the_inputs_and_an_edit_makes_it_custom():
    d = Designer()
    f = d.fibers[2]
    f.preset = "actin"
    assert (f.length_um, f.diameter_um, f.stiffness, f.bending_rigidity) == (1.0, 0.007, "EI (N·m²)", 7.3e-26)
    assert f.fiber().EI == 7.3e-26 and f.fiber().length == pytest.approx(1e-6)
    f.length_um = 2.0
    assert f.preset == "custom" and f.source.startswith("edited from actin")
    d.channel_preset = "glycerol-500um"
    d.width_um = 400.0
    assert d.channel_preset == "custom" and d.channel().width == pytest.approx(400e-6)


def test_designer_migration_curves(monkeypatch, tmp_path):
    """With migration runs: z_m(t) per start in µm against s, run in the worker thread, the page not blocked."""
    monkeypatch.setenv("FIBERSIM_DESIGN_CACHE", str(tmp_path))
    d = shown_designer(n_fibers=1, n_inlets=2, t_end_s=0.05, channel_preset="glycerol-500um")
    thread = d.start()
    assert thread is not None and d.busy and d.start() is None  # one design at a time
    thread.join(300)
    assert not thread.is_alive() and not d.busy
    m = d.result.populations[0].migration
    assert m is not None and m.z_um.shape[0] == 2 and m.t_s[-1] == pytest.approx(0.05)
    assert np.all(np.isfinite(m.z_um[:, 0])) and d.message == ""
