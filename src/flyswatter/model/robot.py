"""The robot model: example-robot-data's UR10 with the swatter of SPEC.md.

The constant *model* (kinematic tree, visual and collision geometry) is loaded
once and shared; every :class:`SwatterRobot` owns its mutable Pinocchio *data*
workspace, as Pinocchio's own examples do.

Frames are named as Pinocchio names them: ``T_world_tip`` is the placement of
``swatter_tip`` in the world (= ``base_link``) frame, ``J_tip`` is the tip
Jacobian in Pinocchio's ``LOCAL_WORLD_ALIGNED`` convention (rows: tip linear
velocity, then angular velocity, both in world axes).
"""

from __future__ import annotations

import functools
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from flyswatter.config import JOINT_NAMES, UR10, WORLD, WorldConfig
from flyswatter.errors import FlyswatterError
from flyswatter.model.dynamics import InverseDynamics, _compiled_core, doubles

UR10_URDF = "robots/ur_description/urdf/ur10_robot.urdf"
ERD_SHARE_NAME = "example-robot-data"
TIP_FRAME = "swatter_tip"
TOOL0_FRAME = "tool0"
ELBOW_FRAME = "forearm_link"  # the elbow joint's origin
NORMAL_AXIS = 0  # the plate normal is the tip's +x axis
TILT_ROLL_AXES = (1, 2)  # rotations about the tip's y and z tilt/roll the plate
TILT_ROLL_SLICE = slice(TILT_ROLL_AXES[0], TILT_ROLL_AXES[-1] + 1)
HANDLE_NAME = "swatter_handle"
PLATE_NAME = "swatter_plate"
SWATTER_COLOR = np.array([0.85, 0.25, 0.15, 1.0])  # RGBA
HANDLE_COLOR = np.array([0.2, 0.2, 0.22, 1.0])  # RGBA
_DAMPING = np.asarray(UR10.joint_damping)  # [N m s/rad]


def find_example_robot_data() -> Path:
    """The ``share`` folder holding ``example-robot-data/robots`` [path].

    example-robot-data installs its URDFs and meshes under Pinocchio's cmeel
    prefix (``.../cmeel.prefix/share/example-robot-data``).

    Raises:
        FlyswatterError: if it is not installed.
    """
    candidates = [Path(pin.__file__).resolve().parents[4] / "share"]
    candidates += [Path(p) / "cmeel.prefix" / "share" for p in sys.path if p]
    for share in candidates:
        if (share / ERD_SHARE_NAME / UR10_URDF).is_file():
            return share
    raise FlyswatterError(
        "example-robot-data's UR10 is not installed; run `make install` "
        "(or pip install example-robot-data)"
    )


def _add_swatter(
    model: pin.Model,
    visual_model: pin.GeometryModel,
    collision_model: pin.GeometryModel,
    world: WorldConfig,
) -> None:
    """Add the swatter's frames and geometry to the models, in place."""
    tool0 = model.frames[model.getFrameId(TOOL0_FRAME)]
    joint_T_tool0 = tool0.placement
    tool0_T_tip = pin.SE3(np.eye(3), np.array([0.0, 0.0, world.tip_offset]))
    tip_frame = pin.Frame(
        TIP_FRAME,
        tool0.parentJoint,
        model.getFrameId(TOOL0_FRAME),
        joint_T_tool0 * tool0_T_tip,
        pin.FrameType.OP_FRAME,
    )
    tip_id = model.addFrame(tip_frame)

    half = world.handle_length / 2
    joint_T_handle = joint_T_tool0 * pin.SE3(np.eye(3), np.array([0.0, 0.0, half]))
    plate = coal.Box(world.plate_thickness, world.plate_width, world.plate_length)
    handle = coal.Cylinder(world.handle_radius, world.handle_length)
    for geometry_model in (visual_model, collision_model):
        for name, shape, placement, color in (
            (HANDLE_NAME, handle, joint_T_handle, HANDLE_COLOR),
            (PLATE_NAME, plate, tip_frame.placement, SWATTER_COLOR),
        ):
            obj = pin.GeometryObject(name, tool0.parentJoint, tip_id, placement, shape)
            obj.meshColor = color
            obj.overrideMaterial = True
            geometry_model.addGeometryObject(obj)
    for _, inertia, placement in swatter_masses(joint_T_tool0, world):
        model.appendBodyToJoint(tool0.parentJoint, inertia, placement)


def swatter_masses(
    joint_T_tool0: pin.SE3, world: WorldConfig = WORLD
) -> list[tuple[str, pin.Inertia, pin.SE3]]:
    """(name, inertia about its centre, placement in the wrist-3 joint frame) of each part.

    Uniform solids (:class:`~flyswatter.config.WorldConfig` gives the masses):
    the handle a cylinder along tool0's z from the flange to the plate, the
    plate a box centred on the tip. The same numbers go into the Pinocchio
    and the MuJoCo models.
    """
    half = world.handle_length / 2
    handle = pin.Inertia.FromCylinder(world.handle_mass, world.handle_radius, world.handle_length)
    plate = pin.Inertia.FromBox(
        world.plate_mass, world.plate_thickness, world.plate_width, world.plate_length
    )
    return [
        (HANDLE_NAME, handle, joint_T_tool0 * pin.SE3(np.eye(3), np.array([0.0, 0.0, half]))),
        (PLATE_NAME, plate, joint_T_tool0 * pin.SE3(np.eye(3), np.array([0, 0, world.tip_offset]))),
    ]


@functools.lru_cache(maxsize=2)
def load_models(
    world: WorldConfig = WORLD,
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """Load the UR10 with the swatter: (model, visual_model, collision_model).

    The models are cached and must be treated as constant.
    """
    share = find_example_robot_data()
    model, collision_model, visual_model = pin.buildModelsFromUrdf(
        str(share / ERD_SHARE_NAME / UR10_URDF), package_dirs=[str(share)]
    )
    names = tuple(model.names[1:])
    if names != JOINT_NAMES:
        raise FlyswatterError(f"unexpected UR10 joints {names}; expected {JOINT_NAMES}")
    _add_swatter(model, visual_model, collision_model, world)
    model.armature[:] = UR10.joint_armature
    return model, visual_model, collision_model


@dataclass(frozen=True)
class TipKinematics:
    """The swatter tip's kinematics at one configuration.

    Attributes:
        T_world_tip: tip placement in the world.
        J_tip: (6, 6) tip Jacobian, LOCAL_WORLD_ALIGNED (linear; angular).
        elbow_world: elbow joint origin [m, world].
        J_origin: (6, 6) Jacobian in Pinocchio's WORLD convention: spatial
            velocity at the world origin; its transpose maps a wrench about the
            origin to joint torques.
    """

    T_world_tip: pin.SE3
    J_tip: np.ndarray
    elbow_world: np.ndarray
    J_origin: np.ndarray

    @property
    def position(self) -> np.ndarray:
        """Tip position [m, world]."""
        return self.T_world_tip.translation

    @property
    def rotation(self) -> np.ndarray:
        """R_world_tip, columns are the tip axes in the world."""
        return self.T_world_tip.rotation

    @property
    def normal(self) -> np.ndarray:
        """The plate's unit normal (tip +x) in the world."""
        return self.T_world_tip.rotation[:, NORMAL_AXIS]


class SwatterRobot:
    """The UR10 + swatter, with its own Pinocchio data workspace."""

    def __init__(self, world: WorldConfig = WORLD) -> None:
        self.world = world
        self.model, self.visual_model, self.collision_model = load_models(world)
        self.data = self.model.createData()
        self.collision_data = pin.GeometryData(self.collision_model)
        self.tip_frame_id = self.model.getFrameId(TIP_FRAME)
        self.tool0_frame_id = self.model.getFrameId(TOOL0_FRAME)
        self.elbow_frame_id = self.model.getFrameId(ELBOW_FRAME)

    @functools.cached_property
    def dynamics(self) -> InverseDynamics:
        """The motors' inverse dynamics of batches, in the compiled core (same model)."""
        return InverseDynamics(self.model, _DAMPING, UR10.torque)

    @functools.cached_property
    def tip_accelerations(self) -> Any:
        """The compiled core's ``TipAcceleration`` of this model.

        The tip's acceleration terms and the hit's braking acceleration, on
        :attr:`dynamics`'s model with the tip frame added.
        """
        frame = self.model.frames[self.tip_frame_id]
        placement = np.concatenate([frame.placement.rotation.ravel(), frame.placement.translation])
        return _compiled_core().TipAcceleration(
            self.dynamics._core, int(frame.parentJoint), doubles(placement)
        )

    def tip_placement(self, q: np.ndarray) -> pin.SE3:
        """T_world_tip at q."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.tip_frame_id).copy()

    def kinematics(self, q: np.ndarray) -> TipKinematics:
        """Tip placement and Jacobians at q, one kinematics pass."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        return TipKinematics(
            T_world_tip=data.oMf[self.tip_frame_id].copy(),
            J_tip=pin.getFrameJacobian(
                model, data, self.tip_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            ),
            elbow_world=data.oMf[self.elbow_frame_id].translation.copy(),
            J_origin=pin.getFrameJacobian(model, data, self.tip_frame_id, pin.ReferenceFrame.WORLD),
        )

    def tip_jacobian(self, q: np.ndarray) -> np.ndarray:
        """(6, 6) tip Jacobian at q, LOCAL_WORLD_ALIGNED."""
        return pin.computeFrameJacobian(
            self.model, self.data, q, self.tip_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )

    def tip_acceleration_terms(
        self, q: np.ndarray, qd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What the tip's acceleration at (q, qd) is made of.

        Returns:
            (R_world_tip, J_tip (6, n) LOCAL_WORLD_ALIGNED, the bias a_lin, a_ang):
            the tip's classical acceleration is ``J_tip qdd + [a_lin; a_ang]``
            (world axes at the tip).
        """
        model, data, tip = self.model, self.data, self.tip_frame_id
        pin.forwardKinematics(model, data, q, qd, np.zeros_like(q))
        bias = pin.getFrameClassicalAcceleration(model, data, tip, pin.LOCAL_WORLD_ALIGNED)
        pin.updateFramePlacement(model, data, tip)
        J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)
        return data.oMf[tip].rotation.copy(), J, bias.linear.copy(), bias.angular.copy()

    def tip_effective_mass(self, q: np.ndarray, direction: np.ndarray) -> float:
        """The arm's inertia felt at the tip along a unit ``direction`` [kg].

        1 / (u^T J M^-1 J^T u), J the tip's linear Jacobian and M the joint-space
        inertia (with the rotor inertia): what a ball striking the plate along u
        pushes against while the motors' torques stay as they are.
        """
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        J = self.tip_jacobian(q)[:3]
        u = np.asarray(direction, dtype=float)
        return float(1.0 / (u @ J @ np.linalg.solve(M, J.T @ u)))

    def compute_joint_jacobians(self, q: np.ndarray) -> None:
        """Every joint's placement and Jacobian at q, for :meth:`point_jacobian`."""
        pin.computeJointJacobians(self.model, self.data, q)

    def point_jacobian(self, joint: int, point_world: np.ndarray) -> np.ndarray:
        """(3, n) world-frame Jacobian of a point fixed to ``joint``'s body.

        It is taken at the configuration of the last :meth:`compute_joint_jacobians`
        call.
        """
        J = pin.getJointJacobian(self.model, self.data, joint, pin.LOCAL_WORLD_ALIGNED)
        r = point_world - self.data.oMi[joint].translation
        return J[:3] - pin.skew(r) @ J[3:]

    def geometry_placements(self, q: np.ndarray) -> list[pin.SE3]:
        """World placements of every collision object at q (model order)."""
        pin.updateGeometryPlacements(
            self.model, self.data, self.collision_model, self.collision_data, q
        )
        return list(self.collision_data.oMg)

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """The motors' torques [N m] for (q, qd, qdd), under Earth's gravity.

        RNEA of the links and the swatter, plus the drives' rotor inertia
        (the model's armature) and viscous friction (``UR10.joint_damping``):
        what a motor must produce. The arm's torques use the real -9.81 m/s^2
        whatever the ball's gravity is: only the fly's world is slowed down
        for display. One state by Pinocchio's own binding (a call into the compiled core
        costs more than it saves for a single state); :attr:`dynamics` evaluates whole
        batches with the same model, to the last bit.
        """
        return pin.rnea(self.model, self.data, q, qd, qdd) + _DAMPING * qd

    def peak_torque_ratio(self, q: np.ndarray, qd: np.ndarray, t: np.ndarray) -> float:
        """max_k,i |tau_i| / limit_i of a joint-velocity command sequence.

        Sample k holds the configuration at t[k] and the velocity commanded from
        then on; tau is the inverse dynamics (Earth gravity) at (q[k+1], qd[k+1])
        with the acceleration (qd[k+1] - qd[k]) / (t[k+1] - t[k]): how the
        simulator's episodes measure their torques, and how precise mode checks a
        plan's before it is run. The whole sequence is one call into the compiled
        core, which runs the RNEA only where a span of periods can hold the peak
        (:meth:`~flyswatter.model.dynamics.InverseDynamics.peak_ratio`); a period whose
        (q, qd, acceleration) repeats the previous one's to the bit (an arm held still)
        has that period's torques and is not computed again.

        Args:
            q: (N, 6) the configuration of each sample [rad].
            qd: (N, 6) the joint velocity commanded from each sample on [rad/s].
            t: (N,) the sample times [s], increasing.
        """
        if len(t) < 2:
            return 0.0
        q, qd, qdd = q[1:], qd[1:], _command_accelerations(qd, t)
        new = _changed_rows(q, qd, qdd)
        return self.dynamics.peak_ratio(q[new], qd[new], qdd[new])

    def command_torques(self, q: np.ndarray, qd: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The motor torques [N m], (N - 1, 6), of a joint-velocity command sequence.

        Row k is the inverse dynamics at (q[k+1], qd[k+1]) with the acceleration
        (qd[k+1] - qd[k]) / (t[k+1] - t[k]) (see :meth:`peak_torque_ratio`).
        """
        return self.dynamics.torques(q[1:], qd[1:], _command_accelerations(qd, t))


def _command_accelerations(qd: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(N - 1, 6): the acceleration of each period of a joint-velocity command sequence."""
    return np.diff(qd, axis=0) / np.diff(t)[:, None]


def _changed_rows(*arrays: np.ndarray) -> np.ndarray:
    """(N,) True for the first row and every row whose bits differ from the previous row's.

    Bits, not values: a -0.0 after a 0.0 is a change, and a NaN repeated bit for bit is
    not one (the same inputs give the same torques, whatever they are).
    """
    bits = np.hstack([np.ascontiguousarray(a, dtype=float).reshape(len(a), -1) for a in arrays])
    bits = bits.view(np.int64)
    changed = np.ones(len(bits), dtype=bool)
    changed[1:] = (bits[1:] != bits[:-1]).any(axis=1)
    return changed


def rotation_exp(rotation_vector: np.ndarray) -> np.ndarray:
    """The rotation matrix of a rotation vector (axis times angle [rad]): SO(3)'s exp."""
    return pin.exp3(rotation_vector)


def adjusted_jacobian(R_world_tip: np.ndarray, J_tip: np.ndarray) -> np.ndarray:
    """The report's 5-row "adjusted" Jacobian.

    The linear rows stay in world axes; the angular rows are rotated into the
    tip frame (R^T J_omega) and the row of the plate normal (pan, which does
    not change the ball's direction) is removed.

    Args:
        R_world_tip: tip orientation.
        J_tip: (6, n) LOCAL_WORLD_ALIGNED tip Jacobian.

    Returns:
        (5, n): [J_v (world); rows tilt, roll of R^T J_omega].
    """
    J5 = np.empty((5, J_tip.shape[1]))
    J5[:3] = J_tip[:3]
    J5[3:] = R_world_tip[:, TILT_ROLL_SLICE].T @ J_tip[3:]
    return J5


def adjusted_angular_velocity(R_world_tip: np.ndarray, omega_world: np.ndarray) -> np.ndarray:
    """The tilt and roll rates of the plate [rad/s]: rows y, z of R^T omega."""
    return omega_world @ R_world_tip[:, TILT_ROLL_SLICE]
