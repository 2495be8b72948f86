"""The shared argument checks, and that the library's entry points use their wording."""

import math

import numpy as np
import pytest

from quadlab.util.validate import finite_number, integer


@pytest.mark.parametrize("value", [0, 2, 2.5, np.float32(1.5), np.int64(3), "4.0"])
def test_finite_number_accepts_numbers_and_returns_float(value):
    out = finite_number("x", value, minimum=0)
    assert isinstance(out, float) and out == float(value)


@pytest.mark.parametrize(
    "value, kwargs, allowed",
    [
        (-1, {"minimum": 0}, "a finite number >= 0"),
        (0, {"above": 0}, "a finite number > 0"),
        (1.5, {"above": 0, "maximum": 1}, "a finite number > 0 and <= 1"),
        (1, {"above": 0, "below": 1}, "a finite number > 0 and < 1"),
        (math.nan, {}, "a finite number"),
        (math.inf, {"minimum": 0}, "a finite number >= 0"),
        ("fast", {}, "a finite number"),
        (None, {}, "a finite number"),
        (True, {}, "a finite number"),
    ],
)
def test_finite_number_names_the_argument_the_rule_and_the_value(value, kwargs, allowed):
    with pytest.raises(ValueError) as err:
        finite_number("speed", value, **kwargs)
    assert str(err.value) == f"speed must be {allowed}, got {value!r}"


@pytest.mark.parametrize("value", [1, 7, np.int32(2)])
def test_integer_accepts_whole_numbers(value):
    assert integer("n", value) == int(value) and isinstance(integer("n", value), int)


@pytest.mark.parametrize("value", [0, -3, 1.0, "2", True, None])
def test_integer_refuses_other_values(value):
    with pytest.raises(ValueError, match=r"^n must be a positive integer, got "):
        integer("n", value)


def test_integer_with_another_minimum():
    assert integer("seed", 0, minimum=0) == 0
    with pytest.raises(ValueError, match=r"^seed must be an integer >= 0, got -1$"):
        integer("seed", -1, minimum=0)


def test_library_entry_points_use_the_shared_wording():
    from quadlab.runs.config import RunConfig
    from quadlab.sim.env import PlanarQuadrupedEnv
    from quadlab.sim.model import build_model

    with pytest.raises(ValueError, match=r"^target_speed must be a finite number >= 0 and <= 30, got -2$"):
        PlanarQuadrupedEnv(target_speed=-2)
    with pytest.raises(ValueError, match=r"^episode_steps must be a positive integer, got 0$"):
        PlanarQuadrupedEnv(episode_steps=0)
    with pytest.raises(ValueError, match=r"^stiffness_scale must be a finite number >= 0, got nan$"):
        build_model(stiffness_scale=math.nan)
    with pytest.raises(ValueError, match=r"^mass of torso must be a finite number > 0, got 0$"):
        build_model(body_masses={"torso": 0})
    with pytest.raises(ValueError, match=r"^target_speed must be a finite number >= 0 and <= 30, got True$"):
        RunConfig(target_speed=True)
    with pytest.raises(ValueError, match=r"^seed must be an integer >= 0 and <= 4294967295, got -1$"):
        RunConfig(seed=-1)
