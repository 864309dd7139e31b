"""Seed mode's hit state: the report's Newton-Raphson pose and 5-task velocity.

:func:`newton_raphson_hit_pose` and :func:`hit_joint_velocity` give the
:class:`~flyswatter.planning.base.HitState` of the report's planner; the
precise planner searches the closed-form IK branches instead
(:mod:`flyswatter.planning.precise.hit_states`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from flyswatter.model.control import normal_error, robust_inverse
from flyswatter.model.robot import SwatterRobot, adjusted_angular_velocity, adjusted_jacobian

TWO_PI = 2.0 * math.pi


class NewtonResult(NamedTuple):
    """The Newton-Raphson hit pose and its final residuals."""

    q: np.ndarray
    position_error: float  # [m]
    normal_error: float  # [rad]


def hit_pose_error(
    robot: SwatterRobot, q: np.ndarray, tip_goal: np.ndarray, normal_goal: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(e, J5): the 5-vector (p_goal - p, tilt/roll rows of R^T (n x n_goal)) and J_adj."""
    kin = robot.kinematics(q)
    e_p = tip_goal - kin.position
    e_n = adjusted_angular_velocity(kin.rotation, normal_error(kin.normal, normal_goal))
    return np.concatenate([e_p, e_n]), adjusted_jacobian(kin.rotation, kin.J_tip)


def newton_raphson_hit_pose(
    robot: SwatterRobot,
    tip_goal: np.ndarray,
    normal_goal: np.ndarray,
    q_initial: np.ndarray,
    iterations: int,
) -> NewtonResult:
    """The report's Newton-Raphson for the hit pose.

    ``iterations`` steps of q += pinv(J_adj) e, then every angle unwrapped
    with fmod(q, 2 pi) (the report's guard against many-times-wrapped angles).
    There is no convergence test: the report always runs all iterations, and
    an unreachable fly ends at the closest pose the iteration drifts to.
    """
    q = np.array(q_initial, dtype=float)
    for _ in range(iterations):
        e, J5 = hit_pose_error(robot, q, tip_goal, normal_goal)
        q = q + np.linalg.pinv(J5) @ e
    q = np.fmod(q, TWO_PI)
    e, _ = hit_pose_error(robot, q, tip_goal, normal_goal)
    return NewtonResult(q, float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:])))


def hit_joint_velocity(
    robot: SwatterRobot, q: np.ndarray, tip_velocity_world: np.ndarray, gamma: float
) -> np.ndarray:
    """qd with tip velocity ``tip_velocity_world`` and no tilt/roll rate [rad/s].

    The 5-task inverse J_adj^# [v; 0; 0] with the report's targeted removal.
    """
    kin = robot.kinematics(q)
    J5 = adjusted_jacobian(kin.rotation, kin.J_tip)
    return robust_inverse(J5, gamma) @ np.concatenate([tip_velocity_world, np.zeros(2)])
