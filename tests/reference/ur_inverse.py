"""The UR arm's inverse kinematics and the search's hit poses as they were in NumPy.

The reference of :func:`flyswatter.model.ur_inverse.inverse_kinematics` and
:func:`flyswatter.planning.precise.hit_states.hit_poses`, which the compiled core
(``UrInverse``, ``cpp/ur_inverse.cpp``) now computes pose by pose: the eight branches
vectorised over the poses, in the product's frames and branch order.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flyswatter.model.geometry import T_TIP_TOOL0
from flyswatter.model.robot import NORMAL_AXIS
from flyswatter.model.ur_dh import (
    N_JOINTS,
    T_DH6_TOOL0,
    T_WORLD_DH0,
    UR10_DH,
    DHParameters,
    FloatArray,
)
from flyswatter.model.ur_inverse import (
    ACOS_TOLERANCE,
    N_IK_SOLUTIONS,
    WRIST_SINGULARITY_TOLERANCE,
    _transform_array,
)
from flyswatter.model.ur_kinematics import wrap_angle
from flyswatter.planning.precise.hit_states import HitPoses, unwrap_towards

BoolArray = NDArray[np.bool_]

_HALF_PI: Final = 0.5 * np.pi

# Sign of the acos(d4 / |c_xy|) term of q1 per shoulder branch (left, right).
_SHOULDER_SIGN: Final = np.array([-1.0, 1.0])
# "up" = +1, "down" = -1 for the wrist and elbow labels.
_UP_DOWN_SIGN: Final = np.array([1.0, -1.0])
# The wrist centre c lies on the +x1 side of the arm plane's origin (c · x1 > 0, x1
# the DH frame 1 x axis) on the left shoulder branch and on the -x1 side on the right
# one, so the up/down geometry mirrors with the shoulder:
# * wrist: DH z4 = (z1 × z_tool) / sin(q5) and (z1 × z_tool) · z_world = z_tool · x1,
#   so "up" has sign(sin q5) = -_SHOULDER_SIGN;
# * elbow: with a2 * a3 > 0 the elbow is above the shoulder-wrist_1 line iff
#   sin(q3) * (wrist_1 · x1) < 0, so "up" has sign(sin q3) = +_SHOULDER_SIGN.
_WRIST_SIN_SIGN: Final = -_SHOULDER_SIGN[:, None] * _UP_DOWN_SIGN[None, :]  # [shoulder, wrist]
_ELBOW_SIN_SIGN: Final = _SHOULDER_SIGN[:, None] * _UP_DOWN_SIGN[None, :]  # [shoulder, elbow]


def inverse_kinematics(
    T_world_tool0: ArrayLike, params: DHParameters = UR10_DH
) -> tuple[FloatArray, BoolArray]:
    """``flyswatter.model.ur_inverse.inverse_kinematics`` in NumPy, vectorised over poses."""
    T = _transform_array(T_world_tool0)
    batch_shape = T.shape[:-2]
    # T_0_6 = T_0_world T_world_tool0 T_tool0_6, flattened to (n, 4, 4).
    T06 = T_WORLD_DH0.T @ T.reshape(-1, 4, 4) @ np.linalg.inv(T_DH6_TOOL0)
    x6, y6, z6 = T06[:, :3, 0], T06[:, :3, 1], T06[:, :3, 2]  # (n, 3) each
    p05 = T06[:, :3, 3] - params.d6 * z6  # wrist centre, DH frame 0 [m]

    # 1. Shoulder: c · z1 = d4 with z1 = (sin q1, -cos q1, 0).
    radius_sq = p05[:, 0] ** 2 + p05[:, 1] ** 2
    shoulder_valid = radius_sq * (1.0 + ACOS_TOLERANCE) ** 2 >= params.d4**2  # (n,)
    half_chord = np.sqrt(np.maximum(radius_sq - params.d4**2, 0.0))
    phi = np.arctan2(half_chord, params.d4)  # acos(d4 / |c_xy|)
    psi = np.arctan2(p05[:, 1], p05[:, 0])
    q1 = psi[:, None] + _HALF_PI + _SHOULDER_SIGN * phi[:, None]  # (n, 2)
    c1, s1 = np.cos(q1), np.sin(q1)

    def on_z1(v: FloatArray) -> FloatArray:  # v · z1, (n, 2)
        return s1 * v[:, 0, None] - c1 * v[:, 1, None]

    def on_x1(v: FloatArray) -> FloatArray:  # v · x1 with x1 = (cos q1, sin q1, 0)
        return c1 * v[:, 0, None] + s1 * v[:, 1, None]

    # 2. Wrist: z1 has tool-frame coordinates (s5 c6, -s5 s6, c5).
    x6_z1, y6_z1, z6_z1 = on_z1(x6), on_z1(y6), on_z1(z6)
    abs_s5 = np.hypot(x6_z1, y6_z1)  # (n, 2)
    sign5 = _WRIST_SIN_SIGN  # [shoulder, wrist], broadcasts to (n, 2, 2)
    s5 = sign5 * abs_s5[:, :, None]
    c5 = np.broadcast_to(z6_z1[:, :, None], s5.shape)
    q5 = np.arctan2(s5, c5)
    singular = abs_s5[:, :, None] < WRIST_SINGULARITY_TOLERANCE
    # At the singularity q6 is free, and with d5 != 0 it moves the wrist_1 joint
    # (c - d5 z4, z4 = -(s6 x6 + c6 y6) turning in the arm plane): choose it so that
    # the wrist_1 joint moves towards the middle of the elbow's reachable annulus.
    w_x = on_x1(p05)  # wrist centre in the arm plane, from the shoulder_lift axis (n, 2)
    w_y = np.broadcast_to(p05[:, 2, None] - params.d1, w_x.shape)
    w_norm = np.maximum(np.hypot(w_x, w_y), 1e-12)
    toward = np.where(w_norm > 0.5 * (abs(params.a2) + abs(params.a3)), 1.0, -1.0)
    z4_x, z4_y = toward * w_x / w_norm, toward * w_y / w_norm  # in-plane (x1, world z)
    z4 = z4_x[..., None] * np.stack([c1, s1, np.zeros_like(c1)], axis=-1)
    z4[..., 2] += z4_y  # (n, 2, 3) in DH frame 0
    q6_free = np.arctan2(-np.einsum("nsi,ni->ns", z4, x6), -np.einsum("nsi,ni->ns", z4, y6))[
        :, :, None
    ]
    q6_regular = np.arctan2(-sign5 * y6_z1[:, :, None], sign5 * x6_z1[:, :, None])
    q6 = np.where(singular, q6_free, q6_regular)
    c6, s6 = np.cos(q6), np.sin(q6)

    # 3. Arm plane (x1, y1 = world z). From the DH chain, in DH frame 0:
    #    z4 = -(s6 x6 + c6 y6) and x4 = c5 (c6 x6 - s6 y6) - s5 z6.
    x6_x1, y6_x1, z6_x1 = (on_x1(v)[:, :, None] for v in (x6, y6, z6))
    x6_y1, y6_y1, z6_y1 = (v[:, None, None, 2] for v in (x6, y6, z6))
    z4_x1 = -(s6 * x6_x1 + c6 * y6_x1)
    z4_y1 = -(s6 * x6_y1 + c6 * y6_y1)
    x4_x1 = c5 * (c6 * x6_x1 - s6 * y6_x1) - s5 * z6_x1
    x4_y1 = c5 * (c6 * x6_y1 - s6 * y6_y1) - s5 * z6_y1
    q234 = np.arctan2(x4_y1, x4_x1)  # (n, 2, 2)
    # Wrist_1 joint (DH frame 4 origin = c - d5 z4) relative to DH frame 1, in plane.
    reach_x = on_x1(p05)[:, :, None] - params.d5 * z4_x1
    reach_y = p05[:, None, None, 2] - params.d1 - params.d5 * z4_y1
    a2, a3 = params.a2, params.a3
    c3 = (reach_x**2 + reach_y**2 - a2**2 - a3**2) / (2.0 * a2 * a3)  # (n, 2, 2)
    elbow_valid = np.abs(c3) <= 1.0 + ACOS_TOLERANCE
    c3 = np.clip(c3, -1.0, 1.0)[..., None]  # (n, 2, 2, 1)
    s3 = _ELBOW_SIN_SIGN[None, :, None, :] * np.sqrt(1.0 - c3**2)  # (n, 2, 2, 2)
    q3 = np.arctan2(s3, c3)
    q2 = np.arctan2(reach_y, reach_x)[..., None] - np.arctan2(a3 * s3, a2 + a3 * c3)
    q4 = q234[..., None] - q2 - q3

    branch_shape = q3.shape  # (n, shoulder, wrist, elbow)
    q = np.stack(
        [
            np.broadcast_to(q1[:, :, None, None], branch_shape),
            q2,
            q3,
            q4,
            np.broadcast_to(q5[..., None], branch_shape),
            np.broadcast_to(q6[..., None], branch_shape),
        ],
        axis=-1,
    )
    valid = shoulder_valid[:, None, None, None] & elbow_valid[..., None]
    valid = np.broadcast_to(valid, branch_shape)
    q = np.where(valid[..., None], wrap_angle(q), np.nan)
    return (
        q.reshape(*batch_shape, N_IK_SOLUTIONS, N_JOINTS),
        valid.reshape(*batch_shape, N_IK_SOLUTIONS),
    )


def tip_orientations(normal_world: np.ndarray, pans: np.ndarray) -> np.ndarray:
    """Rotations whose x axis is the normal, turned about it by each pan [rad].

    Args:
        normal_world: (3,) or (C, 3) unit normals.
        pans: (P,) pan angles.

    Returns:
        (P, 3, 3) for one normal, (C * P, 3, 3) for C normals (normal-major).
    """
    n = np.atleast_2d(np.asarray(normal_world, float))
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    helper = np.where(
        np.abs(n[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]])
    )
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(n, e1)
    c, s = np.cos(pans)[None, :, None], np.sin(pans)[None, :, None]
    y = c * e1[:, None, :] + s * e2[:, None, :]  # (C, P, 3)
    z = np.cross(n[:, None, :], y)
    R = np.empty((n.shape[0], len(pans), 3, 3))
    R[..., NORMAL_AXIS] = n[:, None, :]
    R[..., 1] = y
    R[..., 2] = z
    return R.reshape(-1, 3, 3)


def tip_poses(
    tip_positions_world: np.ndarray, normals_world: np.ndarray, pans: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every (contact, pan) pose: (T_world_tip (C*P, 4, 4), contact index, pan)."""
    rotations = tip_orientations(normals_world, pans)
    contact = np.repeat(np.arange(len(normals_world)), len(pans))
    T = np.tile(np.eye(4), (len(rotations), 1, 1))
    T[:, :3, :3] = rotations
    T[:, :3, 3] = tip_positions_world[contact]
    return T, contact, np.tile(pans, len(normals_world))


def hit_poses(
    tip_positions_world: np.ndarray,
    normals_world: np.ndarray,
    q_reference: np.ndarray,
    position_lower: np.ndarray,
    position_upper: np.ndarray,
    pans: np.ndarray,
) -> HitPoses:
    """:func:`flyswatter.planning.precise.hit_states.hit_poses` in NumPy."""
    T_world_tip, contact, pan = tip_poses(
        np.atleast_2d(tip_positions_world), np.atleast_2d(normals_world), pans
    )
    q_all, valid = inverse_kinematics(T_world_tip @ T_TIP_TOOL0)  # (CP, 8, 6)
    pose, branch = np.nonzero(valid)
    q = unwrap_towards(q_all[pose, branch], q_reference, position_lower, position_upper)
    return HitPoses(q, pan[pose], branch, T_world_tip[pose, :3, :3], contact[pose])
