"""The paper's cases as one-click presets, each with the paragraph shown beside the plots and its replay.

Every preset was checked with runs of 25 000–70 000 time units (docs/app.md lists
them) to show what its text claims. Each preset also ships its start as a replay: the trajectory of
every system it shows, computed by ``fibersim.run`` up to `REPLAY_T_END` and sampled every `REPLAY_DT`
(scripts/app_presets.py makes them), saved in fibersim's NetCDF format in ``data/presets/`` beside this
module. Picking a preset replays its file at once, without computing, and the run continues live from
the file's last state; without its file a preset runs live and says so.
"""

from __future__ import annotations

import functools
from pathlib import Path

import fibersim as fs
from fibersim.trajectory import check_model

CUSTOM = "custom"
#: the presets' replay files
DATA = Path(__file__).resolve().parent / "data" / "presets"
#: simulated time (t0) of each replay, and its sampling interval
REPLAY_T_END = 20000.0
REPLAY_DT = 100.0

#: name -> (parameter values, explanation in Markdown)
PRESETS: dict[str, tuple[dict, str]] = {
    CUSTOM: (
        {},
        "**Your own fiber.** Move any control and the fiber restarts straight and aligned with the flow "
        "at height `z0`. The Poiseuille flow is fastest in the middle of the channel (`z = 25`) and zero at "
        "the walls; a fiber tumbles (flips) because its two ends feel different speeds, and over many flips "
        "it drifts across the channel. Watch the flip heights `z_f` (dots on the `z_m(t)` plot and the trail "
        "in the Γ diagram): where they stop changing is the accumulation plane `z_c`. "
        "The shear-to-bending number `Γ = (h/2 − z_f)/A` tells which mode you are in.",
    ),
    "mode 1: stiff fiber gathers near the wall": (
        dict(N=10, A=2.0, z0=12.0, walls=True, hydrodynamics="fts", tilt=0.0, speed=4000.0, side_by_side=False),
        "**Mode 1 — wall-induced accumulation (Γ < Γ0).** A stiff fiber (`A = 2`) stays nearly straight "
        "while it flips, about once every 1000 time units. Each flip brings it a little closer to the wall "
        "(`z_f` falls by about 0.1 per flip at first): the wall, not the flow, sets where it gathers. "
        "The paper finds `z_c = 6.4` for this fiber, between `N/2` and `N`. Without walls such a fiber has "
        "no plane to gather at (see the *escape* preset).",
    ),
    "mode 2: flexible fiber gathers far from the wall": (
        dict(N=10, A=0.2, z0=20.0, walls=True, hydrodynamics="fts", tilt=0.0, speed=5000.0, side_by_side=False),
        "**Mode 2 — flow-induced accumulation (Γ0 < Γ < Γ1).** A flexible fiber (`A = 0.2`) bends "
        "strongly into a U while it flips (watch `κ(t)` peak at each flip) and tumbles regularly, every "
        "2500 time units at first. Starting at `z0 = 20` it moves *towards* the wall, about 0.2 per flip, "
        "and settles far from it, near `z = 14` (dotted: the paper's `z_c = 14.45`; dashed: this model's "
        "shipped value), after some 70 000 time units. Here the bending of the fiber in the curved flow, "
        "not the wall, drives the migration, so the plane is nearly the same without walls (try the "
        "side-by-side toggle).",
    ),
    "mode 3: very flexible fiber, irregular tumbling": (
        dict(N=10, A=0.01, z0=20.0, walls=True, hydrodynamics="fts", tilt=0.0, speed=3000.0, side_by_side=False),
        "**Mode 3 — irregular tumbling (Γ > Γ1).** A very flexible fiber (`A = 0.01`, Γ ≈ 500) no longer "
        "repeats itself: the time between flips jumps between about 1000 and 2300, and the curvature at the "
        "flips alternates between strongly bent (κ ≈ 0.7) and less bent (κ ≈ 0.4) shapes. Look at the "
        "scatter of `1/τ` against `z_f`: in modes 1 and 2 the points follow a smooth line near Jeffery's, "
        "here they jump.",
    ),
    "two planes: one fiber, two places to gather": (
        dict(N=10, A=0.025, z0=13.0, walls=True, hydrodynamics="fts", tilt=0.0, speed=5000.0, side_by_side=False),
        "**More than one accumulation plane for the same fiber.** The flip-to-flip map `z_f(n) → z_f(n+1)` "
        "can have several stable fixed points, and where the fiber ends up depends on where it starts. "
        "The paper finds two for `N = 10, A = 0.05` (`z_c = 10.1` and `22.2`); with this model's "
        "hydrodynamics the effect shows at `A = 0.025` (the black dots at that `A` in the Γ diagram). "
        "Started at `z0 = 13`, the fiber sinks to `z_c ≈ 11.5` within about 25 000 time units, "
        "tumbling with alternating long and short flips. Now set `z0 = 16.5`: it stays near 16.5; "
        "from `z0 = 19` it climbs, slowly, towards the plane near the centre (≈ 23.4).",
    ),
    "escape: stiff fiber without walls": (
        dict(N=10, A=1.0, z0=12.0, walls=False, hydrodynamics="fts", tilt=0.0, speed=5000.0, side_by_side=True),
        "**No walls, no plane for a stiff fiber.** Two identical stiff fibers (`A = 1`) side by side, one "
        "in the same flow without walls (blue), one between walls (orange). Both drift towards the "
        "nearer wall at first, about 0.2 per flip. The one between walls slows down and stops at "
        "`z_c ≈ 7.8` (the paper: 7.5) after some 50 000 time units; the one without walls keeps going, "
        "faster and faster, out through the plane where the flow vanishes (`z_m < 0`). Stiff fibers "
        "gather only because of the walls (the paper: `A ≥ 0.46` escapes for `N = 10`).",
    ),
}

#: the parameters a preset may set
PRESET_KEYS = ("N", "A", "z0", "walls", "hydrodynamics", "tilt", "speed", "side_by_side")


def slug(name: str) -> str:
    """The file name stem of preset ``name``: the words before its colon (``"mode 1: …"`` → ``mode_1``)."""
    if name not in PRESETS or name == CUSTOM:
        raise ValueError(f"no preset named {name!r}; the presets: {', '.join(repr(p) for p in PRESETS if p != CUSTOM)}")
    return name.split(":")[0].strip().replace(" ", "_")


def replay_path(name: str, walls: bool) -> Path:
    """The replay file of preset ``name`` for the system with (``walls``) or without walls."""
    return DATA / f"{slug(name)}_{'walls' if walls else 'nowalls'}.nc"


def preset_model(name: str, walls: bool) -> fs.FiberModel:
    """The model of preset ``name`` in the system with or without walls (the app's channel, the model's default h)."""
    values = PRESETS[name][0] if name != CUSTOM else {}
    if not values:
        raise ValueError(f"no preset named {name!r} with parameters")
    keys = ("N", "A", "z0", "tilt", "hydrodynamics")
    return fs.FiberModel(**{k: values[k] for k in keys}, walls=walls)


def replay_models() -> dict[str, list[fs.FiberModel]]:
    """Every preset's models, one per system it shows: its own walls setting, then the other when side by side."""
    out = {}
    for name, (values, _) in PRESETS.items():
        if values:
            systems = [values["walls"], not values["walls"]] if values["side_by_side"] else [values["walls"]]
            out[name] = [preset_model(name, w) for w in systems]
    return out


@functools.cache
def load_replay(name: str, walls: bool):
    """The replay of preset ``name`` for one system (fibersim's Dataset, read once per process).

    Raises FileNotFoundError naming the file and the command that makes it, and ValueError when the file holds
    another fiber than the preset's, or a trajectory that does not start at t = 0.
    """
    path = replay_path(name, walls)
    if not path.exists():
        raise FileNotFoundError(
            f"the replay {path.name} of preset {name!r} is missing (`python scripts/app_presets.py`)"
        )
    ds = fs.load(path)
    try:
        check_model(ds, preset_model(name, walls))
    except ValueError as exc:
        raise ValueError(
            f"the replay {path.name} of preset {name!r}: {exc}; make it again with `python scripts/app_presets.py`"
        ) from None
    if ds.sizes.get("time", 0) < 2 or float(ds["time"][0]) != 0.0:
        raise ValueError(f"the replay {path.name} of preset {name!r} does not start at t = 0 with two samples or more")
    return ds
