"""The UR10 + swatter model (flyswatter.model.robot): frames, geometry, Jacobians, dynamics."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from flyswatter.config import UR10, WORLD
from flyswatter.model import ur_kinematics as uk
from flyswatter.model.robot import (
    HANDLE_NAME,
    PLATE_NAME,
    TILT_ROLL_AXES,
    adjusted_angular_velocity,
    adjusted_jacobian,
)
from helpers.configurations import configurations as random_configurations

N_CONFIGURATIONS = 20
FRAME_TOLERANCE = 1e-12  # [m], [-]: composition of placements, rounding only
FD_STEP = 1e-5  # [rad]
JACOBIAN_TOLERANCE = 1e-6  # [m/rad], [rad/rad]: central differences, O(FD_STEP^2)
DYNAMICS_TOLERANCE = 1e-9  # [N m]
EARTH_GRAVITY = -9.81  # [m/s^2]

# SPEC.md, "Conventions": the swatter.
SPEC_TIP_OFFSET = 0.25  # [m] along tool0 z
SPEC_PLATE_SIZE = np.array([0.01, 0.16, 0.20])  # [m] thickness (x), width (y), length (z)


def configurations(rng: np.random.Generator, n: int = N_CONFIGURATIONS) -> np.ndarray:
    """n joint vectors uniform in [-π, π]^6 [rad] (N_CONFIGURATIONS by default)."""
    return random_configurations(rng, n)


def unit(i: int) -> np.ndarray:
    """The i-th joint-space unit vector."""
    e = np.zeros(6)
    e[i] = 1.0
    return e


def central_difference(f, q: np.ndarray, i: int) -> np.ndarray:
    """(f(q + h e_i) - f(q - h e_i)) / 2h."""
    return (f(q + FD_STEP * unit(i)) - f(q - FD_STEP * unit(i))) / (2 * FD_STEP)


def geometry_object(geometry_model: pin.GeometryModel, name: str) -> pin.GeometryObject:
    """The geometry object called ``name``; fails the test if there is none."""
    assert geometry_model.existGeometryName(name), f"no geometry object {name!r}"
    return geometry_model.geometryObjects[geometry_model.getGeometryId(name)]


def world_placement(robot, name: str, q: np.ndarray) -> pin.SE3:
    """World placement of collision object ``name`` at q."""
    placements = robot.geometry_placements(q)
    return placements[robot.collision_model.getGeometryId(name)]


def frame_placement(robot, frame_id: int, q: np.ndarray) -> pin.SE3:
    """oMf of a frame at q."""
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[frame_id].copy()


# --- frames and geometry -------------------------------------------------------------


def test_world_config_matches_spec_swatter():
    """The configured swatter has the SPEC.md tip offset and plate size."""
    assert WORLD.tip_offset == SPEC_TIP_OFFSET
    np.testing.assert_array_equal(
        [WORLD.plate_thickness, WORLD.plate_width, WORLD.plate_length], SPEC_PLATE_SIZE
    )


def test_swatter_tip_is_tool0_moved_along_its_z(robot, rng):
    """oMf[swatter_tip] = oMf[tool0] * (I, (0, 0, 0.25)) at every q."""
    tool0_T_tip = pin.SE3(np.eye(3), np.array([0.0, 0.0, SPEC_TIP_OFFSET]))
    for q in configurations(rng):
        pin.framesForwardKinematics(robot.model, robot.data, q)
        expected = robot.data.oMf[robot.tool0_frame_id] * tool0_T_tip
        tip = robot.data.oMf[robot.tip_frame_id]
        np.testing.assert_allclose(tip.homogeneous, expected.homogeneous, atol=FRAME_TOLERANCE)


def test_swatter_tip_moves_with_wrist_3(robot):
    """swatter_tip is attached to the wrist_3 joint, as tool0 is."""
    tip = robot.model.frames[robot.tip_frame_id]
    assert tip.parentJoint == robot.model.getJointId("wrist_3_joint")
    assert tip.parentJoint == robot.model.frames[robot.tool0_frame_id].parentJoint


def test_tip_placement_matches_the_dh_model(robot, rng):
    """tip_placement(q) equals the independent DH model's tool0 pose moved 0.25 m along z."""
    for q in configurations(rng):
        T_world_tip = (
            uk.forward_kinematics(q)
            @ pin.SE3(np.eye(3), np.array([0.0, 0.0, SPEC_TIP_OFFSET])).homogeneous
        )
        np.testing.assert_allclose(robot.tip_placement(q).homogeneous, T_world_tip, atol=1e-9)


@pytest.mark.parametrize("which", ["visual_model", "collision_model"])
def test_plate_is_a_spec_sized_box(robot, which):
    """The plate is a 0.01 x 0.16 x 0.20 m box (x, y, z of the tip) in the model."""
    plate = geometry_object(getattr(robot, which), PLATE_NAME)
    assert isinstance(plate.geometry, coal.Box)
    np.testing.assert_allclose(2 * plate.geometry.halfSide, SPEC_PLATE_SIZE, atol=1e-15)


@pytest.mark.parametrize("which", ["visual_model", "collision_model"])
def test_handle_is_a_cylinder_from_tool0_to_the_plate(robot, which):
    """The handle is a cylinder whose length spans tool0 to the plate's near edge."""
    handle = geometry_object(getattr(robot, which), HANDLE_NAME)
    assert isinstance(handle.geometry, coal.Cylinder)
    length = SPEC_TIP_OFFSET - SPEC_PLATE_SIZE[2] / 2
    np.testing.assert_allclose(2 * handle.geometry.halfLength, length, atol=1e-15)
    assert handle.geometry.radius > 0.0


@pytest.mark.parametrize("which", ["visual_model", "collision_model"])
def test_swatter_geometry_is_attached_to_wrist_3(robot, which):
    """Plate and handle move with the wrist_3 joint."""
    wrist_3 = robot.model.getJointId("wrist_3_joint")
    for name in (PLATE_NAME, HANDLE_NAME):
        assert geometry_object(getattr(robot, which), name).parentJoint == wrist_3


def test_plate_is_centred_on_the_tip_with_its_axes(robot, rng):
    """The plate box's world placement equals the tip's (centred, normal = tip +x)."""
    for q in configurations(rng, 5):
        plate = world_placement(robot, PLATE_NAME, q)
        tip = frame_placement(robot, robot.tip_frame_id, q)
        np.testing.assert_allclose(plate.homogeneous, tip.homogeneous, atol=FRAME_TOLERANCE)


def test_handle_runs_along_tool0_z(robot, rng):
    """The handle's axis is tool0's z; its ends are at tool0 and at the plate's near edge."""
    length = SPEC_TIP_OFFSET - SPEC_PLATE_SIZE[2] / 2
    for q in configurations(rng, 5):
        handle = world_placement(robot, HANDLE_NAME, q)
        tool0 = frame_placement(robot, robot.tool0_frame_id, q)
        z = tool0.rotation[:, 2]
        np.testing.assert_allclose(handle.rotation[:, 2], z, atol=FRAME_TOLERANCE)
        half = 0.5 * length * handle.rotation[:, 2]
        np.testing.assert_allclose(
            handle.translation - half, tool0.translation, atol=FRAME_TOLERANCE
        )
        np.testing.assert_allclose(
            handle.translation + half, tool0.translation + length * z, atol=FRAME_TOLERANCE
        )


# --- kinematics(q) -------------------------------------------------------------------


def test_kinematics_placement_equals_tip_placement(robot, rng):
    """kinematics(q).T_world_tip equals tip_placement(q) and normal is its +x axis."""
    for q in configurations(rng, 5):
        kin = robot.kinematics(q)
        T = robot.tip_placement(q)
        np.testing.assert_allclose(kin.T_world_tip.homogeneous, T.homogeneous, atol=1e-14)
        np.testing.assert_allclose(kin.position, T.translation, atol=1e-14)
        np.testing.assert_allclose(kin.normal, T.rotation[:, 0], atol=1e-14)


def test_tip_jacobian_linear_rows_match_finite_differences(robot, rng):
    """J_tip[:3] is the derivative of the tip position [m/rad]."""
    for q in configurations(rng):
        J = robot.kinematics(q).J_tip
        for i in range(6):
            fd = central_difference(lambda q_: robot.tip_placement(q_).translation, q, i)
            np.testing.assert_allclose(J[:3, i], fd, atol=JACOBIAN_TOLERANCE)


def test_tip_jacobian_angular_rows_match_finite_differences(robot, rng):
    """J_tip[3:] is the world angular velocity: log3(R(q + h e_i) R(q)^T) / h [rad/rad]."""
    for q in configurations(rng):
        J = robot.kinematics(q).J_tip
        R = robot.tip_placement(q).rotation
        for i in range(6):
            fd = central_difference(
                lambda q_, R=R: pin.log3(robot.tip_placement(q_).rotation @ R.T), q, i
            )
            np.testing.assert_allclose(J[3:, i], fd, atol=JACOBIAN_TOLERANCE)


def test_tip_jacobian_method_equals_kinematics_field(robot, rng):
    """tip_jacobian(q) and kinematics(q).J_tip are the same matrix."""
    for q in configurations(rng, 5):
        np.testing.assert_allclose(robot.tip_jacobian(q), robot.kinematics(q).J_tip, atol=1e-15)


def test_tip_jacobian_times_qd_is_the_tip_velocity(robot, rng):
    """tip_jacobian(q) qd is the central difference of the tip position along qd."""
    for q in configurations(rng, 5):
        qd = rng.normal(size=6)
        v = robot.tip_jacobian(q) @ qd
        position = robot.tip_placement
        fd = (position(q + FD_STEP * qd).translation - position(q - FD_STEP * qd).translation) / (
            2 * FD_STEP
        )
        np.testing.assert_allclose(v[:3], fd, atol=JACOBIAN_TOLERANCE)


def test_tip_acceleration_terms_give_the_tips_second_derivative(robot, rng):
    """J qdd + bias is the tip's acceleration along q(t) = q + qd t + qdd t^2 / 2 (second
    central difference of its position)."""
    h = 1e-4
    for q in configurations(rng, 5):
        qd, qdd = rng.normal(size=(2, 6))
        R, J, bias_linear, _ = robot.tip_acceleration_terms(q, qd)
        np.testing.assert_allclose(R, robot.tip_placement(q).rotation, atol=1e-12)
        path = [q + qd * t + 0.5 * qdd * t**2 for t in (-h, 0.0, h)]
        p = [robot.tip_placement(x).translation for x in path]
        fd = (p[0] - 2.0 * p[1] + p[2]) / h**2
        np.testing.assert_allclose(J[:3] @ qdd + bias_linear, fd, atol=1e-4)


def test_point_jacobian_moves_the_point_with_its_body(robot, rng):
    """point_jacobian(joint, p) qd is the velocity of a point fixed to the joint's body."""
    for q in configurations(rng, 5):
        qd = rng.normal(size=6)
        joint = int(rng.integers(1, robot.model.njoints))
        offset = rng.normal(size=3) * 0.1

        def point(x, joint=joint, offset=offset):
            robot.compute_joint_jacobians(x)
            M = robot.data.oMi[joint]
            return M.translation + M.rotation @ offset

        fd = (point(q + FD_STEP * qd) - point(q - FD_STEP * qd)) / (2 * FD_STEP)
        p = point(q)
        np.testing.assert_allclose(robot.point_jacobian(joint, p) @ qd, fd, atol=JACOBIAN_TOLERANCE)


def test_elbow_world_is_the_elbow_joint_origin(robot, rng):
    """kinematics(q).elbow_world is the elbow joint's origin (DH model's forearm_link)."""
    for q in configurations(rng, 10):
        expected = uk.link_placements(q)["forearm_link"][:3, 3]
        np.testing.assert_allclose(robot.kinematics(q).elbow_world, expected, atol=1e-9)


def test_elbow_jacobian_matches_finite_differences(robot, rng):
    """The elbow point's Jacobian (Pinocchio, forearm_link) is the derivative of elbow_world."""
    for q in configurations(rng, 10):
        J = pin.computeFrameJacobian(
            robot.model,
            robot.data,
            q,
            robot.elbow_frame_id,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )
        for i in range(6):
            fd = central_difference(lambda q_: robot.kinematics(q_).elbow_world, q, i)
            np.testing.assert_allclose(J[:3, i], fd, atol=JACOBIAN_TOLERANCE)


def test_origin_jacobian_is_the_tip_twist_moved_to_the_world_origin(robot, rng):
    """J_origin = [J_v + p x J_w; J_w]: the tip motion as a spatial velocity at the origin."""
    for q in configurations(rng):
        kin = robot.kinematics(q)
        J_v, J_w = kin.J_tip[:3], kin.J_tip[3:]
        expected_linear = J_v + np.cross(kin.position, J_w, axisa=0, axisb=0, axisc=0)
        np.testing.assert_allclose(kin.J_origin[:3], expected_linear, atol=1e-12)
        np.testing.assert_allclose(kin.J_origin[3:], J_w, atol=1e-12)


def test_origin_jacobian_transpose_maps_a_tip_force_to_joint_torques(robot, rng):
    """J_origin^T [F; p x F] equals J_v^T F for a force F applied at the tip."""
    for q in configurations(rng, 10):
        kin = robot.kinematics(q)
        force = rng.normal(size=3)
        wrench = np.concatenate([force, np.cross(kin.position, force)])
        np.testing.assert_allclose(kin.J_origin.T @ wrench, kin.J_tip[:3].T @ force, atol=1e-12)


# --- adjusted Jacobian ---------------------------------------------------------------


def test_tilt_roll_axes_are_the_tip_y_and_z():
    """The tilt and roll rows are the tip's y and z (the normal x is dropped)."""
    assert TILT_ROLL_AXES == (1, 2)


def test_adjusted_jacobian_is_linear_rows_over_tip_frame_tilt_roll_rows(robot, rng):
    """adjusted_jacobian = [J_v (world); rows y, z of R^T J_w], shape (5, 6)."""
    for q in configurations(rng, 10):
        kin = robot.kinematics(q)
        J5 = adjusted_jacobian(kin.rotation, kin.J_tip)
        assert J5.shape == (5, 6)
        np.testing.assert_allclose(J5[:3], kin.J_tip[:3], atol=0)
        np.testing.assert_allclose(J5[3:], (kin.rotation.T @ kin.J_tip[3:])[[1, 2]], atol=1e-15)


def test_adjusted_jacobian_angular_rows_are_pinocchio_local_rows(robot, rng):
    """The tilt/roll rows equal the y, z angular rows of Pinocchio's LOCAL tip Jacobian."""
    for q in configurations(rng, 10):
        kin = robot.kinematics(q)
        J_local = pin.computeFrameJacobian(
            robot.model, robot.data, q, robot.tip_frame_id, pin.ReferenceFrame.LOCAL
        )
        J5 = adjusted_jacobian(kin.rotation, kin.J_tip)
        np.testing.assert_allclose(J5[3:], J_local[[4, 5]], atol=1e-12)


def test_adjusted_angular_velocity_matches_adjusted_jacobian(robot, rng):
    """adjusted_angular_velocity(R, J_w qd) = adjusted_jacobian(R, J)[3:] qd [rad/s]."""
    for q in configurations(rng, 10):
        qd = rng.normal(size=6)
        kin = robot.kinematics(q)
        omega_world = kin.J_tip[3:] @ qd
        np.testing.assert_allclose(
            adjusted_angular_velocity(kin.rotation, omega_world),
            adjusted_jacobian(kin.rotation, kin.J_tip)[3:] @ qd,
            atol=1e-12,
        )


def test_adjusted_angular_velocity_ignores_spin_about_the_normal(rng):
    """A rotation about the plate normal (tip +x) has zero tilt and roll rate."""
    R = pin.exp3(rng.normal(size=3))
    rates = adjusted_angular_velocity(R, 2.7 * R[:, 0])
    np.testing.assert_allclose(rates, np.zeros(2), atol=1e-14)


# --- dynamics ------------------------------------------------------------------------


def test_model_gravity_is_earths(robot):
    """The arm's dynamics use -9.81 m/s^2 along world z."""
    np.testing.assert_array_equal(robot.model.gravity.linear, [0.0, 0.0, EARTH_GRAVITY])


def test_inverse_dynamics_equals_rnea_plus_the_drives(robot, rng):
    """inverse_dynamics(q, qd, qdd) is Pinocchio's RNEA (armature included) plus joint friction."""
    data = robot.model.createData()
    np.testing.assert_array_equal(robot.model.armature, UR10.joint_armature)
    for q in configurations(rng, 10):
        qd, qdd = rng.normal(size=6), rng.normal(size=6)
        expected = pin.rnea(robot.model, data, q, qd, qdd) + np.asarray(UR10.joint_damping) * qd
        np.testing.assert_allclose(
            robot.inverse_dynamics(q, qd, qdd), expected, atol=DYNAMICS_TOLERANCE
        )


def test_inverse_dynamics_equals_mass_matrix_plus_nonlinear_effects(robot, rng):
    """inverse_dynamics = (M(q) + armature) qdd + h(q, qd) + D qd (CRBA, nonLinearEffects)."""
    data = robot.model.createData()
    for q in configurations(rng, 10):
        qd, qdd = rng.normal(size=6), rng.normal(size=6)
        M = pin.crba(robot.model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(robot.model, data, q, qd) + np.asarray(UR10.joint_damping) * qd
        np.testing.assert_allclose(
            robot.inverse_dynamics(q, qd, qdd), M @ qdd + h, atol=DYNAMICS_TOLERANCE
        )


def test_inverse_dynamics_returns_a_copy(robot, rng):
    """The torques returned are not overwritten by the next call."""
    q = configurations(rng, 1)[0]
    first = robot.inverse_dynamics(q, np.zeros(6), np.zeros(6))
    kept = first.copy()
    robot.inverse_dynamics(q, np.ones(6), np.ones(6))
    np.testing.assert_array_equal(first, kept)
