"""Ballistics (flyswatter.model.ballistics): flight time, launch velocity, projectile, landing."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flyswatter.errors import InvalidScenarioError
from flyswatter.model import ballistics as bal

N_SCENARIOS = 100
FLIGHT_TIME_RTOL = 1e-4  # scipy's BFGS (gtol 1e-5) against the closed form
POSITION_TOLERANCE = 1e-12  # [m]: closed-form arithmetic only
FD_STEP = 1e-6  # [s]
MIN_HORIZONTAL_THROW = 1e-3  # [m] between fly and basket, see the property test
HYPOTHESIS_SETTINGS = settings(max_examples=50, deadline=None, derandomize=True)


def random_throw(rng: np.random.Generator):
    """(fly [m], basket [m], gravity [m/s^2], weights): a random reachable throw.

    The fly is in the UR10's workspace above the ground, the basket on the ground
    0.5-10 m from the base, gravity in [-9.81, -0.5] m/s^2, weights in [0.2, 2].
    """
    fly = np.array([*rng.uniform(-1.3, 1.3, size=2), rng.uniform(0.02, 1.3)])
    angle, distance = rng.uniform(0, 2 * np.pi), rng.uniform(0.5, 10.0)
    basket = np.array([distance * np.cos(angle), distance * np.sin(angle), 0.0])
    gravity = -rng.uniform(0.5, 9.81)
    weights = rng.uniform(0.2, 2.0, size=3)
    return fly, basket, gravity, weights


def squared_objective(fly, basket, gravity, weights, T: float) -> float:
    """||v0(T)||_w^2, the report's objective squared [m^2/s^2]."""
    return bal.weighted_norm(bal.launch_velocity(fly, basket, gravity, T), weights) ** 2


coordinates = st.floats(-1.3, 1.3)
fly_strategy = st.tuples(coordinates, coordinates, st.floats(0.02, 1.3)).map(np.array)
basket_strategy = st.tuples(st.floats(-10, 10), st.floats(-10, 10)).map(
    lambda xy: np.array([xy[0], xy[1], 0.0])
)
gravity_strategy = st.floats(-9.81, -0.5)


# --- flight time -----------------------------------------------------------------------


def test_closed_form_flight_time_equals_scipy_optimum(rng):
    """(4 Σw d² / Σw g²)^¼ equals seed_flight's scipy.optimize optimum to 1e-4 relative."""
    for _ in range(N_SCENARIOS):
        fly, basket, gravity, weights = random_throw(rng)
        closed = bal.min_norm_flight_time(fly, basket, gravity, weights)
        d, g = basket - fly, np.array([0.0, 0.0, gravity])
        formula = (4 * np.dot(weights, d**2) / np.dot(weights, g**2)) ** 0.25
        assert closed == pytest.approx(formula, rel=1e-14)
        seed = bal.seed_flight(fly, basket, gravity, weights)
        assert seed.flight_time == pytest.approx(closed, rel=FLIGHT_TIME_RTOL)


@HYPOTHESIS_SETTINGS
@given(fly=fly_strategy, basket=basket_strategy, gravity=gravity_strategy)
def test_closed_form_flight_time_equals_scipy_optimum_property(fly, basket, gravity):
    """With unit weights, seed_flight and min_norm_flight agree on T for any throw."""
    # A basket exactly below the fly makes the optimum a drop, v0 = 0, where the norm
    # has a kink and BFGS may stop at T0; no swatter hit can make that throw.
    assume(np.hypot(*(basket - fly)[:2]) >= MIN_HORIZONTAL_THROW)
    closed = bal.min_norm_flight(fly, basket, gravity)
    seed = bal.seed_flight(fly, basket, gravity)
    assert seed.flight_time == pytest.approx(closed.flight_time, rel=FLIGHT_TIME_RTOL)
    T = closed.flight_time
    speed_scale = np.linalg.norm(basket - fly) / T + abs(gravity) * T  # [m/s]
    np.testing.assert_allclose(
        seed.launch_velocity, closed.launch_velocity, rtol=0, atol=1e-3 * speed_scale
    )


def test_objective_is_quadratic_in_inverse_and_square_flight_time(rng):
    """||v0(T)||_w² = A/T² - C + B T²/4 with A = Σw d², B = Σw g², C = Σw d g."""
    for _ in range(20):
        fly, basket, gravity, weights = random_throw(rng)
        d, g = basket - fly, np.array([0.0, 0.0, gravity])
        A, B, C = np.dot(weights, d**2), np.dot(weights, g**2), np.dot(weights, d * g)
        for T in rng.uniform(0.1, 5.0, size=5):
            expected = A / T**2 - C + B * T**2 / 4
            assert squared_objective(fly, basket, gravity, weights, T) == pytest.approx(
                expected, rel=1e-12
            )


def test_closed_form_flight_time_is_a_stationary_minimum(rng):
    """At T*, d/dT ||v0||_w² = 0 (central difference) and T* ± 1% is no better."""
    for _ in range(N_SCENARIOS):
        fly, basket, gravity, weights = random_throw(rng)
        T = bal.min_norm_flight_time(fly, basket, gravity, weights)

        def f(t, fly=fly, basket=basket, gravity=gravity, weights=weights):
            return squared_objective(fly, basket, gravity, weights, t)

        slope = (f(T + FD_STEP) - f(T - FD_STEP)) / (2 * FD_STEP)
        assert abs(slope) < 1e-6 * f(T) / T
        assert f(T) < f(0.99 * T)
        assert f(T) < f(1.01 * T)


def test_min_norm_flight_refuses_a_ball_already_at_the_target():
    """Zero distance to the target has no flight: InvalidScenarioError."""
    point = np.array([0.5, 0.5, 0.5])
    with pytest.raises(InvalidScenarioError):
        bal.min_norm_flight_time(point, point.copy(), -1.0)


def test_seed_flight_starts_from_the_report_initial_time_and_stays_positive(rng):
    """seed_flight from T0 = 1 s or 5 s returns the same positive flight time."""
    fly, basket, gravity, weights = random_throw(rng)
    a = bal.seed_flight(fly, basket, gravity, weights, initial_flight_time=1.0)
    b = bal.seed_flight(fly, basket, gravity, weights, initial_flight_time=5.0)
    assert a.flight_time > 0.0
    assert a.flight_time == pytest.approx(b.flight_time, rel=FLIGHT_TIME_RTOL)


# --- launch velocity and projectile --------------------------------------------------


def test_launch_velocity_reaches_the_target_at_the_flight_time(rng):
    """position_at(start, v0(T), g, T) is the target for any T > 0."""
    for _ in range(N_SCENARIOS):
        fly, basket, gravity, _ = random_throw(rng)
        T = rng.uniform(0.1, 5.0)
        v0 = bal.launch_velocity(fly, basket, gravity, T)
        np.testing.assert_allclose(
            bal.position_at(fly, v0, gravity, T), basket, atol=POSITION_TOLERANCE
        )


@HYPOTHESIS_SETTINGS
@given(fly=fly_strategy, basket=basket_strategy, gravity=gravity_strategy)
def test_min_norm_launch_lands_at_the_basket_property(fly, basket, gravity):
    """The min-norm launch comes down to the basket's height at T*, at the basket."""
    solution = bal.min_norm_flight(fly, basket, gravity)
    t, landing = bal.landing_point(fly, solution.launch_velocity, gravity, basket[2])
    assert t == pytest.approx(solution.flight_time, rel=1e-9)
    np.testing.assert_allclose(landing, basket, atol=1e-9)


def test_launch_velocity_guards_against_zero_flight_time():
    """T = 0 is replaced by MIN_FLIGHT_TIME: a finite velocity, no division by zero."""
    start, target = np.zeros(3), np.ones(3)
    v_zero = bal.launch_velocity(start, target, -1.0, 0.0)
    v_min = bal.launch_velocity(start, target, -1.0, bal.MIN_FLIGHT_TIME)
    assert np.all(np.isfinite(v_zero))
    np.testing.assert_array_equal(v_zero, v_min)


def test_velocity_at_is_the_derivative_of_position_at(rng):
    """velocity_at equals the central difference of position_at in time."""
    for _ in range(20):
        start, v0 = rng.normal(size=3), rng.normal(size=3)
        gravity, t = -rng.uniform(0.5, 9.81), rng.uniform(0.0, 3.0)
        fd = (
            bal.position_at(start, v0, gravity, t + FD_STEP)
            - bal.position_at(start, v0, gravity, t - FD_STEP)
        ) / (2 * FD_STEP)
        np.testing.assert_allclose(bal.velocity_at(v0, gravity, t), fd, atol=1e-8)


def test_position_at_accepts_an_array_of_times(rng):
    """position_at of N times is (N, 3), row k equal to the scalar call at time k."""
    start, v0 = rng.normal(size=3), rng.normal(size=3)
    times = np.linspace(0.0, 2.0, 7)
    positions = bal.position_at(start, v0, -1.0, times)
    assert positions.shape == (7, 3)
    for t, p in zip(times, positions, strict=True):
        np.testing.assert_allclose(p, bal.position_at(start, v0, -1.0, t), atol=1e-15)


def test_position_at_is_the_start_and_accelerates_with_gravity_only(rng):
    """At t = 0 the ball is at start; the horizontal motion is uniform."""
    start, v0 = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(bal.position_at(start, v0, -9.81, 0.0), start, atol=0)
    p = bal.position_at(start, v0, -9.81, 2.0)
    np.testing.assert_allclose(p[:2], start[:2] + 2.0 * v0[:2], atol=1e-14)
    assert p[2] == pytest.approx(start[2] + 2.0 * v0[2] - 0.5 * 9.81 * 4.0, abs=1e-13)


def test_ballistic_solution_speed_and_direction():
    """speed is |v0| and direction is the unit vector of v0."""
    solution = bal.BallisticSolution(1.5, np.array([3.0, 0.0, 4.0]))
    assert solution.speed == pytest.approx(5.0, abs=1e-15)
    np.testing.assert_allclose(solution.direction, [0.6, 0.0, 0.8], atol=1e-15)


def test_a_drop_leaves_straight_down():
    """A zero launch (a basket right under the fly) has the direction of gravity, no NaN."""
    fly, basket = np.array([0.5, 0.5, 0.5]), np.array([0.5, 0.5, 0.0])
    drop = bal.seed_flight(fly, basket, -1.0)  # from T = 1 s, already the minimum: v0 = 0
    assert drop.speed == 0.0
    with np.errstate(all="raise"):
        np.testing.assert_array_equal(drop.direction, [0.0, 0.0, -1.0])


# --- landing -------------------------------------------------------------------------------


def test_landing_point_is_at_the_height_and_the_ball_is_above_it_before(rng):
    """At the landing time z = height; at every earlier sampled time z > height."""
    radius = 0.02
    for _ in range(N_SCENARIOS):
        start = np.array([*rng.normal(size=2), rng.uniform(radius + 1e-3, 1.5)])
        v0, gravity = rng.normal(size=3), -rng.uniform(0.5, 9.81)
        t, landing = bal.landing_point(start, v0, gravity, radius)
        assert t > 0.0
        assert landing[2] == pytest.approx(radius, abs=1e-12)
        np.testing.assert_allclose(landing, bal.position_at(start, v0, gravity, t), atol=0)
        before = bal.position_at(start, v0, gravity, np.linspace(0.0, t, 200)[:-1])
        assert np.all(before[:, 2] > radius)
        assert bal.velocity_at(v0, gravity, t)[2] < 0.0


def test_time_to_height_from_below_is_the_descending_crossing():
    """A ball thrown up through the height is caught on its way down, not up."""
    start, v0, gravity = np.zeros(3), np.array([0.0, 0.0, 2.0]), -1.0
    t = bal.time_to_height(start, v0, gravity, height=1.5)
    # z = 2 t - t²/2 = 1.5 at t = 1 (rising) and t = 3 (falling).
    assert t == pytest.approx(3.0, abs=1e-12)


def test_time_to_height_is_zero_when_never_reached():
    """A throw that never rises to the height returns 0 s."""
    start, v0 = np.zeros(3), np.array([0.0, 0.0, 1.0])
    assert bal.time_to_height(start, v0, -1.0, height=1.0) == 0.0  # apex at 0.5 m


def test_time_to_height_at_rest_on_the_height_is_zero():
    """A ball at z = height with no vertical speed is already there: 0 s."""
    start = np.array([1.0, 1.0, 0.02])
    assert bal.time_to_height(start, np.zeros(3), -1.0, height=0.02) == 0.0


def test_time_to_height_of_a_dropped_ball():
    """Dropped from h0, it reaches h after sqrt(2 (h0 - h) / |g|)."""
    start = np.array([0.0, 0.0, 2.02])
    t = bal.time_to_height(start, np.zeros(3), -9.81, height=0.02)
    assert t == pytest.approx(np.sqrt(2 * 2.0 / 9.81), rel=1e-14)


def test_flight_time_under_vanishing_gravity_is_finite():
    """|g| = 1e-300 (its square underflows) still gives T* = sqrt(2 |d| / |g|), finite."""
    fly, basket = np.array([0.5, 0.5, 0.5]), np.array([2.0, -2.0, 0.02])
    flight_time = bal.min_norm_flight_time(fly, basket, -1e-300)
    assert np.isfinite(flight_time)
    assert flight_time == pytest.approx(np.sqrt(2 * np.linalg.norm(basket - fly) / 1e-300))


def test_time_to_height_of_a_downward_throw_under_vanishing_gravity():
    """Thrown down at 1 m/s from 1 m above the height with |g| = 1e-300: 1 s, not 0."""
    start, v0 = np.array([0.0, 0.0, 1.02]), np.array([0.3, 0.0, -1.0])
    assert bal.time_to_height(start, v0, -1e-300, height=0.02) == pytest.approx(1.0, rel=1e-12)


# --- against independent computations ------------------------------------------------------

GRAVITIES = (-1e-3, -0.5, -1.0, -3.71, -9.81, -24.79, -1e3)  # [m/s^2]
THROW_WEIGHTS = ((1.0, 1.0, 1.0), (0.5, 1.5, 2.0), (3.0, 0.25, 0.7))


def by_hand_norm(v, weights) -> float:
    """sqrt(sum w_i v_i^2), written out."""
    return float(np.sqrt(np.sum(np.asarray(weights) * np.asarray(v) ** 2)))


def by_hand_launch(start, target, gravity, T) -> np.ndarray:
    """(d - g T^2 / 2) / T, written out [m/s]."""
    return (np.asarray(target) - np.asarray(start) - 0.5 * np.array([0, 0, gravity]) * T**2) / T


def test_weighted_norm_is_the_weighted_euclidean_norm(rng):
    """weighted_norm against the sum written out, for unit and random weights."""
    for _ in range(50):
        v, weights = rng.normal(size=3) * 10.0, rng.uniform(0.1, 5.0, size=3)
        assert bal.weighted_norm(v, weights) == pytest.approx(by_hand_norm(v, weights), rel=1e-14)
        assert bal.weighted_norm(v) == pytest.approx(np.linalg.norm(v), rel=1e-14)
    assert bal.weighted_norm([3, 4, 12], (1, 1, 1)) == 13.0
    assert bal.weighted_norm([1.0, 1.0, 1.0], (4.0, 9.0, 36.0)) == 7.0


def test_weighted_norm_works_in_double_precision_whatever_its_input():
    """Single-precision weights and velocities give the float64 norm of the same values."""
    v32 = np.array([1.1, -2.3, 0.7], dtype=np.float32)
    w32 = np.array([0.3, 0.7, 1.9], dtype=np.float32)
    v, w = v32.astype(np.float64), w32.astype(np.float64)
    assert bal.weighted_norm(v32, w32) == bal.weighted_norm(v, w)
    assert bal.weighted_norm(v, w32) == bal.weighted_norm(v, w)


@pytest.mark.parametrize("gravity", GRAVITIES)
@pytest.mark.parametrize("weights", THROW_WEIGHTS)
def test_min_norm_flight_time_is_the_numerical_minimiser(gravity, weights):
    """T* is where scipy's bounded scalar minimisation of the norm written out stops, at
    each gravity and weighting, and min_norm_flight launches with that T."""
    fly, basket = np.array([0.6, -0.4, 0.5]), np.array([2.0, -3.0, 0.0])
    closed = bal.min_norm_flight_time(fly, basket, gravity, weights)
    scale = np.sqrt(2.0 * np.linalg.norm(basket - fly) / abs(gravity))  # [s], near T*
    numeric = scipy.optimize.minimize_scalar(
        lambda T: by_hand_norm(by_hand_launch(fly, basket, gravity, T), weights) ** 2,
        bounds=(0.05 * scale, 20.0 * scale),
        method="bounded",
        options={"xatol": 1e-10 * scale},
    )
    assert numeric.success
    assert closed == pytest.approx(numeric.x, rel=1e-6)
    solution = bal.min_norm_flight(fly, basket, gravity, weights)
    assert solution.flight_time == closed
    np.testing.assert_allclose(
        solution.launch_velocity, by_hand_launch(fly, basket, gravity, closed), rtol=1e-14
    )


def test_min_norm_flight_uses_its_weights():
    """A heavier vertical weight shortens the flight, and min_norm_flight follows it."""
    fly, basket = np.array([0.6, -0.4, 0.5]), np.array([2.0, -3.0, 0.0])
    unit = bal.min_norm_flight(fly, basket, -9.81)
    heavy = bal.min_norm_flight(fly, basket, -9.81, (1.0, 1.0, 4.0))
    assert heavy.flight_time == bal.min_norm_flight_time(fly, basket, -9.81, (1.0, 1.0, 4.0))
    assert heavy.flight_time < unit.flight_time


def test_a_ball_already_at_the_target_is_refused_with_its_message():
    """The message says why there is no throw, in one line."""
    point = np.array([0.5, 0.5, 0.5])
    with pytest.raises(InvalidScenarioError) as caught:
        bal.min_norm_flight_time(point, point.copy(), -9.81, (0.5, 1.0, 2.0))
    assert str(caught.value) == "the ball is already at the target; nothing to throw"


def test_seed_flight_starts_from_the_reports_one_second():
    """Without an initial flight time the optimisation starts from the report's 1 s: the
    same iterates, so the same result to the last bit."""
    fly, basket = np.array([0.6, -0.4, 0.5]), np.array([2.0, -3.0, 0.0])
    for gravity in (-1.0, -9.81):
        default = bal.seed_flight(fly, basket, gravity, (0.5, 1.5, 2.0))
        explicit = bal.seed_flight(fly, basket, gravity, (0.5, 1.5, 2.0), initial_flight_time=1.0)
        assert default.flight_time == explicit.flight_time
        np.testing.assert_array_equal(default.launch_velocity, explicit.launch_velocity)


def test_the_projectile_works_in_double_precision_whatever_the_times():
    """Single-precision or integer times give the float64 projectile at the same times."""
    start, v0 = np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0, 3.0])
    times32 = np.array([0.0, 0.7, 1.3, 2.9], dtype=np.float32)
    times = times32.astype(np.float64)
    for gravity in (-1.0, -9.81):
        np.testing.assert_array_equal(
            bal.position_at(start, v0, gravity, times32), bal.position_at(start, v0, gravity, times)
        )
        np.testing.assert_array_equal(
            bal.velocity_at(v0, gravity, times32), bal.velocity_at(v0, gravity, times)
        )
        np.testing.assert_array_equal(
            bal.position_at(start, v0, gravity, [0, 1, 2]),
            bal.position_at(start, v0, gravity, np.array([0.0, 1.0, 2.0])),
        )


def sampled_descent(start, v0, gravity, height) -> float:
    """The first time z(t) comes down through ``height``: the first sample interval where
    z - height turns from positive to not, refined by scipy's brentq [s]."""
    z0, vz = start[2], v0[2]
    horizon = 2.0 * (abs(vz) + np.sqrt(vz**2 + 2.0 * abs(gravity) * abs(z0 - height))) / -gravity

    def above(t):
        return z0 + vz * t + 0.5 * gravity * t**2 - height

    times = np.linspace(0.0, horizon, 20001)
    values = above(times)
    first = np.flatnonzero((values[:-1] > 0.0) & (values[1:] <= 0.0))[0]
    return scipy.optimize.brentq(above, times[first], times[first + 1], xtol=1e-15, rtol=1e-15)


@pytest.mark.parametrize("gravity", GRAVITIES)
def test_time_to_height_is_the_sampled_descending_crossing(rng, gravity):
    """Thrown up, down or level, from above the height or from below it with speed enough
    to rise through it: time_to_height is the descent found on the sampled trajectory."""
    for _ in range(20):
        height = 0.02
        start = np.array([*rng.normal(size=2), rng.uniform(-0.5, 1.5)])
        speed_scale = np.sqrt(abs(gravity))  # [m/s] for throws of about a metre
        v0 = rng.normal(size=3) * speed_scale
        if start[2] <= height:  # from below: fast enough upwards to get 0.1 m above
            v0[2] = np.sqrt(2.0 * abs(gravity) * (height - start[2] + 0.1)) * (1 + rng.random())
        t = bal.time_to_height(start, v0, gravity, height)
        assert t == pytest.approx(sampled_descent(start, v0, gravity, height), rel=1e-9)
        assert bal.position_at(start, v0, gravity, t)[2] == pytest.approx(height, abs=1e-9)


def test_time_to_height_of_a_throw_whose_apex_is_the_height():
    """Thrown up from 0.5 m below the height at 1 m/s under g = -1 m/s^2, the ball just
    touches the height at its apex, after 1 s: that is its time, not 0."""
    start, v0 = np.array([0.0, 0.0, -0.48]), np.array([0.5, 0.0, 1.0])
    assert bal.time_to_height(start, v0, -1.0, height=0.02) == 1.0
    assert bal.time_to_height(np.zeros(3), np.array([0.0, 0.0, 3.0]), -4.5, height=1.0) == (
        pytest.approx(2.0 / 3.0, rel=1e-15)
    )
