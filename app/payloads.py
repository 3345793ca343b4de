"""What the explorer sends to its HoloViews streams: plain dicts of arrays, one per plot kind (no physics: the
observables come from `fibersim.observables`); the DynamicMaps in `app.plots` turn them into elements."""

from __future__ import annotations

import holoviews as hv
import numpy as np

from fibersim.observables import distance_to_wall

from .runner import Run

#: samples kept in each trace buffer (2 per frame: 100 s of play)
TRACE_LENGTH = 4000
#: flips kept for the plots (a whole migration has a few hundred)
MAX_FLIPS = 5000


def trace_buffer(name: str) -> hv.streams.Buffer:
    """An empty bounded trace stream of columns ``t`` and ``name`` (`TRACE_LENGTH` samples)."""
    return hv.streams.Buffer({"t": np.empty(0), name: np.empty(0)}, length=TRACE_LENGTH, index=False)


def fiber_payload(run: Run | None, walls: bool, h: float, pos=None) -> dict:
    """The shape of ``run``'s fiber (x about its mean, z; d) at ``pos`` (N, 3) or its last snapshot; empty
    without a run (``walls``: the slot's system, for the empty plot)."""
    if run is None:
        return {"x": np.empty(0), "z": np.empty(0), "z_m": None, "walls": walls, "z0": 10.0}
    if pos is None:
        pos = run.snapshot[1]
    pos = np.asarray(pos, dtype=float)
    return {
        "x": pos[:, 0] - pos[:, 0].mean(),
        "z": pos[:, 2].copy(),
        "z_m": float(distance_to_wall(pos, h)),
        "walls": run.walls,
        "A": run.model.A,
    }


def flip_payload(run: Run | None, flips: list, A: float) -> dict:
    """The last `MAX_FLIPS` flips: times t_f (t0), heights z_f (d), and 1/τ (1/t0) against the z_f it ends at;
    ``A`` is used without a run."""
    flips = flips[-MAX_FLIPS:]
    t_f = np.array([f.time for f in flips], dtype=float)
    z_f = np.array([f.z_f for f in flips], dtype=float)
    tau = np.diff(t_f)
    return {
        "t_f": t_f,
        "z_f": z_f,
        "z_tau": z_f[1:],
        "inv_tau": 1.0 / tau if len(tau) else np.empty(0),
        "A": run.model.A if run is not None else A,
    }
