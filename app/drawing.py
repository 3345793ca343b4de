"""The explorer's drawing: new states to the HoloViews streams, one secondary plot per frame (`Explorer`'s
drawing part).

`Drawing` is a mixin of `app.explorer.Explorer` and holds no state of its own: the streams (a ``Pipe`` for
the shape, bounded ``Buffer`` s for the traces), the pending samples and the dirty set are made in
``Explorer.__init__``. The shape is sent every frame; every other refresh costs the server and, more, the
browser, which repaints the whole plot, so the others are refreshed in turn, at most one per frame and each
at most every ``JOB_INTERVAL_S``.
"""

from __future__ import annotations

import time

import numpy as np

from fibersim.observables import curvature, distance_to_wall

from . import readout
from .frames import GOVERNOR

#: least time between two refreshes of a secondary plot (s); the shape is drawn every frame
JOB_INTERVAL_S = {"where": 0.3, "z_m": 0.3, "kappa": 0.3, "live": 0.5}
#: the refreshes that follow new flips
FLIP_JOBS = ("flips_zm", "flips_tau", "flips_trail")


class Drawing:
    """`draw` a frame and run the refresh jobs (a mixin of `app.explorer.Explorer`)."""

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
