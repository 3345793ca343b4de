"""The explorer's readout: each fiber's numbers, reduced and physical (`readout_values`), as an HTML table,
and the alert text of a stopped run (no physics: the observables come from `fibersim.observables`, the mode
thresholds from the shipped tables)."""

from __future__ import annotations

import math

import numpy as np

from fibersim.observables import distance_to_wall, shear_to_bending
from fibersim.units import HYDRO_LEVELS, PhysicalScale

from .plots import SLOT_COLOURS
from .runner import Run


def fmt(x, digits: int = 4, unit: str = "") -> str:
    """A number for a readout; '–' for anything missing or not finite (the app never shows NaN)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "–"
    if not math.isfinite(v):
        return "–"
    return f"{v:.{digits}g} {unit}".rstrip()


#: the readout's rows: label, reduced value, physical value (each from one fiber's `readout_values`)
ROWS = (
    ("time t", lambda v: fmt(v["t"], 6, "t0"), lambda v: fmt(v["t_s"], 4, "s")),
    ("height z_m", lambda v: fmt(v["z_m"], 4, "d"), lambda v: fmt(v["z_m_um"], 4, "µm")),
    ("Γ (at last z_f)", lambda v: fmt(v["gamma"], 4), lambda v: ""),
    ("flips", lambda v: str(v["flips"]), lambda v: ""),
    ("last z_f", lambda v: fmt(v["z_f"], 4, "d"), lambda v: ""),
    ("last τ", lambda v: fmt(v["tau"], 4, "t0"), lambda v: fmt(v["tau_s"], 3, "s")),
    ("downstream x̄", lambda v: "", lambda v: fmt(v["x_mm"], 4, "mm")),
    ("mode", lambda v: v["mode"], lambda v: ""),
    ("simulated speed", lambda v: fmt(v["speed"], 3, "t0/s"), lambda v: ""),
)


def mode_name(gamma: float | None, walls: bool, gamma0: float, gamma1: float) -> str:
    """The paper's mode (model.md §5) for the shear-to-bending number ``gamma``, given the thresholds Γ0 < Γ1."""
    if gamma is None or not math.isfinite(gamma):
        return "–"
    if gamma < gamma0:
        return "1: wall-induced, nearly straight" + ("" if walls else " (no plane without walls)")
    if gamma < gamma1:
        return "2: flow-induced, bent, regular"
    return "3: very bent, irregular"


def readout_html(cols: list[dict], state: str, fps: float | None, frames_drawn: int, scale: PhysicalScale) -> str:
    """The readout for the fibers' ``cols`` (one dict each, the chosen system first), the play ``state``,
    the frame rate and count, and the physical ``scale`` of the units."""
    if not cols:
        return (
            '<div>no fiber: fix the input. <span class="fs-beads">0</span> beads drawn · '
            f'<span class="fs-state">{state}</span> · t = <span class="fs-time">0</span></div>'
        )
    head = "".join(
        f'<th colspan="2" style="color:{SLOT_COLOURS[i]};text-align:left">{v["system"]}'
        f"{' (stopped)' if v['stopped'] else ''}</th>"
        for i, v in enumerate(cols)
    )
    body = "".join(
        f"<tr><td>{name}</td>" + "".join(f"<td>{a(v)}</td><td>{b(v)}</td>" for v in cols) + "</tr>"
        for name, a, b in ROWS
    )
    return (
        f'<table class="fs-readout" style="font-size:0.9em"><tr><th></th>{head}</tr>{body}</table>'
        f'<div style="font-size:0.9em"><span class="fs-beads">{cols[0]["beads"]}</span> beads drawn · '
        f'<span class="fs-state">{state}</span> · t = <span class="fs-time">{fmt(cols[0]["t"], 6)}</span>'
        f' · <span class="fs-fps">{fmt(fps, 3)}</span> frames/s'
        f' (<span class="fs-frames">{frames_drawn}</span> drawn)'
        f" · here 1 d = {fmt(scale.to_micrometres(1.0), 3, 'µm')}, t0 = {fmt(scale.to_seconds(1.0) * 1e3, 3, 'ms')}"
        "</div>"
    )


def readout_values(
    run: Run, shown: tuple, h: float, scale: PhysicalScale, thresholds: tuple[float, float], speed: float | None
) -> dict:
    """One fiber's readout quantities at the state ``shown`` (time, positions, flips so far), reduced and physical
    (None where not defined yet): ``thresholds`` are (Γ0, Γ1) for the mode, ``speed`` the simulated t0/s shown."""
    t, pos, flips = shown
    pos = np.asarray(pos)
    z_m = float(distance_to_wall(pos, h))
    gamma = float(shear_to_bending(flips[-1].z_f if flips else z_m, run.model.A, h))
    tau = flips[-1].time - flips[-2].time if len(flips) >= 2 else None
    return {
        "system": run.label,
        "t": float(t),
        "z_m": z_m,
        "gamma": gamma,
        "flips": len(flips),
        "z_f": flips[-1].z_f if flips else None,
        "tau": tau,
        "mode": mode_name(gamma, run.walls, *thresholds),
        "beads": len(pos),
        "speed": speed,
        "t_s": scale.to_seconds(t),
        "z_m_um": scale.to_micrometres(z_m),
        "tau_s": scale.to_seconds(tau) if tau is not None else None,
        "x_mm": scale.to_micrometres(float(pos[:, 0].mean())) / 1000.0,
        "stopped": run.done and t >= run.time,
    }


def event_message(run: Run, event, error) -> str:
    """The alert for a run that stopped: on an ``error`` (an exception), or at a named ``event`` (wall contact)."""
    if error is not None:
        return (
            f"**The {run.label} run stopped: {type(error).__name__}.** {error}. "
            "Press Reset, or change the parameters (a stiffer fiber, another start)."
        )
    level = run.model.hydrodynamics
    why = (
        f"At the `{level}` level nothing keeps a bead off the wall"
        + (" (the `sd` level's lubrication does). " if "sd" in HYDRO_LEVELS else ". ")
        if level in ("none", "rpy", "fts")
        else ""
    )
    return (
        f"**The {run.label} run stopped: {event}.** {why}Start the fiber further from the wall "
        "(larger `z0`) or make it stiffer, then press Reset."
    )
