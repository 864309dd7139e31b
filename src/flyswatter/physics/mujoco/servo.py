"""The arm's joint controller in MuJoCo: computed torque, PD and a disturbance observer."""

from __future__ import annotations

import numpy as np

from flyswatter.config import UR10
from flyswatter.model.dynamics import _compiled_core, doubles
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

    The servo and its drive (the clipping to the motors' limits and the
    perturbation's torque delay) run in the compiled core (``cpp/servo.cpp``),
    in NumPy's operations and order and with the inverse dynamics of
    :attr:`SwatterRobot.dynamics`, which is Pinocchio's to the last bit: the
    torques are those of the servo in Python, bit for bit. The gains are read
    from this object at each call.

    Args:
        robot: the arm and swatter model (its compiled inverse dynamics).
        q: the joints at rest [rad], where the reference starts.
        delay_periods: the whole control periods a torque takes to reach the motors.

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
        self._core = _compiled_core().JointServo(
            robot.dynamics._core, doubles(q), doubles(UR10.torque), int(delay_periods)
        )

    @property
    def reference(self) -> np.ndarray:
        """Where the reference is at the next period's start [rad]."""
        return np.asarray(self._core.reference)

    @property
    def disturbance(self) -> np.ndarray:
        """The observer's estimate of the torque the model leaves out [N m]."""
        return np.asarray(self._core.disturbance)

    def gains(self) -> tuple[float, float, float, float]:
        """(kp, kd, observer_time, authority) as the compiled servo takes them."""
        return float(self.kp), float(self.kd), float(self.observer_time), float(self.authority)

    def torque(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        command: np.ndarray,
        acceleration: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """The motor torques [N m] for the next period (not yet clipped)."""
        return np.asarray(
            self._core.torque(
                doubles(q), doubles(qd), doubles(command), doubles(acceleration), float(dt),
                *self.gains(),
            )
        )  # fmt: skip

    def sent(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> None:
        """The torque [N m] sent to the motors for the period that starts at (q, qd)."""
        self._core.sent(doubles(q), doubles(qd), doubles(tau))

    def drive(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, float]:
        """The requested torque ``tau`` [N m] through the drive, for the period from (q, qd).

        Returns:
            (the torque that reaches the motors now [N m], max_i |tau_i| / limit_i:
            above 1, the motor saturates). ``tau`` is clipped to the motors' limits and
            sent (:meth:`sent`); with a delay, the motors get the torque sent that many
            periods ago (before the first arrives, the first).
        """
        applied, ratio = self._core.drive(doubles(q), doubles(qd), doubles(tau))
        return np.asarray(applied), float(ratio)
