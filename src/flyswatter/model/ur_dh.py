"""The UR10's Denavit-Hartenberg (DH) table and its URDF link frames.

Universal Robots publish their DH parameters for the URDF frame ``base``, which
is ``base_link`` of example-robot-data's UR10 (the world, z up) turned by π
about z; that frame is DH frame 0 here: ``T_world_0 = Rz(π)``.

The DH convention is the standard (distal) one, ``T_{i-1,i} = Rz(q_i) Tz(d_i)
Tx(a_i) Rx(alpha_i)``: DH frame ``i`` is rigidly attached to the body moved by
joint ``i`` and joint ``i`` turns about the z axis of DH frame ``i - 1``. The
URDF joint angles equal the DH angles (no offsets, no sign flips), and the URDF
frame ``tool0`` coincides with DH frame 6 (``T_DH6_TOOL0`` is the identity);
every other URDF link frame is a DH frame times a constant offset
(:data:`T_DH_LINK`). Both facts are checked against Pinocchio in
``tests/model/test_ur_kinematics.py``. Lengths in [m], angles in [rad].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

N_JOINTS: Final = 6
N_DH_FRAMES: Final = N_JOINTS + 1  # DH frames 0 (base) .. 6 (flange)
_HALF_PI: Final = 0.5 * np.pi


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
LINK_DH_INDEX: Final = (1, 2, 3, 4, 5, 6, 6)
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
