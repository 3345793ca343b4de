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

No physics lives here: everything is computed by ``fibersim``. The frame clock (period, compute budgets,
the process-wide governor) is in `app.frames`, the layout in `app.layout`, the readout in `app.readout`, the
streams' payloads in `app.payloads`, the document batching in `app.document`, the plots in `app.plots` and
the simulation side (one `runner.Run` per fiber, its NetCDF export) in `app.runner`.
"""

from __future__ import annotations

import io
import os
import threading
import time
import traceback
from collections import deque

import holoviews as hv
import numpy as np
import panel as pn
import param

import fibersim as fs
from fibersim.observables import curvature, distance_to_wall
from fibersim.units import HYDRO_LEVELS, PhysicalScale

from . import document, layout, readout, tables
from .frames import FRAME_MS, GOVERNOR, LIVE, MAX_COMPUTE_S, MIN_COMPUTE_S, SESSIONS_SHARE, SessionTick, nice_step
from .payloads import TRACE_LENGTH, fiber_payload, flip_payload, trace_buffer
from .presets import CUSTOM, PRESET_KEYS, PRESETS
from .runner import Run, warm_up

hv.extension("bokeh", logo=False)

__all__ = ["MODEL_KEYS", "TRACE_LENGTH", "URL_PARAMETERS", "Explorer"]

#: the controls that restart the fiber
MODEL_KEYS = ("N", "A", "z0", "walls", "hydrodynamics", "tilt", "side_by_side")
#: least time between two refreshes of a secondary plot (s); the shape is drawn every frame
JOB_INTERVAL_S = {"where": 0.3, "z_m": 0.3, "kappa": 0.3, "live": 0.5}
#: the refreshes that follow new flips
FLIP_JOBS = ("flips_zm", "flips_tau", "flips_trail")
#: the parameters carried in the served app's URL
URL_PARAMETERS = ("N", "A", "z0", "tilt", "walls", "hydrodynamics", "side_by_side", "speed")
_DEBUG = bool(os.environ.get("FIBERSIM_APP_DEBUG"))


class Explorer(pn.viewable.Viewer):
    """Live explorer of a flexible fiber in Poiseuille flow: shape, migration, modes, walls vs no walls."""

    preset = param.Selector(default=CUSTOM, objects=list(PRESETS), doc="one of the paper's cases")
    N = param.Integer(10, bounds=(3, 30), doc="number of beads")
    A = param.Number(0.2, bounds=(0.01, 5.0), doc="bending stiffness A / (f0 d²)")
    z0 = param.Number(10.0, softbounds=(0.5, 49.5), doc="initial height of the fiber's centre (channel 0 … 50)")
    tilt = param.Number(0.0, softbounds=(-90.0, 90.0), doc="initial angle to the flow (degrees)")
    walls = param.Boolean(True, doc="walls at z = 0 and z = h")
    hydrodynamics = param.Selector(default="fts", objects=list(HYDRO_LEVELS), doc="hydrodynamic level")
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
        if _DEBUG:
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
            for name in ("flips_zm", "flips_tau", "flips_trail"):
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

    # ------------------------------------------------------------------ playing
    def start(self) -> None:
        """Play: the worker advances the fiber(s) frame after frame."""
        self.playing = any(not r.done for r in self.runs)
        if self.playing:
            self._ensure_worker()

    def stop(self) -> None:
        """Pause."""
        self.playing = False
        self._step_frames = 0

    def request_step(self) -> None:
        """Play one second (``speed`` of simulated time, at most), then pause."""
        if any(not r.done for r in self.runs):
            self._step_frames = int(round(1000 / FRAME_MS))
            self._ensure_worker()

    def _ensure_worker(self) -> None:
        if self._closed:
            return
        if self._worker is None:
            warm_up()
            self._worker = threading.Thread(target=self._work, name=f"fibersim-{id(self):x}", daemon=True)
            self._worker.start()
        if self._callback is None and self._view is not None:
            self._start_callback()
        if self._callback is not None and self._idle.is_set():
            self._go.set()

    def _wanted(self) -> bool:
        return (self.playing or self._step_frames > 0) and any(not r.done for r in self.runs)

    def _work(self) -> None:
        """Worker thread: compute one frame each time the UI asks for one."""
        while True:
            self._go.wait()
            self._go.clear()
            if self._stop.is_set():
                return
            self._idle.clear()
            try:
                self.compute_frame()
            except SystemError as exc:
                # seen once per few CI load tests: a compiled stepper "returned a result with an exception
                # set" (an interpreter-level fault, not the physics); the step was not taken, so the state
                # is the last good one and the next frame retries instead of stopping the run
                # keep what the kernel left set (CPython chains it as the cause) to find where it comes from
                cause = exc.__cause__ or exc.__context__
                seen = f"{type(exc).__name__}: {exc}"[:160]
                if cause is not None:
                    where = traceback.extract_tb(cause.__traceback__)[-1:] if cause.__traceback__ else []
                    seen += f" <- {type(cause).__name__}: {cause}"[:160] + "".join(
                        f" at {f.filename.rsplit('/', 1)[-1]}:{f.lineno} {f.name}" for f in where
                    )
                self._transient_faults.append(seen)
            except Exception as exc:  # never let the worker die silently
                self._errors[0] = f"**The simulation failed:** {type(exc).__name__}: {exc}"
                self.playing = False
            finally:
                self._idle.set()

    def compute_budget(self) -> float:
        """Compute seconds for the next frame: what 85 % of the frame leaves after the tick, 10 to 20 ms.

        Scaled down while the computing is not done when the next tick comes (the interpreter lock
        is shared with the event loop: the websocket, the other plots), back up slowly while it is.
        """
        ticks = list(self.stats["tick"])[-20:] or list(self.stats["draw"])[-20:]
        tick = float(np.mean(ticks)) if ticks else 0.01
        return float(np.clip(self._budget_scale * (0.85 * FRAME_MS / 1000.0 - tick), MIN_COMPUTE_S, MAX_COMPUTE_S))

    def compute_frame(self) -> None:
        """Advance every live fiber by one frame (``speed × FRAME_MS``), within the compute budget."""
        runs = [r for r in self.runs if not r.done]
        if not runs:
            return
        t0 = time.perf_counter()
        span = self.speed * FRAME_MS / 1000.0
        budget = self.compute_budget() / len(runs)
        for run in runs:
            run.advance(span, budget, nice_step(min(span, run.rate * budget) / 2.0))
        self._compute_end = time.perf_counter()
        self.stats["compute"].append(self._compute_end - t0)
        GOVERNOR.spend(self.stats["compute"][-1])

    def _tick(self) -> None:
        """UI thread, every frame: draw what the worker computed, then ask it for the next frame."""
        if self._closed:
            return
        if self._doc is None:
            self._doc = pn.state.curdoc  # a notebook's document, known once the view is shown
        now = time.perf_counter()
        late = self._last_tick is not None and now - self._last_tick > 2.5 * FRAME_MS / 1000.0
        if self._last_tick is not None and self._wanted():
            # the frame's computing ran into this tick (or past it): shorter next time; else a little longer
            scale = self._budget_scale
            self._budget_scale = max(0.5, 0.9 * scale) if not self._idle.is_set() else min(1.0, 1.02 * scale)
        self._last_tick = now
        if self._backlog():
            self._skips["backlog"] += 1
            return  # the previous frame's refreshes still wait on the event loop: no new frame on top
        starved = now - self._last_frame > 2.0 * len(LIVE) * FRAME_MS / 1000.0  # fair: each session its turn
        if len(LIVE) > 1 and (late or GOVERNOR.busy() > SESSIONS_SHARE) and not starved:
            self._skips["shared"] += 1
            return  # several sessions and the event loop falls behind: skip a frame, let it (and HTTP) breathe
        ready = self._ready()
        if ready and not self._was_ready:  # the page has loaded: bring every plot up to date
            for slot in range(2 if self._twin_used or self.side_by_side else 1):
                self._dirty.update((name, slot) for name in ("shape", *JOB_INTERVAL_S, *FLIP_JOBS))
        self._was_ready = ready
        wanted = self._wanted()
        if not self._idle.is_set():
            self._skips["computing"] += 1
        if self._idle.is_set():
            with self._batched(skip_recompute=wanted):  # its end sends the frame: part of the tick's time
                moved = self.draw(full=False, paused=not wanted)
            if moved:
                self.stats["tick"].append(time.perf_counter() - now)
                self._last_frame = now
            if _DEBUG and self.frames_drawn % 40 == 39:
                st = {k: round(1000 * float(np.mean(list(v)[-40:])), 1) for k, v in self.stats.items() if v}
                print(
                    f"fibersim app: frames {self.frames_drawn}, mean ms {st}, skipped ticks {self._skips}", flush=True
                )
            if self._step_frames > 0:
                self._step_frames -= 1
            if self.playing and not any(not r.done for r in self.runs):
                self.playing = False
            if self._wanted():
                self._go.set()

    def _ready(self) -> bool:
        """Whether stream updates reach the page now (`document.page_ready`)."""
        return document.page_ready(self._doc)

    def _backlog(self) -> int:
        """Callbacks waiting on the served document's event loop (`document.backlog`)."""
        return document.backlog(self._doc)

    def advance_frame(self, full: bool = False) -> None:
        """Compute and draw one frame in the calling thread (tests, benchmarks, scripts)."""
        warm_up()
        self.compute_frame()
        with self._batched(skip_recompute=not full):
            self.draw(full=full)

    def _batched(self, skip_recompute: bool):
        """One frame's stream updates as one batch (`document.FrameBatch`)."""
        return self._batch(self._doc, skip_recompute)

    def _new_models(self) -> None:
        """Called by a plot hook that added Bokeh models during a frame."""
        self._batch.models_added()

    # ------------------------------------------------------------------ drawing
    def draw(self, full: bool = True, paused: bool = False) -> bool:
        """Hand the new states to the streams; return whether a fiber moved.

        The shape is sent every frame; the other plots are refreshed in turn, one per frame, the one
        waiting longest first (about 5 times a second each), so that drawing a frame stays short.
        ``full`` refreshes them all now (tests, a stopped run); ``paused`` (no frames coming) two per call.
        """
        t0 = time.perf_counter()
        k = self._frame
        self._frame += 1
        moved = False
        ready = self._ready()
        for slot, run in enumerate(self._runs):
            if run is None:
                continue
            times, pos, t_now, pos_now, n_flips, event, error = run.take()
            if len(times):
                pend = self._pending[slot]
                pend["z_m"].append((times, np.asarray(distance_to_wall(pos, self.h), dtype=float)))
                pend["kappa"].append((times, np.nan_to_num(np.asarray(curvature(pos), dtype=float))))
                self._dirty.update({("z_m", slot), ("kappa", slot)})
            if run.drawn_time != t_now:
                run.drawn_time = t_now
                moved = True
                self._latest[slot] = self._fiber_data(run, slot, pos_now)
                if ready:
                    self._shape[slot].send(self._latest[slot])
                else:
                    self._dirty.add(("shape", slot))
                self._dirty.update({("where", slot), ("live", slot)})
            if n_flips != run.drawn_flips:
                run.drawn_flips = n_flips
                self._flip_payload[slot] = self._flip_data(run, run.flips(n_flips))
                self._dirty.update({("flips_zm", slot), ("flips_tau", slot), ("flips_trail", slot)})
            if (event is not None or error is not None) and not self._errors[slot]:
                self._errors[slot] = readout.event_message(run, event, error)
                self._update_alert()
                full = True
        now = time.perf_counter()
        jobs = sorted(self._dirty, key=lambda j: self._job_last.get(j, 0.0))
        if not ready:
            jobs = []  # a client that has not loaded the page: HoloViews could only defer the refreshes
            for pend in self._pending:
                for chunks in pend.values():
                    del chunks[:-50]  # bounded meanwhile: the latest samples only
        elif not full and now < self._jobs_after:
            jobs = []  # just restarted: let the new shape reach the screen first
        elif not full and paused:
            jobs = jobs[:2]
        elif not full:
            jobs = [j for j in jobs if now - self._job_last.get(j, 0.0) >= JOB_INTERVAL_S.get(j[0], 0.0)][:1]
        for job in jobs:
            self._run_job(job)
        if moved:
            self.frames_drawn += 1
            now = time.perf_counter()
            if self._last_draw is not None:
                self.stats["interval"].append(now - self._last_draw)
            self._last_draw = now
            self.stats["draw"].append(now - t0)
            GOVERNOR.spend(now - t0)
        else:
            self._last_draw = None
        if full or paused or (moved and k % 5 == 3):
            self._update_readout()
        return moved

    def _run_job(self, job: tuple[str, int]) -> None:
        name, slot = job
        self._dirty.discard(job)
        self._job_last[job] = time.perf_counter()
        if name == "shape":
            self._shape[slot].send(self._latest[slot])
        elif name == "where":
            self._where[slot].send(self._latest[slot])
        elif name == "live":
            self._live[slot].send(self._latest[slot])
        elif name in ("z_m", "kappa"):
            chunks = self._pending[slot][name]
            buffer = (self._zm if name == "z_m" else self._kappa)[slot]
            if name in self._stale[slot]:  # the trace of the previous fiber
                self._stale[slot].discard(name)
                buffer.clear()
            if chunks:
                t_new, y_new = np.concatenate([c[0] for c in chunks]), np.concatenate([c[1] for c in chunks])
                buffer.send({"t": t_new, name: y_new})
                self._pending[slot][name] = []
        else:
            getattr(self, "_" + name)[slot].send(self._flip_payload[slot])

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

    def use_document(self, doc) -> None:
        """Batch the frames for this Bokeh Document (done by `panel` when served; benchmarks call it)."""
        self._doc = doc

    def __panel__(self):
        return self.panel()

    def _start_callback(self) -> None:
        if self._callback is not None or self._closed:
            return
        doc = pn.state.curdoc
        if doc is not None and doc.session_context is not None:
            # served: a Bokeh session callback (Panel's would defer its own start, forever for a client that
            # never reports the page as loaded, and keep the closed session from being discarded)
            self._callback = SessionTick(doc, self._tick, FRAME_MS)
            return
        try:  # a notebook: Panel's callback on the kernel's event loop
            self._callback = pn.state.add_periodic_callback(self._tick, period=FRAME_MS, start=True)
        except Exception:  # no event loop (a plain script): drive it with advance_frame()
            self._callback = None

    # ------------------------------------------------------------------ cleanup
    @property
    def active(self) -> bool:
        """True while the worker thread or the periodic callback is alive."""
        cb = self._callback is not None and bool(getattr(self._callback, "running", False))
        return cb or (self._worker is not None and self._worker.is_alive())

    def close(self) -> None:
        """Stop the simulation, its worker thread and the periodic callback (the session was closed)."""
        self._closed = True
        LIVE.discard(self)
        self.playing = False
        self._step_frames = 0
        self._stop.set()
        self._go.set()
        if self._callback is not None:
            try:
                self._callback.stop()
            except Exception:
                pass
        if self._worker is not None and self._worker is not threading.current_thread():
            self._worker.join(timeout=2.0)
        self._runs = [None, None]
        self._forget_links()

    def _forget_links(self) -> None:
        """Drop this view's widgets from Panel's process-wide link registry.

        ``panel.links.Callback.registry`` is a WeakKeyDictionary whose values (an
        EditableFloatSlider's slider → text-input jslink) refer back to their key,
        so the entries of a closed session would never be freed, and with them
        the whole session (its explorer, plots and document).
        """
        from panel.links import Callback

        if self._view is None:
            return
        mine = {id(o) for o in self._view.select()}
        for key in [k for k in list(Callback.registry.keys()) if id(k) in mine]:
            Callback.registry.pop(key, None)
