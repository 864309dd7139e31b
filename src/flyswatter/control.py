"""Task-priority differential inverse kinematics (the report's controller).

One control step maps a desired tip motion to joint velocities:

    qd = J^# x_task + (I - J^# J) qd_secondary

* ``x_task`` stacks the desired tip velocity and the pose error scaled by the
  task gain lambda (6 rows in setup and return; 5 in the hit, where the
  rotation about the plate normal is left free -- :func:`task_rows`).
* ``J^#`` is the SVD inverse with the report's *targeted removal* of small
  singular values (:func:`robust_inverse`): 1/s_i above gamma, s_i/gamma^2 below,
  so the joint speed stays bounded through a singularity.
* ``qd_secondary`` is the ground/base repulsion (:func:`repulsion_velocity`),
  projected into the null space of the primary task.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from flyswatter import geometry
from flyswatter.robot import TipKinematics, adjusted_angular_velocity, adjusted_jacobian

N_SHOULDER_JOINTS = 3  # base, shoulder, elbow: the joints that lift the arm (report)


class TaskSet(IntEnum):
    """Which tip tasks are controlled."""

    FULL = 6  # tip linear and angular velocity (setup, return)
    HIT = 5  # tip linear velocity and the plate's tilt and roll (hit)


def robust_inverse(J: np.ndarray, gamma: float) -> np.ndarray:
    """The report's singularity-robust inverse ("targeted removal").

    With J = U diag(s) V^T, returns V diag(s#) U^T where s#_i = 1/s_i if
    s_i >= gamma, else s_i / gamma^2 (continuous at s_i = gamma, zero at s_i = 0).

    Args:
        J: (m, n) Jacobian.
        gamma: singular-value threshold (the report: 0.23).

    Returns:
        (n, m) inverse.
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    s_inv = np.where(s >= gamma, 1.0 / np.maximum(s, gamma), s / gamma**2)
    return (Vt.T * s_inv) @ U.T


def nullspace_projector(J: np.ndarray, J_inv: np.ndarray) -> np.ndarray:
    """N = I - J^# J: joint velocities that J maps to (almost) zero task velocity.

    With the exact pseudo-inverse, J N = 0. With the targeted removal, J N
    keeps the directions whose singular value s < gamma, scaled by
    s (1 - s^2/gamma^2): the price of robustness.
    """
    return np.eye(J.shape[1]) - J_inv @ J


def orientation_error(R_current: np.ndarray, R_desired: np.ndarray) -> np.ndarray:
    """e_o = (r x r_d summed over the three axes) / 2 [rad, world].

    Small-angle rotation that takes R_current to R_desired (Siciliano et al.,
    "Robotics", eq. 3.84).
    """
    return 0.5 * geometry.cross(R_current.T, R_desired.T).sum(axis=0)


def normal_error(normal_current: np.ndarray, normal_desired: np.ndarray) -> np.ndarray:
    """n_error = n_r x n_goal [rad, world]: the report's plate-normal error."""
    return geometry.cross(normal_current, normal_desired)


@dataclass(frozen=True)
class TipTarget:
    """A desired tip state.

    Attributes:
        position: desired tip position [m, world].
        rotation: desired R_world_tip.
        linear_velocity: desired tip velocity [m/s, world].
        angular_velocity: desired tip angular velocity [rad/s, world].
    """

    position: np.ndarray
    rotation: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray


def task_rows(
    tasks: TaskSet, kin: TipKinematics, target: TipTarget, gain: float
) -> tuple[np.ndarray, np.ndarray]:
    """(J_task, x_task): the primary task's Jacobian and desired task velocity.

    FULL: J = J_tip (6 rows), x = [v_d + k e_p; w_d + k e_o].
    HIT: J = adjusted Jacobian (5 rows), x = [v_d + k e_p; tilt/roll rows of
    R^T (w_d + k n_error)], so the pan about the normal stays free.
    """
    e_p = target.position - kin.position
    if tasks is TaskSet.FULL:
        e_o = orientation_error(kin.rotation, target.rotation)
        x = np.concatenate(
            [target.linear_velocity + gain * e_p, target.angular_velocity + gain * e_o]
        )
        return kin.J_tip, x
    e_n = normal_error(kin.normal, target.rotation[:, 0])
    omega = adjusted_angular_velocity(kin.rotation, target.angular_velocity + gain * e_n)
    x = np.concatenate([target.linear_velocity + gain * e_p, omega])
    return adjusted_jacobian(kin.rotation, kin.J_tip), x


@dataclass(frozen=True)
class RepulsionGains:
    """Gains of the ground/base repulsion (the report's section "Repulsion").

    Attributes:
        gain: factor of every force (the report: 0.1).
        decay: [m] decay length of the exponential ground forces (0.02).
        base_radius: [m] radius of the base sphere.
        base_decay: [m] or None. None: the report's tip-base force
            0.1 / d (it never fades). A number: 0.1 exp(-(d - base_radius)/decay),
            the same exponential shape as the ground forces.
    """

    gain: float
    decay: float
    base_radius: float
    base_decay: float | None = None


def repulsion_forces(kin: TipKinematics, gains: RepulsionGains) -> tuple[np.ndarray, np.ndarray]:
    """(F_total [N-like], moment about the origin): the report's three forces.

    * elbow and tip pushed up by ``gain exp(-height / decay)``;
    * tip pushed away from the base along sign(tip - base), magnitude
      ``gain d / d^2`` (report) or the exponential of ``base_decay``.

    The report writes the tip-base direction as the *negated* signs of
    (tip - base), which would pull the tip into the base; its stated intent is
    to repel, and that is what is done here.
    """
    up = np.array([0.0, 0.0, 1.0])
    tip = kin.position
    f_elbow = gains.gain * np.exp(-kin.elbow_world[2] / gains.decay) * up
    f_tip_ground = gains.gain * np.exp(-tip[2] / gains.decay) * up
    distance = float(np.linalg.norm(tip))
    if gains.base_decay is None:
        magnitude = gains.gain * distance / max(distance, 1e-9) ** 2
    else:
        magnitude = gains.gain * np.exp(-(distance - gains.base_radius) / gains.base_decay)
    f_tip_base = magnitude * np.sign(tip)
    force = f_elbow + f_tip_ground + f_tip_base
    moment = geometry.cross(kin.elbow_world, f_elbow) + geometry.cross(
        tip, f_tip_ground + f_tip_base
    )
    return force, moment


def repulsion_velocity(kin: TipKinematics, gains: RepulsionGains) -> np.ndarray:
    """The secondary task: joint "torques" J_origin^T [F; M], used as velocities.

    J_origin is the WORLD-convention Jacobian (spatial velocity at the
    origin), so J_origin^T maps the wrench (F, moment about the origin) to the
    joint torques it produces, whatever points the forces act on. Only the
    first three joints are used (they lift the arm); the wrist gets zero.
    """
    force, moment = repulsion_forces(kin, gains)
    torques = kin.J_origin.T @ np.concatenate([force, moment])
    torques[N_SHOULDER_JOINTS:] = 0.0
    return torques


def task_priority_step(
    J_task: np.ndarray, x_task: np.ndarray, qd_secondary: np.ndarray, gamma: float
) -> np.ndarray:
    """qd = J^# x + (I - J^# J) qd_secondary [rad/s]."""
    J_inv = robust_inverse(J_task, gamma)
    return J_inv @ x_task + nullspace_projector(J_task, J_inv) @ qd_secondary
