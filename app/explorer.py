"""The live fiber explorer: a ``param.Parameterized`` whose parameters are the app's controls.

``Explorer()`` is the whole app for one browser session or one notebook cell:

* its parameters (``N``, ``A``, ``z0``, ``walls``, ``hydrodynamics``, ``tilt``,
  ``speed``, ``preset``, ``side_by_side`` and the physical channel) are the
  controls; changing one restarts the fiber at once;
* a worker thread advances the fiber (`runner.Run`, one, or two when the walls
  and no-walls systems run side by side) off the UI thread, one frame at a
  time, each frame within a compute budget so that the frame rate holds for
  any ``N`` (the readout shows the simulated speed actually reached);
* a periodic callback on the UI thread (every ``FRAME_MS``) hands the new states
  to the HoloViews streams — a ``Pipe`` for the shape, bounded ``Buffer`` s for
  the traces — and asks the worker for the next frame. The other plots are
  refreshed in turn, at most one per frame (each about 3 times a second, the
  Γ diagram's live point twice a second): every refresh costs the server and,
  more, the browser, which repaints the whole plot;
* `close` (called when the browser session is destroyed) stops both.

No physics lives here: everything is computed by ``fibersim``. This module holds the parameters, the
restart and the readouts; the worker and the tick are `app.playback.Playback`, the drawing of a frame
`app.drawing.Drawing` (both mixins of `Explorer`). The frame clock (period, compute budgets, the
process-wide governor) is in `app.frames`, the layout in `app.layout`, the readout in `app.readout`, the
streams' payloads in `app.payloads`, the document batching in `app.document`, the plots in `app.plots` and
the simulation side (one `runner.Run` per fiber, its NetCDF export) in `app.runner`.
"""

from __future__ import annotations

import io
import threading
import time
from collections import deque

import holoviews as hv
import numpy as np
import panel as pn
import param

import fibersim as fs
from fibersim import levels
from fibersim.model import model_parameter
from fibersim.units import BEAD_RADIUS, PhysicalScale

from . import document, layout, readout, tables
from .drawing import FLIP_JOBS, Drawing
from .frames import DEBUG, FRAME_MS, LIVE
from .payloads import TRACE_LENGTH, fiber_payload, flip_payload, trace_buffer
from .playback import Playback
from .presets import CUSTOM, PRESET_KEYS, PRESETS
from .runner import Run, warm_up

hv.extension("bokeh", logo=False)

__all__ = ["MODEL_KEYS", "TRACE_LENGTH", "URL_PARAMETERS", "Explorer", "warm_up"]

#: the controls that restart the fiber
MODEL_KEYS = ("N", "A", "z0", "walls", "hydrodynamics", "tilt", "side_by_side")
#: the channel width the app runs (the model's default)
_H = fs.FiberModel.param["h"].default
#: the parameters carried in the served app's URL
URL_PARAMETERS = ("N", "A", "z0", "tilt", "walls", "hydrodynamics", "side_by_side", "speed")


class Explorer(Playback, Drawing, pn.viewable.Viewer):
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
        self._runs: list[Run | None] = [None, None]
        self._errors = ["", ""]
        self._closed = False
        self._applying_preset = False
        self._step_frames = 0
        self._frame = 0
        self._go = threading.Event()
        self._idle = threading.Event()
        self._idle.set()
        self._stop = threading.Event()
        self._worker: threading.Thread | None = None
        self._callback = None
        self._view = None
        self._doc = None  # the Bokeh Document showing the explorer, once there is one
        self._batch = document.FrameBatch()
        self._last_draw = None
        self._last_tick = None
        self._was_ready = True
        self._budget_scale = 1.0  # of the compute budget, lowered while the computing delays the ticks
        self._compute_end = 0.0
        self._last_frame = 0.0  # when this session last drew a frame (perf_counter)
        self._skips = {"backlog": 0, "shared": 0, "computing": 0}  # ticks without a frame, and why
        self._transient_faults: deque = deque(maxlen=20)  # interpreter-level faults a frame retried past
        LIVE.add(self)
        #: recent frames: compute (worker) and draw (UI) seconds, and the interval between drawn frames
        self.stats = {k: deque(maxlen=400) for k in ("compute", "draw", "tick", "interval")}
        self.frames_drawn = 0
        # streams, per slot (0: the chosen system, 1: its twin when side by side)
        pipe = hv.streams.Pipe
        self._shape = [pipe(data=self._fiber_data(None, s)) for s in range(2)]  # every frame
        self._where = [pipe(data=self._fiber_data(None, s)) for s in range(2)]  # the channel view
        self._live = [pipe(data=self._fiber_data(None, s)) for s in range(2)]  # the Γ diagram's star
        self._zm = [trace_buffer("z_m") for _ in range(2)]
        self._kappa = [trace_buffer("kappa") for _ in range(2)]
        self._flips_zm = [pipe(data=self._flip_data(None, [])) for _ in range(2)]
        self._flips_tau = [pipe(data=self._flip_data(None, [])) for _ in range(2)]
        self._flips_trail = [pipe(data=self._flip_data(None, [])) for _ in range(2)]
        self._model_pipe = pipe(data=self._model_data())
        self._pending = [self._empty_pending() for _ in range(2)]
        self._latest: list[dict] = [self._fiber_data(None, s) for s in range(2)]
        self._stale: list[set[str]] = [set(), set()]  # trace buffers still holding the previous fiber
        self._twin_used = False
        self._jobs_after = 0.0  # no secondary refreshes before this time (perf_counter)
        self._flip_payload: list[dict | None] = [None, None]
        self._dirty: set[tuple[str, int]] = set()
        self._job_last: dict[tuple[str, int], float] = {}
        self._alert = pn.pane.Alert("", alert_type="warning", visible=False, sizing_mode="stretch_width")
        self._readout = pn.pane.HTML("", sizing_mode="stretch_width")
        self._explain = pn.pane.Markdown(PRESETS[self.preset][1], sizing_mode="stretch_width")
        self.param.watch(self._on_model_change, list(MODEL_KEYS))
        self.param.watch(self._on_preset, ["preset"])
        self.param.watch(lambda e: self._update_readout(), ["channel_um", "vmax_mm_s", "playing"])
        if self.preset != CUSTOM:
            self._on_preset(None)
        else:
            self.restart()

    @staticmethod
    def _empty_pending() -> dict:
        return {"z_m": [], "kappa": []}

    # ------------------------------------------------------------------ model and runs
    def slot_walls(self, slot: int) -> bool:
        """Whether the fiber in ``slot`` has walls: slot 0 is the chosen system, slot 1 its twin."""
        return bool(self.walls) ^ bool(slot)

    @property
    def runs(self) -> list[Run]:
        """The fibers now simulated: the chosen system first, then its twin when side by side."""
        return [r for r in self._runs if r is not None]

    @property
    def time(self) -> float:
        """Simulated time of the chosen system's fiber, as last computed (0 when there is none)."""
        run = self._runs[0]
        return float(run.snapshot[0]) if run is not None else 0.0

    @property
    def message(self) -> str:
        """The alert now shown ('' when none)."""
        return self._alert.object if self._alert.visible else ""

    def restart(self) -> None:
        """Start the fiber(s) again, straight, from the current parameters; bad input becomes an alert."""
        t0 = time.time()
        with self._batched(skip_recompute=True):  # no new Bokeh models: data and text only
            self._restart()
        if self._view is not None and self._twin.visible != self.side_by_side:
            self._twin.visible = self.side_by_side  # Panel may render the twin's models now: the normal path
            self._twin_download.visible = self.side_by_side
        if DEBUG:
            print(f"fibersim app: restart at {t0:.3f} took {time.time() - t0:.3f} s", flush=True)

    def _restart(self) -> None:
        runs: list[Run | None] = [None, None]
        errors = ["", ""]
        for slot in range(2 if self.side_by_side else 1):
            walls = self.slot_walls(slot)
            try:
                runs[slot] = Run(fs.FiberModel(**{**self._model_params(), "walls": walls}))
            except (fs.ParameterError, ValueError) as exc:
                errors[slot] = f"**Cannot start the fiber ({'walls' if walls else 'no walls'}).** {exc}"
        self._runs, self._errors = runs, errors
        self._step_frames = 0
        self._dirty.clear()
        for slot, run in enumerate(runs):
            self._pending[slot] = self._empty_pending()
            if run is None and slot == 1 and not self._twin_used:
                continue  # the twin was not running and still is not: nothing to redraw
            self._twin_used = self._twin_used or (slot == 1)
            # the shape now (the first new frame); the other plots follow, one per frame
            data = self._fiber_data(run, slot)
            if self._ready():
                self._shape[slot].send(data)
            else:
                self._dirty.add(("shape", slot))
            self._latest[slot], self._flip_payload[slot] = data, self._flip_data(run, [])
            # redraw only what shows something of the previous fiber
            buffers = (("z_m", self._zm[slot]), ("kappa", self._kappa[slot]))
            self._stale[slot] = {name for name, b in buffers if len(b.data["t"])}
            self._dirty.update((name, slot) for name in self._stale[slot] | {"where", "live"})
            for name in FLIP_JOBS:
                if len(getattr(self, "_" + name)[slot].data["t_f"]):
                    self._dirty.add((name, slot))
            if run is not None:
                run.drawn_time, run.drawn_flips = run.snapshot[0], 0
                run.take()
            if slot == 1 and run is None:
                self._twin_used = False
        self._model_pipe.send(self._model_data())
        self._update_alert()
        if self.playing and not self.runs:
            self.playing = False
        self._update_readout()
        self._jobs_after = time.perf_counter() + 0.15
        if self._callback is None:  # nobody ticks (a script, a test): draw the rest now
            for job in sorted(self._dirty):
                self._run_job(job)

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

    def _on_preset(self, *events) -> None:
        if self._applying_preset:
            return
        values, text = PRESETS[self.preset]
        self._explain.object = text
        if not values:
            return
        self._applying_preset = True
        try:
            self.param.update(**{k: values[k] for k in PRESET_KEYS if k in values})
        finally:
            self._applying_preset = False
        self.restart()

    def _update_alert(self) -> None:
        msgs = [m for m in self._errors if m]
        self._alert.object = "\n\n".join(msgs)
        self._alert.alert_type = "warning" if all("wall contact" in m for m in msgs) else "danger"
        self._alert.visible = bool(msgs)

    # -- stream payloads (`app.payloads`); the DynamicMaps in plots.py turn them into elements
    def _fiber_data(self, run: Run | None, slot: int, pos=None) -> dict:
        return fiber_payload(run, self.slot_walls(slot), self.h, pos)

    def _flip_data(self, run: Run | None, flips: list) -> dict:
        return flip_payload(run, flips, self.A)

    def _model_data(self) -> dict:
        return {
            "N": self.N,
            "A": self.A,
            "walls": self.walls,
            "side_by_side": self.side_by_side,
            "hydrodynamics": self.hydrodynamics,
        }

    # ------------------------------------------------------------------ readouts
    def mode_estimate(self, gamma: float | None, walls: bool) -> str:
        """The paper's mode for this Γ (N = 10 thresholds)."""
        return readout.mode_name(gamma, walls, self.planes.gamma0, self.planes.gamma1)

    def _scale(self) -> PhysicalScale:
        return PhysicalScale(
            channel_width_m=self.channel_um * 1e-6, max_speed_m_s=self.vmax_mm_s * 1e-3, h_reduced=self.h
        )

    def readout_values(self, slot: int = 0) -> dict:
        """The readout quantities of one fiber, reduced and physical (`readout.readout_values`); {} without it."""
        run = self._runs[slot]
        if run is None:
            return {}
        speed = run.achieved * (self.fps or 1000.0 / FRAME_MS) if self.playing else None
        thresholds = (self.planes.gamma0, self.planes.gamma1)
        return readout.readout_values(run, self.h, self._scale(), thresholds, len(self._shape[slot].data["x"]), speed)

    @property
    def fps(self) -> float | None:
        """Frames drawn per second while playing (from the recent intervals), None before there are any."""
        iv = list(self.stats["interval"])[-40:]
        return 1.0 / float(np.mean(iv)) if iv else None

    def _update_readout(self) -> None:
        cols = [self.readout_values(s) for s in range(2) if self._runs[s] is not None]
        state = "playing" if self.playing else "paused"
        fps = self.fps if self.playing else None
        self._readout.object = readout.readout_html(cols, state, fps, self.frames_drawn, self._scale())

    # ------------------------------------------------------------------ export
    def netcdf_bytes(self, slot: int = 0) -> io.BytesIO:
        """The trajectory of one fiber so far, as NetCDF bytes in fibersim's format (`runner.Run.netcdf_bytes`)."""
        run = self._runs[slot]
        if run is None:
            raise ValueError("no fiber to export: fix the input first")
        return run.netcdf_bytes()

    def filename(self, slot: int = 0) -> str:
        """Name of the NetCDF download for ``slot``."""
        sysname = "walls" if self.slot_walls(slot) else "nowalls"
        return f"fiber_N{self.N}_A{self.A:g}_z0{self.z0:g}_{self.hydrodynamics}_{sysname}.nc"

    # ------------------------------------------------------------------ layout
    def controls(self) -> pn.Column:
        """The control column."""
        column, self._download, self._twin_download = layout.control_column(self, MODEL_KEYS)
        return column

    def panel(self) -> pn.viewable.Viewable:
        """The whole explorer, controls beside the plots: served by app/app.py, displayed in Jupyter."""
        if self._view is not None:
            return self._view
        info = pn.Column(self._alert, self._explain, self._readout, min_width=380, sizing_mode="stretch_width")
        main, self._twin = layout.plots_view(self, info)
        self._view = pn.Row(self.controls(), main, sizing_mode="stretch_width")
        doc = pn.state.curdoc
        if doc is not None and doc.session_context is not None:
            self._doc = doc
            pn.state.on_session_destroyed(lambda ctx: self.close())
        self._start_callback()
        return self._view

    def __panel__(self):
        return self.panel()
