"""The MuJoCo arm's joint controller (flyswatter.physics.mujoco.servo): its disturbance observer.

The executed world differs from the servo's model only where a perturbation
says so; the observer must find what differs and the servo must then track
the plan as if the model were right.
"""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10, WORLD
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.model.scenario import Scenario
from flyswatter.physics.mujoco.backend import MujocoPhysics
from flyswatter.physics.mujoco.servo import JointServo
from flyswatter.physics.perturbation import Perturbation
from flyswatter.simulation.registry import make_planner
from flyswatter.simulation.system import System
from flyswatter.trajectories.trajectory import Phase

FAR_FLY = Scenario((0.9, 0.4, 1.4), (2.0, -2.0, 0.0))  # out of the way of the moving arm
START = np.array([0.0, -1.2, 1.2, -1.5, -1.57, 0.0])  # [rad]: the arm clear of itself
SPIN = np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.6])  # [rad/s]: the base and the wrist


@pytest.fixture(scope="module")
def precise():
    return make_planner("precise")


def _spin(robot, perturbation: Perturbation, authority: float, periods: int = 250):
    """The arm driven at SPIN from rest for ``periods``: (servo, its position error then
    [rad]: the joints against the servo's reference)."""
    physics = MujocoPhysics(robot, perturbation=perturbation)
    physics.reset(FAR_FLY, START)
    servo = physics.servo
    servo.authority = authority
    dt = WORLD.control_period
    for _ in range(periods):
        physics.step(dt, SPIN, Phase.SETUP, np.zeros(6))
    return servo, physics.data.qpos[:6] - servo.reference


def test_the_observer_finds_the_friction_the_model_lacks(precise):
    """With the joints' friction 1.5 times the model's, the observer's estimate at a steady
    speed is the missing half of the friction torque, b_i qd_i / 2, to 2%."""
    servo, _ = _spin(precise.robot, Perturbation(damping=1.5), JointServo.authority)
    missing = 0.5 * np.asarray(UR10.joint_damping) * SPIN
    moving = SPIN != 0.0
    np.testing.assert_allclose(servo.disturbance[moving], missing[moving], rtol=0.02)
    assert np.all(np.abs(servo.disturbance) <= JointServo.authority * np.asarray(UR10.torque))


def test_the_observer_removes_most_of_the_tracking_error(precise):
    """The same spin, half a second on: the PD alone lags its reference by over 5 mrad,
    with the observer by under a hundredth of that."""
    for damping in (0.5, 1.5):
        world = Perturbation(damping=damping)
        _, observed = _spin(precise.robot, world, JointServo.authority)
        _, pd_only = _spin(precise.robot, world, 0.0)  # no authority: the PD alone
        assert np.abs(pd_only).max() > 5e-3
        assert np.abs(observed).max() < 0.01 * np.abs(pd_only).max()


def test_a_nominal_world_leaves_the_observer_idle(precise):
    """Where the world is the model, the estimate stays near zero and the servo on its
    reference."""
    servo, error = _spin(precise.robot, Perturbation(), JointServo.authority)
    assert np.all(np.abs(servo.disturbance) < 1e-3 * np.asarray(UR10.torque))
    assert np.abs(error).max() < 1e-4


def test_the_observer_keeps_the_hit_on_time_with_half_the_friction(precise):
    """A fly whose hit the PD alone makes 1.5 ms late (and misses the basket) with half
    the joints' friction: with the observer the touch is within 0.2 ms of the plan and
    the ball lands in the basket."""
    spec = random_scenarios(8, 1)[2]
    scenario = Scenario(spec.fly, spec.basket)
    planned = System(planner=precise, physics="mujoco").plan(scenario)
    world = System(planner=precise, physics="mujoco", perturbation=Perturbation(damping=0.5))
    results = {}
    for authority in (0.0, JointServo.authority):
        servo_authority = JointServo.authority
        try:
            JointServo.authority = authority
            results[authority] = world.run(scenario, planned, record=False)
        finally:
            JointServo.authority = servo_authority
    pd_only, observed = results[0.0], results[JointServo.authority]
    assert abs(pd_only.contact_time - pd_only.planned_contact_time) > 1e-3
    assert not pd_only.in_basket
    assert abs(observed.contact_time - observed.planned_contact_time) < 2e-4
    assert observed.in_basket and observed.impacts == 1
    assert observed.peak_torque_ratio <= 1.0
