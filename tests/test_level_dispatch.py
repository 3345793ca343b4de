"""Per-level compilation (fibersim.hydro.velocity's selectors, fibersim.integrate's per-level steppers).

A level given as a constant in compiled code must compile that level's kernels only, so a user of one
level never waits for another's (the ``sd`` kernels are about two thirds of a full first compile).
"""

import importlib
import json
import os
import subprocess
import sys
import textwrap

import numba as nb
import numpy as np
import pytest

import fibersim as fs
from fibersim import integrate as ig
from fibersim import levels
from fibersim.hydro import velocity
from fibersim.units import HYDRO_CODE

PROBE = textwrap.dedent(
    """
    import json
    import numba as nb, numpy as np
    from fibersim.hydro import velocity as v

    from fibersim import integrate as ig

    @nb.njit
    def free_draining(pos, force, flow):
        return v.bead_velocity(pos, force, 0, True, 50.0, flow)

    @nb.njit
    def at_level(pos, force, level, flow):  # a level not known when this is compiled
        return v.bead_velocity(pos, force, level, True, 50.0, flow)

    pos = np.array([[0.0, 0.0, 10.0], [1.01, 0.0, 10.0]])
    flow = np.array([0.0, 0.08, -0.0016])
    u = free_draining(pos, np.zeros((2, 3)), flow)
    calls = [at_level(pos, np.zeros((2, 3)), 0, flow)[0, 0]]  # compiled code, the level given at run time
    calls.append(v.bead_velocity(pos, np.zeros((2, 3)), 0, True, 50.0, flow)[0, 0])  # from Python
    calls.append(v.mobility_and_ambient(pos, 0, True, 50.0, flow)[1][0])
    elastic = np.array([80.0, 1.01, 1.0])  # the beads at rest length: no force
    calls.append(ig.rhs(pos.reshape(-1).copy(), 0, True, 50.0, flow, elastic)[0])
    compiled = {k.__name__: len(k.signatures) for k in v.VELOCITY_AT_LEVEL + v.MOBILITY_AT_LEVEL}
    print(json.dumps({"compiled": compiled, "u": u[0, 0], "calls": calls}))
    """
)


def test_a_level_compiles_that_level_only_whether_constant_or_given_at_run_time(tmp_path):
    # an empty numba cache: a cached caller loads without registering its callees' signatures, so on a warm
    # cache the count would read 0 for the level that did run
    env = os.environ | {"NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True, env=env).stdout
    res = json.loads(out.splitlines()[-1])
    others = [f"{lv}_{kind}" for lv in ("rpy", "fts", "sd", "mbsd", "mbsd42", "mbsd_mr") for kind in ("velocity",
              "mobility_and_ambient")]  # fmt: skip
    compiled = res["compiled"]
    assert compiled["free_draining_velocity"] >= 1 and compiled["free_draining_mobility_and_ambient"] >= 1
    assert {name: compiled[name] for name in others} == dict.fromkeys(others, 0)
    assert res["u"] == pytest.approx(0.08 * 10.0 - 0.0016 * 100.0)  # v0 at z = 10, no force
    assert res["calls"] == pytest.approx([res["u"]] * 4)


@pytest.mark.parametrize("compiled_constant", [True, False])
def test_a_bad_level_code_is_an_error_naming_the_levels(compiled_constant):
    @nb.njit
    def bad(pos):
        return velocity.bead_velocity(pos, np.zeros((1, 3)), 7, False, 50.0, np.zeros(3))

    with pytest.raises(ValueError, match=r"not one of 0 none, 1 rpy, 2 fts, 3 sd, 4 mbsd, 5 mbsd42"):
        if compiled_constant:
            bad(np.zeros((1, 3)))
        else:
            velocity.bead_velocity(np.zeros((1, 3)), np.zeros((1, 3)), 7, False, 50.0, np.zeros(3))


def test_each_level_has_its_stepper():
    assert [f.__name__ for f in ig.STEPPER_AT_LEVEL] == [f"stepper_{name}" for name in HYDRO_CODE]


def test_the_registry_is_what_every_list_of_levels_derives_from():
    names = tuple(lv.name for lv in levels.LEVELS)
    assert fs.units.HYDRO_LEVELS == names and list(fs.FiberModel.param["hydrodynamics"].objects) == list(names)
    assert fs.units.HYDRO_CODE == {lv.name: lv.code for lv in levels.LEVELS}
    assert (
        fs.model.NEAR_FIELD_LEVELS
        == tuple(lv.name for lv in levels.LEVELS if lv.near_field)
        == ("sd", "mbsd", "mbsd42", "mbsd-mr")
    )
    assert fs.units.LIVE_LEVELS == tuple(lv.name for lv in levels.LEVELS if lv.live)
    assert ig.NEAR_FIELD_AT_LEVEL == tuple(lv.near_field for lv in levels.LEVELS)
    for lv in levels.LEVELS:  # each level's kernels are the ones its record names, in the module it names
        module = importlib.import_module(f"fibersim.hydro.{lv.module}")
        assert velocity.MOBILITY_AT_LEVEL[lv.code] is getattr(module, lv.mobility)
        assert velocity.VELOCITY_AT_LEVEL[lv.code] is getattr(module, lv.velocity)
    with pytest.raises(KeyError, match="not a hydrodynamic level"):
        levels.level("stokes")


def test_the_command_line_offers_and_warms_the_registry_levels(capsys):
    from fibersim.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(["warm"]).hydro == list(levels.NAMES)
    with pytest.raises(SystemExit):
        parser.parse_args(["run", "--help"])
    run_help = " ".join(capsys.readouterr().out.split())
    for lv in levels.LEVELS:
        assert f"{lv.name}: {lv.description}" in run_help


@pytest.mark.parametrize("name", ["none", "rpy", "fts"])
def test_the_run_time_dispatch_picks_the_registry_kernel(name):
    """A level code known only at run time (a call from Python) reaches the same kernel as its compiled constant."""
    lv = levels.level(name)
    rng = np.random.default_rng(lv.code)
    pos = np.column_stack([np.arange(4) * 1.2, rng.normal(0, 0.1, 4), 10 + rng.normal(0, 0.3, 4)])
    force = rng.normal(size=(4, 3))
    flow = np.array([0.0, 0.08, -0.0016])
    direct = velocity.VELOCITY_AT_LEVEL[lv.code](pos, force, True, 50.0, flow)
    assert np.array_equal(velocity.bead_velocity(pos, force, lv.code, True, 50.0, flow), direct)
    m, u = velocity.mobility_and_ambient(pos, lv.code, True, 50.0, flow)
    m0, u0 = velocity.MOBILITY_AT_LEVEL[lv.code](pos, True, 50.0, flow)
    assert np.array_equal(m, m0) and np.array_equal(u, u0)
