"""Closed-form kinematics of the UR10, over batches, in the compiled core.

Forward kinematics, the URDF link placements and point Jacobians, from the DH
table of :mod:`flyswatter.model.ur_dh`; the eight inverse kinematics branches
are in :mod:`flyswatter.model.ur_inverse`. The DH chain and the link frames run
in the compiled core (``DHChain``: the numbers of :mod:`~flyswatter.model.ur_dh`,
handed over once per DH table), one call per batch; the rest is numpy on its
frames.

Everything is expressed in the *world* frame, which is the URDF's
``base_link`` of example-robot-data's UR10 (z up). Joints are in URDF order:
shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3; angles in [rad],
lengths in [m]. Every function accepts any leading batch shape ``...``.
Homogeneous transforms are named ``T_a_b``: the placement of frame ``b``
expressed in frame ``a`` (maps ``b`` coordinates to ``a``).

This module deliberately does not use Pinocchio (its numbers are Universal
Robots' DH table); the tests use it as the reference.
"""

from __future__ import annotations

import functools
from typing import Final

import numpy as np
from numpy.typing import ArrayLike

from flyswatter.model.dynamics import _compiled_core
from flyswatter.model.ur_dh import (
    DH_ALPHA,
    LINK_DH_INDEX,
    LINK_NAMES,
    N_DH_FRAMES,
    N_JOINTS,
    T_DH6_TOOL0,
    T_DH_LINK,
    T_WORLD_DH0,
    UR10_DH,
    DHParameters,
    FloatArray,
)

_TWO_PI: Final = 2.0 * np.pi
# The twists are multiples of π/2, so their cosines and sines are exactly 0 or ±1;
# rounding removes the 6e-17 residue of cos(π/2).
_COS_ALPHA: Final = np.round(np.cos(DH_ALPHA))
_SIN_ALPHA: Final = np.round(np.sin(DH_ALPHA))


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Wrap angles to the interval (-π, π].

    Args:
        angle: Angles of any shape [rad].

    Returns:
        The angles shifted by multiples of 2π into (-π, π] [rad], same shape.
    """
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), _TWO_PI)


def _joint_array(q: ArrayLike) -> FloatArray:
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (N_JOINTS,):
        raise ValueError(f"q must have shape (..., {N_JOINTS}), got {q.shape}")
    return q


@functools.cache
def compiled_chain(params: DHParameters = UR10_DH):
    """The compiled core's ``DHChain`` of ``params``: built once per DH table.

    It holds the DH lengths, the twists' exact cosines and sines, DH frame 0 in
    the world and every link frame's offset from its DH frame
    (:mod:`~flyswatter.model.ur_dh`).
    """
    return _compiled_core().DHChain(
        a=params.a,
        d=params.d,
        cos_alpha=_COS_ALPHA,
        sin_alpha=_SIN_ALPHA,
        world_dh0=T_WORLD_DH0,
        dh_link=T_DH_LINK,
        link_dh_index=np.array(LINK_DH_INDEX, dtype=np.int64),
    )


def _rows(array: FloatArray, tail: tuple[int, ...]) -> FloatArray:
    """``array`` (..., *tail) as one contiguous batch (N, *tail), for the compiled core."""
    return np.ascontiguousarray(array.reshape(-1, *tail), dtype=float)


def link_dict(placements: FloatArray) -> dict[str, FloatArray]:
    """``{name: T_world_name}`` of link placements (..., 7, 4, 4) in :data:`LINK_NAMES` order."""
    return {name: placements[..., k, :, :] for k, name in enumerate(LINK_NAMES)}


def dh_frames(q: ArrayLike, params: DHParameters = UR10_DH) -> FloatArray:
    """World placements of the DH frames 0..6.

    Args:
        q: Joint angles, shape (..., 6) [rad], URDF order.
        params: DH lengths of the arm [m].

    Returns:
        ``T_world_i`` for ``i = 0..6``, shape (..., 7, 4, 4): DH frame ``i`` in
        the world (``base_link``) frame, translations in [m]. Frame 0 is the UR
        base frame (``base_link`` turned by π about z), frame 6 the flange
        (= URDF ``tool0``).
    """
    q = _joint_array(q)
    frames = compiled_chain(params).frames(_rows(q, (N_JOINTS,)))
    return np.asarray(frames).reshape(*q.shape[:-1], N_DH_FRAMES, 4, 4)


def forward_kinematics(q: ArrayLike, params: DHParameters = UR10_DH) -> FloatArray:
    """World placement of the URDF frame ``tool0``.

    Args:
        q: Joint angles, shape (..., 6) [rad], URDF order.
        params: DH lengths of the arm [m].

    Returns:
        ``T_world_tool0``, shape (..., 4, 4), translation in [m], world =
        ``base_link``.
    """
    return dh_frames(q, params)[..., N_JOINTS, :, :] @ T_DH6_TOOL0


def link_placements(
    q: ArrayLike | None = None, frames: ArrayLike | None = None
) -> dict[str, FloatArray]:
    """World placements of the UR10's URDF link frames (see :data:`LINK_NAMES`).

    Each is a DH frame times a constant offset (``T_DH_LINK``); they equal
    Pinocchio's ``oMf`` of the frames with these names (to the 5e-12 rounding of
    π/2 in the URDF).

    Args:
        q: Joint angles, shape (..., 6) [rad], URDF order.
        frames: ``dh_frames(q)`` instead of q, if already computed.

    Returns:
        ``{name: T_world_name}`` for ``shoulder_link``, ``upper_arm_link``,
        ``forearm_link``, ``wrist_1_link``, ``wrist_2_link``, ``wrist_3_link`` and
        ``tool0``, each of shape (..., 4, 4), translations in [m].
    """
    chain = compiled_chain(UR10_DH)
    if frames is None:
        if q is None:
            raise ValueError("link_placements needs q or frames")
        q = _joint_array(q)
        shape = q.shape[:-1]
        placements = chain.links(_rows(q, (N_JOINTS,)))
    else:
        frames = np.asarray(frames, dtype=float)
        if frames.shape[-3:] != (N_DH_FRAMES, 4, 4):
            raise ValueError(
                f"frames must have shape (..., {N_DH_FRAMES}, 4, 4), got {frames.shape}"
            )
        shape = frames.shape[:-3]
        placements = chain.links_of_frames(_rows(frames, (N_DH_FRAMES, 4, 4)))
    return link_dict(np.asarray(placements).reshape(*shape, len(LINK_NAMES), 4, 4))


def point_velocities(
    q: ArrayLike, qd: ArrayLike, p_tool0: ArrayLike, params: DHParameters = UR10_DH
) -> FloatArray:
    """``J(q) @ qd`` of :func:`point_jacobian`, without forming J: one compiled call.

    Args:
        q: Joint angles, shape (..., 6) [rad], URDF order.
        qd: Joint speeds, the shape of q [rad/s].
        p_tool0: The point's coordinates in the ``tool0`` frame, shape (3,) [m].
        params: DH lengths of the arm [m].

    Returns:
        ``[v; ω]``, shape (..., 6): the point's linear velocity [m/s] and the tool's
        angular velocity [rad/s], in world (``base_link``) axes.
    """
    q = _joint_array(q)
    qd = np.broadcast_to(np.asarray(qd, dtype=float), q.shape)
    point = np.ascontiguousarray(np.asarray(p_tool0, dtype=float).reshape(3))
    twists = compiled_chain(params).point_velocities(
        _rows(q, (N_JOINTS,)), _rows(qd, (N_JOINTS,)), point
    )
    return np.asarray(twists).reshape(*q.shape[:-1], 6)


def point_jacobian(q: ArrayLike, p_tool0: ArrayLike, params: DHParameters = UR10_DH) -> FloatArray:
    """Geometric Jacobian of a point fixed in the ``tool0`` frame.

    Args:
        q: Joint angles, shape (..., 6) [rad], URDF order.
        p_tool0: The point's coordinates in the ``tool0`` frame, shape (3,) or
            broadcastable to (..., 3) [m].
        params: DH lengths of the arm [m].

    Returns:
        ``J``, shape (..., 6, 6), with ``[v; ω] = J @ dq``: rows 0-2 the linear
        velocity of the point [m/rad], rows 3-5 the angular velocity of the tool
        [rad/rad], both in world (``base_link``) axes; columns are the joints.
        This is Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobian of a frame
        placed at that point.
    """
    frames = dh_frames(q, params)
    T_world_tool0 = frames[..., N_JOINTS, :, :] @ T_DH6_TOOL0
    p_tool0 = np.asarray(p_tool0, dtype=float)
    point = np.einsum("...ij,...j->...i", T_world_tool0[..., :3, :3], p_tool0)
    point = point + T_world_tool0[..., :3, 3]
    # Joint i turns about the z axis of DH frame i-1, through its origin.
    axes = frames[..., :N_JOINTS, :3, 2]  # (..., 6, 3)
    origins = frames[..., :N_JOINTS, :3, 3]  # (..., 6, 3)
    linear = np.cross(axes, point[..., None, :] - origins)  # (..., 6, 3)
    return np.concatenate([linear, axes], axis=-1).swapaxes(-1, -2)
