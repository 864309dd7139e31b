"""The ball's physics (flyswatter.physics.ball): contact tests, impact, flight, rest."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

from flyswatter.config import WORLD
from flyswatter.model import ballistics
from flyswatter.model.scenario import ImpactModel
from flyswatter.physics.ball import APPROACH_SPEED, Ball, BallState, resolve_impact
from flyswatter.physics.contact import seed_contact

RADIUS = WORLD.ball_radius  # 0.02 m
SEED_TOLERANCE = RADIUS + 0.1  # [m], the report's per-axis contact box
HYPOTHESIS_SETTINGS = settings(max_examples=50, deadline=None, derandomize=True)
SURFACE_GRID = 41  # samples per box edge in the brute-force distance
EXACT = 1e-12  # [m], [m/s]: closed-form arithmetic


def waiting_ball(rng: np.random.Generator, gravity: float = -1.0) -> Ball:
    """A ball at a random fly position above the ground."""
    fly = np.array([*rng.uniform(-1.0, 1.0, size=2), rng.uniform(0.1, 1.3)])
    return Ball(fly=fly, radius=RADIUS, gravity=gravity)


def unit_vector(rng: np.random.Generator) -> np.ndarray:
    """A random unit vector."""
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


# --- seed contact --------------------------------------------------------------------


def test_seed_contact_is_a_per_axis_box_not_a_sphere():
    """A ball 0.09 m off on every axis (0.156 m away) touches; 0.13 m on one axis does not."""
    tip = np.array([0.5, 0.5, 0.5])
    assert seed_contact(tip + np.array([0.09, -0.09, 0.09]), tip, SEED_TOLERANCE)
    assert not seed_contact(tip + np.array([0.13, 0.0, 0.0]), tip, SEED_TOLERANCE)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_seed_contact_needs_every_axis_within_tolerance(axis):
    """One axis just outside the tolerance is no contact, just inside is."""
    tip = np.zeros(3)
    offset = np.full(3, 0.05)
    offset[axis] = SEED_TOLERANCE + 1e-9
    assert not seed_contact(tip + offset, tip, SEED_TOLERANCE)
    offset[axis] = SEED_TOLERANCE - 1e-9
    assert seed_contact(tip + offset, tip, SEED_TOLERANCE)


def test_seed_contact_is_strict_at_the_boundary():
    """Exactly the tolerance away on one axis is not a contact (strict <)."""
    assert not seed_contact(np.array([0.25, 0.0, 0.0]), np.zeros(3), 0.25)


# --- the ball ------------------------------------------------------------------------


def test_ball_waits_still_at_the_fly_until_launched(rng):
    """Before any impact the ball is at the fly, with zero velocity, at every time."""
    ball = waiting_ball(rng)
    for t in (0.0, 0.5, 10.0):
        ball.update(t)
        assert ball.state is BallState.WAITING
        np.testing.assert_array_equal(ball.position(t), ball.fly)
        np.testing.assert_array_equal(ball.velocity(t), np.zeros(3))


def test_ball_leaves_the_fly_with_the_launch_velocity(rng):
    """At the impact time the ball is at the fly and has exactly the launch velocity."""
    ball = waiting_ball(rng)
    v0 = rng.normal(size=3)
    ball.launch(1.25, v0)
    assert ball.state is BallState.FLYING
    assert ball.impacts == 1
    np.testing.assert_array_equal(ball.position(1.25), ball.fly)
    np.testing.assert_array_equal(ball.launch_position, ball.fly)
    np.testing.assert_array_equal(ball.velocity(1.25), v0)


def test_ball_is_still_at_the_fly_before_the_impact_time(rng):
    """Queried before its launch time, a launched ball is at the fly, at rest."""
    ball = waiting_ball(rng)
    ball.launch(2.0, np.array([1.0, 0.0, 1.0]))
    np.testing.assert_array_equal(ball.position(1.0), ball.fly)
    np.testing.assert_array_equal(ball.velocity(1.0), np.zeros(3))


def test_flying_ball_follows_the_closed_form_projectile(rng):
    """Between launch and landing, position and velocity are the projectile's exactly."""
    for gravity in (-1.0, -9.81):
        ball = waiting_ball(rng, gravity)
        v0 = np.array([*rng.normal(size=2), rng.uniform(0.5, 2.0)])
        t0 = 0.7
        ball.launch(t0, v0)
        for t in np.linspace(t0, ball.landing_time, 25)[1:-1]:
            elapsed = t - t0
            g = np.array([0.0, 0.0, gravity])
            expected = ball.fly + v0 * elapsed + 0.5 * g * elapsed**2
            np.testing.assert_allclose(ball.position(t), expected, atol=EXACT)
            np.testing.assert_allclose(ball.velocity(t), v0 + g * elapsed, atol=EXACT)
            assert ball.position(t)[2] > RADIUS


def test_ball_lands_where_its_centre_comes_down_to_its_radius(rng):
    """landing_position has z = radius and is the projectile at landing_time."""
    ball = waiting_ball(rng)
    v0 = np.array([1.0, -1.0, 1.5])
    ball.launch(0.3, v0)
    assert ball.landing_position[2] == pytest.approx(RADIUS, abs=EXACT)
    expected = ballistics.position_at(ball.fly, v0, ball.gravity, ball.landing_time - 0.3)
    np.testing.assert_allclose(ball.landing_position, expected, atol=EXACT)


def test_ball_rests_at_its_landing_point_with_zero_velocity(rng):
    """From the landing time on, the ball rests at z = radius, velocity zero."""
    ball = waiting_ball(rng)
    ball.launch(0.0, np.array([0.5, 0.2, 1.0]))
    for t in (ball.landing_time, ball.landing_time + 1e-3, ball.landing_time + 100.0):
        ball.update(t)
        assert ball.state is BallState.RESTING
        np.testing.assert_array_equal(ball.position(t), ball.landing_position)
        assert ball.position(t)[2] == pytest.approx(RADIUS, abs=EXACT)
        np.testing.assert_array_equal(ball.velocity(t), np.zeros(3))


def test_ball_is_flying_just_before_the_landing_time(rng):
    """update() keeps the ball flying until the landing time."""
    ball = waiting_ball(rng)
    ball.launch(0.0, np.array([0.5, 0.2, 1.0]))
    ball.update(ball.landing_time - 1e-6)
    assert ball.state is BallState.FLYING


def test_ball_hit_again_in_flight_leaves_from_where_it_is(rng):
    """A second launch starts from the ball's position at that time, counted as impact 2."""
    ball = waiting_ball(rng)
    ball.launch(0.0, np.array([0.0, 0.0, 1.0]))
    t = 0.5 * ball.landing_time
    here = ball.position(t)
    ball.launch(t, np.array([1.0, 0.0, 0.0]))
    assert ball.impacts == 2
    np.testing.assert_allclose(ball.launch_position, here, atol=EXACT)
    np.testing.assert_allclose(ball.position(t), here, atol=EXACT)


# --- impact --------------------------------------------------------------------------


@pytest.mark.parametrize("restitution", [0.0, 0.5, 1.0])
def test_mirror_impact_on_a_waiting_ball(rng, restitution):
    """mirror: a ball at rest leaves with (1 + e)(v_tip · n) n."""
    impact = ImpactModel("mirror", restitution)
    for _ in range(20):
        ball = waiting_ball(rng)
        n, v_tip = unit_vector(rng), rng.normal(size=3)
        v_out = resolve_impact(impact, ball, 0.0, v_tip, n)
        np.testing.assert_allclose(v_out, (1 + restitution) * np.dot(v_tip, n) * n, atol=EXACT)


def test_transfer_impact_gives_a_waiting_ball_the_tip_velocity(rng):
    """transfer (the report): a ball at rest leaves with the tip's velocity."""
    ball = waiting_ball(rng)
    v_tip = rng.normal(size=3)
    v_out = resolve_impact(ImpactModel("transfer"), ball, 0.0, v_tip, unit_vector(rng))
    np.testing.assert_array_equal(v_out, v_tip)


@pytest.mark.parametrize("restitution", [0.0, 0.5, 1.0])
def test_impact_on_a_flying_ball_reverses_the_closing_normal_speed(rng, restitution):
    """A flying ball closing on the plate leaves with -e times its relative normal speed."""
    impact = ImpactModel("mirror", restitution)
    ball = waiting_ball(rng)
    ball.launch(0.0, np.array([0.3, -0.2, 1.0]))
    t = 0.25 * ball.landing_time
    v_ball = ball.velocity(t)
    n = unit_vector(rng)
    v_tip = v_ball + 2.0 * n + 0.7 * np.cross(n, unit_vector(rng))  # closing at 2 m/s
    v_out = resolve_impact(impact, ball, t, v_tip, n)
    relative_in, relative_out = v_ball - v_tip, v_out - v_tip
    assert np.dot(relative_out, n) == pytest.approx(
        -restitution * np.dot(relative_in, n), abs=EXACT
    )
    tangential_in = relative_in - np.dot(relative_in, n) * n
    tangential_out = relative_out - np.dot(relative_out, n) * n
    np.testing.assert_allclose(tangential_out, tangential_in, atol=EXACT)


def test_transfer_on_a_flying_ball_moves_it_with_the_plate_along_the_normal(rng):
    """transfer in flight: the relative normal velocity becomes zero (e = 0)."""
    ball = waiting_ball(rng)
    ball.launch(0.0, np.array([0.3, -0.2, 1.0]))
    t = 0.25 * ball.landing_time
    n = unit_vector(rng)
    v_tip = ball.velocity(t) + 1.5 * n
    v_out = resolve_impact(ImpactModel("transfer"), ball, t, v_tip, n)
    assert np.dot(v_out - v_tip, n) == pytest.approx(0.0, abs=EXACT)


def test_separating_flying_ball_is_no_impact(rng):
    """A flying ball moving away from the plate (or resting on it) is not hit again."""
    ball = waiting_ball(rng)
    ball.launch(0.0, np.array([0.3, -0.2, 1.0]))
    t = 0.25 * ball.landing_time
    n = unit_vector(rng)
    v_ball = ball.velocity(t)
    assert resolve_impact(ImpactModel(), ball, t, v_ball - 0.5 * n, n) is None
    assert resolve_impact(ImpactModel(), ball, t, v_ball.copy(), n) is None


# --- the launch state, by hand ---------------------------------------------------------


def test_the_ball_keeps_its_state_in_floats_whatever_it_is_given():
    """An integer fly and an integer launch velocity become float arrays: the positions and
    velocities the ball reports are floats, and its own copies."""
    ball = Ball(fly=(1, 0, 1), radius=RADIUS, gravity=-1.0)
    waiting = ball.position(0.0)
    assert waiting.dtype == np.float64
    np.testing.assert_array_equal(waiting, [1.0, 0.0, 1.0])
    waiting[0] = 5.0
    np.testing.assert_array_equal(ball.position(0.0), [1.0, 0.0, 1.0])

    velocity = [1, 0, 2]
    ball.launch(1, velocity)
    velocity[0] = 7
    assert isinstance(ball.launch_time, float) and ball.launch_time == 1.0
    assert ball.launch_velocity.dtype == np.float64
    np.testing.assert_array_equal(ball.launch_velocity, [1.0, 0.0, 2.0])
    at_launch = ball.velocity(1.0)
    assert at_launch.dtype == np.float64
    np.testing.assert_array_equal(at_launch, [1.0, 0.0, 2.0])


def test_a_flying_ball_that_was_never_launched_is_a_runtime_error():
    """The flight of a ball marked flying without a launch is asked for: a RuntimeError
    that says so, not a None dereferenced later."""
    ball = Ball(fly=np.array([0.5, 0.5, 0.5]), radius=RADIUS, gravity=-1.0)
    ball.state = BallState.FLYING
    with pytest.raises(RuntimeError, match=r"^the ball has not been launched$"):
        ball.update(0.0)
    ball.launch_time = 0.0
    with pytest.raises(RuntimeError, match=r"^the ball has not been launched$"):
        ball.position(0.5)


def test_at_its_landing_time_the_ball_is_exactly_at_its_landing_point():
    """At the landing time itself the ball is at the landing point, bit for bit, even where
    the flight recomputed from the clock (landing time less launch time) is not the flight
    the landing was computed with."""
    ball = Ball(fly=np.array([0.6, -0.4, 0.5]), radius=RADIUS, gravity=-9.81)
    t0 = 0.1
    ball.launch(t0, np.array([0.4, -0.3, 1.1]))
    flight, _ = ballistics.landing_point(
        ball.launch_position, ball.launch_velocity, ball.gravity, RADIUS
    )
    assert ball.landing_time - t0 != flight  # the clock's rounding, which the rule hides
    np.testing.assert_array_equal(ball.position(ball.landing_time), ball.landing_position)
    np.testing.assert_array_equal(ball.velocity(ball.landing_time), np.zeros(3))


# --- impact, by hand -------------------------------------------------------------------


def flying_ball_at(t: float) -> Ball:
    """A ball launched at 0 s with (1, 0, 2) m/s under g = -1 m/s^2: (1, 0, 1) m/s at 1 s."""
    ball = Ball(fly=np.array([0.5, 0.5, 0.5]), radius=RADIUS, gravity=-1.0)
    ball.launch(0.0, np.array([1.0, 0.0, 2.0]))
    assert t < ball.landing_time
    return ball


@pytest.mark.parametrize(
    ("impact", "expected"),
    [
        (ImpactModel("transfer"), [1.0, 0.0, -1.0]),
        (ImpactModel("mirror", 0.0), [1.0, 0.0, -1.0]),
        (ImpactModel("mirror", 0.5), [1.0, 0.0, -2.0]),
        (ImpactModel("mirror", 1.0), [1.0, 0.0, -3.0]),
    ],
)
def test_a_plate_coming_down_on_a_rising_ball_by_hand(impact, expected):
    """The ball rises at (1, 0, 1) m/s under a plate moving at (0.5, 0.25, -1) m/s, normal
    (0, 0, -1): the relative normal velocity -2 m/s becomes 2 e m/s, and the tangential
    velocity is kept (no friction): v = (1, 0, 1) - (1 + e) 2 (0, 0, 1)."""
    ball = flying_ball_at(1.0)
    np.testing.assert_array_equal(ball.velocity(1.0), [1.0, 0.0, 1.0])
    v_out = resolve_impact(impact, ball, 1.0, np.array([0.5, 0.25, -1.0]), np.array([0, 0, -1.0]))
    np.testing.assert_allclose(v_out, expected, rtol=0, atol=EXACT)


def test_a_closing_speed_of_exactly_the_approach_speed_is_resting_contact():
    """Closing on the plate at APPROACH_SPEED exactly is resting contact (no impact); at
    twice that it is an impact, which stops the ball's normal motion under ``transfer``."""
    ball = Ball(fly=np.array([0.5, 0.5, 0.5]), radius=RADIUS, gravity=-1.0)
    ball.launch(0.0, np.array([0.3, 0.0, -APPROACH_SPEED]))
    up, still = np.array([0.0, 0.0, 1.0]), np.zeros(3)
    assert resolve_impact(ImpactModel(), ball, 0.0, still, up) is None
    ball.launch(0.0, np.array([0.3, 0.0, -2.0 * APPROACH_SPEED]))
    v_out = resolve_impact(ImpactModel(), ball, 0.0, still, up)
    np.testing.assert_array_equal(v_out, [0.3, 0.0, 0.0])


def test_the_flying_ball_is_where_the_closed_form_puts_it_to_the_bit(rng):
    """10,000 random flights and times: the ball's scalar state equals
    ballistics.position_at and velocity_at (the vectorised closed form) bit for bit."""
    for k in range(10_000):
        gravity = -rng.uniform(0.5, 10.0)
        ball = Ball(rng.uniform(-1.0, 1.0, 3) + np.array([0.0, 0.0, 1.5]), 0.02, gravity)
        if k % 5 == 0:  # a launch along an axis: zero components (and their signs)
            velocity = np.zeros(3)
            velocity[k % 3] = rng.choice([-1.0, 1.0]) * rng.uniform(0.0, 3.0)
        else:
            velocity = rng.normal(size=3)
        launch = rng.uniform(0.0, 1.0)
        ball.launch(launch, velocity)
        t = launch + rng.uniform(0.0, 0.999) * (ball.landing_time - launch)
        start = ball.launch_position
        np.testing.assert_array_equal(
            ball.position(t), ballistics.position_at(start, velocity, gravity, t - launch)
        )
        np.testing.assert_array_equal(
            ball.velocity(t), ballistics.velocity_at(velocity, gravity, t - launch)
        )


def test_many_times_at_once_are_the_one_time_states_to_the_bit(rng):
    """Ball.positions and velocities against position and velocity, time by time: waiting and
    launched balls, at random times before, at and after the launch and the landing."""
    checked = 0
    for _ in range(100):
        ball = waiting_ball(rng, gravity=-rng.uniform(0.5, 20.0))
        if rng.random() < 0.8:
            ball.launch(rng.uniform(0.0, 1.0), rng.normal(size=3) * 3.0)
        start = ball.launch_time or 0.0
        end = ball.landing_time or 1.0
        times = np.concatenate([rng.uniform(start - 0.5, end + 0.5, 98), [start, end]])
        positions, velocities = ball.positions(times), ball.velocities(times)
        for t, position, velocity in zip(times.tolist(), positions, velocities, strict=True):
            np.testing.assert_array_equal(position, ball.position(t))
            np.testing.assert_array_equal(velocity, ball.velocity(t))
            checked += 1
    assert checked == 10_000
