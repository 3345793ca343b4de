"""Model parameters: defaults and clear errors naming the parameter and range."""

import math

import numpy as np
import pytest

from fibersim import FiberModel, ParameterError


def test_defaults_are_the_papers():
    m = FiberModel()
    assert (m.N, m.A, m.k, m.l0, m.h, m.z0) == (10, 0.2, 80.0, 1.01, 50.0, 10.0)
    assert m.walls and m.hydrodynamics == "fts" and m.tilt == 0.0


def test_initial_fiber_is_straight_centred_and_aligned():
    pos = FiberModel(N=5, z0=7.0).initial_positions()
    np.testing.assert_allclose(pos[:, 0], (np.arange(5) - 2) * 1.01)
    np.testing.assert_allclose(pos[:, 2], 7.0)
    np.testing.assert_allclose(pos[:, 1], 0.0)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"N": 2}, ["N", "at least 3"]),
        ({"N": 2.5}, ["N", "integer"]),
        ({"N": 10**6}, ["N", "at most"]),
        ({"A": 0.0}, ["A", "greater than 0"]),
        ({"A": -1.0}, ["A", "greater than 0"]),
        ({"A": math.nan}, ["A", "nan"]),
        ({"A": math.inf}, ["A", "at most"]),
        ({"k": -3.0}, ["k", "greater than 0"]),
        ({"k": math.nan}, ["k", "nan"]),
        ({"h": 0.0}, ["h", "at least 15"]),
        ({"l0": 0.9}, ["l0", "at least 1"]),
        ({"hydrodynamics": "stokes"}, ["hydrodynamics", "fts"]),
    ],
)
def test_bad_single_parameters_are_named(kwargs, words):
    with pytest.raises(ParameterError) as err:
        FiberModel(**kwargs)
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"z0": 0.3}, ["z0", "a < z < h - a"]),
        ({"z0": 49.6}, ["z0", "a < z < h - a"]),
        ({"z0": 60.0}, ["z0"]),
        ({"z0": 3.0, "tilt": 60.0}, ["z0", "tilt"]),
        ({"N": 60}, ["N", "does not fit"]),
    ],
)
def test_bad_combinations_fail_validation(kwargs, words):
    with pytest.raises(ParameterError) as err:
        FiberModel(**kwargs).validate()
    for w in words:
        assert w in str(err.value)


def test_no_wall_system_accepts_any_height():
    FiberModel(z0=-5.0, walls=False).validate()


def test_a_parameter_declared_from_the_model_validates_with_the_models_bounds():
    """`model_parameter`: another object's control for a model parameter keeps the model's kind, default, doc and
    bounds; softbounds narrow only the slider range."""
    import param

    from fibersim.model import model_parameter

    class Controls(param.Parameterized):
        N = model_parameter("N", softbounds=(3, 30))
        A = model_parameter("A")
        hydrodynamics = model_parameter("hydrodynamics", objects=["fts", "sd"])

    c = Controls()
    assert (c.N, c.A, c.hydrodynamics) == (10, 0.2, "fts")
    assert Controls.param.N.doc == FiberModel.param["N"].doc and Controls.param.N.get_soft_bounds() == (3, 30)
    c.N = 100  # beyond the slider, inside the model's bounds
    for name, bad in (("N", 201), ("N", 2.5), ("A", 0.0), ("hydrodynamics", "rpy")):
        with pytest.raises(ValueError):
            setattr(c, name, bad)
