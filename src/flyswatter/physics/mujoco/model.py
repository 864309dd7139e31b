"""The MuJoCo model: the same UR10 and swatter as the Pinocchio model, a ball and the ground.

The arm is read from the URDF that :func:`flyswatter.model.robot.load_models`
reads (example-robot-data's UR10, its ``package://`` mesh paths resolved;
MuJoCo takes the STL collision meshes, not the COLLADA visuals). To it we add:

* the swatter, a body welded to ``wrist_3_link`` at ``tool0``: the handle's
  cylinder and the plate's box, with the masses and inertias the Pinocchio
  model has (:func:`flyswatter.model.robot.swatter_masses`);
* the drives: a torque motor per joint limited to the UR10's 330/330/150/56/56/56
  N m, the joints' armature and viscous damping (``UR10.joint_armature``,
  ``UR10.joint_damping``);
* the ball (the fly): a free 40 mm, 2.7 g table-tennis ball, a thin shell,
  with a gravity compensation that :class:`~flyswatter.physics.mujoco.backend.MujocoPhysics`
  sets so that it hovers until it is touched and then falls under the
  scenario's gravity while the arm keeps Earth's;
* the ground, a plane at z = 0.

Only the ball collides: with the plate, the handle, the arm's links and the
ground. The arm's own collisions (with itself, the ground, the base) are
what the planner's proofs and the safety filter keep away, so MuJoCo does
not look for them.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from flyswatter.config import JOINT_NAMES, UR10, WORLD, WorldConfig
from flyswatter.model.robot import (
    ERD_SHARE_NAME,
    HANDLE_NAME,
    PLATE_NAME,
    TOOL0_FRAME,
    UR10_URDF,
    SwatterRobot,
    find_example_robot_data,
    load_models,
    swatter_masses,
)
from flyswatter.model.scenario import ImpactModel

EARTH_GRAVITY = -9.81  # [m/s^2], the arm's (as in the Pinocchio model)
BALL_NAME = "ball"
GROUND_NAME = "ground"
SWATTER_BODY = "swatter"
WRIST_3_BODY = "wrist_3_link"
# Collision bits: only the ball's contype meets the others' conaffinity.
_BALL_BITS = (1, 0)  # (contype, conaffinity)
_OTHER_BITS = (0, 1)


@dataclass(frozen=True)
class ContactSettings:
    """The ball's contact (its geom has priority: these are the contact's settings).

    MuJoCo's soft contact with a negative ``solref``: a spring of stiffness
    ``stiffness`` [1/s^2] and damping ``damping`` [1/s] per unit mass of the
    ball, scaled by the impedance ``solimp``'s d. For a ball on a rigid plate the
    normal motion is a damped oscillator, so the damping ratio
    zeta = d damping / (2 sqrt(d stiffness)) sets the restitution,
    e = exp(-pi zeta / sqrt(1 - zeta^2)), and the contact lasts
    pi / (sqrt(d stiffness) sqrt(1 - zeta^2)).

    Attributes:
        stiffness: [1/s^2].
        damping: [1/s].
        impedance: solimp's dmin = dmax (the impedance d, constant).
        friction: sliding friction coefficient (ball on the plate, plastic on plastic).
    """

    stiffness: float
    damping: float
    impedance: float = 0.99
    friction: float = 0.4

    @classmethod
    def for_restitution(cls, restitution: float, duration: float) -> ContactSettings:
        """The spring-damper whose free bounce has ``restitution`` and lasts ``duration`` [s].

        A restitution of 0 gives a critically damped contact.
        """
        impedance = cls.impedance
        if restitution <= 0.0:
            zeta = 1.0
            omega = np.pi / duration  # the critically damped pulse, about as long
        else:
            log_e = np.log(restitution)
            zeta = -log_e / np.sqrt(np.pi**2 + log_e**2)
            omega = np.pi / (duration * np.sqrt(1.0 - zeta**2))
        stiffness = omega**2 / impedance
        damping = 2.0 * zeta * omega / impedance
        return cls(float(stiffness), float(damping))


def resolved_urdf() -> str:
    """The UR10's URDF text, its mesh paths absolute and its COLLADA visuals dropped."""
    share = find_example_robot_data()
    text = (share / ERD_SHARE_NAME / UR10_URDF).read_text()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<gazebo.*?</gazebo>", "", text, flags=re.S)
    return text.replace("package://", f"{share.as_posix()}/")


def _se3_to_pose(placement: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """(pos, quat w-x-y-z) of a placement, MuJoCo's convention."""
    quat = pin.Quaternion(placement.rotation)
    return placement.translation.copy(), np.array([quat.w, quat.x, quat.y, quat.z])


def _full_inertia(inertia: np.ndarray) -> np.ndarray:
    """MuJoCo's fullinertia order: Ixx, Iyy, Izz, Ixy, Ixz, Iyz."""
    return np.array(
        [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
    )


def build_spec(
    contact: ContactSettings,
    timestep: float,
    world: WorldConfig = WORLD,
    swatter_mass: float = 1.0,
) -> mujoco.MjSpec:
    """The scene's specification (see the module's text); compile it with ``.compile()``.

    ``swatter_mass`` scales the swatter's mass and inertia (a perturbed world;
    compiling fuses the swatter into the wrist_3 body).
    """
    spec = mujoco.MjSpec.from_string(resolved_urdf())
    set_options(spec, timestep, EARTH_GRAVITY)
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = _OTHER_BITS
    for name, armature, damping, limit in zip(
        JOINT_NAMES, UR10.joint_armature, UR10.joint_damping, UR10.joint_torque, strict=True
    ):
        joint = spec.joint(name)
        joint.armature = armature
        joint.damping = np.array([damping, 0.0, 0.0])
        motor = spec.add_actuator(name=name, target=name)
        motor.trntype = mujoco.mjtTrn.mjTRN_JOINT
        motor.set_to_motor()
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        motor.ctrlrange = np.array([-limit, limit])

    model, _, _ = load_models(world)
    tool0 = model.frames[model.getFrameId(TOOL0_FRAME)].placement
    swatter = spec.body(WRIST_3_BODY).add_body(name=SWATTER_BODY)
    parts = swatter_masses(tool0, world)
    # the swatter body at the joint frame; its inertia the sum of the parts about its origin
    total = pin.Inertia.Zero()
    for _, inertia, placement in parts:
        total += placement.act(inertia)
    swatter.explicitinertial = True
    swatter.mass = total.mass * swatter_mass
    swatter.ipos = total.lever.copy()
    swatter.fullinertia = _full_inertia(total.inertia) * swatter_mass  # about the centre of mass
    size = {
        HANDLE_NAME: (
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            [world.handle_radius, world.handle_length / 2, 0],
        ),
        PLATE_NAME: (mujoco.mjtGeom.mjGEOM_BOX, list(world.plate_half_extents)),
    }
    for name, _, placement in parts:
        kind, half = size[name]
        pos, quat = _se3_to_pose(placement)
        geom = swatter.add_geom(name=name, type=kind, size=half, pos=pos, quat=quat)
        geom.contype, geom.conaffinity = _OTHER_BITS
        geom.mass = 0.0

    ground = spec.worldbody.add_geom(
        name=GROUND_NAME, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1]
    )
    ground.contype, ground.conaffinity = _OTHER_BITS

    add_ball(spec, contact, world).gravcomp = 1.0  # compiled with it: MuJoCo then applies it
    return spec


def set_options(spec: mujoco.MjSpec, timestep: float, gravity: float) -> None:
    """The episodes' solver: RK4 at ``timestep`` [s], elliptic friction cones, gravity along z."""
    spec.option.timestep = timestep
    spec.option.gravity = np.array([0.0, 0.0, gravity])
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC


def add_ball(
    spec: mujoco.MjSpec, contact: ContactSettings, world: WorldConfig = WORLD
) -> mujoco.MjsBody:
    """Add the ball: a free thin shell whose geom sets the contact (it has priority).

    It collides only as the ball does: its contype meets the others' conaffinity.
    """
    r, m = world.ball_radius, world.ball_mass
    ball = spec.worldbody.add_body(name=BALL_NAME)
    ball.add_freejoint(name=BALL_NAME)
    ball.explicitinertial = True
    ball.ipos = np.zeros(3)
    ball.mass = m
    ball.inertia = np.full(3, 2.0 / 3.0 * m * r * r)
    geom = ball.add_geom(name=BALL_NAME, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0])
    geom.contype, geom.conaffinity = _BALL_BITS
    geom.priority = 1
    geom.condim = 3
    geom.friction = np.array([contact.friction, 0.0, 0.0])
    geom.solref = np.array([-contact.stiffness, -contact.damping])
    geom.solimp = np.array([contact.impedance, contact.impedance, 0.001, 0.5, 2.0])
    geom.mass = 0.0
    return ball


@functools.lru_cache(maxsize=8)
def build_model(
    contact: ContactSettings,
    timestep: float,
    world: WorldConfig = WORLD,
    swatter_mass: float = 1.0,
) -> mujoco.MjModel:
    """The compiled scene, cached: copy it (``copy.copy``) before changing anything."""
    return build_spec(contact, timestep, world, swatter_mass).compile()


def plate_reach(robot: SwatterRobot) -> float:
    """No point of the plate is farther than this from any joint axis [m].

    The chain from the shoulder to the wrist, and the plate's farthest corner beyond it.
    """
    model = robot.model
    chain = sum(np.linalg.norm(model.jointPlacements[j].translation) for j in range(2, 7))
    tip = model.frames[robot.tip_frame_id].placement
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    corners = corners * WORLD.plate_half_extents @ tip.rotation.T + tip.translation
    return float(chain + np.linalg.norm(corners, axis=1).max())


def put_ball(
    data: mujoco.MjData, qpos: int, dof: int, position: np.ndarray, velocity: np.ndarray
) -> None:
    """A moving fly on its path: the ball at ``position`` [m], at ``velocity`` [m/s].

    Its free joint's coordinates start at ``qpos`` and ``dof``; it does not spin.
    """
    data.qpos[qpos : qpos + 3] = position
    data.qvel[dof : dof + 3] = velocity
    data.qvel[dof + 3 : dof + 6] = 0.0


CONTACT_DURATION = 1.5e-3  # [s], the plate-ball contact's length (ContactSettings)
# MuJoCo's contacts do not stick: ``transfer`` (the ball leaves with the plate's
# velocity) becomes a near-plastic bounce, which lets go of the ball by itself.
TRANSFER_RESTITUTION = 0.05


def contact_settings(impact: ImpactModel) -> ContactSettings:
    """The ball's contact: ``mirror``'s restitution, or ``transfer``'s near-plastic bounce."""
    restitution = impact.restitution if impact.kind == "mirror" else TRANSFER_RESTITUTION
    return ContactSettings.for_restitution(restitution, CONTACT_DURATION)
