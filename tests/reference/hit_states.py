"""The precise search's hit velocities as they were in numpy.

The reference of :func:`flyswatter.planning.precise.hit_states.hit_velocities`, whose
velocities, null directions, spin intervals and ratios the compiled core
(``DHChain.hit_velocities``) now computes: :func:`hit_velocities` here returns the same
:class:`~flyswatter.planning.precise.hit_states.HitCandidates`.
"""

from __future__ import annotations

import numpy as np

from flyswatter.model import ur_kinematics
from flyswatter.model.geometry import T_TOOL0_TIP
from flyswatter.model.robot import TILT_ROLL_AXES
from flyswatter.planning.precise.hit_states import (
    NULL_PROBE,
    RANK_TOLERANCE,
    HitCandidates,
    HitPoses,
)

# (i, j, s) of every breakpoint A_i + α B_i = s (A_j + α B_j) of the minimax
_BREAKPOINTS = tuple(
    np.array(column)
    for column in zip(
        *[
            (i, j, s)
            for i in range(6)
            for j in range(i, 6)
            for s in (1.0, -1.0)
            if (i, s) != (j, 1.0)
        ],
        strict=True,
    )
)


def minimax_null_velocity(
    a: np.ndarray, b: np.ndarray, limit: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A point on the line qd = a + α b inside the speed limits, if there is one.

    With A = a / limit and B = b / limit, the cheap choice is the α that
    minimises ||A + α B||_2 (closed form). Where that leaves some joint above
    its limit, α is refined to the exact minimiser of
    f(α) = max_i |A_i + α B_i|: f is convex and piecewise linear, so the
    minimiser is one of its breakpoints, all of which are tried. The ratio
    returned is then the least any velocity on the line needs.

    Args:
        a: (K, 6) a solution of the hit tasks [rad/s].
        b: (K, 6) the null-space direction [rad/s].
        limit: (6,) joint speed limits [rad/s].

    Returns:
        ``(qd, ratio)``: (K, 6) the joint velocities, (K,) max_i |qd_i| / limit_i.
    """
    A, B = a / limit, b / limit
    BB = np.einsum("ki,ki->k", B, B)
    alpha = -np.einsum("ki,ki->k", A, B) / np.maximum(BB, 1e-300)
    values = A + alpha[:, None] * B
    ratio = np.abs(values).max(axis=1)
    refine = np.nonzero(ratio > 1.0)[0]
    if len(refine):
        # f is convex and piecewise linear: its minimum is where two of the terms
        # ±(A_i + α B_i) cross (i = j included: a term at its zero). Try them all.
        Ar, Br = A[refine], B[refine]
        i, j, sign = _BREAKPOINTS
        denominator = Br[:, i] - sign * Br[:, j]
        safe = np.abs(denominator) > 1e-12
        candidates = np.where(
            safe,
            (sign * Ar[:, j] - Ar[:, i]) / np.where(safe, denominator, 1.0),
            alpha[refine, None],
        )
        values = np.abs(Ar[:, None, :] + candidates[:, :, None] * Br[:, None, :]).max(axis=2)
        alpha[refine] = candidates[np.arange(len(refine)), np.argmin(values, axis=1)]
    qd = a + alpha[:, None] * b
    return qd, np.abs(qd / limit).max(axis=1)


def hit_velocities(
    poses: HitPoses,
    tip_velocities_world: np.ndarray,
    speed_limit: np.ndarray,
    least_demanding: bool = False,
) -> HitCandidates:
    """The five hit tasks' joint velocities of each pose (see the module docstring).

    Args:
        poses: from :func:`hit_poses`.
        tip_velocities_world: (C, 3) the tip velocity at each contact [m/s].
        speed_limit: (6,) [rad/s].
        least_demanding: where no pose is feasible, find the least demanding
            velocity of each (:func:`minimax_null_velocity`), for a reason.
    """
    q, R = poses.q, poses.R_world_tip
    if len(q) == 0:
        return HitCandidates(
            np.zeros((0, 6)), np.zeros((0, 6)), np.zeros(0), np.zeros(0), np.zeros(0, int),
            np.zeros((0, 3, 3)), np.zeros(0, int), np.zeros((0, 6)), np.zeros((0, 2)),
        )  # fmt: skip
    J = ur_kinematics.point_jacobian(q, T_TOOL0_TIP[:3, 3])  # (K, 6, 6): the tip's
    angular_tip = np.einsum("kji,kjc->kic", R, J[:, 3:, :])  # R^T J_ang
    J5 = np.concatenate([J[:, :3, :], angular_tip[:, list(TILT_ROLL_AXES), :]], axis=1)
    # One solve gives a solution of the hit tasks and the null direction: with a row c
    # appended, [J5; c] a = [x; 0] and [J5; c] b = [0; 1].
    M = np.concatenate([J5, np.broadcast_to(NULL_PROBE, (len(q), 1, 6))], axis=1)
    rhs = np.zeros((len(q), 6, 2))
    rhs[:, :3, 0] = np.atleast_2d(tip_velocities_world)[poses.contact]
    rhs[:, 5, 1] = 1.0
    try:
        solution = np.linalg.solve(M, rhs)
        well_posed = np.all(np.isfinite(solution), axis=(1, 2))
    except np.linalg.LinAlgError:  # an exactly singular pose in the batch
        well_posed = np.abs(np.linalg.det(M)) > RANK_TOLERANCE
        M[~well_posed] = np.eye(6)
        solution = np.linalg.solve(M, rhs)
    a, b = solution[..., 0], solution[..., 1]
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    # The exact feasible spin interval decides feasibility; inside it, its middle.
    null_range = feasible_null_range(a, b, speed_limit)
    feasible = well_posed & (null_range[:, 0] <= null_range[:, 1])
    qd = a + np.where(feasible, null_range.mean(axis=1), 0.0)[:, None] * b
    ratio = np.where(feasible, np.abs(qd / speed_limit).max(axis=1), np.inf)
    if least_demanding and not np.any(feasible):
        rows = np.nonzero(well_posed)[0]
        qd[rows], ratio[rows] = minimax_null_velocity(a[rows], b[rows], speed_limit)
    null_range = null_range - np.where(feasible, null_range.mean(axis=1), 0.0)[:, None]
    return HitCandidates(q, qd, ratio, poses.pan, poses.branch, R, poses.contact, b, null_range)


def feasible_null_range(qd: np.ndarray, b: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """(K, 2): the α interval with |qd_i + α b_i| <= limit_i for every joint.

    Each joint allows an interval of α (all of R if b_i = 0 and qd_i is within
    its limit, none if it is not); the result is their intersection, empty
    (lo > hi) when the line misses the limit box.
    """
    A, B = qd / limit, b / limit
    moving = np.abs(B) > 1e-12
    safe_B = np.where(moving, B, 1.0)
    ends = np.stack([(-1.0 - A) / safe_B, (1.0 - A) / safe_B])  # (2, K, 6)
    lo = np.where(moving, ends.min(axis=0), np.where(np.abs(A) <= 1.0, -np.inf, np.inf))
    hi = np.where(moving, ends.max(axis=0), np.where(np.abs(A) <= 1.0, np.inf, -np.inf))
    return np.stack([lo.max(axis=1), hi.min(axis=1)], axis=1)
