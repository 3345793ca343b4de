"""``fibersim design``: the designer on the command line (SI units in, a table or JSON out)."""

from __future__ import annotations

import argparse
import json
import math

from .errors import DesignError
from .populations import Channel, Fiber
from .presets import PRESET_CHANNELS, PRESETS

FIBER_HELP = (
    "a population: NAME L d EI (metres, metres, N·m²), or NAME L d E=VALUE (Young's modulus, Pa), or a preset "
    f"({', '.join(PRESETS)}) optionally with its length: PRESET [L]; append sigma=VALUE for a length spread (m); "
    "repeatable"
)


def _float(name: str, text: str, who: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise DesignError(f"{who} {name} = {text!r} is not a number (SI units)") from None


def parse_fiber(tokens: list[str]) -> Fiber:
    """A `Fiber` from the tokens of one ``--fiber`` option."""
    extra = [t for t in tokens if t.lower().startswith("sigma=")]
    toks = [t for t in tokens if t not in extra]
    spread = _float("length_spread", extra[-1].split("=", 1)[1], "--fiber") if extra else 0.0
    if len(toks) in (1, 2) and toks[0] in PRESETS:
        f = PRESETS[toks[0]]
        if len(toks) == 2:
            L = _float("length", toks[1], f"--fiber {toks[0]}")
            f = f.with_length(L, f"{f.name}-{L * 1e6:.4g}um")
        return Fiber(f.name, f.length, f.diameter, bending_rigidity=f.EI, length_spread=spread or f.length_spread,
                     source=f.source)  # fmt: skip
    if len(toks) != 4:
        raise DesignError(
            f"--fiber {' '.join(tokens)!r}: expected NAME L d EI (or E=VALUE), or a preset ({', '.join(PRESETS)})"
        )
    name, L, d, stiff = toks
    who = f"--fiber {name}"
    kw = {}
    if stiff.lower().startswith("e="):
        kw["youngs_modulus"] = _float("youngs_modulus", stiff.split("=", 1)[1], who)
    else:
        kw["bending_rigidity"] = _float("bending_rigidity", stiff.split("=", 1)[-1], who)
    return Fiber(name, _float("length", L, who), _float("diameter", d, who), length_spread=spread, **kw)


def parse_channel(tokens: list[str] | None, density: float | None, mean: bool) -> Channel:
    """A `Channel` from ``--channel H V_MAX ETA`` or ``--channel PRESET`` (default: the first preset)."""
    if not tokens:
        tokens = [next(iter(PRESET_CHANNELS))]
    if len(tokens) == 1:
        if tokens[0] not in PRESET_CHANNELS:
            raise DesignError(
                f"--channel {tokens[0]!r} is not a preset ({', '.join(PRESET_CHANNELS)}); or give H V_MAX ETA"
            )
        c = PRESET_CHANNELS[tokens[0]]
        return Channel(c.width, max_speed=c.max_speed, viscosity=c.viscosity,
                       density=c.density if density is None else density, name=c.name, source=c.source)  # fmt: skip
    if len(tokens) != 3:
        raise DesignError(f"--channel {' '.join(tokens)!r}: expected H V_MAX ETA (m, m/s, Pa·s) or a preset")
    H, v, eta = (_float(n, t, "--channel") for n, t in zip(("width", "speed", "viscosity"), tokens, strict=True))
    speed = {"mean_speed": v} if mean else {"max_speed": v}
    return Channel(H, viscosity=eta, density=1000.0 if density is None else density, **speed)


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``design`` subcommand to the ``fibersim`` subparsers."""
    p = sub.add_parser("design", help="where real fibers gather in a real channel, and how long it must be (SI units)")
    p.add_argument("--fiber", nargs="+", action="append", required=True, metavar="ARG", help=FIBER_HELP)
    p.add_argument(
        "--channel",
        nargs="+",
        default=None,
        metavar="ARG",
        help=f"H V_MAX ETA (m, m/s, Pa·s), or a preset ({', '.join(PRESET_CHANNELS)}; the default)",
    )
    p.add_argument("--mean-speed", action="store_true", help="the channel's speed is the mean (2/3 of the maximum)")
    p.add_argument("--density", type=float, default=None, help="liquid density in kg/m³ (default 1000 or the preset's)")
    p.add_argument("--no-walls", action="store_true", help="the no-wall reference system")
    p.add_argument("--hydro", default=None, help="hydrodynamic level (default: the model's, fts)")
    p.add_argument(
        "--inlet",
        nargs=2,
        type=float,
        default=(0.05, 0.5),
        metavar=("LO", "HI"),
        help="inlet heights as fractions of H from the wall (default 0.05 0.5)",
    )
    p.add_argument("--n-inlets", type=int, default=5, help="starts spread over the inlet range (default 5)")
    p.add_argument("--tolerance", type=float, default=0.05, help="arrived within this fraction of H (default 0.05)")
    p.add_argument("--fraction", type=float, default=0.9, help="share of starts that must arrive (default 0.9)")
    p.add_argument("--t-end", type=float, default=None, help="simulated time per start, seconds")
    p.add_argument("--split", type=float, default=None, help="split height in m from the wall (default: the purest)")
    p.add_argument("--no-migration", action="store_true", help="planes only, no channel-length runs")
    p.add_argument(
        "--budget",
        default="standard",
        choices=["quick", "standard", "full"],
        help="plane-finder budget where the tables do not answer",
    )
    p.add_argument("--scheduler", default=None, help="Dask scheduler address for the plane finder (default: local)")
    p.add_argument("--cache-dir", default=None, help="finder and run cache (default $FIBERSIM_DESIGN_CACHE or "
                   "$XDG_CACHE_HOME/fibersim/design)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run_command)
    return p


def _fmt(v, spec: str, none: str = "—") -> str:
    return none if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def run_command(args: argparse.Namespace) -> int:
    """Run ``fibersim design`` (bad input raises `DesignError`, which the CLI turns into exit status 2)."""
    from .core import design

    fibers = [parse_fiber(tokens) for tokens in args.fiber]
    channel = parse_channel(args.channel, args.density, args.mean_speed)
    result = design(
        fibers, channel, walls=not args.no_walls, hydro=args.hydro, inlet=tuple(args.inlet), n_inlets=args.n_inlets,
        fraction=args.fraction, tolerance=args.tolerance, migrate=not args.no_migration, t_end=args.t_end,
        scheduler=args.scheduler, cache_dir=args.cache_dir, progress=not (args.quiet or args.json),
        split_height=args.split, budget=args.budget,
    )  # fmt: skip
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    c = channel
    print(f"channel {c.name or ''}: H = {c.width * 1e6:.4g} µm, v_max = {c.v_max:.3g} m/s, η = {c.viscosity:.3g} Pa·s, "
          f"Re = {c.reynolds:.3g}, dp/dx = {c.pressure_gradient * 1e-6:.3g} kPa/mm")  # fmt: skip
    print(f"{'population':<16}{'N':>4}{'A':>10}{'h':>8}{'z_c (µm)':>18}{'z_c/H':>8}{'mode':>6}{'source':>14}"
          f"{'arrival (s)':>13}{'length (mm)':>13}")  # fmt: skip
    for p in result.populations:
        m = p.migration
        t = _fmt(None if m is None else m.arrival_time_s, ".3g", "—" if m is None else "not reached")
        x = _fmt(None if m is None else m.arrival_length_mm, ".3g", "—" if m is None else "not reached")
        planes = p.planes or [None]
        for i, pl in enumerate(planes):
            head = f"{p.name:<16}{p.N:>4}{p.A:>10.4g}{p.h:>8.4g}" if i == 0 else " " * 38
            if pl is None:
                print(f"{head}{'no plane':>18}")
                continue
            z = f"{pl.z_c_um:.4g} ± {pl.error_um:.2g}"
            mode = "—" if pl.mode is None else str(pl.mode)
            tail = f"{t:>13}{x:>13}" if i == 0 else ""
            print(f"{head}{z:>18}{pl.fraction_of_H:>8.3f}{mode:>6}{pl.source:>14}{tail}")
        for w in p.warnings:
            print(f"  note ({p.name}): {w}")
    print(result.verdict)
    return 0
