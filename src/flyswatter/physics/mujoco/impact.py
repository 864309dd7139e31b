"""The impact law of MuJoCo's plate-ball contact, measured.

MuJoCo's contact is soft: the plate presses into the ball for about
:data:`~flyswatter.physics.mujoco.backend.CONTACT_DURATION`, and what the ball
leaves with is whatever that spring and damper, its friction and the time
step make of it, not the ideal law of the scenario. So we measure it. A rig
(:func:`strike`) holds a ball at rest and strikes it with the swatter's plate
-- the same box, the same contact settings and time step as the episodes --
moving at a set velocity and acceleration. Over a sweep of speeds, approach
angles and accelerations (:func:`calibrate`) a least-squares fit gives, for
a ball at rest and a plate velocity v = v_n n + v_t and acceleration a_n n,

    v_out = (1 + e) v_n n + k_t v_t + c_a a_n n

with e the effective restitution, k_t the tangential transfer and c_a [s]
how much of the plate's acceleration the ball takes during the contact (of
the order of the contact's duration). Precise mode plans with the
calibrated law when the physics is MuJoCo
(:meth:`flyswatter.physics.mujoco.backend.MujocoPhysics.impact_law`, handed to the
planner by :class:`flyswatter.simulation.system.System`; seed mode, the report's
system, keeps the scenario's); its hits are along the plate
normal, so k_t does not enter.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import mujoco
import numpy as np

from flyswatter.config import WORLD
from flyswatter.physics.mujoco.model import (
    ContactSettings,
    add_ball,
    contact_settings,
    set_options,
)

PLATE_MASS = 1e3  # [kg]: the rig's plate, driven at its set velocity anyway
SPEEDS = (0.5, 1.5, 3.0, 5.0)  # [m/s] along the normal
TANGENTIAL = (0.0, 0.3)  # v_t / v_n
ACCELERATIONS = (-40.0, 0.0, 40.0)  # [m/s^2] along the normal


@dataclass(frozen=True)
class ImpactFit:
    """The fitted law (see the module's text) and how well it fits.

    Attributes:
        restitution: e.
        tangential: k_t.
        acceleration_gain: c_a [s].
        residual: the largest |measured - fitted| outgoing velocity over the sweep [m/s].
        relative_residual: the largest of those over the outgoing speed.
    """

    restitution: float
    tangential: float
    acceleration_gain: float
    residual: float
    relative_residual: float

    def launch_velocity(self, v_normal: float, v_tangential: np.ndarray, a_normal: float):
        """The fitted outgoing velocity: (normal component [m/s], tangential vector [m/s])."""
        normal = (1.0 + self.restitution) * v_normal + self.acceleration_gain * a_normal
        return normal, self.tangential * np.asarray(v_tangential, dtype=float)


@dataclass(frozen=True)
class EngineImpact:
    """The fitted law as a planner uses it: a mirror of restitution e, the arm's give, an offset.

    An :class:`~flyswatter.model.scenario.ImpactLaw`, a sibling of the user's
    :class:`~flyswatter.model.scenario.ImpactModel`: the engine's measured
    contact, not an input to validate.

    v_out = ((1 + e) mu (v_tip . n) + offset) n, where mu = m / (m + m_ball)
    for the arm's effective mass m at the tip along n (the ball pushes the
    plate back: the two-body law), and ``offset`` = c_a a_n [m/s] is what the
    plate's acceleration relative to the ball, a_n, adds during the contact.
    Both come from the arm's state at the planned touch (:meth:`MujocoPhysics.impact_law
    <flyswatter.physics.mujoco.backend.MujocoPhysics.impact_law>`); without it the
    law is the rig's (a plate that does not give, no acceleration).
    """

    restitution: float = 1.0
    offset: float = 0.0  # [m/s] along the normal
    mass_ratio: float = 1.0  # mu

    def launch_velocity(
        self, tip_velocity_world: np.ndarray, normal_world: np.ndarray
    ) -> np.ndarray:
        """The ball's velocity after the impact [m/s, world]."""
        n = np.asarray(normal_world, dtype=float)
        gain = (1.0 + self.restitution) * self.mass_ratio
        return (gain * float(np.dot(tip_velocity_world, n)) + self.offset) * n

    def tip_velocity_for(self, launch_velocity_world: np.ndarray) -> np.ndarray:
        """The tip velocity along the launch direction that gives this launch.

        A drop (a zero launch) has no direction: it needs no tip velocity along one.
        """
        launch = np.asarray(launch_velocity_world, dtype=float)
        speed = float(np.linalg.norm(launch))
        if speed == 0.0:
            return np.zeros(3)
        gain = (1.0 + self.restitution) * self.mass_ratio
        return launch * ((speed - self.offset) / (gain * speed))


def _rig(settings: ContactSettings, timestep: float) -> mujoco.MjModel:
    """A plate on three slides, its normal +x, and a ball at rest in front of it."""
    spec = mujoco.MjSpec()
    set_options(spec, timestep, 0.0)
    plate = spec.worldbody.add_body(name="plate")
    for axis in np.eye(3):
        plate.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    plate.explicitinertial = True
    plate.mass = PLATE_MASS
    plate.inertia = np.ones(3)
    box = plate.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=WORLD.plate_half_extents)
    box.contype, box.conaffinity = 0, 1
    add_ball(spec, settings)
    return spec.compile()


def strike(
    settings: ContactSettings,
    timestep: float,
    velocity: np.ndarray,
    acceleration: float = 0.0,
    model: mujoco.MjModel | None = None,
) -> np.ndarray:
    """The velocity a resting ball leaves the plate with [m/s, plate frame: x the normal].

    Args:
        settings: the contact, as in the episodes.
        timestep: MuJoCo's step, as near the ball in the episodes [s].
        velocity: the plate's velocity at the first touch [m/s]; its x > 0.
        acceleration: the plate's acceleration along its normal from then on [m/s^2].
        model: a rig already built for ``settings`` and ``timestep``.
    """
    model = model or _rig(settings, timestep)
    data = mujoco.MjData(model)
    velocity = np.asarray(velocity, dtype=float)
    gap = 1e-4  # [m]: the ball starts just out of reach, the plate closes on it
    start = WORLD.ball_radius + WORLD.plate_half_extents[0] + gap
    data.qpos[3:6] = [start, 0.0, 0.0]
    data.qpos[6] = 1.0
    t_touch = gap / velocity[0]
    touched = False
    for k in range(int(1.0 / timestep)):
        t = k * timestep
        along = acceleration * max(0.0, t - t_touch)
        data.qvel[:3] = velocity + np.array([along, 0.0, 0.0])  # the plate, driven
        mujoco.mj_step(model, data)
        mujoco.mj_kinematics(model, data)  # the contacts of the state now, as in the episodes
        mujoco.mj_collision(model, data)
        if data.ncon:
            touched = True
        elif touched:
            return data.qvel[3:6].copy()
    raise RuntimeError(f"the rig's ball did not leave the plate (velocity {velocity.tolist()})")


@functools.lru_cache(maxsize=8)
def calibrate(settings: ContactSettings, timestep: float) -> ImpactFit:
    """Fit the law over the sweep (SPEEDS x TANGENTIAL x ACCELERATIONS)."""
    model = _rig(settings, timestep)
    rows, normal_out, tangential_in, tangential_out = [], [], [], []
    for v_n, ratio, a_n in itertools.product(SPEEDS, TANGENTIAL, ACCELERATIONS):
        out = strike(settings, timestep, np.array([v_n, ratio * v_n, 0.0]), a_n, model)
        rows.append((v_n, a_n))
        normal_out.append(out[0])
        tangential_in.append(ratio * v_n)
        tangential_out.append(out[1])
    A = np.array(rows)
    (gain_v, gain_a), *_ = np.linalg.lstsq(A, np.array(normal_out), rcond=None)
    t_in, t_out = np.array(tangential_in), np.array(tangential_out)
    k_t = float(t_in @ t_out / (t_in @ t_in))
    predicted_n = A @ np.array([gain_v, gain_a])
    error = np.hypot(predicted_n - np.array(normal_out), k_t * t_in - t_out)
    speed = np.hypot(np.array(normal_out), t_out)
    return ImpactFit(
        float(gain_v - 1.0), k_t, float(gain_a), float(error.max()), float((error / speed).max())
    )


def engine_law(robot, impact, gravity: float, arm, fine_step: float) -> EngineImpact:
    """The measured law of the contact ``impact`` stands for, with the arm's give.

    :func:`calibrate`'s mirror law at the ``fine_step`` [s] contact; with the arm's state
    during the touch (``arm``: its q, qd, qdd; None: none), also its effective mass at the
    tip along the plate normal and the plate's acceleration along the normal relative to
    the ball's (``gravity`` [m/s^2]), times the fitted gain c_a.
    """
    fit = calibrate(contact_settings(impact), fine_step)
    if arm is None:
        return EngineImpact(restitution=min(max(fit.restitution, 0.0), 1.0))
    rotation, J, bias, _ = robot.tip_acceleration_terms(arm.q, arm.qd)
    normal = rotation[:, 0]
    relative = J[:3] @ arm.qdd + bias - np.array([0.0, 0.0, gravity])
    offset = fit.acceleration_gain * float(normal @ relative)
    mass = robot.tip_effective_mass(arm.q, normal)
    return EngineImpact(
        restitution=min(max(fit.restitution, 0.0), 1.0),
        offset=offset,
        mass_ratio=mass / (mass + WORLD.ball_mass),
    )
