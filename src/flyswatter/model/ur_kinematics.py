"""Closed-form kinematics of the UR10, in pure, vectorised numpy.

Everything here is expressed in the *world* frame, which is the URDF's
``base_link`` of example-robot-data's UR10 (z up). Universal Robots publish
their Denavit-Hartenberg (DH) parameters for the URDF frame ``base``, which is
``base_link`` turned by π about z; that frame is DH frame 0 here:
``T_world_0 = Rz(π)``.

The DH convention is the standard (distal) one, ``T_{i-1,i} = Rz(q_i) Tz(d_i)
Tx(a_i) Rx(alpha_i)``: DH frame ``i`` is rigidly attached to the body moved by
joint ``i`` and joint ``i`` turns about the z axis of DH frame ``i - 1``. The
URDF joint angles equal the DH angles (no offsets, no sign flips), and the URDF
frame ``tool0`` coincides with DH frame 6 (``T_DH6_TOOL0`` is the identity);
both facts are checked against Pinocchio in ``tests/test_ur_kinematics.py``.

Joints are in URDF order: shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2,
wrist_3; angles in [rad], lengths in [m]. Every function accepts any leading
batch shape ``...``. Homogeneous transforms are named ``T_a_b``: the placement
of frame ``b`` expressed in frame ``a`` (maps ``b`` coordinates to ``a``).

This module deliberately does not import Pinocchio; the tests use it as the
reference.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

N_JOINTS: Final = 6
N_DH_FRAMES: Final = N_JOINTS + 1  # DH frames 0 (base) .. 6 (flange)
N_IK_SOLUTIONS: Final = 8  # 2 shoulder x 2 wrist x 2 elbow branches
_HALF_PI: Final = 0.5 * np.pi
_TWO_PI: Final = 2.0 * np.pi


@dataclass(frozen=True)
class DHParameters:
    """The six non-zero lengths of a UR arm's DH table [m].

    The twists are the same for every UR model, see :data:`DH_ALPHA`; the
    remaining entries of the table (``a1``, ``d2``, ``d3``, ``a4``, ``a5``,
    ``a6``) are zero.

    Attributes:
        d1: Height of the shoulder_lift axis above DH frame 0 [m].
        a2: Upper arm length, shoulder_lift to elbow axis (negative on UR) [m].
        a3: Forearm length, elbow to wrist_1 axis (negative on UR) [m].
        d4: Offset along the parallel shoulder_lift/elbow/wrist_1 axes between
            the arm plane and the wrist_2 axis [m].
        d5: Offset along the wrist_2 axis from the wrist_1 axis to the wrist_3
            axis [m].
        d6: Offset along the wrist_3 axis from the wrist_2 axis to the flange
            (``tool0``) [m].
    """

    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float

    @property
    def a(self) -> FloatArray:
        """DH link lengths ``a_1 .. a_6`` [m], shape (6,)."""
        return np.array([0.0, self.a2, self.a3, 0.0, 0.0, 0.0])

    @property
    def d(self) -> FloatArray:
        """DH link offsets ``d_1 .. d_6`` [m], shape (6,)."""
        return np.array([self.d1, 0.0, 0.0, self.d4, self.d5, self.d6])


# Universal Robots, "DH parameters for calculations of kinematics and dynamics"
# (support article, UR10 / CB3 nominal values).
UR10_DH: Final = DHParameters(d1=0.1273, a2=-0.612, a3=-0.5723, d4=0.163941, d5=0.1157, d6=0.0922)

# DH twists alpha_1 .. alpha_6 [rad], common to all UR arms (same source).
DH_ALPHA: Final = np.array([_HALF_PI, 0.0, 0.0, _HALF_PI, -_HALF_PI, 0.0])
# The twists are multiples of π/2, so their cosines and sines are exactly 0 or ±1;
# rounding removes the 6e-17 residue of cos(π/2).
_COS_ALPHA: Final = np.round(np.cos(DH_ALPHA))
_SIN_ALPHA: Final = np.round(np.sin(DH_ALPHA))

# T_world_0: DH frame 0 (URDF frame `base`) in the world (`base_link`): Rz(π).
# The URDF joint `base_link-base_fixed_joint` has rpy = (0, 0, -π); Rz(-π) = Rz(π).
T_WORLD_DH0: Final = np.diag([-1.0, -1.0, 1.0, 1.0])

# --- URDF link frames as constant offsets from DH frames --------------------------
# Joint origins of example-robot-data's ur10_robot.urdf that the DH table folds
# into d4 (the rest equal DH entries: 0.1273 = d1, 0.612 = -a2, 0.5723 = -a3,
# 0.1157 = d5, 0.0922 = d6):
URDF_SHOULDER_OFFSET: Final = 0.220941  # shoulder_lift_joint origin, y [m]
URDF_ELBOW_OFFSET: Final = -0.1719  # elbow_joint origin, y [m]
URDF_WRIST_1_OFFSET: Final = 0.1149  # wrist_2_joint origin, y [m]
# d4 = URDF_SHOULDER_OFFSET + URDF_ELBOW_OFFSET + URDF_WRIST_1_OFFSET (= 0.163941).

# T_DHi_LINK = inv(T_world_DHi(q)) @ T_world_link(q) for the link moved by joint i.
# It is q-independent because both frames are fixed to the same body. Each one is
# derived by composing the URDF joint origins (rpy rotations of exactly ±π/2; the
# URDF writes them as 1.57079632679, i.e. to 5e-12) with the inverse DH chain.
# In every case the URDF joint axis (y, or z for the pan and wrist_2 joints) of the
# link is mapped onto the DH z axis of the previous DH frame, so the joint
# rotation commutes through and cancels.
#
# shoulder_link: T_world_link = Tz(d1) Rz(q1), T_world_DH1 = Rz(π) Rz(q1) Tz(d1) Rx(π/2)
#   => Rx(-π/2) Rz(-π).
T_DH1_SHOULDER_LINK: Final = np.array(
    [
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
# upper_arm_link = shoulder_link Ty(shoulder) Ry(π/2) Ry(q2); DH2 = DH1 Rz(q2) Tx(a2)
#   => Tx(-a2) T_DH1_SHOULDER_LINK Ty(shoulder) Ry(π/2).
T_DH2_UPPER_ARM_LINK: Final = np.array(
    [
        [0.0, 0.0, -1.0, -UR10_DH.a2],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, URDF_SHOULDER_OFFSET],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
# forearm_link = upper_arm_link Ty(elbow) Tz(-a2) Ry(q3); DH3 = DH2 Rz(q3) Tx(a3)
#   => Tx(-a3) T_DH2_UPPER_ARM_LINK Ty(elbow) Tz(-a2) Tz(a2) = same rotation, the
#   elbow offset added along DH z.
T_DH3_FOREARM_LINK: Final = np.array(
    [
        [0.0, 0.0, -1.0, -UR10_DH.a3],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, URDF_SHOULDER_OFFSET + URDF_ELBOW_OFFSET],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
# wrist_1_link = forearm_link Tz(-a3) Ry(π/2) Ry(q4); DH4 = DH3 Rz(q4) Tz(d4) Rx(π/2)
#   => axes aligned; the origin lies d4 - shoulder - elbow = wrist_1 offset before
#   DH4 along the shared axis (DH4's y).
T_DH4_WRIST_1_LINK: Final = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, -URDF_WRIST_1_OFFSET],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
# wrist_2_link = wrist_1_link Ty(wrist_1) Rz(q5); DH5 = DH4 Rz(q5) Tz(d5) Rx(-π/2)
#   => Rx(π/2) Tz(-d5), i.e. the link origin sits d5 back along the wrist_2 axis
#   (DH5's -y).
T_DH5_WRIST_2_LINK: Final = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, -1.0, UR10_DH.d5],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
# wrist_3_link = wrist_2_link Tz(d5) Ry(q6); DH6 = DH5 Rz(q6) Tz(d6)
#   => Tz(-d6) Rx(π/2).
T_DH6_WRIST_3_LINK: Final = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0],
        [0.0, 1.0, 0.0, -UR10_DH.d6],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
# tool0 = wrist_3_link Ty(d6) Rx(-π/2) = DH6 exactly: no offset.
T_DH6_TOOL0: Final = np.eye(4)

# URDF link frames returned by `link_placements`, with the DH frame each one is
# fixed to and the constant offset from that DH frame.
LINK_NAMES: Final = (
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
    "tool0",
)
_LINK_DH_INDEX: Final = (1, 2, 3, 4, 5, 6, 6)
T_DH_LINK: Final = np.stack(
    [
        T_DH1_SHOULDER_LINK,
        T_DH2_UPPER_ARM_LINK,
        T_DH3_FOREARM_LINK,
        T_DH4_WRIST_1_LINK,
        T_DH5_WRIST_2_LINK,
        T_DH6_WRIST_3_LINK,
        T_DH6_TOOL0,
    ]
)

# --- Inverse kinematics branches -------------------------------------------------
ShoulderBranch = Literal["left", "right"]
UpDownBranch = Literal["up", "down"]


class IKBranch(NamedTuple):
    """One of the eight closed-form inverse kinematics branches.

    The branches are sign choices of three square roots, so a branch index is
    continuous along a joint trajectory (away from singularities). Notation:
    ``c`` is the wrist centre (the wrist_2/wrist_3 axes' crossing, DH frame 5
    origin), ``u`` the horizontal unit vector from the base's z axis towards
    ``c``, and "arm plane" the vertical plane of the shoulder_lift, elbow and
    wrist_1 link motion.

    Attributes:
        shoulder: ``"left"``: looking from above along ``u``, the arm plane runs
            to the left of the wrist centre (``q1 = atan2(c_y, c_x) + π/2 -
            acos(d4 / |c_xy|)`` in DH frame 0); ``"right"``: to its right
            (``+ acos``). Exact for every pose.
        wrist: ``"up"``: the wrist_2 joint (DH frame 5 origin) lies above the
            wrist_1 joint (DH frame 4 origin) whenever the tool z axis points
            outwards (``z_tool0 · u > 0``), and below it when the tool points
            inwards. ``"down"`` is the opposite. The two differ by ``q5 -> -q5``,
            ``q6 -> q6 + π``.
        elbow: ``"up"``: the elbow joint lies above the line from the
            shoulder_lift joint to the wrist_1 joint whenever the wrist_1 joint
            is on the ``u`` side of the base axis (the usual case); ``"down"``
            is the opposite. The two differ in the sign of ``q3``.
    """

    shoulder: ShoulderBranch
    wrist: UpDownBranch
    elbow: UpDownBranch

    @property
    def name(self) -> str:
        """A label such as ``"shoulder_left-wrist_up-elbow_down"``."""
        return f"shoulder_{self.shoulder}-wrist_{self.wrist}-elbow_{self.elbow}"


_SHOULDER_BRANCHES: Final[tuple[ShoulderBranch, ...]] = ("left", "right")
_UP_DOWN_BRANCHES: Final[tuple[UpDownBranch, ...]] = ("up", "down")

# Branch order of `inverse_kinematics`: index = 4 * shoulder + 2 * wrist + elbow with
# shoulder (left, right), wrist (up, down), elbow (up, down).
IK_BRANCHES: Final = tuple(
    IKBranch(shoulder, wrist, elbow)
    for shoulder in _SHOULDER_BRANCHES
    for wrist in _UP_DOWN_BRANCHES
    for elbow in _UP_DOWN_BRANCHES
)
IK_BRANCH_NAMES: Final = tuple(branch.name for branch in IK_BRANCHES)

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

# Reachability slack on the cosines of the shoulder and elbow angles: arguments up
# to 1 + ACOS_TOLERANCE are clipped to 1 (a pose outside the workspace by at most
# ~1e-10 m, e.g. an exactly stretched arm rounded outwards) instead of rejected.
ACOS_TOLERANCE: Final = 1e-10
# Wrist singularity: if |sin q5| < WRIST_SINGULARITY_TOLERANCE the wrist_1 and
# wrist_3 axes are parallel and only q4 + q6 (or q4 - q6) is determined; q6 also
# places the wrist_1 joint (d5 != 0), so we choose the q6 that moves it towards the
# middle of the elbow's reach, and q4 absorbs the rest of the rotation. The pose
# error this causes is below WRIST_SINGULARITY_TOLERANCE * π [rad].
WRIST_SINGULARITY_TOLERANCE: Final = 1e-12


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


def _transform_array(T: ArrayLike) -> FloatArray:
    T = np.asarray(T, dtype=float)
    if T.shape[-2:] != (4, 4):
        raise ValueError(f"transforms must have shape (..., 4, 4), got {T.shape}")
    return T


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
    if frames is None:
        if q is None:
            raise ValueError("link_placements needs q or frames")
        frames = dh_frames(q, UR10_DH)
    placements = np.asarray(frames)[..., _LINK_DH_INDEX, :, :] @ T_DH_LINK
    return {name: placements[..., k, :, :] for k, name in enumerate(LINK_NAMES)}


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


def inverse_kinematics(
    T_world_tool0: ArrayLike, params: DHParameters = UR10_DH
) -> tuple[FloatArray, BoolArray]:
    """All eight closed-form inverse kinematics solutions of a UR arm.

    The classic UR solution (e.g. Hawkins, "Analytic inverse kinematics for the
    Universal Robots UR-5/UR-10 arms", 2013), with q5 from ``atan2`` of the
    rotation so that the wrist is well conditioned everywhere:

    1. q1 from the wrist centre ``c = p - d6 z_tool`` having offset d4 along
       the shoulder_lift axis ``z1`` (2 shoulder branches);
    2. q5 from ``cos q5 = z1 · z_tool``, ``|sin q5| = |z1 × z_tool|`` (2 wrist
       branches), q6 from the components of ``z1`` in the tool frame;
    3. q2, q3, q4 from the planar 3R arm (2 elbow branches).

    At the wrist singularity (``|sin q5| < WRIST_SINGULARITY_TOLERANCE``, wrist_1
    and wrist_3 axes parallel) only ``q4 ± q6`` is determined. Because d5 != 0,
    q6 also places the wrist_1 joint, so we choose the q6 that moves it towards
    the middle of the elbow's reach (a reachable pose keeps a valid branch), and
    q4 takes the rest of the rotation. Both wrist branches then coincide.

    Args:
        T_world_tool0: Desired placements of ``tool0`` in the world
            (``base_link``) frame, shape (..., 4, 4), translation in [m]. The
            rotation must be orthonormal.
        params: DH lengths of the arm [m].

    Returns:
        ``(q, valid)``: ``q`` of shape (..., 8, 6), joint angles [rad] wrapped to
        (-π, π], branch ``k`` being ``IK_BRANCHES[k]``; ``valid`` of shape
        (..., 8), False where the branch has no real solution (the wrist centre
        is inside the shoulder's d4 cylinder or the arm cannot reach it). Invalid
        branches are NaN in ``q``.
    """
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
