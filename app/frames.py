"""The explorer's frame clock: frame period and compute budgets, the process-wide frame governor, and the
periodic callback of a served session (no physics, no plots).
"""

from __future__ import annotations

import math
import os
import threading
import time
import weakref
from collections import deque

from panel.io.state import set_curdoc

#: UI frame period (ms): 25 frames per second (a late tick skips one: the mean stays above 20)
FRAME_MS = 40
#: largest compute time of one frame, all fibers together (s); the frame's rest is for drawing
MAX_COMPUTE_S = 0.020
#: least compute time of a frame, so that a loaded machine still moves the fiber
MIN_COMPUTE_S = 0.010
#: the explorers of this process that are not closed (several sessions share one event loop)
LIVE: weakref.WeakSet = weakref.WeakSet()
#: with several sessions, the share of the process's time (one interpreter lock) that frames may take
SESSIONS_SHARE = 0.6
#: FIBERSIM_APP_DEBUG set: the explorer prints restart times and frame statistics
DEBUG = bool(os.environ.get("FIBERSIM_APP_DEBUG"))


class Governor:
    """Time spent on frames by all sessions of this process over the last second (drawing and computing)."""

    def __init__(self, window: float = 1.0):
        self.window = window
        self._lock = threading.Lock()
        self._spent: deque = deque()

    def spend(self, seconds: float) -> None:
        with self._lock:
            self._spent.append((time.perf_counter(), seconds))

    def busy(self) -> float:
        """Fraction of the last ``window`` seconds spent on frames."""
        now = time.perf_counter()
        with self._lock:
            while self._spent and self._spent[0][0] < now - self.window:
                self._spent.popleft()
            return sum(s for _, s in self._spent) / self.window


GOVERNOR = Governor()


def nice_step(x: float) -> float:
    """The sampling interval: ``x`` rounded down to 1, 2 or 5 times a power of ten (a stable grid)."""
    if not (x > 0 and math.isfinite(x)):
        return 1.0
    e = math.floor(math.log10(x))
    m = x / 10**e
    return float((5 if m >= 5 else 2 if m >= 2 else 1) * 10**e)


class SessionTick:
    """A periodic callback on a served Bokeh document, run with Panel's current document set to it."""

    def __init__(self, doc, fn, period_ms: int):
        self._doc = doc

        def tick():
            with set_curdoc(doc):
                fn()

        self._cb = doc.add_periodic_callback(tick, period_ms)
        self.running = True

    def stop(self) -> None:
        if self.running:
            self.running = False
            try:
                self._doc.remove_periodic_callback(self._cb)
            except ValueError:  # already gone with the session
                pass
