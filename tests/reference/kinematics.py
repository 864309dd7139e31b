"""The UR10's closed-form DH chain and link placements as they were in numpy.

The reference of :func:`flyswatter.model.ur_kinematics.dh_frames` and
:func:`~flyswatter.model.ur_kinematics.link_placements`, which the compiled core
(``DHChain``) now computes.
"""

from __future__ import annotations

import numpy as np

from flyswatter.model.ur_dh import (
    DH_ALPHA,
    LINK_DH_INDEX,
    LINK_NAMES,
    N_DH_FRAMES,
    N_JOINTS,
    T_DH_LINK,
    T_WORLD_DH0,
    UR10_DH,
    DHParameters,
)

# The twists are multiples of π/2, so their cosines and sines are exactly 0 or ±1;
# rounding removes the 6e-17 residue of cos(π/2).
_COS_ALPHA = np.round(np.cos(DH_ALPHA))
_SIN_ALPHA = np.round(np.sin(DH_ALPHA))


def dh_frames(q: np.ndarray, params: DHParameters = UR10_DH) -> np.ndarray:
    """(..., 7, 4, 4) the world placements of the DH frames 0..6 of q (..., 6) [rad]."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (N_JOINTS,):
        raise ValueError(f"q must have shape (..., {N_JOINTS}), got {q.shape}")
    cos_q, sin_q = np.cos(q), np.sin(q)
    zero, one = np.zeros_like(q), np.ones_like(q)
    a, d = params.a, params.d
    # T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), all six at once: (..., 6, 4, 4),
    # built row by row in one stack (fewer array operations than element writes).
    A = np.stack(
        [
            cos_q, -sin_q * _COS_ALPHA, sin_q * _SIN_ALPHA, a * cos_q,
            sin_q, cos_q * _COS_ALPHA, -cos_q * _SIN_ALPHA, a * sin_q,
            zero, zero + _SIN_ALPHA, zero + _COS_ALPHA, zero + d,
            zero, zero, zero, one,
        ],
        axis=-1,
    ).reshape(*q.shape, 4, 4)  # fmt: skip

    frames = np.empty((*q.shape[:-1], N_DH_FRAMES, 4, 4))
    frames[..., 0, :, :] = T_WORLD_DH0
    for i in range(N_JOINTS):
        frames[..., i + 1, :, :] = frames[..., i, :, :] @ A[..., i, :, :]
    return frames


def link_placements(
    q: np.ndarray | None = None, frames: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """``{name: T_world_name}`` (..., 4, 4) of the URDF link frames, of q or its DH frames."""
    if frames is None:
        if q is None:
            raise ValueError("link_placements needs q or frames")
        frames = dh_frames(q, UR10_DH)
    placements = np.asarray(frames)[..., LINK_DH_INDEX, :, :] @ T_DH_LINK
    return {name: placements[..., k, :, :] for k, name in enumerate(LINK_NAMES)}
