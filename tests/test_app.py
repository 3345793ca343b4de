"""The Panel app without a browser: the Explorer's behaviour, its sources, URL input, shared runs, cleanup, cost."""

from __future__ import annotations

import asyncio
import io
import json
import re
import sys
import threading
import time
from pathlib import Path

import numpy as np
import param
import pytest

pytest.importorskip("panel")
pytest.importorskip("holoviews")

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bokeh.document import Document  # noqa: E402
from panel.io.state import set_curdoc  # noqa: E402

import fibersim as fs  # noqa: E402
from app import presets, runner, tables  # noqa: E402
from app.designer import Designer  # noqa: E402
from app.explorer import TRACE_LENGTH, Explorer, url_values  # noqa: E402
from app.presets import CUSTOM, PRESETS, REPLAY_T_END, load_replay, replay_models  # noqa: E402
from app.readout import fmt  # noqa: E402
from app.runner import HISTORY_LENGTH, warm_up  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def _warm():
    warm_up()


@pytest.fixture
def explorer():
    ex = Explorer()
    yield ex
    ex.close()


def rendered(ex: Explorer) -> Document:
    """Render the explorer into a Document (as the server does), so that source changes reach Bokeh models."""
    doc = Document()
    doc.add_root(ex.panel().get_root(doc))
    return doc


def play_until(ex: Explorer, done, timeout: float = 60.0) -> bool:
    """Play, ticking as the periodic callback would, until ``done()`` or ``timeout`` seconds."""
    ex.playing = True
    deadline = time.time() + timeout
    while not done() and time.time() < deadline:
        ex.tick()
        time.sleep(0.02)
    return done()


def beads_drawn(ex: Explorer, slot: int = 0) -> int:
    return len(ex.figures.beads[slot].data["x"])


def test_builds_and_renders(explorer):
    doc = rendered(explorer)
    assert len(doc.models) > 100
    assert beads_drawn(explorer) == 10
    assert explorer.message == ""
    values = explorer.readout_values()
    assert values["beads"] == 10 and values["flips"] == 0 and values["t"] == 0.0
    assert values["system"] == "walls"
    assert '<span class="fs-time">0</span>' in explorer.readout_text


def test_changing_N_changes_the_shape(explorer):
    rendered(explorer)
    x10 = np.array(explorer.figures.beads[0].data["x"])
    explorer.N = 14
    assert beads_drawn(explorer) == 14
    assert explorer._runs[0].model.N == 14
    assert not np.array_equal(x10, np.array(explorer.figures.beads[0].data["x"])[:10])
    explorer.N = 3
    assert beads_drawn(explorer) == 3
    assert '<span class="fs-beads">3</span>' in explorer.readout_text


def test_play_advances_time_and_streams_the_traces(explorer):
    rendered(explorer)
    assert play_until(explorer, lambda: explorer.time > 500)
    z = np.array(explorer.figures.beads[0].data["z"])
    assert np.all(np.isfinite(z)) and len(z) == 10
    t = np.array(explorer.figures.trace[0].data["t"])
    assert len(t) > 5 and np.all(np.diff(t) > 0) and t[-1] <= explorer.time + 1e-9
    explorer.stop()
    explorer.tick()
    assert re.search(r't = <span class="fs-time">\d+', explorer.readout_text)


def test_the_run_computes_in_its_own_thread_ahead_of_the_view(explorer):
    """The worker advances in chunks while the view plays; pausing stops it asking for more."""
    rendered(explorer)
    run = explorer._runs[0]
    explorer.speed = 100.0
    assert play_until(explorer, lambda: run.time > 150, timeout=30)
    assert run._thread is not None and run._thread is not threading.current_thread() and run.alive
    assert run._thread.name.startswith("fibersim")
    assert explorer.time <= run.time and explorer.time < 0.5 * run.time + 10  # the shown time lags at 100 t0/s
    explorer.stop()
    t = run.time
    time.sleep(0.5)
    assert run.time - t < explorer.speed * 2.5  # nobody wants more: it stops within its lead
    run.want(id(explorer), 1e9, explorer.speed)  # a wish not renewed (a page closed without a word) ...
    time.sleep(1.5)
    t = run.time
    time.sleep(1.0)
    assert run.time == t  # ... expires
    explorer.close()
    assert not explorer.active and not run.alive


def test_a_run_that_waits_long_for_its_turns_is_shown_moving_at_every_frame(explorer, monkeypatch):
    """A classroom's runs share the computing turns, so each computes a chunk every few seconds: its view plays
    on between the chunks at the rate it is computed (a chunk behind), instead of catching up and standing still."""

    class Scarce(runner.Turns):
        def __exit__(self, *exc):
            super().__exit__(*exc)
            time.sleep(1.2)  # the other runs' turns

    monkeypatch.setattr(runner, "TURNS", Scarce(1))
    rendered(explorer)
    explorer.speed = 20000.0
    run = explorer._runs[0]
    assert play_until(explorer, lambda: len(run._progress) >= 3, timeout=60)
    moved = []
    for _ in range(100):  # 4 s of frames at 40 ms
        moved.append(explorer.tick())
        time.sleep(0.04)
    assert np.mean(moved) > 0.8, f"{np.mean(moved):.2f} of the frames moved; progress {run.progress()}"
    assert explorer.time <= run.time


def test_a_served_page_that_stops_reporting_stops_its_computing(explorer, monkeypatch):
    """A served page reports every second that it is open (`watch_page`); a closed tab's session lives on until the
    server discards it, and while its page is silent the tick neither computes nor draws; a report resumes it."""
    import app.explorer as ax

    monkeypatch.setattr(ax, "PAGE_GONE_S", 0.3)
    doc = rendered(explorer)
    explorer.watch_page(doc)
    beat = next(m for m in doc.roots if m.name == "fs-heartbeat")
    assert not beat.visible and "setInterval" in json.dumps(doc.to_json(), default=str)  # the page's JavaScript
    run = explorer._runs[0]
    explorer.speed = 200.0

    def open_page_and(done):  # the page's reports, as its JavaScript sends them (here at every tick)
        return lambda: setattr(beat, "tags", [time.time()]) or done()

    assert play_until(explorer, open_page_and(lambda: run.time > 50), timeout=30)
    time.sleep(0.5)  # no report: the page is gone
    frames = explorer.frames_drawn
    assert explorer.tick() is False and explorer.frames_drawn == frames and explorer.playing
    time.sleep(1.5)  # the run's last wish expires
    t = run.time
    time.sleep(1.0)
    assert run.time == t
    assert play_until(explorer, open_page_and(lambda: run.time > t + 20), timeout=30)  # the page reports again
    assert explorer.frames_drawn > frames


def test_bad_z0_gives_an_alert_not_an_exception(explorer):
    rendered(explorer)
    explorer.z0 = 0.2  # a bead in the wall
    assert explorer._alert.visible and explorer._alert.alert_type == "danger"
    assert "z0" in explorer.message
    assert explorer.runs == [] and beads_drawn(explorer) == 0
    explorer.start()  # nothing to play: no error, stays paused
    assert not explorer.playing
    explorer.tick()
    assert "nan" not in explorer.readout_text.lower()
    explorer.z0 = 10.0
    assert not explorer._alert.visible and len(explorer.runs) == 1 and beads_drawn(explorer) == 10


@pytest.mark.parametrize("value", [-40.0, 60.0])
def test_a_start_outside_the_channel_is_an_alert(explorer, value):
    explorer.z0 = value
    assert explorer._alert.visible and "z0" in explorer.message


@pytest.mark.parametrize("value", [float("nan"), 1e9, "ten"])
def test_a_value_outside_the_declared_bounds_is_refused_by_name(explorer, value):
    with pytest.raises(ValueError, match="z0"):
        explorer.z0 = value
    assert explorer.z0 == 10.0 and len(explorer.runs) == 1


@pytest.mark.parametrize(
    "name, text, expected",
    [
        ("z0", "nan", r"`z0`.*“nan” is not finite; allowed: a number from 0\.5 to 49\.5"),
        ("z0", "inf", r"`z0`.*is not finite"),
        ("z0", "abc", r"`z0`.*“abc” is not a number; allowed: a number from 0\.5 to 49\.5"),
        ("N", "-3", r"`N`.*is out of range; allowed: an integer from 3 to 30"),
        ("N", "10.5", r"`N`.*is not an integer"),
        ("N", "1e300", r"`N`.*is out of range"),
        ("A", "0", r"`A`.*is out of range; allowed: a number from 0\.01 to 5"),
        ("speed", "1e9", r"`speed`.*is out of range; allowed: a number from 10 to 20000"),
        ("walls", "maybe", r"`walls`.*“maybe” is not true or false"),
        ("hydrodynamics", "mbsd42", r"`hydrodynamics`.*is not one of 'none', 'rpy', 'fts', 'sd', 'mbsd', 'mbsd-mr'"),
        ("side_by_side", "<b>x</b>", r"`side_by_side`.*“&lt;b&gt;x&lt;/b&gt;” is not true or false"),
    ],
)
def test_a_bad_url_value_is_named_with_its_range_and_the_rest_applies(explorer, name, text, expected):
    problems = explorer.apply_url({name: [text.encode()], "tilt": [b"5"]})
    assert len(problems) == 1 and re.search(expected, problems[0]), problems
    assert "<b>" not in problems[0]
    assert explorer.tilt == 5.0 and explorer._url_alert.visible and name in explorer.message
    assert explorer.runs, "the page still runs a fiber"


def test_good_url_values_apply():
    values, problems = url_values(
        {"N": [b"20"], "A": [b"0.05"], "z0": [b"8"], "walls": [b"false"], "hydrodynamics": [b"sd"]}
    )
    assert problems == [] and values == {"N": 20, "A": 0.05, "z0": 8.0, "walls": False, "hydrodynamics": "sd"}


def test_wall_contact_is_a_clear_message(explorer):
    """Nothing keeps beads off the wall at the RPY levels: N = 10 from z0 = 3 touches it in its first flip."""
    rendered(explorer)
    explorer.param.update(N=10, A=1.0, z0=3.0, hydrodynamics="fts", tilt=0.0, speed=20000.0)
    assert play_until(explorer, lambda: explorer._alert.visible, timeout=60)
    assert explorer._runs[0].sim.event is not None
    assert "wall contact" in explorer.message and not explorer.playing
    assert "nan" not in explorer.readout_text.lower()
    explorer.restart()  # and the app stays usable: the same fiber replays from its start
    assert not explorer._alert.visible and explorer.time == 0.0


def test_the_level_selector_offers_the_live_levels_only(explorer):
    """The app lists the levels that run live; `mbsd42` (~8 time units per second at N = 10) is refused by name."""
    assert explorer.param.hydrodynamics.objects == ["none", "rpy", "fts", "sd", "mbsd", "mbsd-mr"]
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


@pytest.mark.parametrize("level", ["sd", "mbsd-mr"])
def test_the_same_start_at_near_field_levels_flips_clear_of_the_wall(explorer, level):
    """The near-field levels in the app (sd, and mbsd-mr with its held many-body part): the start that touches the
    wall at fts (above) flips without contact."""
    rendered(explorer)
    explorer.param.update(N=10, A=1.0, z0=3.0, hydrodynamics=level, tilt=0.0, speed=20000.0)
    run = explorer._runs[0]
    assert play_until(explorer, lambda: run.done or explorer._flips_shown[0] >= 1, timeout=240)
    assert not run.done and run.sim.event is None
    assert len(explorer.figures.flips[0].data["t"]) >= 1
    assert not explorer._alert.visible and "nan" not in explorer.readout_text.lower()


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


MODE2 = "mode 2: flexible fiber gathers far from the wall"
ESCAPE = "escape: stiff fiber without walls"


def shown_x_z(ex: Explorer, slot: int = 0) -> np.ndarray:
    return np.c_[ex.figures.beads[slot].data["x"], ex.figures.beads[slot].data["z"]]


def x_z(pos) -> np.ndarray:
    """Positions (N, 3) as the shape view draws them: x about its mean, z."""
    pos = np.asarray(pos, dtype=float)
    return np.c_[pos[:, 0] - pos[:, 0].mean(), pos[:, 2]]


def test_every_preset_ships_a_small_replay_of_each_system_it_shows():
    files = []
    for name, models in replay_models().items():
        values = PRESETS[name][0]
        assert [m.walls for m in models] == ([values["walls"], not values["walls"]] if values["side_by_side"]
                                             else [values["walls"]])  # fmt: skip
        for model in models:
            ds = load_replay(name, model.walls)
            path = presets.replay_path(name, model.walls)
            files.append(path.stat().st_size)
            assert ds.attrs["N"] == model.N and ds.attrs["A"] == model.A and bool(ds.attrs["walls"]) == model.walls
            assert float(ds["time"][0]) == 0.0 and float(ds["time"][-1]) == REPLAY_T_END and ds.sizes["flip"] >= 3
            assert ds.attrs["event"] == "t_end" and np.all(np.isfinite(ds["positions"]))
    assert len(files) == 6 and max(files) < 80_000 and sum(files) < 400_000, files


def test_a_preset_plays_its_replay_at_once_without_computing(explorer):
    """Picking a preset plays its shipped trajectory at once: the fiber moves on the first frames and nothing is
    computed (no integrator step) while the shown time is inside the replay."""
    rendered(explorer)
    t0 = time.perf_counter()
    explorer.preset = MODE2
    assert explorer.playing
    run = explorer.runs[0]
    ds = load_replay(MODE2, True)
    assert run.replayed == run.time == REPLAY_T_END and len(run.t) == ds.sizes["time"]
    assert len(run.flips) == ds.sizes["flip"] and run.flips[0].z_f == pytest.approx(float(ds["z_f"][0]))
    start = shown_x_z(explorer)
    while explorer.time == 0.0 and time.perf_counter() - t0 < 5.0:
        explorer.tick()
        time.sleep(0.02)
    moved_s = time.perf_counter() - t0
    assert explorer.time > 0.0 and moved_s < 1.0, moved_s
    assert play_until(explorer, lambda: explorer.time > 5000.0, timeout=10)
    assert not np.allclose(shown_x_z(explorer), start)
    t_shown, pos, _ = run.state(explorer.time)
    assert np.allclose(shown_x_z(explorer), x_z(pos))
    assert run.sim.n_steps == 0 and run.time == REPLAY_T_END  # nothing computed: all of it came from the file
    assert len(explorer.figures.trace[0].data["t"]) > 10 and len(explorer.figures.flips[0].data["t"]) >= 1
    explorer.stop()


def test_a_preset_side_by_side_replays_both_systems(explorer):
    rendered(explorer)
    explorer.preset = ESCAPE
    assert [r.walls for r in explorer.runs] == [False, True]
    assert all(r.replayed == REPLAY_T_END and r.sim.n_steps == 0 for r in explorer.runs)
    assert play_until(explorer, lambda: min(explorer._shown) > 1000.0, timeout=10)
    assert all(r.sim.n_steps == 0 for r in explorer.runs)
    explorer.stop()


def release(slider, value: float) -> None:
    """What the page sends when a slider is let go (or moved by a key): its value, then its ``value_throttled``."""
    slider.value = value
    with param.edit_constant(slider):
        slider.value_throttled = value


def test_the_time_slider_moves_the_shown_state_back_and_forth(explorer):
    """The slider shows any time computed so far: the beads, traces and flips as they were then; it pauses."""
    rendered(explorer)
    explorer.preset = MODE2
    assert play_until(explorer, lambda: explorer.time > 8000.0, timeout=10)
    slider = explorer._time_slider
    explorer.stop()
    slider.value = 500.0  # a value alone (the page's echo of one set by playback) does not seek
    assert explorer.time > 8000.0
    explorer.stop()
    assert slider.end == REPLAY_T_END and slider.value == pytest.approx(explorer.time)
    release(slider, 1000.0)  # what a drag in the browser ends with
    ds = load_replay(MODE2, True)
    assert explorer.time == 1000.0 and not explorer.playing
    assert np.allclose(shown_x_z(explorer), x_z(ds["positions"].sel(time=1000.0)))
    trace_t = explorer.figures.trace[0].data["t"]
    assert trace_t[-1] == 1000.0 and len(trace_t) == 11  # the samples 0, 100, …, 1000
    flips_before = int((ds["t_f"] <= 1000.0).sum())
    assert len(explorer.figures.flips[0].data["t"]) == flips_before
    assert f'<span class="fs-time">{1000:g}</span>' in explorer.readout_text
    release(slider, 15000.0)  # and forwards again, within what is computed
    assert explorer.time == 15000.0 and len(explorer.figures.flips[0].data["t"]) > flips_before
    assert np.allclose(shown_x_z(explorer), x_z(ds["positions"].sel(time=15000.0)))
    assert explorer.seek(1e9) == REPLAY_T_END  # never past what is computed
    with pytest.raises(ValueError, match="seek: the time must be a number"):
        explorer.seek("soon")
    with pytest.raises(ValueError, match="NaN"):
        explorer.seek(float("nan"))
    assert explorer._runs[0].sim.n_steps == 0


def test_a_late_echo_of_the_time_sliders_own_value_is_not_a_drag(explorer):
    """A notebook's page sends the slider values it was given back to the kernel, late: such a value, seconds behind
    the time shown, leaves playback going; a value the explorer never set is the page's drag, and pauses."""
    rendered(explorer)
    explorer.preset = MODE2
    slider = explorer._time_slider
    assert play_until(explorer, lambda: slider.value > 2000.0, timeout=10)
    early = slider.value
    assert play_until(explorer, lambda: slider.value > early + 1000.0, timeout=10)
    latest = slider.value
    slider.value = early  # the echo of a value set more than a thousand t0 ago
    assert explorer.playing
    slider.value = 0.5 * (early + latest) + 0.25  # never set here: the page's own move
    assert not explorer.playing


def test_a_drag_of_the_time_slider_pauses_so_that_playback_leaves_the_handle_alone(explorer):
    """While playing, the handle follows the time shown; the page's first move of it (a drag) pauses playback,
    which then no longer sets the handle back under the pointer, and the release seeks there."""
    rendered(explorer)
    explorer.preset = MODE2
    slider = explorer._time_slider
    assert play_until(explorer, lambda: explorer.time > 8000.0 and slider.value > 4000.0, timeout=10)
    slider.value = slider.value + 0.5  # within one step: not a drag (the page's rounding of a pushed value)
    assert explorer.playing
    slider.value = 3000.0  # the page drags the handle
    assert not explorer.playing and slider.value == 3000.0
    explorer.tick()
    assert slider.value == 3000.0  # nothing moves it back
    release(slider, 2500.0)
    assert explorer.time == 2500.0 and slider.value == 2500.0 and not explorer.playing


def test_the_time_slider_goes_back_through_a_live_run(explorer):
    rendered(explorer)
    run = explorer._runs[0]
    assert play_until(explorer, lambda: explorer.time > 400.0)
    explorer.stop()
    assert explorer.seek(100.0) <= 100.0
    t_shown, pos, _ = run.state(100.0)
    assert explorer.time == t_shown and np.allclose(shown_x_z(explorer), x_z(pos))
    assert explorer.figures.trace[0].data["t"][-1] == t_shown


def test_play_after_the_slider_continues_live_from_the_end(explorer):
    """Play after a move of the slider goes on from the end of what is computed: for a preset, a live run
    continued from the replay's last state (the replay kept as the start of its history)."""
    rendered(explorer)
    explorer.preset = MODE2
    explorer.stop()
    run = explorer.runs[0]
    explorer.seek(2000.0)
    explorer.start()
    assert explorer.time == REPLAY_T_END and explorer.playing  # from the end, not from the slider's time
    explorer.speed = 20000.0
    ds = load_replay(MODE2, True)
    n, n_flips = ds.sizes["time"], ds.sizes["flip"]
    assert play_until(explorer, lambda: explorer.time > REPLAY_T_END + 2000.0 and len(run.flips) > n_flips, 60)
    assert run.sim.n_steps > 0 and run.time > REPLAY_T_END + 2000.0
    assert np.array_equal(run.t[:n], ds["time"]) and np.allclose(run.pos[:n], ds["positions"])
    assert run.t[n] > REPLAY_T_END  # the live samples follow the replay's
    # a continuation, not a restart: the first live sample a little downstream of the replay's last, at its height
    dx = run.pos[n, :, 0].mean() - run.pos[n - 1, :, 0].mean()
    assert 0.0 < dx < run.t[n] - run.t[n - 1], dx  # the flow is at most 1 d/t0
    assert abs(run.zm[n] - run.zm[n - 1]) < 0.5
    assert run.flips[n_flips].time > REPLAY_T_END
    assert explorer._time_slider.end > REPLAY_T_END
    explorer.stop()


def test_a_replay_of_another_model_is_refused_by_name():
    ds = load_replay(MODE2, True)
    with pytest.raises(ValueError, match=r"A = 0\.2, the model 0\.3"):
        runner.Run.from_dataset(fs.FiberModel(N=10, A=0.3, z0=20.0), ds)
    bad = ds.copy(deep=True)
    bad["time"] = bad["time"][::-1].values
    with pytest.raises(ValueError, match="increasing"):
        runner.Run.from_dataset(presets.preset_model(MODE2, True), bad)


def test_a_replay_file_of_another_fiber_is_refused_naming_the_file_and_parameter(monkeypatch, tmp_path):
    ds = load_replay(MODE2, True).copy()
    ds.attrs["A"] = 0.3
    monkeypatch.setattr(presets, "DATA", tmp_path)
    fs.save(ds, presets.replay_path(MODE2, True))
    load_replay.cache_clear()
    try:
        with pytest.raises(ValueError, match=r"mode_2_walls\.nc of preset .*A = 0\.3, the model 0\.2.*app_presets"):
            load_replay(MODE2, True)
    finally:
        load_replay.cache_clear()


def test_without_its_replay_a_preset_runs_live_and_says_so(explorer, monkeypatch, tmp_path):
    monkeypatch.setattr(presets, "DATA", tmp_path)
    load_replay.cache_clear()
    try:
        rendered(explorer)
        explorer.preset = MODE2
        assert "No replay of this preset" in explorer.message and "mode_2_walls.nc" in explorer.message
        run = explorer.runs[0]
        assert run.replayed == 0.0 and run.time == 0.0 and explorer.playing
        assert play_until(explorer, lambda: explorer.time > 100.0)
    finally:
        load_replay.cache_clear()


def test_side_by_side_runs_both_systems(explorer):
    doc = rendered(explorer)
    assert not explorer._twin.visible
    alone = len(doc.models)  # the twin's views are not made until it is shown
    assert not explorer.figures.has_twin and doc.get_model_by_id(explorer.figures.beads[1].id) is None
    explorer.side_by_side = True
    assert explorer._twin.visible and explorer._twin_download.visible
    assert [r.walls for r in explorer.runs] == [True, False]
    assert beads_drawn(explorer, 1) == 10
    assert len(doc.models) > alone + 30 and doc.get_model_by_id(explorer.figures.beads[1].id) is not None
    assert play_until(explorer, lambda: min(explorer._shown) > 100)
    assert "no walls" in explorer.readout_text
    explorer.side_by_side = False
    assert len(explorer.runs) == 1 and not explorer._twin.visible
    lines = len(explorer.figures.zm.renderers)
    explorer.side_by_side = True  # shown again: the same views, made once
    assert len(explorer.figures.zm.renderers) == lines and len(explorer._twin.objects) == 2


def test_identical_runs_are_computed_once_and_shared():
    """Two viewers of the same fiber watch one run; it stops when the last one leaves."""
    a, b, c = Explorer(N=8, z0=11.0), Explorer(N=8, z0=11.0), Explorer(N=8, z0=12.0)
    run = a._runs[0]
    assert b._runs[0] is run and c._runs[0] is not run and run.watchers == 2
    assert play_until(a, lambda: a.time > 200)
    assert b.time == 0.0  # b has its own time: it replays what a computed
    assert play_until(b, lambda: b.time > 100) and b._runs[0] is run
    a.close()
    assert run in runner.running() and run.watchers == 1
    b.close()
    c.close()
    assert run not in runner.running() and not run.alive


def test_netcdf_export(explorer):
    assert play_until(explorer, lambda: explorer.time > 100)
    data = explorer.netcdf_bytes()
    assert isinstance(data, io.BytesIO) and data.getbuffer().nbytes > 1000
    path = Path(explorer.filename())
    assert path.suffix == ".nc" and "N10" in path.name
    xr = pytest.importorskip("xarray")
    ds = xr.open_dataset(data, engine="h5netcdf").load()
    assert ds.sizes["bead"] == 10 and ds.sizes["time"] >= 2
    assert ds.attrs["N"] == 10 and "app_note" in ds.attrs


def test_an_export_while_the_run_adds_a_flip_is_consistent():
    """The trajectory's flips are read once: a run's thread that adds a flip while a download is built cannot make
    the flip table and the flip shapes disagree in length."""
    from fibersim.trajectory import to_dataset

    sim = fs.Simulation(fs.FiberModel(N=10, A=0.2, z0=10.0))
    t, pos = sim.advance(3000.0, 100.0)
    assert len(sim.flips) >= 2

    class Running:  # the simulation as an export sees it while its thread goes on: each look, one flip more
        def __init__(self):
            self.looks = len(sim.flips) - 2

        def __getattr__(self, name):
            return getattr(sim, name)

        @property
        def flips(self):
            self.looks += 1
            return sim.flips[: self.looks]

    ds = to_dataset(Running(), t, pos)
    assert ds.sizes["flip"] == len(ds["positions_f"]) == len(ds["t_f"])


def test_history_and_traces_are_bounded():
    run = runner.acquire(fs.FiberModel(N=5))
    deadline = time.time() + 60
    while run.time < 6000.0 and time.time() < deadline:
        run.want(1, 6000.0, 30.0)  # sampled every 0.5 t0: 12 000 samples; a wish holds a second unless renewed
        time.sleep(0.1)
    runner.release(run, 1)
    assert run.time >= 6000.0 - 0.5 and not run.alive
    assert HISTORY_LENGTH // 2 <= len(run.t) <= HISTORY_LENGTH and np.all(np.diff(run.t) > 0) and run.t[0] == 0.0
    ex = Explorer()
    trace = ex.figures.trace[0]
    n = 2 * TRACE_LENGTH
    trace.stream({"t": np.arange(n), "z_m": np.zeros(n), "kappa": np.zeros(n)}, rollover=TRACE_LENGTH)
    assert len(trace.data["t"]) == TRACE_LENGTH and trace.data["t"][-1] == n - 1
    ex.close()


def test_session_destroyed_stops_callback_and_runs():
    """A served session (Bokeh's own session machinery, no server socket) that is destroyed leaves nothing running."""
    from bokeh.application import Application
    from bokeh.application.handlers import FunctionHandler
    from bokeh.application.handlers.document_lifecycle import DocumentLifecycleHandler
    from bokeh.server.contexts import ApplicationContext
    from tornado.httputil import HTTPHeaders, HTTPServerRequest, RequestStartLine
    from tornado.ioloop import IOLoop

    made: list[Explorer] = []

    def build(doc):
        with set_curdoc(doc):
            made.append(Explorer())
            doc.add_root(made[0].panel().get_root(doc))

    async def serve_and_destroy():
        # as `panel serve` does: the app's handler and the one that calls the document's session-destroyed callbacks
        app = Application(FunctionHandler(build), DocumentLifecycleHandler())
        ctx = ApplicationContext(app, io_loop=IOLoop.current())
        start, headers = RequestStartLine("GET", "/app", "HTTP/1.1"), HTTPHeaders({"Host": "localhost"})
        request = HTTPServerRequest(start_line=start, headers=headers)
        session = await ctx.create_session_if_needed("test-session", request)
        ex = made[0]
        run = ex._runs[0]
        assert run.watchers == 1
        assert session.document.session_destroyed_callbacks, "the explorer registers a session-destroyed callback"

        def play():  # as a click on Play does: with the session's document locked
            with set_curdoc(session.document):
                ex.start()

        await session.with_document_locked(play)
        run.want(id(ex), 1e6, ex.speed)
        deadline = time.time() + 10
        while not run.alive and time.time() < deadline:
            await asyncio.sleep(0.05)
        assert run.alive and ex.active
        context = session.document.session_context
        session.destroy()  # what the server does with a session nobody uses any more
        await ctx.application.on_session_destroyed(context)
        return ex, run

    ex, run = asyncio.run(serve_and_destroy())
    assert not ex.active and not run.alive
    assert ex.runs == []


def test_never_shows_nan():
    assert fmt(float("nan")) == "–" and fmt(None) == "–" and fmt(float("inf"), 3, "s") == "–"
    assert fmt(1.23456, 3, "s") == "1.23 s"
    ex = Explorer()
    html = ex.readout_text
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
    """Without a readable planes.csv the app draws no z_c curves, says why, and keeps the thresholds."""
    from fibersim.planes import shipped

    def missing():
        raise FileNotFoundError("planes.csv")

    monkeypatch.setattr(shipped, "load_planes", missing)
    tables.load.cache_clear()
    try:
        planes = tables.load()
        assert planes.frame is None and "no shipped table" in planes.message and "planes.csv" in planes.message
        assert planes.rows(10, "fts", True) is None and planes.z_c(10, 0.2, True, "fts") == []
        assert planes.gamma0 == shipped.GAMMA0 < planes.gamma1 == shipped.GAMMA1
        ex = Explorer()
        rendered(ex)
        assert ex.figures.curves.data["xs"] == [] and ex.figures.points.data["A"] == []
        ex.close()
    finally:
        tables.load.cache_clear()


def test_paper_planes_lookup():
    assert tables.paper_z_c(10, 0.2, True) == [(14.45, 0.05)]
    assert tables.paper_z_c(10, 0.2, False) == [] and tables.paper_z_c(20, 0.2, True) == []


def test_known_planes_and_shipped_curves_follow_the_model(explorer):
    """Redrawn when N or the level change: N = 10 at fts has shipped planes (curves in the Γ diagram)."""
    rendered(explorer)
    f = explorer.figures
    explorer.param.update(N=10, A=0.2)
    assert 14.45 in f.zc.data["z"] and len(f.curves.data["xs"]) >= 1
    explorer.N = 11
    assert 14.45 not in f.zc.data["z"]


def test_drawing_a_frame_costs_under_5_ms_at_n20():
    """Server CPU of a frame's drawing (beads, new trace samples, flips) at N = 20, rendered as served.

    The tick's own thread's CPU time: the physics runs in the run's thread and does not count;
    benchmarks/app_fps.py measures the served app in a browser.
    """
    ex = Explorer(N=20, z0=12.0, speed=20000.0)
    rendered(ex)
    assert play_until(ex, lambda: ex.frames_drawn >= 5)
    cpu = []
    while len(cpu) < 30:
        c0 = time.thread_time()
        moved = ex.tick()
        if moved:
            cpu.append(time.thread_time() - c0)
        time.sleep(0.03)
    ex.close()
    assert np.median(cpu) < 0.005, cpu


def test_displays_in_a_notebook():
    """``pn.extension(); Explorer()`` in Jupyter: the explorer renders itself (a panel Viewer)."""
    import panel as pn

    pn.extension()
    ex = Explorer()
    bundle, _meta = ex._repr_mimebundle_()
    assert "text/html" in bundle and "application/vnd.holoviews_exec.v0+json" in bundle
    assert ex.__panel__() is ex.panel()
    ex.close()


def test_the_notebook_explorer_inlines_panels_stylesheets():
    """Offline, stylesheets linked from Panel's CDN fail: `inline_stylesheets` puts the installed files' text in
    their place, one shared model per file."""
    from bokeh.models import ImportedStyleSheet, InlineStyleSheet, UIElement
    from panel.io.resources import CDN_DIST, DIST_DIR

    from app import inline_stylesheets

    ex = Explorer()
    model = ex.panel().get_root(Document())

    def sheets(kind):
        return [s for m in model.select({"type": UIElement}) for s in m.stylesheets if isinstance(s, kind)]

    linked = {s.url for s in sheets(ImportedStyleSheet) if s.url.startswith(CDN_DIST)}
    assert len(linked) >= 4  # Panel's theme and its widgets' stylesheets
    assert inline_stylesheets(model) > 0
    assert not [s for s in sheets(ImportedStyleSheet) if s.url.startswith(CDN_DIST)]
    inlined = {id(s): s for s in sheets(InlineStyleSheet)}
    texts = {(DIST_DIR / u[len(CDN_DIST) :].split("?")[0]).read_text(encoding="utf-8") for u in linked}
    assert texts <= {s.css for s in inlined.values()}
    assert len([s for s in inlined.values() if s.css in texts]) == len(texts)  # one model per file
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


def test_a_level_is_made_ready_outside_the_computing_turns_once(monkeypatch):
    """A run's first chunk waits for its level's kernels (a first use compiles for 20–70 s) without holding a
    computing turn, so the runs of other levels go on meanwhile; once per level and process."""
    calls = []

    def compile_levels(levels):
        calls.append((tuple(levels), runner.TURNS._busy))
        return {name: 0.0 for name in levels}

    monkeypatch.setattr(runner, "_compiled", {})
    monkeypatch.setattr(runner.fs, "compile_levels", compile_levels)
    runs = [runner.acquire(fs.FiberModel(N=5, z0=z0)) for z0 in (11.0, 12.0)]
    try:
        for run in runs:
            deadline = time.time() + 30
            while run.time < 50.0 and time.time() < deadline:
                run.want(1, 50.0, 100.0)
                time.sleep(0.05)
            assert run.time >= 50.0
    finally:
        for run in runs:
            runner.release(run, 1)
    assert calls == [(("fts",), 0)]  # no turn held while compiling; the second run found the level ready


def test_other_levels_precompile_in_a_process_of_their_own_once(monkeypatch):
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
