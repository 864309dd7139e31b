"""The MuJoCo arm's joint controller as it was in Python, and its drive.

The reference of the compiled servo (:class:`flyswatter.physics.mujoco.servo.JointServo`,
``cpp/servo.cpp``): :class:`JointServo` is the servo as it was, and :func:`drive` the
backend's treatment of its torque each period (the ratio to the limits, the clipping,
the torque sent, the motors' delay) as ``MujocoPhysics.step`` did it.
"""

from __future__ import annotations

import collections

import numpy as np

from flyswatter.config import UR10
from flyswatter.model.robot import SwatterRobot


class JointServo:
    """The arm's joint controller: computed torque, PD and a disturbance observer.

    Over the period [t, t + dt] the reference moves at the commanded velocity
    u from its position r (so its average velocity is the command, as in the
    kinematic backend), with the plan's acceleration a fed forward:

        qdd* = a + kp (r + u dt/2 - q_m) + kd (u - qd_m)
        tau  = ID(q_m, qd_m, qdd*) + d

    where (q_m, qd_m) is the measured state predicted to the period's middle,
    ID the inverse dynamics of the arm, the swatter, the rotor inertia and
    the joint friction (:meth:`SwatterRobot.inverse_dynamics`), and d the
    observer's estimate of the torque the model leaves out. Then r advances
    by u dt. Seed mode has no acceleration to feed forward: its commands go
    through the same loop as a velocity-tracking servo.

    The observer compares each period's torque with the torque the model says
    the measured motion took: ID at the period's middle state with the
    measured change of velocity over the period. What differs is friction,
    rotor inertia or payload the model has wrong (or a torque that arrived
    late); d follows it through a first-order filter of time constant
    ``observer_time``, so that the PD corrects only what is left. Its authority
    is bounded: |d_i| at most ``authority`` of joint i's torque limit, so that
    a wrong estimate cannot take over. One torque a control period, held over
    it.

    Attributes:
        kp, kd: the PD gains [1/s^2, 1/s] (critically damped at 20 rad/s).
        observer_time: the disturbance observer's time constant [s].
        authority: the largest |d_i| as a share of joint i's torque limit.
    """

    kp = 400.0
    kd = 40.0
    observer_time = 0.005
    authority = 0.1

    def __init__(self, robot: SwatterRobot, q: np.ndarray, delay_periods: int = 0) -> None:
        self.robot = robot
        self.delay_periods = delay_periods
        self.late: collections.deque[np.ndarray] = collections.deque()  # torques on their way
        self.reference = np.array(q, dtype=float)
        self.disturbance = np.zeros(len(q))  # [N m]
        self._previous: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def torque(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        command: np.ndarray,
        acceleration: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """The motor torques [N m] for the next period (not yet clipped)."""
        self._observe(q, qd, dt)
        q_mid = q + qd * (dt / 2)
        qd_mid = qd + acceleration * (dt / 2)
        target = acceleration + self.kp * (self.reference + command * (dt / 2) - q_mid)
        target += self.kd * (command - qd_mid)
        self.reference = self.reference + command * dt
        return self.robot.inverse_dynamics(q_mid, qd_mid, target) + self.disturbance

    def sent(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> None:
        """The torque [N m] sent to the motors for the period that starts at (q, qd)."""
        self._previous = (np.array(q, float), np.array(qd, float), np.array(tau, float))

    def _observe(self, q: np.ndarray, qd: np.ndarray, dt: float) -> None:
        """Update the disturbance estimate from the last period's torque and motion."""
        if self._previous is None:
            return
        q0, qd0, tau = self._previous
        measured = (qd - qd0) / dt
        model = self.robot.inverse_dynamics(0.5 * (q0 + q), 0.5 * (qd0 + qd), measured)
        gain = dt / (self.observer_time + dt)
        self.disturbance = self.disturbance + gain * (tau - model - self.disturbance)
        bound = self.authority * np.asarray(UR10.torque, float)
        self.disturbance = np.clip(self.disturbance, -bound, bound)


def drive(servo: JointServo, q: np.ndarray, qd: np.ndarray, tau: np.ndarray):
    """(the torque reaching the motors now, max |tau_i| / limit_i), as the backend did it."""
    limits = UR10.torque
    ratio = float(np.max(np.abs(tau) / limits))
    applied = np.clip(tau, -np.asarray(limits), limits)
    servo.sent(q, qd, applied)
    if servo.delay_periods:  # the motors get the torque asked that many periods ago
        if not servo.late:  # before the first request arrives, it holds the first one
            servo.late.extend([applied] * servo.delay_periods)
        servo.late.append(applied)
        applied = servo.late.popleft()
    return applied, ratio
