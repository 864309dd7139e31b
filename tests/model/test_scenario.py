"""Scenario validation: SPEC.md's rules, as properties of any input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.model.scenario import (
    BASKET_HEIGHT_TOLERANCE,
    GRAVITY_RANGE,
    MAX_COORDINATE,
    MIN_BASKET_DISTANCE,
    ImpactModel,
    Scenario,
    basket_clear_of_base,
    check_gravity,
    in_basket,
    landing_error,
    number_from_text,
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


# --- the messages and boundaries of each rule --------------------------------------------

FLY, BASKET = (0.5, 0.5, 0.5), (2.0, -2.0, 0.0)


def refusal(build, *args) -> str:
    """The message of the InvalidScenarioError ``build(*args)`` raises."""
    with pytest.raises(InvalidScenarioError) as caught:
        build(*args)
    return str(caught.value)


def test_a_scenario_holds_its_inputs_as_float_tuples():
    """Lists, arrays, integers, a column vector and numbers written as text are read into
    tuples of three floats, each coordinate in its place, and the gravity into a float."""
    scenario = Scenario([0.5, -0.25, 1], np.array([[3], [-2], [0]]), -9)
    assert scenario.fly == (0.5, -0.25, 1.0)
    assert scenario.basket == (3.0, -2.0, 0.0)
    assert scenario.gravity == -9.0
    assert all(type(v) is float for v in (*scenario.fly, *scenario.basket, scenario.gravity))
    assert type(scenario.fly) is tuple and type(scenario.basket) is tuple
    text = Scenario(("0.5", "-0.25", "5e-1"), ("2", "-2", "0"), "-1e-3")
    assert text.fly == (0.5, -0.25, 0.5)
    assert text.basket == (2.0, -2.0, 0.0)
    assert text.gravity == -0.001


@pytest.mark.parametrize(
    ("fly", "basket", "message"),
    [
        (("a", 1, 2), BASKET, "fly must be three numbers, got ('a', 1, 2)"),
        (FLY, (2.0, "two", 0.0), "basket must be three numbers, got (2.0, 'two', 0.0)"),
        ((0.5, 0.5), BASKET, "fly must be three numbers, got 2"),
        (FLY, (2.0, -2.0, 0.0, 1.0), "basket must be three numbers, got 4"),
        ((math.nan, 0.5, 0.5), BASKET, "fly has a non-finite coordinate: [nan, 0.5, 0.5]"),
        (FLY, (2.0, -math.inf, 0.0), "basket has a non-finite coordinate: [2.0, -inf, 0.0]"),
        (
            (0.5, 0.5, 1e4),
            BASKET,
            "fly [0.5, 0.5, 10000.0] is too far out: each coordinate must be within "
            "+-1000 m of the base",
        ),
        (
            FLY,
            (-2e3, -2.0, 0.0),
            "basket [-2000.0, -2.0, 0.0] is too far out: each coordinate must be within "
            "+-1000 m of the base",
        ),
        (FLY, (2.0, -2.0, 0.1), "basket z=0.1 m: the basket stands on the ground, z must be 0"),
    ],
)
def test_a_bad_coordinate_is_refused_with_a_message_naming_it(fly, basket, message):
    """Each coordinate rule refuses with its one-line message, naming the fly or the basket."""
    assert refusal(Scenario, fly, basket) == message


def test_the_coordinate_bound_is_pinned_on_both_sides():
    """A coordinate exactly MAX_COORDINATE from the base is allowed, one float beyond is not."""
    far = Scenario((MAX_COORDINATE, -MAX_COORDINATE, MAX_COORDINATE), (-MAX_COORDINATE, 0, 0))
    assert far.fly == (1e3, -1e3, 1e3)
    beyond = math.nextafter(MAX_COORDINATE, math.inf)
    assert refusal(Scenario, FLY, (2.0, -beyond, 0.0)).startswith(
        f"basket [2.0, {-beyond!r}, 0.0] is too far out"
    )


def test_the_fly_height_is_pinned_on_both_sides():
    """A ball resting on the ground (centre at z = radius) is a fly; one float lower is not."""
    r = WORLD.ball_radius
    assert Scenario((0.9, -0.9, r), BASKET).fly[2] == r
    assert "into the ground" in refusal(Scenario, (0.9, -0.9, math.nextafter(r, 0.0)), BASKET)


def test_the_base_sphere_rule_is_pinned_on_both_sides():
    """A fly exactly the base's radius plus the ball's from the origin is allowed; one float
    nearer is inside the base sphere, with the message stating the distance. The ball's radius
    counts: a centre on the base sphere itself is refused."""
    edge = WORLD.base_radius + WORLD.ball_radius
    assert Scenario((0.0, 0.0, edge), BASKET).fly == (0.0, 0.0, edge)
    inside = math.nextafter(edge, 0.0)
    assert refusal(Scenario, (0.0, 0.0, inside), BASKET) == (
        f"fly [0.0, 0.0, {inside!r}] is inside the robot's base sphere; its distance from the "
        f"origin must be >= {edge:g} m"
    )
    assert "base sphere" in refusal(Scenario, (0.0, 0.0, 0.25), BASKET)


def test_the_basket_height_tolerance_is_pinned_on_both_sides():
    """A basket within BASKET_HEIGHT_TOLERANCE of the ground, either side, stands on it; one
    float beyond does not."""
    for z in (BASKET_HEIGHT_TOLERANCE, -BASKET_HEIGHT_TOLERANCE):
        assert Scenario(FLY, (2.0, -2.0, z)).basket[2] == z
        beyond = math.nextafter(z, math.copysign(math.inf, z))
        assert refusal(Scenario, FLY, (2.0, -2.0, beyond)) == (
            f"basket z={beyond:g} m: the basket stands on the ground, z must be 0"
        )


# --- gravity -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("gravity", "message"),
    [
        ("abc", "gravity must be a number, got 'abc'"),
        (None, "gravity must be a number, got None"),
        (0.0, "gravity 0.0 m/s^2 must be negative and finite (along world z)"),
        (0.5, "gravity 0.5 m/s^2 must be negative and finite (along world z)"),
        (9.81, "gravity 9.81 m/s^2 must be negative and finite (along world z)"),
        (math.nan, "gravity nan m/s^2 must be negative and finite (along world z)"),
        (-math.inf, "gravity -inf m/s^2 must be negative and finite (along world z)"),
        (
            -2e4,
            "gravity -20000 m/s^2 is out of range: it must be between -10000 and -1e-06 m/s^2",
        ),
        (
            -1e-7,
            "gravity -1e-07 m/s^2 is out of range: it must be between -10000 and -1e-06 m/s^2",
        ),
    ],
)
def test_a_bad_gravity_is_refused_with_its_message(gravity, message):
    """Each gravity rule has its one-line message; the scenario gives the same one."""
    assert refusal(check_gravity, gravity) == message
    assert refusal(Scenario, FLY, BASKET, gravity) == message


def test_the_gravity_range_is_pinned_on_both_sides():
    """-1e-6 and -1e4 m/s^2 are allowed (SPEC.md), one float beyond either is not."""
    weakest, strongest = GRAVITY_RANGE
    for gravity in (-weakest, -strongest, -9.81, "-9.81"):
        assert check_gravity(gravity) == float(gravity)
        assert Scenario(FLY, BASKET, gravity).gravity == float(gravity)
    for gravity in (math.nextafter(-weakest, 0.0), math.nextafter(-strongest, -math.inf)):
        assert "is out of range" in refusal(check_gravity, gravity)


# --- the impact model ----------------------------------------------------------------------------


def test_the_impact_models_messages():
    """An unknown kind names the known ones; a restitution outside [0, 1] is stated."""
    assert refusal(ImpactModel, "sticky") == (
        "impact model 'sticky' is unknown; use one of transfer, mirror"
    )
    assert refusal(ImpactModel, "mirror", 1.5) == "restitution 1.5 is outside [0, 1]"
    assert refusal(ImpactModel, "mirror", math.nan) == "restitution nan is outside [0, 1]"
    assert refusal(ImpactModel, "mirror", -math.inf) == "restitution -inf is outside [0, 1]"


def test_the_restitution_range_is_pinned_on_both_sides():
    """e = 0 (a dead ball) and e = 1 (an elastic one) are allowed, one float beyond is not."""
    assert ImpactModel("mirror", 0.0).restitution == 0.0
    assert ImpactModel("mirror", 1.0).restitution == 1.0
    for e in (math.nextafter(0.0, -1.0), math.nextafter(1.0, 2.0)):
        assert refusal(ImpactModel, "mirror", e) == f"restitution {e} is outside [0, 1]"


def test_launch_velocity_is_computed_in_double_precision():
    """Integer tip velocities and single-precision normals give the float64 launch of the
    same values."""
    transfer = ImpactModel().launch_velocity([2, -1, 3], (1, 0, 0))
    assert transfer.dtype == np.float64
    np.testing.assert_array_equal(transfer, [2.0, -1.0, 3.0])
    n32 = (np.array([1.0, 2.0, 2.0]) / 3.0).astype(np.float32)
    tip = np.array([0.3, -1.7, 2.9])
    mirror = ImpactModel("mirror", 0.7).launch_velocity(tip, n32)
    assert mirror.dtype == np.float64
    n = n32.astype(np.float64)
    np.testing.assert_array_equal(mirror, 1.7 * float(np.dot(tip, n)) * n)


@pytest.mark.parametrize("restitution", [0.0, 0.25, 1.0])
def test_tip_velocity_for_a_mirror_launch_by_hand(restitution):
    """mirror: the tip velocity along the launch is the launch over 1 + e, and the impact
    law gives the launch back from it along its own direction."""
    impact = ImpactModel("mirror", restitution)
    launch = np.array([1.5, -3.0, 4.5])
    tip = impact.tip_velocity_for(launch)
    assert tip.dtype == np.float64
    np.testing.assert_allclose(tip, launch / (1.0 + restitution), rtol=1e-15)
    n = launch / np.linalg.norm(launch)
    np.testing.assert_allclose(impact.launch_velocity(tip, n), launch, rtol=1e-14)


def test_tip_velocity_for_by_hand_values():
    """A launch of (3, 0, -1.5) m/s needs a tip at (2, 0, -1) m/s with e = 0.5, and half the
    launch with e = 1."""
    np.testing.assert_array_equal(
        ImpactModel("mirror", 0.5).tip_velocity_for([3, 0, -1.5]), [2.0, 0.0, -1.0]
    )
    np.testing.assert_array_equal(
        ImpactModel("mirror", 1.0).tip_velocity_for((3.0, 0.0, -1.5)), [1.5, 0.0, -0.75]
    )


def test_tip_velocity_for_a_transfer_launch_is_the_launch():
    """transfer: the tip moves as the ball must leave, as a float64 array of its own."""
    launch = [2, -1, 3]
    tip = ImpactModel("transfer").tip_velocity_for(launch)
    assert tip.dtype == np.float64
    np.testing.assert_array_equal(tip, [2.0, -1.0, 3.0])
    launch[0] = 9
    np.testing.assert_array_equal(tip, [2.0, -1.0, 3.0])
    array = np.array([0.25, 0.5, -0.75])
    copy = ImpactModel().tip_velocity_for(array)
    assert copy is not array
    np.testing.assert_array_equal(copy, array)


def test_tip_velocity_for_keeps_single_precision_input_in_double():
    """A float32 launch velocity gives the float64 tip velocity of the same values."""
    launch32 = np.array([1.1, -2.3, 0.7], dtype=np.float32)
    launch = launch32.astype(np.float64)
    for impact in (ImpactModel(), ImpactModel("mirror", 0.3)):
        tip = impact.tip_velocity_for(launch32)
        assert tip.dtype == np.float64
        np.testing.assert_array_equal(tip, impact.tip_velocity_for(launch))


def test_number_from_text_refuses_the_underscores_float_takes():
    """float() reads 0_5 as 5 and 1_000 as 1000; number_from_text refuses them, and reads
    numbers without underscores as float() does."""
    assert number_from_text("-1e-3") == -0.001 and number_from_text(" 0.5 ") == 0.5
    for text in ("0_5", "1_000", "-1_0.5e1_0"):
        assert math.isfinite(float(text))
        with pytest.raises(ValueError, match=repr(text)):
            number_from_text(text)
