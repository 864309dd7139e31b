"""The kinematic physics backend (flyswatter.physics.kinematic): the arm follows its
command exactly, the ball moves only because the swatter touched it."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.model.scenario import Scenario
from flyswatter.physics.ball import BallState
from flyswatter.physics.contact import PlateContact
from flyswatter.physics.kinematic import KinematicPhysics
from flyswatter.trajectories.trajectory import Phase

Q = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
DT = WORLD.control_period


@pytest.fixture
def physics(robot) -> KinematicPhysics:
    return KinematicPhysics(robot, PlateContact(WORLD.plate_half_extents, WORLD.ball_radius))


def _ball_in_front_of_the_plate(robot, gap: float) -> np.ndarray:
    """A fly ``gap`` [m] in front of the plate's face at Q."""
    kin = robot.kinematics(Q)
    return kin.position + (0.5 * WORLD.plate_thickness + WORLD.ball_radius + gap) * kin.normal


def test_the_arm_integrates_its_command_and_keeps_the_clock(physics, robot):
    """q advances by qd dt per period; the clock is k dt; an untouched ball waits."""
    fly = _ball_in_front_of_the_plate(robot, 0.5)  # far from the plate
    physics.reset(Scenario(tuple(fly), (2.0, -2.0, 0.0)), Q)
    qd = np.array([0.1, -0.2, 0.3, 0.0, 0.1, -0.1])
    for k in range(5):
        instants = physics.step(DT, qd, Phase.HIT)
        assert len(instants) == 1 and instants[0].t == k * DT
        np.testing.assert_array_equal(instants[0].ball_position, fly)
        np.testing.assert_array_equal(instants[0].ball_velocity, np.zeros(3))
    np.testing.assert_allclose(physics.q, Q + 5 * DT * qd, atol=1e-15)
    assert physics.t == 5 * DT
    assert physics.ball.state is BallState.WAITING and physics.ball.impacts == 0


def test_a_touch_inside_the_period_launches_the_ball_there(physics, robot):
    """The plate moving 1 m/s along its normal at a ball 1 mm away touches it after 1 ms:
    an instant at the touch, the ball leaving with the tip's velocity (transfer)."""
    fly = _ball_in_front_of_the_plate(robot, 1e-3)
    physics.reset(Scenario(tuple(fly), (2.0, -2.0, 0.0)), Q)
    kin = robot.kinematics(Q)
    qd = np.linalg.pinv(kin.J_tip[:3]) @ kin.normal  # the tip at 1 m/s along the normal
    instants = physics.step(DT, qd, Phase.HIT)
    assert len(instants) == 2
    touch = instants[1]
    assert touch.impact and 0.0 < touch.t < DT
    assert touch.t == pytest.approx(1e-3, abs=5e-5)  # the tip also turns a little
    tip_velocity = robot.kinematics(touch.q).J_tip[:3] @ qd
    np.testing.assert_allclose(touch.ball_velocity, tip_velocity, atol=1e-12)
    np.testing.assert_array_equal(touch.ball_position, fly)
    assert physics.ball.state is BallState.FLYING and physics.ball.impacts == 1


def test_the_landing_is_an_instant_and_the_ball_then_rests(physics, robot):
    """Once launched, the period holding the landing reports it, at rest on the ground."""
    fly = _ball_in_front_of_the_plate(robot, 1e-3)
    physics.reset(Scenario(tuple(fly), (2.0, -2.0, 0.0), gravity=-9.81), Q)
    kin = robot.kinematics(Q)
    qd = np.linalg.pinv(kin.J_tip[:3]) @ kin.normal
    physics.step(DT, qd, Phase.HIT)
    landing = physics.ball.landing_time
    rest = np.zeros(6)
    while physics.ball.state is BallState.FLYING:
        instants = physics.step(DT, rest, Phase.DONE)
    assert instants[-1].t == landing
    assert instants[-1].ball_position[2] == pytest.approx(WORLD.ball_radius, abs=1e-12)
    np.testing.assert_array_equal(instants[-1].ball_velocity, np.zeros(3))
    assert physics.ball.state is BallState.RESTING
