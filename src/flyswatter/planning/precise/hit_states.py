"""The precise hit-state search: every IK branch and pan angle, within speed limits.

A hit is fixed by the contact: the plate's face touches the ball with its
normal (the tip's +x) along the launch direction n, so the tip sits at
``fly - (ball radius + half plate thickness) n`` and moves with the tip
velocity the impact model needs. The rotation about n (the *pan* angle ψ) is
free, and each pose has up to eight closed-form UR10 IK solutions
(:func:`flyswatter.model.ur_inverse.inverse_kinematics`).

For each candidate configuration the hit joint velocity solves the report's
five hit tasks, ``J5 qd = [v_tip; 0; 0]`` (tip velocity, no tilt/roll rate),
whose solution set is a line ``qd = a + α b`` (b spans the 1-D null space of
J5: spinning the paddle about its normal). The interval of α that keeps every
joint inside its UR10 speed limit is exact (:func:`feasible_null_range`);
candidates whose interval is empty are infeasible, and the planner picks α
inside it. When no candidate is feasible, the least demanding velocity on each
line says how far off the limits are (:func:`hit_velocities`).

The poses are vectorised over candidates; their velocities are solved in the
compiled core, one pose at a time.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from flyswatter.model import ur_inverse, ur_kinematics
from flyswatter.model.dynamics import doubles
from flyswatter.model.geometry import T_TIP_TOOL0, T_TOOL0_TIP
from flyswatter.model.robot import TILT_ROLL_AXES

RANK_TOLERANCE = 1e-9  # |det [J5; c]| below this: J5 is rank-deficient (a singular pose)
# Any fixed row not orthogonal to J5's null space completes J5 to an invertible matrix;
# a generic one (not aligned with a joint axis) almost never is.
NULL_PROBE = np.array([[0.31, -0.17, 0.43, 0.29, -0.53, 0.59]])


_TIP_TOOL0 = np.ascontiguousarray(T_TIP_TOOL0, float)  # as the compiled hit poses take it


@dataclass(frozen=True)
class HitCandidates:
    """Hit states for one contact, one row per (pan angle, IK branch) that exists.

    Attributes:
        q: (K, 6) joint positions [rad], unwrapped towards the reference.
        qd: (K, 6) joint velocities of the five hit tasks [rad/s].
        speed_ratio: (K,) max_i |qd_i| / limit_i.
        pan: (K,) pan angle about the normal [rad].
        branch: (K,) index into :data:`ur_inverse.IK_BRANCHES`.
        R_world_tip: (K, 3, 3) the tip orientation at contact.
        contact: (K,) index of the contact (launch) the candidate hits with.
        null_direction: (K, 6) unit joint velocity that changes none of the hit
            tasks (spinning the paddle about its normal) [rad/s].
        null_range: (K, 2) the interval of α for which ``qd + α null_direction``
            stays within the speed limits (empty, lo > hi, if none does).
    """

    q: np.ndarray
    qd: np.ndarray
    speed_ratio: np.ndarray
    pan: np.ndarray
    branch: np.ndarray
    R_world_tip: np.ndarray
    contact: np.ndarray
    null_direction: np.ndarray
    null_range: np.ndarray

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def take(self, mask: np.ndarray) -> HitCandidates:
        """The candidates where ``mask`` holds."""
        return _take_rows(self, mask)


def _take_rows(batch, rows):
    """The same dataclass of per-row arrays, with only ``rows`` (indices or mask)."""
    return type(batch)(*(getattr(batch, f.name)[rows] for f in fields(batch)))


def unwrap_towards(q: np.ndarray, reference: np.ndarray, lower: np.ndarray, upper: np.ndarray):
    """q shifted by multiples of 2π to the value nearest ``reference`` within [lower, upper]."""
    two_pi = 2.0 * np.pi
    shifted = reference + ur_kinematics.wrap_angle(q - reference)
    shifted = np.where(shifted > upper, shifted - two_pi, shifted)
    shifted = np.where(shifted < lower, shifted + two_pi, shifted)
    return shifted


@dataclass(frozen=True)
class HitPoses:
    """The IK stage of the search: every (contact, pan, branch) configuration.

    Attributes:
        q: (K, 6) joint positions [rad], unwrapped towards the reference.
        pan: (K,) pan angle [rad]; branch: (K,) IK branch index;
        R_world_tip: (K, 3, 3); contact: (K,) index of the contact.
    """

    q: np.ndarray
    pan: np.ndarray
    branch: np.ndarray
    R_world_tip: np.ndarray
    contact: np.ndarray

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def take(self, rows: np.ndarray) -> HitPoses:
        """The poses at ``rows`` (indices or mask)."""
        return _take_rows(self, rows)


def hit_poses(
    tip_positions_world: np.ndarray,
    normals_world: np.ndarray,
    q_reference: np.ndarray,
    position_lower: np.ndarray,
    position_upper: np.ndarray,
    pans: np.ndarray,
) -> HitPoses:
    """Every configuration that puts the tip on a contact with its normal along n.

    Each contact's tip orientations (x along the normal, turned about it by each pan),
    the eight IK branches of each (the valid ones, pose by pose and branch by branch) and
    their joints unwrapped towards ``q_reference`` (:func:`unwrap_towards`): one call
    into the compiled core (``UrInverse.hit_poses``; the NumPy form is
    ``tests/reference/ur_inverse.py``).

    Args:
        tip_positions_world: (C, 3) the tip at each contact [m].
        normals_world: (C, 3) the plate normal at each contact (unit).
        q_reference: joints to unwrap towards (the arm's start) [rad].
        position_lower: (6,) lower joint limits [rad].
        position_upper: (6,) upper joint limits [rad].
        pans: pan angles to try [rad].
    """
    q, pan, branch, rotation, contact = ur_inverse.solver().hit_poses(
        _TIP_TOOL0, doubles(np.atleast_2d(tip_positions_world)),
        doubles(np.atleast_2d(normals_world)), doubles(pans), doubles(q_reference),
        doubles(position_lower), doubles(position_upper),
    )  # fmt: skip
    return HitPoses(q, pan, branch, rotation, contact)


def hit_velocities(
    poses: HitPoses,
    tip_velocities_world: np.ndarray,
    speed_limit: np.ndarray,
    least_demanding: bool = False,
) -> HitCandidates:
    """The five hit tasks' joint velocities of each pose (see the module docstring).

    One solve per pose, in the compiled core (``DHChain.hit_velocities``): with the row
    :data:`NULL_PROBE` appended, ``[J5; c] a = [v_tip; 0; 0; 0]`` gives a solution of the
    hit tasks and ``[J5; c] b = [0; 0; 0; 0; 0; 1]`` the null direction (normalised). A
    pose whose ``[J5; c]`` is singular is not well posed (where one of a batch is exactly
    singular, those of ``|det| <= RANK_TOLERANCE`` are). The exact feasible spin interval
    of α (each joint's |qd_i + α b_i| <= limit_i, intersected) decides feasibility;
    inside it, its middle is taken. With ``least_demanding`` and no pose feasible, each
    well-posed pose gets the least demanding velocity on its line: the minimiser of
    max_i |qd_i| / limit_i, which is convex and piecewise linear in α, at the 2-norm's
    minimiser or, where that leaves a joint above its limit, at the best of the
    breakpoints, where two terms ±(A_i + α B_i) cross (i = j: a term at its zero).

    Args:
        poses: from :func:`hit_poses`.
        tip_velocities_world: (C, 3) the tip velocity at each contact [m/s].
        speed_limit: (6,) [rad/s].
        least_demanding: where no pose is feasible, find the least demanding
            velocity of each, for a reason.
    """
    q, R = poses.q, poses.R_world_tip
    if len(q) == 0:
        return HitCandidates(
            np.zeros((0, 6)), np.zeros((0, 6)), np.zeros(0), np.zeros(0), np.zeros(0, int),
            np.zeros((0, 3, 3)), np.zeros(0, int), np.zeros((0, 6)), np.zeros((0, 2)),
        )  # fmt: skip
    velocities = np.atleast_2d(np.asarray(tip_velocities_world, float))[poses.contact]
    qd, ratio, b, null_range, _ = ur_kinematics.compiled_chain().hit_velocities(
        np.ascontiguousarray(q, float), np.ascontiguousarray(R, float),
        np.ascontiguousarray(velocities), T_TOOL0_TIP[:3, 3].copy(),
        np.ascontiguousarray(speed_limit, float), NULL_PROBE[0].copy(), TILT_ROLL_AXES,
        RANK_TOLERANCE, least_demanding,
    )  # fmt: skip
    return HitCandidates(q, qd, ratio, poses.pan, poses.branch, R, poses.contact, b, null_range)
