"""The hit's braking acceleration as it was in numpy.

The reference of :meth:`flyswatter.planning.precise.motions.HitMotions.hit_acceleration`,
whose minimum-norm solve the compiled core (``TipAcceleration.hit_acceleration``) now
computes: Pinocchio's tip acceleration terms, the five hit tasks' adjusted Jacobian and
``numpy.linalg.pinv``.
"""

from __future__ import annotations

import numpy as np

from flyswatter.model.robot import SwatterRobot, adjusted_angular_velocity, adjusted_jacobian


def hit_acceleration(
    robot: SwatterRobot,
    q: np.ndarray,
    qd: np.ndarray,
    tip: np.ndarray,
    limits: np.ndarray,
    margin: float,
) -> np.ndarray:
    """The joint accelerations giving the tip the acceleration ``tip`` (3, world) with no
    tilt or roll acceleration (min-norm), scaled by margin / r when their largest ratio r
    to ``limits`` is above ``margin``."""
    R, J, bias_linear, bias_angular = robot.tip_acceleration_terms(q, qd)
    J5 = adjusted_jacobian(R, J)
    a5 = np.concatenate([tip - bias_linear, -adjusted_angular_velocity(R, bias_angular)])
    qdd = np.linalg.pinv(J5) @ a5
    ratio = float(np.max(np.abs(qdd) / limits))
    return qdd / ratio * margin if ratio > margin else qdd
