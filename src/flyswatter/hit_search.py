"""The precise hit-state search: every IK branch and pan angle, within speed limits.

A hit is fixed by the contact: the plate's face touches the ball with its
normal (the tip's +x) along the launch direction n, so the tip sits at
``fly - (ball radius + half plate thickness) n`` and moves with the tip
velocity the impact model needs. The rotation about n (the *pan* angle ψ) is
free, and each pose has up to eight closed-form UR10 IK solutions
(:func:`flyswatter.ur_kinematics.inverse_kinematics`).

For each candidate configuration the hit joint velocity solves the report's
five hit tasks, ``J5 qd = [v_tip; 0; 0]`` (tip velocity, no tilt/roll rate),
whose solution set is a line ``qd = a + α b`` (b spans the 1-D null space of
J5: spinning the paddle about its normal). α is chosen to minimise the
largest joint speed relative to the UR10 limits (a 1-D minimax, solved
exactly at its breakpoints); candidates whose best ratio exceeds one are
infeasible.

Everything is vectorised over candidates: one planning call searches a few
hundred poses in about a millisecond.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from flyswatter import ur_kinematics
from flyswatter.robot import NORMAL_AXIS, TILT_ROLL_AXES

RANK_TOLERANCE = 1e-6  # smallest singular value of J5 kept as full rank
_PAIRS = np.array(list(combinations(range(6), 2)))  # joint pairs of the minimax breakpoints


@dataclass(frozen=True)
class HitCandidates:
    """Hit states for one contact, one row per (pan angle, IK branch) that exists.

    Attributes:
        q: (K, 6) joint positions [rad], unwrapped towards the reference.
        qd: (K, 6) joint velocities of the five hit tasks [rad/s].
        speed_ratio: (K,) max_i |qd_i| / limit_i.
        pan: (K,) pan angle about the normal [rad].
        branch: (K,) index into :data:`ur_kinematics.IK_BRANCHES`.
        R_world_tip: (K, 3, 3) the tip orientation at contact.
    """

    q: np.ndarray
    qd: np.ndarray
    speed_ratio: np.ndarray
    pan: np.ndarray
    branch: np.ndarray
    R_world_tip: np.ndarray

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def take(self, mask: np.ndarray) -> HitCandidates:
        """The candidates where ``mask`` holds."""
        return HitCandidates(
            self.q[mask],
            self.qd[mask],
            self.speed_ratio[mask],
            self.pan[mask],
            self.branch[mask],
            self.R_world_tip[mask],
        )


def tip_orientations(normal_world: np.ndarray, pans: np.ndarray) -> np.ndarray:
    """(P, 3, 3) rotations whose x axis is ``normal_world``, turned by each pan [rad]."""
    n = np.asarray(normal_world, float) / np.linalg.norm(normal_world)
    helper = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    c, s = np.cos(pans)[:, None], np.sin(pans)[:, None]
    y = c * e1 + s * e2
    z = np.cross(n, y)
    R = np.empty((len(pans), 3, 3))
    R[:, :, NORMAL_AXIS] = n
    R[:, :, 1] = y
    R[:, :, 2] = z
    return R


def unwrap_towards(q: np.ndarray, reference: np.ndarray, lower: np.ndarray, upper: np.ndarray):
    """q shifted by multiples of 2π to the value nearest ``reference`` within [lower, upper]."""
    two_pi = 2.0 * np.pi
    shifted = reference + ur_kinematics.wrap_angle(q - reference)
    shifted = np.where(shifted > upper, shifted - two_pi, shifted)
    shifted = np.where(shifted < lower, shifted + two_pi, shifted)
    return shifted


def minimax_null_velocity(
    a: np.ndarray, b: np.ndarray, limit: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """α minimising max_i |a_i + α b_i| / limit_i, for each row.

    The objective is convex and piecewise linear in α; its minimum lies where
    two of the terms ±(a_i + α b_i)/L_i are equal (a single term at its zero
    included, and α = 0 when b = 0), so
    evaluating every such breakpoint finds it exactly.

    Args:
        a, b: (K, 6) particular solution and null-space direction [rad/s].
        limit: (6,) joint speed limits [rad/s].

    Returns:
        ``(qd, ratio)``: (K, 6) the best joint velocities, (K,) their ratio.
    """
    A, B = a / limit, b / limit
    i, j = _PAIRS[:, 0], _PAIRS[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.where(np.abs(B) > 1e-12, -A / B, 0.0)  # one term alone at its zero
    candidates = [np.zeros((a.shape[0], 1)), roots]
    for sign in (1.0, -1.0):  # A_i + α B_i = ±(A_j + α B_j)
        denominator = B[:, i] - sign * B[:, j]
        with np.errstate(divide="ignore", invalid="ignore"):
            alpha = (sign * A[:, j] - A[:, i]) / denominator
        candidates.append(np.where(np.abs(denominator) > 1e-12, alpha, 0.0))
    alphas = np.concatenate(candidates, axis=1)  # (K, M)
    values = np.abs(A[:, None, :] + alphas[:, :, None] * B[:, None, :]).max(axis=2)
    best = np.argmin(values, axis=1)
    alpha = alphas[np.arange(len(best)), best]
    return a + alpha[:, None] * b, values[np.arange(len(best)), best]


def search_hit_states(
    tip_position_world: np.ndarray,
    normal_world: np.ndarray,
    tip_velocity_world: np.ndarray,
    q_reference: np.ndarray,
    speed_limit: np.ndarray,
    position_lower: np.ndarray,
    position_upper: np.ndarray,
    tip_offset: float,
    pans: np.ndarray,
) -> HitCandidates:
    """Every hit state of a contact, over pan angles and IK branches.

    Args:
        tip_position_world: the tip at contact [m].
        normal_world: the plate normal at contact (unit).
        tip_velocity_world: the tip velocity at contact [m/s].
        q_reference: joints to unwrap towards (the arm's start) [rad].
        speed_limit: (6,) [rad/s].
        position_lower, position_upper: (6,) joint limits [rad].
        tip_offset: the tip's distance from tool0 along tool0's z [m].
        pans: pan angles to try [rad].
    """
    R = tip_orientations(normal_world, pans)  # (P, 3, 3)
    T_world_tip = np.tile(np.eye(4), (len(pans), 1, 1))
    T_world_tip[:, :3, :3] = R
    T_world_tip[:, :3, 3] = tip_position_world
    T_tip_tool0 = np.eye(4)
    T_tip_tool0[2, 3] = -tip_offset
    q_all, valid = ur_kinematics.inverse_kinematics(T_world_tip @ T_tip_tool0)  # (P, 8, 6)
    pan_index, branch = np.nonzero(valid)
    q = unwrap_towards(q_all[pan_index, branch], q_reference, position_lower, position_upper)
    R = R[pan_index]
    empty = HitCandidates(
        np.zeros((0, 6)), np.zeros((0, 6)), np.zeros(0), np.zeros(0), np.zeros(0, int), R
    )
    if len(q) == 0:
        return empty
    J = ur_kinematics.point_jacobian(q, np.array([0.0, 0.0, tip_offset]))  # (K, 6, 6)
    angular_tip = np.einsum("kji,kjc->kic", R, J[:, 3:, :])  # R^T J_ang
    J5 = np.concatenate([J[:, :3, :], angular_tip[:, list(TILT_ROLL_AXES), :]], axis=1)
    task = np.concatenate([np.asarray(tip_velocity_world, float), np.zeros(2)])
    U, S, Vt = np.linalg.svd(J5)  # (K,5,5), (K,5), (K,6,6)
    full_rank = S[:, -1] > RANK_TOLERANCE
    coefficients = np.einsum("kij,i->kj", U, task) / np.where(full_rank[:, None], S, 1.0)
    a = np.einsum("kji,kj->ki", Vt[:, :5, :], coefficients)
    b = Vt[:, 5, :]
    qd, ratio = minimax_null_velocity(a, b, speed_limit)
    ratio = np.where(full_rank, ratio, np.inf)
    return HitCandidates(q, qd, ratio, pans[pan_index], branch, R)
