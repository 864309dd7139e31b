"""The ball's physics (flyswatter.physics.ball): contact tests, impact, flight, rest."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

from flyswatter.config import WORLD
from flyswatter.model import ballistics
from flyswatter.model.scenario import ImpactModel
from flyswatter.physics.ball import Ball, BallState, resolve_impact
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
