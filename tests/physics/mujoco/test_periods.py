"""The MuJoCo backend's compiled servo, quiet periods and stretches against the Python.

The servo (``cpp/servo.cpp``) against the Python servo and drive it replaced
(``tests/reference/servo.py``) on random sequences of periods, bit for bit; the
compiled near test against the backend's own; and whole episodes with the quiet
periods and the plan's stretches in the compiled core against the same episodes
run period by period in Python with the reference servo, record and result bit
for bit.
"""

from __future__ import annotations

import collections
import copy

import mujoco
import numpy as np
import pytest
from scipy.linalg import cython_blas

from flyswatter.config import UR10
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.physics.ball import BallState
from flyswatter.physics.mujoco import backend
from flyswatter.physics.mujoco import periods as periods_module
from flyswatter.physics.mujoco.backend import MujocoPhysics
from flyswatter.physics.mujoco.periods import _BALL
from flyswatter.physics.mujoco.servo import JointServo
from flyswatter.physics.mujoco.stretch import MujocoStretch
from flyswatter.physics.perturbation import Perturbation
from flyswatter.simulation.registry import make_planner
from flyswatter.simulation.system import System
from flyswatter.trajectories.trajectory import Phase
from helpers.episodes import assert_same_episodes
from reference import servo as reference

PERIODS = 10_000  # random periods through the compiled servo and the reference


@pytest.fixture(scope="module")
def precise():
    return make_planner("precise")


class ReferenceServo(reference.JointServo):
    """The servo as it was in Python, with the backend's drive as it was."""

    def gains(self):
        return self.kp, self.kd, self.observer_time, self.authority

    def drive(self, q, qd, tau):
        return reference.drive(self, q, qd, tau)


@pytest.mark.parametrize("delay_periods", [0, 2])
def test_the_compiled_servo_is_the_python_one_bit_for_bit(precise, delay_periods):
    """Random states, commands, accelerations, periods and gains, period after period: the
    torques, the driven torques, their ratio (NaN with a NaN torque), the reference and the
    disturbance estimate equal to the last bit."""
    rng = np.random.default_rng(delay_periods)
    q0 = rng.uniform(-3.0, 3.0, 6)
    compiled = JointServo(precise.robot, q0, delay_periods)
    python = ReferenceServo(precise.robot, q0, delay_periods)
    limits = np.asarray(UR10.torque)
    for k in range(PERIODS // 2):
        if k % 500 == 0:  # now and then other gains, on both
            kp, kd, observer_time, authority = rng.uniform([0, 0, 1e-3, 0], [1e3, 1e2, 0.1, 1])
            for servo in (compiled, python):
                servo.kp, servo.kd, servo.observer_time = kp, kd, observer_time
                servo.authority = authority
        q, qd = rng.uniform(-3.0, 3.0, 6), rng.uniform(-3.0, 3.0, 6)
        command, acceleration = rng.uniform(-3.0, 3.0, 6), rng.uniform(-50.0, 50.0, 6)
        dt = rng.uniform(1e-3, 5e-3)
        tau = compiled.torque(q, qd, command, acceleration, dt)
        np.testing.assert_array_equal(tau, python.torque(q, qd, command, acceleration, dt))
        request = tau * rng.uniform(0.0, 3.0) if k % 97 else np.where(q > 0, np.nan, limits)
        applied, ratio = compiled.drive(q, qd, request)
        expected, expected_ratio = python.drive(q, qd, request)
        np.testing.assert_array_equal(applied, expected)
        np.testing.assert_equal(ratio, expected_ratio)
        np.testing.assert_array_equal(compiled.reference, python.reference)
        np.testing.assert_array_equal(compiled.disturbance, python.disturbance)


def test_the_compiled_near_test_is_the_backends(precise):
    """On random arm and ball states (the ball anywhere, or within a few plate sizes of the
    plate), the compiled near test says no exactly where the backend's does, for a period's
    slack and a medium step's; each of its three tests decides some of them."""
    rng = np.random.default_rng(3)
    physics = MujocoPhysics(precise.robot)
    start = np.array(precise.config.start_pose)
    physics.reset(random_scenarios(1, seed=0)[0].scenario(), start)
    core = physics.quiet_periods._core
    distances = []
    exact = backend.plate_ball_distance

    def measured(*args):
        distances.append(exact(*args))
        return distances[-1]

    quiet_at = {"bounds": 0, "distance": 0}
    try:
        backend.plate_ball_distance = measured
        for k in range(PERIODS):
            data = physics.data
            data.qpos[:6] = start + rng.uniform(-1.0, 1.0, 6)
            data.qvel[:6] = rng.uniform(-3.0, 3.0, 6) * rng.uniform(0.0, 1.0)
            mujoco.mj_forward(physics.model, data)
            around = data.geom_xpos[physics.plate_geom] if k % 2 else np.zeros(3)
            spread = rng.uniform(0.02, 0.5) if k % 2 else 1.5
            ball = around + rng.uniform(-spread, spread, 3)
            data.qpos[physics.ball_qpos : physics.ball_qpos + 3] = ball
            data.qvel[physics.ball_dof : physics.ball_dof + 3] = rng.uniform(-3.0, 3.0, 3)
            mujoco.mj_forward(physics.model, data)
            state = list(_BALL)[k % 3]
            physics.ball.state, physics.touching = state, k % 7 == 0
            dt = rng.uniform(1e-4, 4e-3)
            slack = backend.NEAR if k % 4 < 2 else backend.NEAR_MEDIUM  # a period's, a step's
            asked = len(distances)
            quiet = core.quiet(_BALL[state], physics.touching, dt, slack)
            assert quiet == (not physics._near(dt, slack))
            if quiet and state is not BallState.RESTING:
                quiet_at["distance" if len(distances) > asked else "bounds"] += 1
    finally:
        backend.plate_ball_distance = exact
    assert min(quiet_at.values()) > 0.02 * PERIODS
    assert len(distances) - quiet_at["distance"] > 0.02 * PERIODS  # and near by distance


WORLDS = [
    None,
    Perturbation(torque_delay=0.002, joint_noise=1e-4, seed=7),
    Perturbation(damping=0.5, armature=1.5, swatter_mass=1.2, torque_delay=0.004,
                 joint_noise=2e-4, seed=11),
]  # fmt: skip


def _compared(planner, scenario, world, monkeypatch, stops):
    """The episode run with the compiled periods, after asserting it is the Python one."""
    planned = System(planner=planner, physics="mujoco").plan(scenario)
    run = MujocoStretch.run

    def counted(self, recorder):
        periods, peak, stop = run(self, recorder)
        stops[stop] += periods > 0
        return periods, peak, stop

    with monkeypatch.context() as patch:
        patch.setattr(MujocoStretch, "run", counted)
        fast = System(planner=planner, physics="mujoco", perturbation=world).run(scenario, planned)
    with monkeypatch.context() as patch:
        patch.setattr(MujocoPhysics, "compiled", False)
        patch.setattr(backend, "JointServo", ReferenceServo)
        slow = System(planner=planner, physics="mujoco", perturbation=world)
        python = slow.run(scenario, planned)
    assert_same_episodes(fast, python)
    return fast


@pytest.mark.parametrize("world", WORLDS)
def test_episodes_with_the_compiled_periods_are_the_python_ones(precise, world, monkeypatch):
    """Whole episodes (nominal and perturbed, their encoder noise seeded): record and result
    the same, bit for bit, as every period run in Python with the servo as it was."""
    stops: collections.Counter = collections.Counter()
    for spec in random_scenarios(4, seed=1)[:2]:
        fast = _compared(precise, spec.scenario(), world, monkeypatch, stops)
        assert fast.hit and fast.record is not None
        assert np.any(fast.record.phase == int(Phase.DONE))
    assert stops["step"] > 0  # the stretches ran up to the touch, and handed it back


def test_more_episodes_with_the_compiled_periods_are_the_python_ones(precise, monkeypatch):
    """Six more random scenarios of precise mode and three of seed mode (no acceleration
    fed forward, the seed contact), each the same as in Python, bit for bit."""
    stops: collections.Counter = collections.Counter()
    seed = make_planner("seed")
    specs = random_scenarios(12, seed=5)
    for planner, chosen in ((precise, specs[:6]), (seed, specs[6:9])):
        for spec in chosen:
            _compared(planner, spec.scenario(), None, monkeypatch, stops)
    assert sum(stops.values()) > 0


def test_the_compiled_core_refuses_what_does_not_fit(precise):
    """Wrong shapes, states and objects are ValueErrors, not crashes."""
    physics = MujocoPhysics(precise.robot)
    physics.reset(random_scenarios(1, seed=0)[0].scenario(), np.array(precise.config.start_pose))
    servo, periods = physics.servo._core, physics.quiet_periods._core
    with pytest.raises(ValueError, match="6 values"):
        servo.torque(np.zeros(5), np.zeros(6), np.zeros(6), np.zeros(6), 0.002, 1, 1, 1, 1)
    with pytest.raises(ValueError, match="delay_periods"):
        type(servo)(precise.robot.dynamics._core, np.zeros(6), np.ones(6), -1)
    arguments = dict(
        t=0.0, periods=0, ball=0, touching=False, pending=False, peak=0.0, command=np.zeros(6),
        acceleration=np.zeros(6), dt=0.002, max_time=1.0, count=2, noise=np.zeros((0, 6)),
        kp=1.0, kd=1.0, observer_time=1.0, authority=0.1, until_rest=False,
    )  # fmt: skip
    wrongs = [
        ({"ball": 3}, "0, 1 or 2"),
        ({"noise": np.zeros((1, 6))}, "noise"),
        ({"dt": 0.0}, "dt > 0"),
        ({"command": np.zeros(7)}, "6 values"),
    ]
    for wrong, message in wrongs:
        with pytest.raises(ValueError, match=message):
            periods.run(**(arguments | wrong))
    other = mujoco.MjData(copy.copy(physics.model))
    numbers = dict(
        library=periods_module.library_path(), servo=servo, plate_geom=physics.plate_geom,
        ball_geom=physics.ball_geom, ball_qpos=physics.ball_qpos, ball_dof=physics.ball_dof,
        coarse_step=1e-3, plate_reach=1.0, plate_corner=0.1, half_extents=np.ones(3),
        ball_radius=0.03, near=0.002, fine_step=1e-5, medium_ticks=10, near_medium=2e-4,
        gravity=-9.81, rest_speed=1e-3, runaway=np.full(6, 10.0),
        ddot=cython_blas.__pyx_capi__["ddot"],
    )  # fmt: skip
    for model, data in ((physics.model._address, physics.data), (physics.model, other)):
        with pytest.raises(ValueError, match="MjModel and its MjData"):
            type(periods)(model=model, data=data, **numbers)
    with pytest.raises(ValueError, match="not loaded"):
        type(periods)(model=physics.model, data=physics.data, **(numbers | {"library": "x.so"}))
    with pytest.raises(ValueError, match="runaway must have 6 values"):
        type(periods)(model=physics.model, data=physics.data, **(numbers | {"runaway": np.ones(5)}))
