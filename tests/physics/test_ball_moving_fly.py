"""A fly that moves, in both backends: until the first touch the ball follows its
motion's true path, and the impact law meets its incoming velocity."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.flight.motions import make_motion
from flyswatter.model.scenario import ImpactModel, Scenario
from flyswatter.physics.ball import Ball, BallState, incoming_launch_velocity, resolve_impact
from flyswatter.physics.contact import PlateContact
from flyswatter.physics.kinematic import KinematicPhysics
from flyswatter.trajectories.trajectory import Phase

Q = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
DT = WORLD.control_period
FLY = (0.9, 0.4, 0.8)
BASKET = (2.0, -2.0, 0.0)
TIMES = np.arange(40) * DT


def _scenario(kind: str, velocity=(0.3, -0.1, 0.05)) -> Scenario:
    motion = make_motion(kind, np.array(FLY), velocity=np.array(velocity))
    return Scenario(FLY, BASKET, motion=motion)


def test_a_hover_motion_is_the_hovering_scenario():
    """``hover`` is stored as no motion: the same scenario as today's."""
    hovering = Scenario(FLY, BASKET, motion=make_motion("hover", np.array(FLY)))
    assert hovering.motion is None and hovering.fly_motion == "hover"
    assert hovering == Scenario(FLY, BASKET)


def test_a_motion_must_start_at_the_fly():
    motion = make_motion("constant", np.array([1.0, 0.0, 1.0]), velocity=np.ones(3))
    with pytest.raises(InvalidScenarioError, match="starts at"):
        Scenario(FLY, BASKET, motion=motion)


@pytest.mark.parametrize("kind", ["constant", "toss"])
def test_an_untouched_ball_is_on_its_path(kind):
    """Position and velocity, one time or many, are the motion's own until the launch,
    and the launch leaves from where the path had brought it."""
    scenario = _scenario(kind)
    motion = scenario.motion
    assert motion is not None
    ball = Ball(scenario.fly_position, WORLD.ball_radius, scenario.gravity, motion)
    expected_p, expected_v = motion.state(TIMES)
    np.testing.assert_array_equal(ball.positions(TIMES), expected_p)
    np.testing.assert_array_equal(ball.velocities(TIMES), expected_v)
    np.testing.assert_array_equal(ball.position(0.05), motion.state(0.05)[0])
    ball.launch(0.05, np.array([1.0, 0.0, 2.0]))
    np.testing.assert_array_equal(ball.launch_position, motion.state(0.05)[0])
    np.testing.assert_array_equal(ball.position(0.02), motion.state(0.02)[0])  # before it
    np.testing.assert_array_equal(ball.positions(TIMES)[:20], expected_p[:20])
    np.testing.assert_array_equal(ball.velocity(0.05), [1.0, 0.0, 2.0])


def test_the_laws_for_an_incoming_ball():
    """transfer: the tip's velocity whatever came in; mirror: the relative velocity's
    normal part returned, the tangential velocity kept; at rest, the model's own law."""
    n = np.array([0.0, 0.0, 1.0])
    tip, incoming = np.array([0.5, 0.0, 3.0]), np.array([0.2, 0.1, -1.0])
    transfer, mirror = ImpactModel(), ImpactModel("mirror", 0.8)
    np.testing.assert_array_equal(incoming_launch_velocity(transfer, tip, n, incoming), tip)
    out = incoming_launch_velocity(mirror, tip, n, incoming)
    np.testing.assert_allclose(out, [0.2, 0.1, -1.0 + 1.8 * 4.0], rtol=0, atol=1e-15)
    at_rest = incoming_launch_velocity(mirror, tip, n, np.zeros(3))
    np.testing.assert_array_equal(at_rest, mirror.launch_velocity(tip, n))


def test_a_moving_ball_the_plate_does_not_close_on_is_not_struck():
    """A plate that moves away from the incoming ball faster than it comes is no impact."""
    scenario = _scenario("constant", velocity=(0.0, 0.0, 0.3))
    ball = Ball(scenario.fly_position, WORLD.ball_radius, scenario.gravity, scenario.motion)
    n = np.array([0.0, 0.0, -1.0])  # from the plate (above) towards the ball
    assert resolve_impact(scenario.impact, ball, 0.1, np.array([0.0, 0.0, 0.5]), n) is None
    struck = resolve_impact(scenario.impact, ball, 0.1, np.array([0.0, 0.0, -0.5]), n)
    np.testing.assert_array_equal(struck, [0.0, 0.0, -0.5])


@pytest.mark.parametrize("kind", ["constant", "toss"])
def test_the_kinematic_world_moves_the_ball_on_its_path(robot, kind):
    """Period by period, the recorded ball is the motion's, the arm far from it."""
    scenario = _scenario(kind)
    world = KinematicPhysics(robot, PlateContact(WORLD.plate_half_extents, WORLD.ball_radius))
    world.reset(scenario, Q)
    for k in range(40):
        (instant,) = world.step(DT, np.zeros(6), Phase.HIT)
        p, v = scenario.motion.state(k * DT)  # type: ignore[union-attr]
        np.testing.assert_array_equal(instant.ball_position, p)
        np.testing.assert_array_equal(instant.ball_velocity, v)
    assert world.ball.state is BallState.WAITING


@pytest.mark.parametrize("kind", ["constant", "toss"])
def test_the_mujoco_world_moves_the_ball_on_its_path(robot, kind):
    """The engine's ball keeps to the motion's path (its steps integrate it exactly but
    for rounding), the arm at rest far from it."""
    pytest.importorskip("mujoco")
    from flyswatter.physics.mujoco.backend import MujocoPhysics

    scenario = _scenario(kind)
    world = MujocoPhysics(robot)
    world.reset(scenario, Q)
    for k in range(40):
        instants = world.step(DT, np.zeros(6), Phase.HIT)
        p, v = scenario.motion.state(k * DT)  # type: ignore[union-attr]
        np.testing.assert_allclose(instants[0].ball_position, p, rtol=0, atol=1e-9)
        np.testing.assert_allclose(instants[0].ball_velocity, v, rtol=0, atol=1e-9)
    assert world.ball.state is BallState.WAITING
