"""The hydrodynamic levels, one record each (model.md §3): the one place a level is declared.

Everything that lists or dispatches on the levels derives from `LEVELS`: the names and codes
(`fibersim.units.HYDRO_LEVELS`, `HYDRO_CODE`), `FiberModel.hydrodynamics`, the near-field checks, the kernel
tables and level selection of `fibersim.hydro.velocity`, the per-level compiled steppers of `fibersim.integrate`,
`fibersim.compile_levels`, the command line's ``--hydro`` and the app's level selector. Adding a level is a
record here plus the module with its two kernels (and, for a level that holds a correction between refreshes,
its three ``correction``/``*_with`` kernels and its ``refresh`` distance).

This module imports nothing of the package, so that the lightest modules may use it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Level:
    """One hydrodynamic level: its name, kernel code, physics flags, kernels and compile probe."""

    name: str  #: as users write it (``FiberModel.hydrodynamics``, ``--hydro``)
    code: int  #: the integer the compiled kernels dispatch on: its index in `LEVELS`
    near_field: bool  #: has pair lubrication (tolerance cap, bead-overlap check)
    live: bool  #: fast enough to watch live in the app
    module: str  #: the ``fibersim.hydro`` module holding its kernels
    mobility: str  #: ``(pos, walls, h, flow) -> (M (3N, 3N), U_amb (3N,))`` in ``module``
    velocity: str  #: ``(pos, force, walls, h, flow) -> U (N, 3)`` in ``module``
    description: str  #: one line: what the level adds (CLI help, docs' table)
    summary: str = ""  #: the short note ``FiberModel.hydrodynamics``'s doc gives it ("" for none)
    probe: tuple[tuple[str, float], ...] = (("A", 1.0), ("z0", 10.0))  #: `FiberModel` values of the compile probe
    probe_time: float = 5.0  #: simulated time (t0) of the compile probe, sampled every 1 t0
    #: a level holding a correction between refreshes (`fibersim.integrate.stepper`): ``(pos, walls, h) -> C``
    #: in ``module`` ("" for none), the kernels taking the held C, ``(pos, walls, h, flow, C)`` and
    #: ``(pos, force, walls, h, flow, C)``, and the bead displacement (d) that triggers a refresh
    correction: str = ""
    mobility_with: str = ""
    velocity_with: str = ""
    refresh: float = 0.0

    def probe_model(self, N: int) -> dict:
        """Keyword arguments of the tiny `FiberModel` whose run compiles this level (N beads)."""
        return {"N": N, **dict(self.probe), "hydrodynamics": self.name}


LEVELS: tuple[Level, ...] = (
    Level(
        "none", 0, near_field=False, live=True, module="velocity",
        mobility="free_draining_mobility_and_ambient", velocity="free_draining_velocity",
        description="free draining: each bead's Stokes drag in the ambient flow, no interactions",
    ),
    Level(
        "rpy", 1, near_field=False, live=True, module="velocity",
        mobility="rpy_mobility_and_ambient", velocity="rpy_velocity",
        description="Rotne–Prager–Yamakawa pair mobility, Faxén term, Blake wall images",
    ),
    Level(
        "fts", 2, near_field=False, live=True, module="velocity",
        mobility="fts_mobility_and_ambient", velocity="fts_velocity",
        description="rpy plus the stresslets of rigid beads (force–torque–stresslet far field)",
    ),
    Level(
        "sd", 3, near_field=True, live=True, module="stokesian",
        mobility="sd_mobility_and_ambient", velocity="sd_velocity",
        description="fts plus pair and sphere–wall lubrication (Stokesian dynamics)",
        summary="fts + lubrication",
    ),
    Level(
        "mbsd", 4, near_field=True, live=True, module="multiblob",
        mobility="mbsd_mobility_and_ambient", velocity="mbsd_velocity",
        description="sd plus the many-body hydrodynamics of beads resolved as 12-blob shells",
        summary="sd + many-body part of 12-blob shells",
    ),
    Level(
        "mbsd42", 5, near_field=True, live=False, module="multiblob",
        mobility="mbsd42_mobility_and_ambient", velocity="mbsd42_velocity",
        description="mbsd with 42-blob shells: the resolution check of mbsd",
        summary="the same with 42-blob shells: the resolution check",
    ),
    Level(
        "mbsd-mr", 6, near_field=True, live=True, module="multirate",
        mobility="mbsd_mr_mobility_and_ambient", velocity="mbsd_mr_velocity",
        description="mbsd with its many-body correction held between refreshes (multirate)",
        summary="mbsd, many-body part refreshed when a bead has moved 0.02 d",
        correction="mbsd_correction", mobility_with="mbsd_mr_mobility_and_ambient_with",
        velocity_with="mbsd_mr_velocity_with", refresh=0.02,
    ),
)  # fmt: skip

assert [level.code for level in LEVELS] == list(range(len(LEVELS))), "a level's code is its index in LEVELS"
assert len({level.name for level in LEVELS}) == len(LEVELS), "level names are unique"

#: the levels by name
BY_NAME: dict[str, Level] = {level.name: level for level in LEVELS}
#: the level names, in code order
NAMES: tuple[str, ...] = tuple(BY_NAME)
#: the levels with pair lubrication
NEAR_FIELD: tuple[str, ...] = tuple(level.name for level in LEVELS if level.near_field)
#: the levels the app offers
LIVE: tuple[str, ...] = tuple(level.name for level in LEVELS if level.live)


def level(name: str) -> Level:
    """The record of the level called ``name`` (KeyError naming the levels otherwise)."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise KeyError(f"{name!r} is not a hydrodynamic level; the levels are {NAMES}") from None


def help_text() -> str:
    """The levels, one ``name: description`` each, joined for a command line's help."""
    return "; ".join(f"{lv.name}: {lv.description}" for lv in LEVELS)
