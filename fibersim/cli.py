"""Command line: ``fibersim run | zc | table | warm | design`` (and ``python -m fibersim ...``).

Bad input exits with status 2 and a one-line message naming the parameter,
never a traceback. A numerical fault exits with status 3 after saving the
trajectory so far.
"""

from __future__ import annotations

import argparse
import json
import sys

import param

from . import levels
from .model import FiberModel, ParameterError, allowed_range

_OTHER_RANGES = {
    "workers": "an integer ≥ 1",
    "map_flips": "an integer 2 … 1000",
    "t_end": "a finite number > 0",
    "dt_out": "a finite number > 0",
}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line ``error: ...`` and exit status 2."""

    def error(self, message: str):
        self.exit(2, f"error: {message}\n")


def number(name: str, integer: bool = False):
    """An argparse type converting to int/float, whose error names the parameter and its range."""

    def convert(text: str):
        try:
            return int(text) if integer else float(text)
        except ValueError:
            if name in FiberModel.param:
                rng = allowed_range(FiberModel.param[name], name)
            else:
                rng = _OTHER_RANGES.get(name, "a finite number > 0")
            kind = "an integer" if integer else "a number"
            raise argparse.ArgumentTypeError(f"{name} = {text!r} is not {kind}; allowed: {rng}") from None

    convert.__name__ = name
    return convert


def add_map_flips_argument(p: argparse.ArgumentParser) -> None:
    """``--map-flips N`` of the plane finder (`zc`, `table`)."""
    p.add_argument(
        "--map-flips", type=number("map_flips", integer=True), default=None, metavar="N",
        help="flips per map run (default: the budget's, 6 standard); longer maps see past a start's transient",
    )  # fmt: skip


#: the `FiberModel` parameters every model subcommand takes as ``--NAME`` options, and those of the start
_MODEL_OPTIONS = ("N", "A", "k", "l0", "h")
_START_OPTIONS = ("z0", "tilt")
_TOLERANCE_OPTIONS = ("rtol", "atol")


def add_model_option(p: argparse.ArgumentParser, name: str) -> None:
    """``--NAME`` for the `FiberModel` parameter ``name``: its type, default and doc from the model's declaration."""
    q = FiberModel.param[name]
    p.add_argument(
        f"--{name}", type=number(name, integer=isinstance(q, param.Integer)), default=q.default,
        help=f"{q.doc} (default {q.default:g})".replace("%", "%%"),
    )  # fmt: skip


def add_model_arguments(p: argparse.ArgumentParser, with_z0: bool = True) -> None:
    """Options shared by the subcommands that build a `FiberModel`, declared from its parameters."""
    for name in _MODEL_OPTIONS + (_START_OPTIONS if with_z0 else ()):
        add_model_option(p, name)
    walls = FiberModel.param["walls"].doc
    p.add_argument("--no-walls", action="store_true", help=f"walls off (the model's walls: {walls})")
    hydro = FiberModel.param["hydrodynamics"].default
    p.add_argument(
        "--hydro", default=hydro, metavar="LEVEL", help=f"hydrodynamic level (default {hydro}): {levels.help_text()}"
    )
    for name in _TOLERANCE_OPTIONS:
        add_model_option(p, name)


def check_hydro(name: str) -> None:
    """ParameterError naming ``--hydro`` and the levels unless ``name`` is one."""
    if name not in levels.NAMES:
        raise ParameterError(f"--hydro {name!r} is not a hydrodynamic level; choose one of {levels.NAMES}")


def model_from_args(args: argparse.Namespace, **overrides) -> FiberModel:
    """Build a `FiberModel` from parsed options (ParameterError on bad values)."""
    check_hydro(args.hydro)
    names = _MODEL_OPTIONS + _TOLERANCE_OPTIONS + (_START_OPTIONS if hasattr(args, "z0") else ())
    kw = {name: getattr(args, name) for name in names}
    kw.update(walls=not args.no_walls, hydrodynamics=args.hydro)
    kw.update(overrides)
    return FiberModel(**kw)


def _cmd_run(args: argparse.Namespace) -> int:
    from .simulation import SimulationError, run
    from .trajectory import save

    model = model_from_args(args).validate()
    try:
        traj = run(model, args.t_end, dt_out=args.dt_out, progress=not args.quiet)
        code = 0
    except SimulationError as exc:
        print(f"error: {type(exc).__name__}: {exc}", file=sys.stderr)
        traj, code = exc.trajectory, 3
    if args.out:
        save(traj, args.out)
    flips = [
        {"t_f": float(t), "z_f": float(z), "tau": None if tau != tau else float(tau)}
        for t, z, tau in zip(traj.t_f.values, traj.z_f.values, traj.tau.values, strict=True)
    ]
    if args.json:
        out = {"event": traj.attrs["event"], "t_final": traj.attrs["t_final"], "flips": flips}
        if traj.attrs["event"] == "wall_contact":
            out.update(event_time=traj.attrs["event_time"], event_bead=traj.attrs["event_bead"])
        print(json.dumps(out))
    else:
        print(f"{'flip':>5} {'t_f':>12} {'z_f':>9} {'tau':>10}")
        for i, f in enumerate(flips, 1):
            tau = "" if f["tau"] is None else f"{f['tau']:10.2f}"
            print(f"{i:5d} {f['t_f']:12.2f} {f['z_f']:9.4f} {tau:>10}")
        if flips:
            print(f"last z_f = {flips[-1]['z_f']:.4f} after {len(flips)} flips")
        else:
            print("no flip")
        if traj.attrs["event"] == "wall_contact":
            print(
                f"stopped: bead {traj.attrs['event_bead']} touched the {traj.attrs['event_wall']} wall "
                f"at t = {traj.attrs['event_time']:.2f}"
            )
        if args.out:
            print(f"trajectory written to {args.out}")
    return code


def _planes_kwargs(model) -> dict:
    return dict(h=model.h, k=model.k, l0=model.l0, rtol=model.rtol, atol=model.atol)


def _cmd_zc(args: argparse.Namespace) -> int:
    from .planes.finder import accumulation_planes
    from .planes.runs import get_budget

    model = model_from_args(args, z0=args.h / 4 if hasattr(args, "h") else 12.5).validate()
    budget = get_budget(args.budget).with_map_flips(args.map_flips)
    result = accumulation_planes(
        model.N, model.A, walls=model.walls, hydrodynamics=model.hydrodynamics, budget=budget,
        progress=not (args.quiet or args.json), map_range=args.map_range, **_planes_kwargs(model),
    )  # fmt: skip
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    where = "with walls" if model.walls else "without walls"
    band = "" if result.map_range is None else f", map runs from z = {result.map_range[0]:g} … {result.map_range[1]:g}"
    print(f"N = {model.N}, A = {model.A:g}, {where}, {model.hydrodynamics}{band}: {result.message}")
    for p in sorted(result.planes, key=lambda p: -p.z_c):
        mode = "" if p.mode is None else f"mode {p.mode}" + (f", period {p.period} flips" if p.period > 1 else "")
        extra = f"  Γ = {p.gamma:.1f}  {mode}" if p.stability == "stable" else ""
        notes = [p.note] if p.note else []
        if p.rescued:
            notes.append("one of a close pair the map alone would cancel, confirmed: its runs are irregular")
        print(f"  {p.stability:>8}  z_c = {p.z_c:.3f} ± {p.error:.3f}{extra}" + "".join(f"  ({n})" for n in notes))
    print(f"{len(result.runs)} runs, {result.sim_time:.0f} t0 simulated in {result.wall_s:.1f} s")
    return 0


def _cmd_table(args: argparse.Namespace) -> int:
    from .planes.runs import get_budget
    from .planes.sweeps import make_cells, run_table
    from .planes.tables import paper_layout, read_csv, to_markdown

    walls = [True, False] if args.both else [not args.no_walls]
    cells = make_cells(args.N, args.A, walls, args.hydro)
    for c in cells:  # validate every fiber before anything starts
        model_from_args(args, N=c.N, A=c.A, walls=c.walls, z0=args.h / 4).validate()
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers {args.workers} must be at least 1")
    scheduler = "sync" if args.workers == 1 and not args.scheduler else args.scheduler
    kw = dict(h=args.h, k=args.k, l0=args.l0, rtol=args.rtol, atol=args.atol)
    budget = get_budget(args.budget).with_map_flips(args.map_flips)
    run_table(cells, args.out, budget=budget, scheduler=scheduler, workers=args.workers, progress=not args.quiet, **kw)
    df = read_csv(args.out)
    for w in walls:
        print(f"\nz_c {'with' if w else 'without'} walls ({args.hydro}):\n")
        print(to_markdown(paper_layout(df, w, args.hydro)))
    print(f"\ntable written to {args.out}")
    return 0


def _cmd_warm(args: argparse.Namespace) -> int:
    from .simulation import compile_levels

    for name in args.hydro:
        check_hydro(name)
    for name, seconds in compile_levels(args.hydro).items():
        if not args.quiet:
            print(f"{name}: {seconds:.1f} s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``fibersim`` command."""
    parser = _Parser(prog="fibersim", description="Flexible fibers in Poiseuille flow.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="simulate one fiber and print its flip table")
    add_model_arguments(p)
    p.add_argument("--t-end", type=number("t_end"), default=20000.0, help="simulated time (default 20000)")
    p.add_argument("--dt-out", type=number("dt_out"), default=None, help="sampling interval of the trajectory")
    p.add_argument("--out", default=None, help="NetCDF file for the trajectory")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("zc", help="find the accumulation planes z_c of one fiber")
    add_model_arguments(p, with_z0=False)
    p.add_argument("--budget", default="standard", choices=["quick", "standard", "full"], help="how much to simulate")
    p.add_argument(
        "--map-range", nargs=2, type=number("map_range"), default=None, metavar=("LO", "HI"),
        help="start the map runs between these heights only (resolves planes closer than the full map's spacing)",
    )  # fmt: skip
    add_map_flips_argument(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_zc)

    p = sub.add_parser(
        "table", help="z_c for a grid of N and A (the paper's Tables 1-2), resumable", conflict_handler="resolve"
    )
    add_model_arguments(p, with_z0=False)
    p.add_argument(
        "--N", type=number("N", integer=True), nargs="+", default=[5, 10, 20], help="numbers of beads (default 5 10 20)"
    )
    p.add_argument(
        "--A",
        type=number("A"),
        nargs="+",
        default=[0.025, 0.05, 0.125, 0.2, 0.25, 0.38, 0.46, 0.5, 1.0, 2.0],
        help="bending stiffnesses",
    )
    p.add_argument("--both", action="store_true", help="with and without walls")
    p.add_argument(
        "--out", required=True, help="CSV file of the table (cell files go to OUT.cells/); resumes if present"
    )
    p.add_argument("--budget", default="standard", choices=["quick", "standard", "full"], help="per-cell budget")
    add_map_flips_argument(p)
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument(
        "--workers",
        type=number("workers", integer=True),
        default=None,
        help="local Dask workers (default: all cores; 1: no Dask)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_table)

    p = sub.add_parser("warm", help="compile the hydrodynamic levels' kernels into numba's cache (first use only)")
    p.add_argument("--hydro", nargs="+", default=list(levels.NAMES), metavar="LEVEL", help="levels (default: all)")
    p.add_argument("--quiet", action="store_true", help="print nothing")
    p.set_defaults(func=_cmd_warm)

    from .designer.cli import add_parser as add_design_parser

    add_design_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fibersim`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
