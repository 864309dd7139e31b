"""The control step's small-vector arithmetic as it was, in NumPy calls.

The reference of the scalar forms in :mod:`flyswatter.model.control`
(:func:`orientation_error`, :func:`task_rows`, :func:`repulsion_forces`) and
of :meth:`PreciseController.limit_velocity
<flyswatter.controllers.precise.PreciseController.limit_velocity>`: the same
operations in the same order, so the two agree to the last bit.
"""

from __future__ import annotations

import math

import numpy as np

from flyswatter.config import UR10
from flyswatter.model import geometry
from flyswatter.model.control import RepulsionGains, TaskSet, TipTarget, normal_error
from flyswatter.model.robot import TipKinematics, adjusted_angular_velocity, adjusted_jacobian

SPEED_LIMIT = UR10.speed  # [rad/s]


def orientation_error(R_current: np.ndarray, R_desired: np.ndarray) -> np.ndarray:
    """e_o = (r x r_d summed over the three axes) / 2 [rad, world]."""
    return 0.5 * geometry.cross(R_current.T, R_desired.T).sum(axis=0)


def task_rows(
    tasks: TaskSet, kin: TipKinematics, target: TipTarget, gain: float
) -> tuple[np.ndarray, np.ndarray]:
    """(J_task, x_task): the primary task's Jacobian and desired task velocity."""
    rotation = kin.rotation
    x = np.empty(int(tasks))
    x[:3] = target.linear_velocity + gain * (target.position - kin.position)
    if tasks is TaskSet.FULL:
        e_o = orientation_error(rotation, target.rotation)
        x[3:] = target.angular_velocity + gain * e_o
        return kin.J_tip, x
    e_n = normal_error(rotation[:, 0], target.rotation[:, 0])
    x[3:] = adjusted_angular_velocity(rotation, target.angular_velocity + gain * e_n)
    return adjusted_jacobian(rotation, kin.J_tip), x


def repulsion_forces(kin: TipKinematics, gains: RepulsionGains) -> tuple[np.ndarray, np.ndarray]:
    """(F_total [N-like], moment about the origin): the report's three forces."""
    tip = kin.position
    elbow = kin.elbow_world
    f_elbow = gains.gain * math.exp(-elbow[2] / gains.decay)
    f_tip_ground = gains.gain * math.exp(-tip[2] / gains.decay)
    distance = math.sqrt(tip[0] ** 2 + tip[1] ** 2 + tip[2] ** 2)
    if gains.base_decay is None:
        magnitude = gains.gain * distance / max(distance, 1e-9) ** 2
    else:
        magnitude = gains.gain * math.exp(-(distance - gains.base_radius) / gains.base_decay)
    f_tip_base = magnitude * np.sign(tip)
    f_tip = f_tip_base.copy()
    f_tip[2] += f_tip_ground
    force = f_tip.copy()
    force[2] += f_elbow
    moment = geometry.cross(tip, f_tip)
    moment[0] += elbow[1] * f_elbow
    moment[1] -= elbow[0] * f_elbow
    return force, moment


def limit_velocity(qd: np.ndarray) -> np.ndarray:
    """Scale the command down uniformly if any joint is above its UR10 limit."""
    ratio = float(np.max(np.abs(qd) / SPEED_LIMIT))
    if ratio <= 1.0:
        return qd
    return np.clip(qd / ratio, -SPEED_LIMIT, SPEED_LIMIT)
