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

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from scipy.linalg import lapack

from flyswatter.model import geometry
from flyswatter.model.robot import TipKinematics, adjusted_angular_velocity, adjusted_jacobian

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
    U, s, Vt = _svd(J)
    return (Vt.T * _targeted_removal(s, gamma)) @ U.T


def _svd(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The thin SVD (U, s, V^T) of a small matrix: LAPACK's dgesvd, called directly.

    ``np.linalg.svd`` wraps the same routine in checks that cost more than the
    decomposition of a 6 x 6 matrix.
    """
    U, s, Vt, info = lapack.dgesvd(J, full_matrices=0)
    if info != 0:  # LAPACK did not converge: numpy's own error
        raise np.linalg.LinAlgError(f"SVD did not converge (dgesvd info {info})")
    return U, s, Vt


def _targeted_removal(s: np.ndarray, gamma: float) -> np.ndarray:
    """s#: 1/s_i above gamma, s_i / gamma^2 below."""
    if s[-1] >= gamma:  # LAPACK sorts them, largest first: none below gamma
        return 1.0 / s
    return np.where(s >= gamma, 1.0 / np.maximum(s, gamma), s / gamma**2)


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
    "Robotics", eq. 3.84). In scalars: the control loop takes it every period,
    and a NumPy call costs more than its nine products; the cross products
    and their sum are NumPy's own operations in its order, to the bit.
    """
    return np.array(_orientation_error(R_current.tolist(), R_desired.tolist()))


def _orientation_error(a: list[list[float]], b: list[list[float]]) -> list[float]:
    """:func:`orientation_error` of two rotations as nested lists (rows)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = b
    # column i of each: r_i x d_i, summed over i in order
    x = (a10 * b20 - a20 * b10) + (a11 * b21 - a21 * b11) + (a12 * b22 - a22 * b12)
    y = (a20 * b00 - a00 * b20) + (a21 * b01 - a01 * b21) + (a22 * b02 - a02 * b22)
    z = (a00 * b10 - a10 * b00) + (a01 * b11 - a11 * b01) + (a02 * b12 - a12 * b02)
    return [0.5 * x, 0.5 * y, 0.5 * z]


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

    The 3-vectors' arithmetic in scalars (NumPy's operations in its order).
    """
    rotation = kin.rotation
    R = rotation.tolist()
    R_d = target.rotation.tolist()
    v_d, w_d = target.linear_velocity.tolist(), target.angular_velocity.tolist()
    p, p_d = kin.position.tolist(), target.position.tolist()
    linear = [v_d[i] + gain * (p_d[i] - p[i]) for i in range(3)]
    if tasks is TaskSet.FULL:
        e_o = _orientation_error(R, R_d)
        return kin.J_tip, np.array(linear + [w_d[i] + gain * e_o[i] for i in range(3)])
    (n0, _, _), (n1, _, _), (n2, _, _) = R
    (d0, _, _), (d1, _, _), (d2, _, _) = R_d
    e_n = (n1 * d2 - n2 * d1, n2 * d0 - n0 * d2, n0 * d1 - n1 * d0)  # normal_error
    w = np.array([w_d[i] + gain * e_n[i] for i in range(3)])
    x = np.empty(int(tasks))
    x[:3] = linear
    x[3:] = adjusted_angular_velocity(rotation, w)
    return adjusted_jacobian(rotation, kin.J_tip), x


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

    In scalars, as :func:`orientation_error` (the same operations as NumPy's).
    """
    position = kin.position
    t0, t1, t2 = position.tolist()
    e0, e1, e2 = kin.elbow_world.tolist()
    # the ground forces point up, (0, 0, f): their moments r x f are (r_y f, -r_x f, 0)
    f_elbow = gains.gain * math.exp(-e2 / gains.decay)
    f_tip_ground = gains.gain * math.exp(-t2 / gains.decay)
    distance = math.sqrt(t0**2 + t1**2 + t2**2)
    if gains.base_decay is None:
        magnitude = gains.gain * distance / max(distance, 1e-9) ** 2
    else:
        magnitude = gains.gain * math.exp(-(distance - gains.base_radius) / gains.base_decay)
    s0, s1, s2 = np.sign(position).tolist()
    f0, f1, f2 = magnitude * s0, magnitude * s1, magnitude * s2 + f_tip_ground  # on the tip
    force = np.array([f0, f1, f2 + f_elbow])
    moment = np.array(
        [t1 * f2 - t2 * f1 + e1 * f_elbow, t2 * f0 - t0 * f2 - e0 * f_elbow, t0 * f1 - t1 * f0]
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
    J = kin.J_origin
    torques = np.zeros(J.shape[1])
    shoulder = J[:, :N_SHOULDER_JOINTS]
    torques[:N_SHOULDER_JOINTS] = force @ shoulder[:3] + moment @ shoulder[3:]
    return torques


def task_priority_step(
    J_task: np.ndarray, x_task: np.ndarray, qd_secondary: np.ndarray, gamma: float
) -> np.ndarray:
    """qd = J^# x + (I - J^# J) qd_secondary [rad/s].

    From one SVD J = U S V^T: J^# = V S# U^T and J^# J = V (S# S) V^T, so
    qd = V (S# U^T x) + qd_secondary - V (S# S V^T qd_secondary), with no
    matrix inverse or projector formed.
    """
    U, s, Vt = _svd(J_task)
    s_inv = _targeted_removal(s, gamma)
    return qd_secondary + Vt.T @ (s_inv * (x_task @ U) - s_inv * s * (Vt @ qd_secondary))
