"""The arm's joint controller in MuJoCo: computed torque with PD feedback, once a period."""

from __future__ import annotations

import numpy as np

from flyswatter.model.robot import SwatterRobot


class JointServo:
    """The arm's joint controller: computed torque and PD, once per control period.

    Over the period [t, t + dt] the reference moves at the commanded velocity
    u from its position r (so its average velocity is the command, as in the
    kinematic backend), with the plan's acceleration a fed forward:

        qdd* = a + kp (r + u dt/2 - q_m) + kd (u - qd_m)
        tau  = ID(q_m, qd_m, qdd*)

    where (q_m, qd_m) is the measured state predicted to the period's middle
    and ID the inverse dynamics of the arm, the swatter, the rotor inertia and
    the joint friction (:meth:`SwatterRobot.inverse_dynamics`). Then r
    advances by u dt. Seed mode has no acceleration to feed forward: its
    commands go through the same loop as a velocity-tracking servo.

    Attributes:
        kp, kd: the PD gains [1/s^2, 1/s] (critically damped at 20 rad/s).
    """

    kp = 400.0
    kd = 40.0

    def __init__(self, robot: SwatterRobot, q: np.ndarray) -> None:
        self.robot = robot
        self.reference = np.array(q, dtype=float)

    def torque(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        command: np.ndarray,
        acceleration: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """The motor torques [N m] for the next period (not yet clipped)."""
        q_mid = q + qd * (dt / 2)
        qd_mid = qd + acceleration * (dt / 2)
        target = acceleration + self.kp * (self.reference + command * (dt / 2) - q_mid)
        target += self.kd * (command - qd_mid)
        self.reference = self.reference + command * dt
        return self.robot.inverse_dynamics(q_mid, qd_mid, target)
