"""The explorer's clock: a worker thread computes frames, a UI callback draws them (`Explorer`'s playing part).

`Playback` is a mixin of `app.explorer.Explorer` and holds no state of its own: the events, the worker, the
callback and the statistics it uses are made in ``Explorer.__init__``. Each tick (every ``FRAME_MS``, on the UI
thread) draws what the worker computed (`app.drawing.Drawing.draw`) and then asks the worker for the next
frame; each frame's computing stays within a compute budget (`compute_budget`) so the frame rate holds for any
``N``; with several sessions in one server, ticks are skipped fairly (`app.frames.GOVERNOR`). `close` stops
both when the browser session is destroyed.
"""

from __future__ import annotations

import threading
import time
import traceback

import numpy as np
import panel as pn

from . import document
from .drawing import FLIP_JOBS, JOB_INTERVAL_S
from .frames import (
    DEBUG,
    FRAME_MS,
    GOVERNOR,
    LIVE,
    MAX_COMPUTE_S,
    MIN_COMPUTE_S,
    SESSIONS_SHARE,
    SessionTick,
    nice_step,
)
from .runner import warm_up


class Playback:
    """Play, pause, step and close; the worker thread and the UI tick (a mixin of `app.explorer.Explorer`)."""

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
            if DEBUG and self.frames_drawn % 40 == 39:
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

    def use_document(self, doc) -> None:
        """Batch the frames for this Bokeh Document (done by `panel` when served; benchmarks call it)."""
        self._doc = doc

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
