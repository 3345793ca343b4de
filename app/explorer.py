"""The live fiber explorer: a ``param.Parameterized`` whose parameters are the app's controls.

``Explorer()`` is the whole explorer for one browser session or one notebook cell. Its model controls
(``N``, ``A``, ``z0``, ``tilt``, ``walls``, ``hydrodynamics``) are `fibersim.FiberModel`'s declarations;
changing one restarts the fiber. Each fiber is a shared `app.runner.Run`, computed in a thread of its
own; while playing, a periodic callback (Panel's ``PeriodicCallback``) moves the shown time on by
``speed`` × the time since the last frame — never past what is computed — and sends the frame under
``pn.io.hold()``: the beads at that time and the trace samples since the last frame (`app.plots.Figures`).
Going back (Reset with the same parameters, a second viewer of the same fiber, the time slider: `seek`)
shows what is computed. A preset starts as its shipped replay (`app.presets.load_replay`) and plays at
once; its run continues live from the replay's end. No physics lives here: everything is computed by
``fibersim``.
"""

from __future__ import annotations

import html
import io
import math
import time
from collections import deque

import numpy as np
import panel as pn
import param
from bokeh.models import Div

import fibersim as fs
from fibersim import levels
from fibersim.model import allowed_range, model_parameter
from fibersim.units import BEAD_RADIUS, PhysicalScale

from . import layout, readout, runner, tables
from .plots import TRACE_LENGTH, Figures
from .presets import CUSTOM, PRESET_KEYS, PRESETS, load_replay, replay_models
from .runner import Run

__all__ = ["MODEL_KEYS", "TRACE_LENGTH", "URL_PARAMETERS", "Explorer", "url_values", "warm_up"]

#: the controls that restart the fiber
MODEL_KEYS = ("N", "A", "z0", "walls", "hydrodynamics", "tilt", "side_by_side")
#: the channel width the app runs (the model's default)
_H = fs.FiberModel.param["h"].default
#: the parameters carried in the served app's URL
URL_PARAMETERS = ("N", "A", "z0", "tilt", "walls", "hydrodynamics", "side_by_side", "speed")
#: frame period while playing (ms)
FRAME_MS = 40
#: how far ahead of the shown time a run is computed while playing (s of play)
LEAD_S = 2.0
#: the traces get their new samples every this many frames (the beads every frame)
TRACE_EVERY = 3
#: a served page reports every 2 s that it is open (`watch_page`); after this long without a report its
#: fibers stop computing (a closed tab, a lost connection) until the page reports again
PAGE_GONE_S = 5.0


class Explorer(pn.viewable.Viewer):
    """Live explorer of a flexible fiber in Poiseuille flow: shape, migration, modes, walls vs no walls."""

    preset = param.Selector(default=CUSTOM, objects=list(PRESETS), doc="one of the paper's cases")
    # the model's parameters, declared from `FiberModel` (its bounds validate); softbounds: the sliders' ranges
    N = model_parameter("N", softbounds=(3, 30))
    A = model_parameter("A", softbounds=(0.01, 5.0))
    z0 = model_parameter("z0", softbounds=(BEAD_RADIUS, _H - BEAD_RADIUS))
    tilt = model_parameter("tilt")
    walls = model_parameter("walls")
    hydrodynamics = model_parameter("hydrodynamics", objects=list(levels.LIVE))
    side_by_side = param.Boolean(False, doc="run the same fiber with and without walls")
    speed = param.Number(2000.0, bounds=(10.0, 20000.0), doc="simulated time per second of play (t0/s)")
    channel_um = param.Number(250.0, bounds=(1.0, 1e5), doc="physical channel width h (µm)")
    vmax_mm_s = param.Number(1.0, bounds=(1e-3, 1e3), doc="physical maximal flow speed v_m (mm/s)")
    playing = param.Boolean(False, doc="the simulation is running")

    play = param.Action(lambda self: self.start(), label="Play")
    pause = param.Action(lambda self: self.stop(), label="Pause")
    step = param.Action(lambda self: self.request_step(), label="Step")
    reset = param.Action(lambda self: self.restart(), label="Reset")

    def __init__(self, **params):
        super().__init__(**params)
        self.h = float(fs.FiberModel().h)
        self.planes = tables.load()
        self.figures = Figures(self.h, self.planes)
        self._runs: list[Run | None] = [None, None]
        self._errors = ["", ""]
        self._notes = ["", ""]  # a preset whose replay could not be used (it runs live instead)
        self._scrubbed = False  # the time slider moved the shown time back: Play goes on from the end
        self._time_slider = None
        self._syncing_slider = False
        self._pushed = deque(maxlen=64)  # the time slider's latest values set here (a notebook's page echoes them)
        self._readout_due = True
        self._shown = [0.0, 0.0]  # simulated time shown, per slot
        self._traced = [0.0, 0.0]  # simulated time streamed to the traces, per slot
        self._flips_shown = [0, 0]
        self._closed = False
        self._applying_preset = False
        self._callback = None
        self._view = None
        self._step_until = 0.0
        self._last_tick: float | None = None
        self._page_seen: float | None = None  # the served page's last report (`watch_page`); None: not served
        self.frames_drawn = 0
        #: recent frames: drawing seconds, wall seconds between frames, simulated time shown per frame
        self.stats = {k: deque(maxlen=200) for k in ("draw", "interval", "advanced")}
        self._alert = pn.pane.Alert("", alert_type="warning", visible=False, sizing_mode="stretch_width")
        self._url_alert = pn.pane.Alert("", alert_type="warning", visible=False, sizing_mode="stretch_width")
        # the readout, a few times a second: a plain Bokeh Div (a new text is one property; an HTML pane's new text
        # costs Panel's pane machinery 25 times as much, and brings stylesheets linked from its CDN)
        self._readout = Div(text="", sizing_mode="stretch_width")
        self._explain = pn.pane.Markdown(PRESETS[self.preset][1], sizing_mode="stretch_width")
        self.param.watch(self._on_model_change, list(MODEL_KEYS))
        self.param.watch(lambda e: self._apply_preset(play=True), ["preset"])
        self.param.watch(lambda e: self._update_readout(), ["channel_um", "vmax_mm_s", "playing"])
        if self.preset != CUSTOM:
            self._apply_preset(play=False)
        else:
            self.restart()

    # ------------------------------------------------------------------ model and runs
    def slot_walls(self, slot: int) -> bool:
        """Whether the fiber in ``slot`` has walls: slot 0 is the chosen system, slot 1 its twin."""
        return bool(self.walls) ^ bool(slot)

    @property
    def runs(self) -> list[Run]:
        """The fibers now shown: the chosen system first, then its twin when side by side."""
        return [r for r in self._runs if r is not None]

    @property
    def time(self) -> float:
        """Simulated time shown of the chosen system's fiber (0 when there is none)."""
        return self._shown[0] if self._runs[0] is not None else 0.0

    @property
    def message(self) -> str:
        """The alerts now shown ('' when none)."""
        return "\n\n".join(a.object for a in (self._url_alert, self._alert) if a.visible)

    def restart(self) -> None:
        """Start the fiber(s) again, straight, from the current parameters; bad input becomes an alert.

        With a preset chosen, each fiber starts as the preset's replay (nothing computed until it plays past
        the replay's end); without its replay file it is computed live, and a note says why."""
        old = self._runs
        runs: list[Run | None] = [None, None]
        errors, notes = ["", ""], ["", ""]
        if not self._closed:
            for slot in range(2 if self.side_by_side else 1):
                walls = self.slot_walls(slot)
                label = "walls" if walls else "no walls"
                try:
                    model = fs.FiberModel(**{**self._model_params(), "walls": walls})
                    if self.preset != CUSTOM:
                        try:
                            runs[slot] = runner.acquire(model, replay=load_replay(self.preset, walls))
                        except (OSError, ValueError) as exc:
                            notes[slot] = f"**No replay of this preset ({label}): it is computed live.** {exc}"
                    if runs[slot] is None:
                        runs[slot] = runner.acquire(model)
                except (fs.ParameterError, ValueError) as exc:
                    errors[slot] = f"**Cannot start the fiber ({label}).** {exc}"
        self._runs, self._errors, self._notes = runs, errors, notes
        for run in old:
            runner.release(run, id(self))
        self._shown, self._traced, self._flips_shown = [0.0, 0.0], [0.0, 0.0], [0, 0]
        self._scrubbed = False
        self._readout_due = True  # the readout follows the first frame that moves, then every 6th
        with pn.io.hold():
            if self.side_by_side and self.figures.add_twin() and self._view is not None:
                self._twin.objects = layout.fiber_views(self.figures, 1)
            self.figures.set_model(self.N, self.A, self.walls, self.side_by_side, self.hydrodynamics)
            for slot, run in enumerate(runs):
                self.figures.clear(slot)
                self.figures.show_beads(slot, None if run is None else run.state(0.0)[1])
            if self._view is not None:
                self._twin.visible = self._twin_download.visible = self.side_by_side
            self._update_alert()
            if self.playing and not self.runs:
                self.playing = False
            self._update_readout()
            self._sync_slider()

    def _model_params(self) -> dict:
        return dict(N=self.N, A=self.A, z0=self.z0, walls=self.walls, hydrodynamics=self.hydrodynamics, tilt=self.tilt)

    def _on_model_change(self, *events) -> None:
        if not self._applying_preset and self.preset != CUSTOM:
            wanted = PRESETS[self.preset][0]
            if any(getattr(self, k) != v for k, v in wanted.items() if k in MODEL_KEYS):
                self._applying_preset = True
                try:
                    self.preset = CUSTOM
                finally:
                    self._applying_preset = False
                self._explain.object = PRESETS[CUSTOM][1]
        if not self._applying_preset:
            self.restart()

    def _apply_preset(self, play: bool) -> None:
        """Set the chosen preset's parameters and start its replay; ``play``: and play it at once (a click)."""
        if self._applying_preset:
            return
        values, text = PRESETS[self.preset]
        self._explain.object = text
        if not values:
            return
        with pn.io.hold():  # the preset's controls, its replay's start and (playing) its first frame: one message
            self._applying_preset = True
            try:
                self.param.update(**{k: values[k] for k in PRESET_KEYS if k in values})
            finally:
                self._applying_preset = False
            self.restart()
            if play:
                self.start()
                if self.playing:
                    self.tick()

    def _update_alert(self) -> None:
        errors = [m for m in self._errors if m]
        msgs = errors + [m for m in self._notes if m]
        self._alert.object = "\n\n".join(msgs)
        self._alert.alert_type = "warning" if all("wall contact" in m for m in errors) else "danger"
        self._alert.visible = bool(msgs)

    def apply_url(self, args: dict) -> list[str]:
        """Set the parameters from URL arguments (``pn.state.session_args``); show and return what was refused."""
        values, problems = url_values(args, self)
        if values:
            self.param.update(**values)
        self._url_alert.object = "\n\n".join(problems)
        self._url_alert.visible = bool(problems)
        return problems

    # ------------------------------------------------------------------ playing
    def start(self) -> None:
        """Play: the shown time moves on at ``speed`` while the runs compute ahead of it. After the time slider
        moved the view back (`seek`), play goes on from the end of what is computed."""
        if self._scrubbed:
            self._show_at(math.inf)
            self._scrubbed = False
        self.playing = any(not (r.done and self._shown[s] >= r.time) for s, r in enumerate(self._runs) if r)
        if self.playing:
            self._start_callback()

    def seek(self, t: float) -> float:
        """Show the fibers at simulated time ``t`` (the time slider): anywhere in what is computed so far, the
        replay of a preset included; pauses. Return the time shown (``t`` clipped to what is computed)."""
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise ValueError(f"seek: the time must be a number, not {t!r}") from None
        if math.isnan(t):
            raise ValueError("seek: the time must be a number, not NaN")
        if self.playing or time.perf_counter() < self._step_until:
            self.stop()
        self._show_at(t)
        self._scrubbed = any(self._shown[s] < r.time for s, r in enumerate(self._runs) if r is not None)
        return self.time

    def _show_at(self, t: float) -> None:
        """Draw every fiber afresh at ``t`` (clipped to 0 … its computed time): beads, traces and flips until then."""
        with pn.io.hold():
            for slot, run in enumerate(self._runs):
                if run is None:
                    continue
                self.figures.clear(slot)
                self._traced[slot], self._flips_shown[slot] = -math.inf, 0
                self._draw(slot, run, min(max(t, 0.0), run.time), full=True)
            self._update_readout()
            self._sync_slider()

    def _sync_slider(self) -> None:
        """The time slider: its end at what is computed, its value at the time shown."""
        slider = self._time_slider
        if slider is None:
            return
        end = max(max((r.time for r in self.runs), default=0.0), 1.0)  # a slider needs start < end
        value = min(self.time, end)
        if slider.end == end and slider.value == value:
            return
        self._syncing_slider = True
        try:
            if end < slider.end:
                slider.param.update(value=value, end=end)
            else:
                slider.param.update(end=end, value=value)
            self._pushed.append(value)
        finally:
            self._syncing_slider = False

    def _on_slider(self, event) -> None:
        if not self._syncing_slider:
            self.seek(event.new)

    def _on_slider_move(self, event) -> None:
        """The page's handle moves (a drag, before its release seeks: `_on_slider`): pause without moving the
        handle, so that playback no longer sets it back under the pointer. A move within one step is not a drag, nor
        is a value set here coming back late (a notebook's page sends the changes it applied back to the kernel)."""
        if self._syncing_slider or not self._wanted() or abs(event.new - event.old) <= event.obj.step:
            return
        if not any(math.isclose(event.new, v, rel_tol=1e-12, abs_tol=1e-9) for v in self._pushed):
            self.stop(follow=False)

    def stop(self, follow: bool = True) -> None:
        """Pause; ``follow``: the time slider shows the time shown (else it stays where the page put it)."""
        self.playing = False
        self._step_until = 0.0
        for run in self.runs:
            run.unwant(id(self))
        if follow:
            self._sync_slider()

    def request_step(self) -> None:
        """Play one second, then pause."""
        if self.runs:
            self._step_until = time.perf_counter() + 1.0
            self._start_callback()

    def _wanted(self) -> bool:
        return self.playing or time.perf_counter() < self._step_until

    def _start_callback(self) -> None:
        if self._callback is not None or self._closed:
            return
        self._last_tick = None
        # Panel's periodic callback, in the background: a frame does not mark the page busy (each busy change
        # would reach every session's busy indicator)
        self._callback = pn.io.PeriodicCallback(callback=self.tick, period=FRAME_MS, background=True)
        try:
            self._callback.start()
        except Exception:  # no event loop (a plain script): call tick() yourself
            self._callback = None

    def _stop_callback(self) -> None:
        if self._callback is not None:
            self._callback.stop()
            self._callback = None

    def tick(self) -> bool:
        """One frame: move the shown time on, send what changed; return whether a fiber moved."""
        now = time.perf_counter()
        wall = min(now - self._last_tick, 0.25) if self._last_tick is not None else FRAME_MS / 1000.0
        self._last_tick = now
        if self._closed or not self._wanted():
            for run in self.runs:
                run.unwant(id(self))
            self._stop_callback()
            if self.playing:
                self.playing = False
            return False
        if self._page_seen is not None and now - self._page_seen > PAGE_GONE_S:
            for run in self.runs:  # the page is gone (or hidden and throttled): nothing is computed or sent
                run.unwant(id(self))
            return False
        moved = False
        with pn.io.hold():
            for slot, run in enumerate(self._runs):
                if run is None:
                    continue
                shown = self._shown[slot]
                run.want(id(self), shown + self.speed * LEAD_S, self.speed)
                # at the chosen speed while half the lead is computed, else as fast as it is computed: smoothly, a
                # chunk behind the computing
                ahead = run.time - shown >= 0.5 * self.speed * LEAD_S
                rate = self.speed if ahead else min(self.speed, run.progress() or self.speed)
                target = min(shown + rate * wall, run.time)
                if target > shown:
                    moved = True
                    self._draw(slot, run, target)
                    if slot == 0:
                        self.stats["advanced"].append(target - shown)
                if run.done and target >= run.time and not self._errors[slot]:
                    self._errors[slot] = readout.event_message(run, run.sim.event, run.error)
                    self._update_alert()
            if moved:
                self.frames_drawn += 1
                self.stats["draw"].append(time.perf_counter() - now)
                self.stats["interval"].append(wall)
            if self.frames_drawn % 6 == 0 or not moved or self._readout_due:
                self._readout_due = self._readout_due and not moved
                self._update_readout()
                self._sync_slider()
        if all(r.done and self._shown[s] >= r.time for s, r in enumerate(self._runs) if r is not None):
            self.playing = False
        return moved

    def _draw(self, slot: int, run: Run, target: float, full: bool = False) -> None:
        """Send the frame of ``slot`` at simulated time ``target``: beads, new trace samples, new flips
        (``full``: the traces and the Γ diagram's star now, whatever the frame)."""
        fig = self.figures
        self._shown[slot] = target
        if full or self.frames_drawn % TRACE_EVERY == 0:  # each trace repaint costs the browser: a few a second
            t, zm, kappa = run.history(self._traced[slot], target)
            self._traced[slot] = target
            if len(t):
                new = {"t": t.tolist(), "z_m": zm.tolist(), "kappa": kappa.tolist()}  # inline, not binary buffers
                fig.trace[slot].stream(new, rollover=TRACE_LENGTH)
        ts, pos, flips = run.state(target)
        fig.show_beads(slot, pos)
        if len(flips) > self._flips_shown[slot]:
            new = flips[self._flips_shown[slot] :]
            before = flips[self._flips_shown[slot] - 1].time if self._flips_shown[slot] else math.nan
            t_f = [f.time for f in new]
            z_f = [f.z_f for f in new]
            inv_tau = (1.0 / np.diff(np.r_[before, t_f])).tolist()
            fig.flips[slot].stream(
                {"t": t_f, "z_f": z_f, "z_tau": list(z_f), "inv_tau": inv_tau, "A": [run.model.A] * len(new)}
            )
            self._flips_shown[slot] = len(flips)
        if full or self.frames_drawn % (2 * TRACE_EVERY) == 0:
            z_m = float(run.history(-math.inf, target)[1][-1])
            fig.star[slot].data = {"A": [run.model.A], "z": [min(max(z_m, 0.0), self.h / 2)]}

    # ------------------------------------------------------------------ readouts
    def mode_estimate(self, gamma: float | None, walls: bool) -> str:
        """The paper's mode for this Γ (N = 10 thresholds)."""
        return readout.mode_name(gamma, walls, self.planes.gamma0, self.planes.gamma1)

    def _scale(self) -> PhysicalScale:
        return PhysicalScale(
            channel_width_m=self.channel_um * 1e-6, max_speed_m_s=self.vmax_mm_s * 1e-3, h_reduced=self.h
        )

    @property
    def fps(self) -> float | None:
        """Frames drawn per second while playing (the recent frames), None before there are any."""
        iv = list(self.stats["interval"])[-40:]
        return len(iv) / float(np.sum(iv)) if iv else None

    @property
    def simulated_speed(self) -> float | None:
        """Simulated time shown per second of play (the recent frames), None before there are any."""
        iv, adv = list(self.stats["interval"])[-40:], list(self.stats["advanced"])[-40:]
        return float(np.sum(adv)) / float(np.sum(iv)) if iv and adv else None

    def readout_values(self, slot: int = 0) -> dict:
        """The readout quantities of one fiber at the time shown, reduced and physical; {} without it."""
        run = self._runs[slot]
        if run is None:
            return {}
        speed = self.simulated_speed if self.playing else None
        thresholds = (self.planes.gamma0, self.planes.gamma1)
        return readout.readout_values(run, run.state(self._shown[slot]), self.h, self._scale(), thresholds, speed)

    def _update_readout(self) -> None:
        cols = [self.readout_values(s) for s in range(2) if self._runs[s] is not None]
        state = "playing" if self.playing else "paused"
        fps = self.fps if self.playing else None
        with pn.io.hold():  # held: a text set outside a hold, then again inside one by the same callback (pause, then
            # seek: a tap on the time slider during play), did not reach the page
            self._readout.text = readout.readout_html(cols, state, fps, self.frames_drawn, self._scale())

    @property
    def readout_text(self) -> str:
        """The readout as sent to the page (HTML)."""
        return self._readout.text

    # ------------------------------------------------------------------ export
    def netcdf_bytes(self, slot: int = 0) -> io.BytesIO:
        """The trajectory of one fiber computed so far, as NetCDF bytes in fibersim's format."""
        run = self._runs[slot]
        if run is None:
            raise ValueError("no fiber to export: fix the input first")
        return run.netcdf_bytes()

    def filename(self, slot: int = 0) -> str:
        """Name of the NetCDF download for ``slot``."""
        sysname = "walls" if self.slot_walls(slot) else "nowalls"
        return f"fiber_N{self.N}_A{self.A:g}_z0{self.z0:g}_{self.hydrodynamics}_{sysname}.nc"

    # ------------------------------------------------------------------ layout and lifetime
    def panel(self) -> pn.viewable.Viewable:
        """The whole explorer, controls beside the plots: served by app/app.py, displayed in Jupyter."""
        if self._view is None:
            controls, self._download, self._twin_download, self._time_slider = layout.control_column(self, MODEL_KEYS)
            self._time_slider.param.watch(self._on_slider, "value_throttled")
            self._time_slider.param.watch(self._on_slider_move, "value")
            self._sync_slider()
            readout_pane = pn.pane.Bokeh(self._readout, sizing_mode="stretch_width")
            info = pn.Column(self._url_alert, self._alert, self._explain, readout_pane, min_width=360, max_width=520)
            main, self._twin = layout.plots_view(self, info)
            # controls beside the plots, above them where the page (or a notebook's cell) is too narrow for both
            self._view = pn.FlexBox(
                controls, main, flex_wrap="wrap", align_items="flex-start", sizing_mode="stretch_width"
            )
            self._twin.visible = self._twin_download.visible = self.side_by_side
            if pn.state.curdoc is not None and pn.state.curdoc.session_context is not None:
                pn.state.on_session_destroyed(lambda ctx: self.close())
        return self._view

    def __panel__(self):
        return self.panel()

    def watch_page(self, doc) -> None:
        """Have the served page in Bokeh Document ``doc`` report every 2 s that it is open; while it does not
        (a closed tab: its session lives on until the server discards it, 15-30 s later), nothing is computed."""
        beat = layout.page_heartbeat(doc)
        self._page_seen = time.perf_counter()  # the page is loading
        beat.on_change("tags", lambda attr, old, new: setattr(self, "_page_seen", time.perf_counter()))

    @property
    def active(self) -> bool:
        """True while the periodic callback runs or a run this explorer watches still computes for it."""
        return self._callback is not None or any(r.alive and r.watchers for r in self.runs)

    def close(self) -> None:
        """Stop playing and leave the runs (the last watcher out stops a run's thread): the session closed."""
        self._closed = True
        self.playing = False
        self._stop_callback()
        for run in self._runs:
            runner.release(run, id(self))
        self._runs = [None, None]


def warm_up() -> float:
    """Ready a server process: the default level's kernels (`app.runner.warm_up`) and every preset's replay read
    into memory (so that a preset plays at once); return the kernels' seconds. Once per process."""
    seconds = runner.warm_up()
    for name, models in replay_models().items():
        for model in models:
            try:
                load_replay(name, bool(model.walls))
            except (OSError, ValueError):  # a replay not shipped: that preset says so when picked
                pass
    return seconds


def url_values(args: dict, ex: param.Parameterized | None = None) -> tuple[dict, list[str]]:
    """Parse URL arguments (name → [bytes]) of `URL_PARAMETERS`: the values to set, and a message per refusal.

    Numbers must be finite and within the control's range (its softbounds, else its bounds); booleans are
    true/false (or 1/0, yes/no); the level is one of the live levels. Every message names the parameter,
    quotes the value (escaped) and gives the allowed range.
    """
    params = (ex or Explorer).param
    values, problems = {}, []
    for name in URL_PARAMETERS:
        if name not in args:
            continue
        raw = args[name][-1] if isinstance(args[name], list) else args[name]
        text = raw.decode(errors="replace") if isinstance(raw, bytes) else str(raw)
        p = params[name]
        shown = html.escape(text[:40] + ("…" if len(text) > 40 else ""))
        default = getattr(ex, name) if ex is not None else p.default
        try:
            values[name] = _parse(p, name, text)
        except ValueError as exc:
            problems.append(f"**URL parameter `{name}`:** “{shown}” {exc}; kept {default!r}.")
    return values, problems


def _parse(p: param.Parameter, name: str, text: str):
    """The value of URL text for parameter ``p``, or ValueError saying why not and what is allowed."""
    t = text.strip()
    if isinstance(p, param.Boolean):
        if t.lower() in ("true", "1", "yes", "on"):
            return True
        if t.lower() in ("false", "0", "no", "off"):
            return False
        raise ValueError("is not true or false")
    if isinstance(p, param.Selector):
        if t in p.objects:
            return t
        raise ValueError("is not " + allowed_range(p, name))
    lo, hi = p.get_soft_bounds()
    kind = "an integer" if isinstance(p, param.Integer) else "a number"
    allowed = f"allowed: {kind} from {lo:g} to {hi:g}"
    try:
        v = float(t)
    except ValueError:
        raise ValueError(f"is not a number; {allowed}") from None
    if not math.isfinite(v):
        raise ValueError(f"is not finite; {allowed}")
    if isinstance(p, param.Integer):
        if v != int(v):
            raise ValueError(f"is not an integer; {allowed}")
        v = int(v)
    if not lo <= v <= hi:
        raise ValueError(f"is out of range; {allowed}")
    return v
