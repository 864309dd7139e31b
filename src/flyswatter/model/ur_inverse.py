"""The eight closed-form inverse kinematics branches of a UR arm, vectorised.

Same frames and conventions as :mod:`flyswatter.model.ur_kinematics`: world =
``base_link``, joints in URDF order, angles in [rad], lengths in [m], any
leading batch shape ``...``.
"""

from __future__ import annotations

import functools
from typing import Final, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flyswatter.model.dynamics import _compiled_core
from flyswatter.model.ur_dh import (
    N_JOINTS,
    T_DH6_TOOL0,
    T_WORLD_DH0,
    UR10_DH,
    DHParameters,
    FloatArray,
)

BoolArray = NDArray[np.bool_]

N_IK_SOLUTIONS: Final = 8  # 2 shoulder x 2 wrist x 2 elbow branches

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

# The branches' signs (the acos term of q1, sin q5 and sin q3 per branch) are the NumPy
# form's, tests/reference/ur_inverse.py, where they are explained.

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


def _transform_array(T: ArrayLike) -> FloatArray:
    T = np.asarray(T, dtype=float)
    if T.shape[-2:] != (4, 4):
        raise ValueError(f"transforms must have shape (..., 4, 4), got {T.shape}")
    return T


def inverse_kinematics(
    T_world_tool0: ArrayLike, params: DHParameters = UR10_DH
) -> tuple[FloatArray, BoolArray]:
    """All eight closed-form inverse kinematics solutions of a UR arm (compiled core).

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
    q, valid = solver(params).solve(np.ascontiguousarray(T.reshape(-1, 4, 4)))
    return (
        q.reshape(*batch_shape, N_IK_SOLUTIONS, N_JOINTS),
        valid.reshape(*batch_shape, N_IK_SOLUTIONS),
    )


@functools.cache
def solver(params: DHParameters = UR10_DH):
    """The compiled core's ``UrInverse`` of ``params`` (built once per DH table).

    It solves the eight branches as the NumPy form (``tests/reference/ur_inverse.py``)
    does, pose by pose, with the same operations in the same order; the C library's
    ``atan2`` differs from NumPy's vectorised one in the last bit on a few inputs in a
    hundred, so the two agree to 1e-12 rad (the test's bound), not bit for bit.
    """
    return _compiled_core().UrInverse(
        params.d1, params.a2, params.a3, params.d4, params.d5, params.d6,
        ACOS_TOLERANCE, WRIST_SINGULARITY_TOLERANCE,
        np.ascontiguousarray(T_WORLD_DH0, float),
        np.ascontiguousarray(np.linalg.inv(T_DH6_TOOL0), float),
    )  # fmt: skip
