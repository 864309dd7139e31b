"""The independent DH model of the UR10 (flyswatter.model.ur_kinematics) against Pinocchio.

ur_kinematics is written from Universal Robots' published DH table and does not
import Pinocchio, so agreement here checks both the URDF model the controller
uses and the closed-form kinematics.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flyswatter.model import ur_dh, ur_inverse
from flyswatter.model import ur_kinematics as uk

N_RANDOM_CONFIGURATIONS = 200
N_FD_CONFIGURATIONS = 20
N_IK_POSES = 200
POSE_TOLERANCE = 1e-9  # [m] and [-] on homogeneous matrix entries
JACOBIAN_TOLERANCE = 1e-6  # [m/rad], [rad/rad]: central differences with FD_STEP
FD_STEP = 1e-5  # [rad]
IK_ANGLE_TOLERANCE = 1e-7  # [rad], away from singularities
# Away from singularities: |sin q5| (wrist), |sin q3| (elbow) above this, and the
# wrist centre this far outside the shoulder's d4 cylinder [m].
SINGULARITY_MARGIN = 0.2
SHOULDER_MARGIN = 0.05  # [m]
HYPOTHESIS_SETTINGS = settings(max_examples=50, deadline=None, derandomize=True)

joint_angles = st.tuples(*[st.floats(-2 * np.pi, 2 * np.pi) for _ in range(ur_dh.N_JOINTS)]).map(
    np.array
)


def random_configurations(rng: np.random.Generator, n: int) -> np.ndarray:
    """n joint vectors uniform in [-2π, 2π]^6 [rad], shape (n, 6)."""
    return rng.uniform(-2 * np.pi, 2 * np.pi, size=(n, ur_dh.N_JOINTS))


def pinocchio_tool0(robot, q: np.ndarray) -> np.ndarray:
    """Pinocchio's T_world_tool0 at q, as a 4x4 array."""
    pin.forwardKinematics(robot.model, robot.data, q)
    return pin.updateFramePlacement(robot.model, robot.data, robot.tool0_frame_id).homogeneous


def is_regular(q: np.ndarray) -> bool:
    """Whether q is away from the wrist, elbow and shoulder singularities."""
    wrist_centre = uk.dh_frames(q)[5, :3, 3]
    return (
        abs(np.sin(q[4])) > SINGULARITY_MARGIN
        and abs(np.sin(q[2])) > SINGULARITY_MARGIN
        and np.hypot(wrist_centre[0], wrist_centre[1]) > ur_dh.UR10_DH.d4 + SHOULDER_MARGIN
    )


def regular_configurations(rng: np.random.Generator, n: int) -> np.ndarray:
    """n joint vectors in (-π, π]^6 away from singularities (rejection sampling)."""
    samples: list[np.ndarray] = []
    while len(samples) < n:
        q = rng.uniform(-np.pi, np.pi, size=ur_dh.N_JOINTS)
        if is_regular(q):
            samples.append(q)
    return np.array(samples)


def angle_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b wrapped to (-π, π] [rad]."""
    return uk.wrap_angle(np.asarray(a) - np.asarray(b))


def rotation_rate(rotation_of, q: np.ndarray, i: int) -> np.ndarray:
    """Central difference of the world angular velocity per unit q_i [rad/rad]."""
    R = rotation_of(q)
    step = np.zeros_like(q)
    step[i] = FD_STEP
    forward = pin.log3(rotation_of(q + step) @ R.T)
    backward = pin.log3(rotation_of(q - step) @ R.T)
    return (forward - backward) / (2 * FD_STEP)


def position_rate(position_of, q: np.ndarray, i: int) -> np.ndarray:
    """Central difference of a position per unit q_i [m/rad]."""
    step = np.zeros_like(q)
    step[i] = FD_STEP
    return (position_of(q + step) - position_of(q - step)) / (2 * FD_STEP)


# --- forward kinematics --------------------------------------------------------------


def test_forward_kinematics_matches_pinocchio_tool0(robot, rng):
    """T_world_tool0 of the DH model equals Pinocchio's tool0 on 200 random q."""
    for q in random_configurations(rng, N_RANDOM_CONFIGURATIONS):
        np.testing.assert_allclose(
            uk.forward_kinematics(q), pinocchio_tool0(robot, q), rtol=0, atol=POSE_TOLERANCE
        )


@HYPOTHESIS_SETTINGS
@given(q=joint_angles)
def test_forward_kinematics_matches_pinocchio_property(robot, q):
    """For any q in [-2π, 2π]^6, the DH tool0 placement equals Pinocchio's."""
    np.testing.assert_allclose(
        uk.forward_kinematics(q), pinocchio_tool0(robot, q), rtol=0, atol=POSE_TOLERANCE
    )


def test_forward_kinematics_batched_equals_one_by_one(rng):
    """A (4, 5, 6) batch of q gives the same (4, 5, 4, 4) placements as a loop."""
    qs = random_configurations(rng, 20).reshape(4, 5, ur_dh.N_JOINTS)
    batched = uk.forward_kinematics(qs)
    assert batched.shape == (4, 5, 4, 4)
    for index in np.ndindex(4, 5):
        np.testing.assert_allclose(batched[index], uk.forward_kinematics(qs[index]), atol=1e-15)


def test_dh_frame_0_is_base_link_turned_by_pi(rng):
    """DH frame 0 is Rz(π) in the world, whatever q."""
    frames = uk.dh_frames(random_configurations(rng, 10))
    Rz_pi = pin.SE3(pin.utils.rotate("z", np.pi), np.zeros(3)).homogeneous
    np.testing.assert_allclose(frames[:, 0], np.broadcast_to(Rz_pi, (10, 4, 4)), atol=1e-15)


def test_forward_kinematics_rejects_wrong_joint_count():
    """q with 5 entries is refused with a ValueError."""
    with pytest.raises(ValueError, match="shape"):
        uk.forward_kinematics(np.zeros(5))


def test_link_placements_match_pinocchio_link_frames(robot, rng):
    """Every URDF link frame of the DH model equals Pinocchio's frame of that name."""
    model, data = robot.model, robot.data
    for q in random_configurations(rng, 50):
        placements = uk.link_placements(q)
        pin.framesForwardKinematics(model, data, q)
        for name, T_world_link in placements.items():
            expected = data.oMf[model.getFrameId(name)].homogeneous
            np.testing.assert_allclose(T_world_link, expected, atol=POSE_TOLERANCE, err_msg=name)


def test_link_placements_match_pinocchio_joint_placements(robot, rng):
    """The link moved by joint i sits at Pinocchio's joint placement oMi[i]."""
    model, data = robot.model, robot.data
    moved_links = ur_dh.LINK_NAMES[: ur_dh.N_JOINTS]  # tool0 is the 7th, fixed to wrist_3
    for q in random_configurations(rng, 50):
        placements = uk.link_placements(q)
        pin.forwardKinematics(model, data, q)
        for joint_id, name in enumerate(moved_links, start=1):
            np.testing.assert_allclose(
                placements[name], data.oMi[joint_id].homogeneous, atol=POSE_TOLERANCE, err_msg=name
            )


# --- point Jacobian ------------------------------------------------------------------


def test_point_jacobian_matches_finite_differences(rng):
    """point_jacobian's linear and angular rows equal central differences of the FK."""
    for q in random_configurations(rng, N_FD_CONFIGURATIONS):
        p_tool0 = rng.uniform(-0.3, 0.3, size=3)
        J = uk.point_jacobian(q, p_tool0)

        def point(q_, p_tool0=p_tool0):
            T = uk.forward_kinematics(q_)
            return T[:3, :3] @ p_tool0 + T[:3, 3]

        def rotation(q_):
            return uk.forward_kinematics(q_)[:3, :3]

        for i in range(ur_dh.N_JOINTS):
            np.testing.assert_allclose(
                J[:3, i], position_rate(point, q, i), atol=JACOBIAN_TOLERANCE
            )
            np.testing.assert_allclose(
                J[3:, i], rotation_rate(rotation, q, i), atol=JACOBIAN_TOLERANCE
            )


def test_point_jacobian_of_tip_matches_pinocchio(robot, rng):
    """point_jacobian at (0, 0, 0.25) in tool0 equals Pinocchio's swatter_tip Jacobian."""
    for q in random_configurations(rng, 50):
        J = uk.point_jacobian(q, np.array([0.0, 0.0, robot.world.tip_offset]))
        J_pin = pin.computeFrameJacobian(
            robot.model, robot.data, q, robot.tip_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        np.testing.assert_allclose(J, J_pin, atol=POSE_TOLERANCE)


# --- inverse kinematics --------------------------------------------------------------


def test_inverse_kinematics_solutions_reproduce_the_pose(rng):
    """Every valid IK solution of a reachable pose has that pose as its FK."""
    qs = random_configurations(rng, N_IK_POSES)
    poses = uk.forward_kinematics(qs)
    solutions, valid = ur_inverse.inverse_kinematics(poses)
    assert solutions.shape == (N_IK_POSES, ur_inverse.N_IK_SOLUTIONS, ur_dh.N_JOINTS)
    assert valid.shape == (N_IK_POSES, ur_inverse.N_IK_SOLUTIONS)
    assert valid.any(axis=1).all()
    reached = uk.forward_kinematics(solutions[valid])
    expected = np.broadcast_to(poses[:, None], (*valid.shape, 4, 4))[valid]
    np.testing.assert_allclose(reached, expected, atol=POSE_TOLERANCE)


def test_inverse_kinematics_contains_the_generating_configuration(rng):
    """Away from singularities, one IK branch is the q that made the pose (mod 2π)."""
    qs = regular_configurations(rng, N_IK_POSES)
    solutions, valid = ur_inverse.inverse_kinematics(uk.forward_kinematics(qs))
    for q, branch_q, branch_valid in zip(qs, solutions, valid, strict=True):
        errors = np.abs(angle_difference(branch_q[branch_valid], q)).max(axis=1)
        assert errors.min() < IK_ANGLE_TOLERANCE


def test_inverse_kinematics_regular_pose_has_eight_distinct_solutions(rng):
    """A pose of a regular q well inside the workspace has 8 valid, distinct branches."""
    q = np.array([0.3, -1.2, 1.4, -0.9, 1.1, 0.4])  # elbow bent, wrist tilted
    solutions, valid = ur_inverse.inverse_kinematics(uk.forward_kinematics(q))
    assert valid.all()
    for a in range(ur_inverse.N_IK_SOLUTIONS):
        for b in range(a + 1, ur_inverse.N_IK_SOLUTIONS):
            assert np.abs(angle_difference(solutions[a], solutions[b])).max() > 1e-3


def test_inverse_kinematics_branch_order_is_by_label():
    """IK branch k is (shoulder, wrist, elbow) with index 4 shoulder + 2 wrist + elbow."""
    assert len(ur_inverse.IK_BRANCHES) == ur_inverse.N_IK_SOLUTIONS
    for k, branch in enumerate(ur_inverse.IK_BRANCHES):
        index = (
            4 * ("left", "right").index(branch.shoulder)
            + 2 * ("up", "down").index(branch.wrist)
            + ("up", "down").index(branch.elbow)
        )
        assert index == k
        assert ur_inverse.IK_BRANCH_NAMES[k] == (
            f"shoulder_{branch.shoulder}-wrist_{branch.wrist}-elbow_{branch.elbow}"
        )


def test_inverse_kinematics_wrist_branches_flip_q5_and_turn_q6(rng):
    """Wrist up/down of one shoulder share q1 and differ by q5 -> -q5, q6 -> q6 + π."""
    qs = regular_configurations(rng, 50)
    solutions, valid = ur_inverse.inverse_kinematics(uk.forward_kinematics(qs))
    by_label = solutions.reshape(-1, 2, 2, 2, ur_dh.N_JOINTS)  # pose, shoulder, wrist, elbow
    ok = valid.reshape(-1, 2, 2, 2)
    up, down = by_label[:, :, 0], by_label[:, :, 1]
    both = ok[:, :, 0] & ok[:, :, 1]
    np.testing.assert_allclose(angle_difference(up[..., 0], down[..., 0])[both], 0, atol=1e-9)
    np.testing.assert_allclose(angle_difference(up[..., 4], -down[..., 4])[both], 0, atol=1e-9)
    np.testing.assert_allclose(
        angle_difference(up[..., 5], down[..., 5] + np.pi)[both], 0, atol=1e-9
    )


def test_inverse_kinematics_elbow_branches_flip_q3(rng):
    """Elbow up/down of one shoulder and wrist differ in the sign of q3 only (for q3)."""
    qs = regular_configurations(rng, 50)
    solutions, valid = ur_inverse.inverse_kinematics(uk.forward_kinematics(qs))
    pairs = solutions.reshape(-1, 4, 2, ur_dh.N_JOINTS)  # pose, (shoulder, wrist), elbow
    ok = valid.reshape(-1, 4, 2).all(axis=-1)
    np.testing.assert_allclose(pairs[..., 0, 2][ok], -pairs[..., 1, 2][ok], atol=1e-9)
    np.testing.assert_allclose(
        angle_difference(pairs[..., 0, 0], pairs[..., 1, 0])[ok], 0, atol=1e-12
    )


def test_inverse_kinematics_at_wrist_singularity_reproduces_the_pose(rng):
    """With q5 = 0 (wrist_1 and wrist_3 parallel) every valid IK solution reaches the pose."""
    qs = rng.uniform(-np.pi, np.pi, size=(50, ur_dh.N_JOINTS))
    qs[:, 4] = 0.0
    poses = uk.forward_kinematics(qs)
    solutions, valid = ur_inverse.inverse_kinematics(poses)
    assert valid.sum() >= 4 * len(qs)  # most poses keep their branches
    expected = np.broadcast_to(poses[:, None], (*valid.shape, 4, 4))[valid]
    np.testing.assert_allclose(
        uk.forward_kinematics(solutions[valid]), expected, atol=POSE_TOLERANCE
    )


# A reachable pose at the wrist singularity (q5 = 0): FK of this q.
SINGULAR_REACHABLE_Q = np.array([2.4560965, -0.23581165, -0.09443913, -2.32924041, 0.0, -1.1363044])


def test_inverse_kinematics_at_wrist_singularity_finds_a_reachable_pose():
    """A pose reached with q5 = 0 has at least one valid IK branch (q6 = 0 would put
    this one's wrist_1 joint out of reach)."""
    _, valid = ur_inverse.inverse_kinematics(uk.forward_kinematics(SINGULAR_REACHABLE_Q))
    assert valid.any()


def test_every_singular_pose_keeps_a_branch(rng):
    """Every pose reached with q5 = 0 has a valid branch, and each valid one reaches it."""
    qs = rng.uniform(-np.pi, np.pi, size=(500, ur_dh.N_JOINTS))
    qs[:, 4] = 0.0
    poses = uk.forward_kinematics(qs)
    solutions, valid = ur_inverse.inverse_kinematics(poses)
    assert valid.any(axis=1).all()
    expected = np.broadcast_to(poses[:, None], (*valid.shape, 4, 4))[valid]
    np.testing.assert_allclose(
        uk.forward_kinematics(solutions[valid]), expected, atol=POSE_TOLERANCE
    )


def test_inverse_kinematics_out_of_reach_is_invalid_and_nan():
    """A tool0 pose 3 m from the base has no solution: all branches invalid, NaN."""
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.5]
    solutions, valid = ur_inverse.inverse_kinematics(T)
    assert not valid.any()
    assert np.isnan(solutions).all()


def test_inverse_kinematics_inside_shoulder_cylinder_is_invalid():
    """A wrist centre on the base axis (inside the d4 cylinder) has no solution."""
    T = np.eye(4)  # tool z up: wrist centre = position - d6 z
    T[:3, 3] = [0.0, 0.0, 0.8 + ur_dh.UR10_DH.d6]
    _, valid = ur_inverse.inverse_kinematics(T)
    assert not valid.any()


@HYPOTHESIS_SETTINGS
@given(q=st.tuples(*[st.floats(-np.pi, np.pi) for _ in range(ur_dh.N_JOINTS)]).map(np.array))
def test_inverse_kinematics_round_trip_property(q):
    """For any regular q, IK of FK(q) contains q and every valid branch reaches FK(q)."""
    assume(is_regular(q))
    pose = uk.forward_kinematics(q)
    solutions, valid = ur_inverse.inverse_kinematics(pose)
    np.testing.assert_allclose(
        uk.forward_kinematics(solutions[valid]),
        np.broadcast_to(pose, (int(valid.sum()), 4, 4)),
        atol=POSE_TOLERANCE,
    )
    errors = np.abs(angle_difference(solutions[valid], q)).max(axis=1)
    assert errors.min() < IK_ANGLE_TOLERANCE


# --- angles ----------------------------------------------------------------------------


@HYPOTHESIS_SETTINGS
@given(angle=st.floats(-100.0, 100.0))
def test_wrap_angle_lands_in_half_open_interval(angle):
    """wrap_angle is in (-π, π] and differs from its input by a multiple of 2π."""
    wrapped = float(uk.wrap_angle(angle))
    assert -np.pi < wrapped <= np.pi
    turns = (angle - wrapped) / (2 * np.pi)
    assert abs(turns - round(turns)) < 1e-9


def test_wrap_angle_maps_minus_pi_to_pi():
    """Both ends of the circle, -π and π, wrap to π."""
    np.testing.assert_allclose(uk.wrap_angle([-np.pi, np.pi]), [np.pi, np.pi], atol=0)
