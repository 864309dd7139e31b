"""Scenario validation: SPEC.md's rules, as properties of any input."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.model.scenario import (
    MIN_BASKET_DISTANCE,
    ImpactModel,
    Scenario,
    basket_clear_of_base,
    in_basket,
    landing_error,
)

coordinates = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(
    st.tuples(coordinates, coordinates, coordinates),
    st.tuples(coordinates, coordinates, coordinates),
    coordinates,
)
def test_any_input_is_valid_or_refused_with_a_message(fly, basket, gravity):
    """Every input either builds a scenario that meets SPEC.md or raises InvalidScenarioError."""
    try:
        scenario = Scenario(fly, basket, gravity)
    except InvalidScenarioError as exc:
        message = str(exc)
        assert message and "\n" not in message
        return
    assert all(math.isfinite(v) for v in (*scenario.fly, *scenario.basket, scenario.gravity))
    assert scenario.gravity < 0.0
    assert scenario.fly[2] >= WORLD.ball_radius
    assert math.dist(scenario.fly, (0, 0, 0)) >= WORLD.base_radius + WORLD.ball_radius
    assert scenario.basket[2] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(
    ("fly", "needle"),
    [
        ((0.92, -0.92, 0.0), "into the ground"),
        ((0.76, 0.2, -0.76), "into the ground"),
        ((0.0, 0.0, 0.1), "base sphere"),
    ],
)
def test_report_bad_cases_are_refused(fly, needle):
    """The report's fly at z = 0 and its below-ground flies are bad input."""
    with pytest.raises(InvalidScenarioError, match=needle):
        Scenario(fly, (2.0, -2.0, 0.0))


def test_mirror_model_launches_along_the_normal():
    """mirror: v = (1 + e)(v_tip . n) n; transfer: v = v_tip."""
    n = (1.0, 0.0, 0.0)
    assert ImpactModel("mirror", 0.5).launch_velocity((2.0, 1.0, 0.0), n).tolist() == [3.0, 0, 0]
    assert ImpactModel().launch_velocity((2.0, 1.0, 0.0), n).tolist() == [2.0, 1.0, 0.0]


def test_bad_impact_model_is_refused():
    """Unknown impact kinds and restitutions outside [0, 1] are refused."""
    with pytest.raises(InvalidScenarioError):
        ImpactModel("sticky")
    with pytest.raises(InvalidScenarioError):
        ImpactModel("mirror", 1.5)


@pytest.mark.parametrize("z", [0.0, 0.01])
def test_a_fly_touching_the_ground_is_refused_with_the_real_rule(z):
    """A fly at 0 <= z < radius is not below the ground: the message says the ball's centre
    must be a radius above it."""
    with pytest.raises(InvalidScenarioError) as caught:
        Scenario((0.9, -0.9, z), (2.0, -2.0, 0.0))
    message = str(caught.value)
    assert "below the ground" not in message
    assert f"into the ground: its centre must be at z >= {WORLD.ball_radius:g} m" in message


def test_the_basket_rule_is_pinned_on_both_sides():
    """In the basket up to the basket's radius less the ball's, exactly; not one float past
    it, nor without a landing."""
    edge = WORLD.basket_tolerance
    assert edge == pytest.approx(WORLD.basket_radius - WORLD.ball_radius)
    assert in_basket(0.0) and in_basket(edge)
    assert not in_basket(math.nextafter(edge, math.inf))
    assert not in_basket(None)


def test_the_landing_error_is_horizontal():
    """The error is the horizontal distance to the basket centre: height does not count."""
    assert landing_error((3.0, 4.0, 0.7), (0.0, 0.0, 0.0)) == 5.0
    assert landing_error((1.0, -2.0, 0.0), (1.0, -2.0, 0.0)) == 0.0


def test_the_basket_clear_of_the_base_is_pinned_on_both_sides():
    """A basket exactly the base's and its own radius from the base axis is clear; one
    float nearer overlaps the base, and is refused."""
    edge = MIN_BASKET_DISTANCE
    assert edge == pytest.approx(WORLD.base_radius + WORLD.basket_radius)
    assert basket_clear_of_base((edge, 0.0, 0.0))
    assert basket_clear_of_base((0.0, -edge, 0.0))
    assert not basket_clear_of_base((math.nextafter(edge, 0.0), 0.0, 0.0))
    Scenario((0.5, 0.5, 0.5), (edge, 0.0, 0.0))  # valid
    with pytest.raises(InvalidScenarioError, match="overlaps the robot's base"):
        Scenario((0.5, 0.5, 0.5), (math.nextafter(edge, 0.0), 0.0, 0.0))
