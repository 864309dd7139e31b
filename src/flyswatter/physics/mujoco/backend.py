"""The MuJoCo backend: a torque-controlled UR10 and a ball that is a body.

The arm (:mod:`flyswatter.physics.mujoco.model`) has torque motors, rotor inertia and
joint friction. Each control period its joint controller
(:class:`~flyswatter.physics.mujoco.servo.JointServo`, at the UR e-Series' 500 Hz) turns
the period's joint-velocity command and the plan's acceleration into one motor torque,
held over the period: computed torque (Pinocchio's inverse dynamics of the same model,
the swatter included) with PD feedback and a disturbance observer, clipped to the
motors' limits. MuJoCo steps the physics with RK4 at 1 kHz; within a period's travel of
the plate at 100 us, and within a 100 us step's reach of a touch at 10 us, so that the
soft contact is resolved in about 150 steps. An arm that runs away from its commands is
stopped, and its brakes hold it (:mod:`flyswatter.physics.mujoco.brakes`).

The ball hovers where the fly is (MuJoCo's gravity compensation holds it), or a moving
fly's is put on its path at every step's start (at its velocity, a toss under the
scenario's gravity), until something touches it; from then on it falls under the
scenario's gravity while the arm keeps Earth's. It moves only through its contacts: with
the swatter, the arm's moving links (their touches are impacts too), the base and the
ground. A touch is reported as one instant when the contact ends, stamped with the time
the contact began, and with the velocity the ball left with; the landing is its centre's
first crossing of z = radius (its first touch of the ground), interpolated within the
step. A landed ball is taken out of the world, as a basket would hold it.

A :class:`~flyswatter.physics.perturbation.Perturbation` changes the world
executed, not the joint controller's model: the joints' friction and rotor
inertia and the swatter's mass and inertia are scaled, each period's torque
reaches the motors whole periods late, and the controller measures the joint
positions with Gaussian noise.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np

from flyswatter.config import WORLD
from flyswatter.model import ballistics
from flyswatter.model.geometry import cross, plate_ball_distance
from flyswatter.model.robot import PLATE_NAME, SwatterRobot
from flyswatter.model.scenario import ImpactModel, Scenario
from flyswatter.physics.ball import BallState
from flyswatter.physics.base import ArmAtTouch, Instant, Instants, Physics
from flyswatter.physics.mujoco.brakes import runaway, runaway_speeds
from flyswatter.physics.mujoco.impact import EngineImpact, engine_law
from flyswatter.physics.mujoco.model import (
    BALL_NAME,
    CONTACT_DURATION,
    EARTH_GRAVITY,
    GROUND_NAME,
    build_model,
    contact_settings,
    plate_reach,
    put_ball,
)
from flyswatter.physics.mujoco.periods import QuietPeriods, QuietRun
from flyswatter.physics.mujoco.servo import JointServo
from flyswatter.physics.perturbation import Perturbation
from flyswatter.safety.promise import CONTRACT
from flyswatter.trajectories.trajectory import Phase

COARSE_STEP = 1e-3  # [s], away from the ball
FINE_STEP = 1e-5  # [s], near and during a contact
_PLATE_CORNER = float(np.linalg.norm(WORLD.plate_half_extents))  # [m], centre to a corner
REST_SPEED = 1e-3  # [rad/s]: a joint slower than this has come to rest
IMPACT_SPEED = 0.01  # [m/s]: a slower closing touch is resting contact, not an impact
NEAR = 0.002  # [m] of slack on twice a period's travel: closer than that, the fine step
MEDIUM_TICKS = 10  # fine steps in a medium step (100 us), taken near the ball but not at it
NEAR_MEDIUM = 2e-4  # [m] of slack on twice a medium step's travel


@dataclass
class MujocoBall:
    """The ball's outcome as MuJoCo plays it (see :class:`BallOutcome`)."""

    state: BallState = BallState.WAITING
    impacts: int = 0
    landing_position: np.ndarray | None = None


class MujocoPhysics(Physics):
    """The UR10 and the ball in MuJoCo (see the module's text).

    Args:
        robot: the arm and swatter model (the servo's inverse dynamics).
        coarse_step, fine_step: MuJoCo's timestep away from and near the ball [s].

    Attributes:
        peak_torque_ratio: max over periods and joints of the torque the servo
            asked for over the motor's limit (above 1: the motor saturated).
        compiled: run the periods in the compiled core (off: all in Python, for the
            tests that replace the servo's torque).
        tolerances: the contract's (:data:`~flyswatter.safety.promise.CONTRACT`:
            1 ms, 1 mm/s, 1 mm, 0.5 mm), not loosened for the engine: the soft
            contact, the fitted impact law and the torque-driven tracking make an
            episode stray from its plan by more than the kinematic world does,
            and the departures (``EpisodeResult.departure_sizes``) say by how much.
    """

    name = "mujoco"
    ball: MujocoBall
    touch_duration = CONTACT_DURATION
    law_depends_on_arm = True
    tolerances = CONTRACT
    compiled = True

    def __init__(
        self,
        robot: SwatterRobot,
        coarse_step: float = COARSE_STEP,
        fine_step: float = FINE_STEP,
        perturbation: Perturbation | None = None,
    ) -> None:
        self.robot = robot
        self.perturbation = perturbation or Perturbation()
        self.coarse_step, self.fine_step = coarse_step, fine_step
        self.plate_reach = plate_reach(robot)  # [m] from any joint axis, at most

    def impact_law(
        self, impact: ImpactModel, gravity: float, arm: ArmAtTouch | None = None
    ) -> EngineImpact:
        """The measured law of the contact ``impact`` stands for: a mirror of its restitution.

        (:func:`~flyswatter.physics.mujoco.impact.calibrate`; the tangential
        transfer does not enter, the precise hits being along the normal.) With
        the arm's state during the touch, the law adds the arm's give (its
        effective mass at the tip along the plate normal) and the plate's
        acceleration along the normal relative to the ball's (``gravity``),
        times the fitted gain c_a (:func:`~flyswatter.physics.mujoco.impact.engine_law`).
        """
        return engine_law(self.robot, impact, gravity, arm, self.fine_step)

    def reset(self, scenario: Scenario, q: np.ndarray) -> None:
        """The arm at rest at ``q``, the ball hovering at the fly."""
        self.scenario = scenario
        self.model = copy.copy(
            build_model(
                contact_settings(scenario.impact),
                self.coarse_step,
                swatter_mass=self.perturbation.swatter_mass,
            )
        )
        model = self.model
        self.data = mujoco.MjData(model)
        self._perturb(model)  # before the state is set: mj_setConst works at qpos0
        self.ball_body = model.body(BALL_NAME).id
        self.ball_geom = model.geom(BALL_NAME).id
        self.ground_geom = model.geom(GROUND_NAME).id
        self.plate_geom = model.geom(PLATE_NAME).id
        ball_joint = model.joint(BALL_NAME)
        self.ball_qpos = int(model.jnt_qposadr[ball_joint.id])
        self.ball_dof = int(model.jnt_dofadr[ball_joint.id])
        self.data.qpos[:6] = q
        self.data.qpos[self.ball_qpos : self.ball_qpos + 3] = scenario.fly_position
        self.data.qpos[self.ball_qpos + 3 : self.ball_qpos + 7] = [1.0, 0.0, 0.0, 0.0]
        model.body_gravcomp[self.ball_body] = 1.0
        if scenario.fly_motion == "toss":  # thrown: it falls under the scenario's gravity
            model.body_gravcomp[self.ball_body] = 1.0 - scenario.gravity / EARTH_GRAVITY
        self.ball = MujocoBall()
        self._drive(0.0)
        mujoco.mj_forward(model, self.data)
        self.servo = JointServo(self.robot, q, self.perturbation.delay_periods)
        self.q = np.array(q, dtype=float)
        self.t = 0.0
        self.periods = 0
        self.peak_torque_ratio: float | None = 0.0
        self.touching = False
        self._phase = Phase.SETUP
        self._pending: list[Instant] = []  # held back while the ball is in contact
        self._touch: Instant | None = None
        self._noise = np.random.default_rng(self.perturbation.seed)
        self.quiet_periods: QuietPeriods | None = None  # the periods compiled (None: in Python)
        self.braked: np.ndarray | None = None  # the joints the brakes hold (None: released)
        if self.compiled and scenario.motion is None:  # the compiled periods' ball hovers
            numbers = (_PLATE_CORNER, NEAR, NEAR_MEDIUM, MEDIUM_TICKS, REST_SPEED)
            self.quiet_periods = QuietPeriods(self, *numbers, runaway_speeds())

    def _perturb(self, model: mujoco.MjModel) -> None:
        """Scale the executed arm's friction and rotor inertia, in this copy of the model.

        The swatter's mass is scaled in the model built (:func:`build_model`).
        """
        p = self.perturbation
        if p.damping == 1.0 and p.armature == 1.0:
            return
        model.dof_damping[:6] *= p.damping
        model.dof_armature[:6] *= p.armature
        mujoco.mj_setConst(model, self.data)  # the quantities derived from the inertia

    # -- the state --------------------------------------------------------------
    def _drive(self, t: float) -> None:
        """A moving fly not yet touched: the ball on its motion's path at time t [s]."""
        if self.scenario.motion is not None and self.ball.state is BallState.WAITING:
            put_ball(self.data, self.ball_qpos, self.ball_dof, *self.scenario.motion.state(t))

    def _ball_position(self) -> np.ndarray:
        return self.data.qpos[self.ball_qpos : self.ball_qpos + 3].copy()

    def _ball_velocity(self) -> np.ndarray:
        return self.data.qvel[self.ball_dof : self.ball_dof + 3].copy()

    def _instant(self, t: float, impact: bool = False) -> Instant:
        data = self.data
        return Instant(
            t, data.qpos[:6].copy(), data.qvel[:6].copy(), self._ball_position(),
            self._ball_velocity(), impact=impact, phase=self._phase,
        )  # fmt: skip

    def _arm_touch(self) -> float | None:
        """The closing speed of the ball's contact with the arm's moving bodies [m/s] (None: none).

        The largest over its contacts now: the speed at which the touching
        point of the other body moves into the ball along the contact normal.
        """
        model, data = self.model, self.data
        closing: float | None = None
        v_ball = self._ball_velocity()
        twist = np.zeros(6)
        for k in range(data.ncon):
            pair = data.contact.geom[k]
            if self.ball_geom not in pair:
                continue
            other = int(pair[1] if pair[0] == self.ball_geom else pair[0])
            if model.geom_bodyid[other] == 0:  # the ground or the base: they do not strike
                continue
            normal = data.contact.frame[k][:3]  # from geom 1 to geom 2
            into_ball = normal if pair[0] == other else -normal
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, other, twist, 0)
            arm = twist[3:] + cross(twist[:3], data.contact.pos[k] - data.geom_xpos[other])
            speed = float((arm - v_ball) @ into_ball)
            closing = speed if closing is None else max(closing, speed)
        return closing

    def _near(self, dt: float, slack: float = NEAR) -> bool:
        """Could the ball and the plate meet within the next ``dt`` [s] (``slack`` [m] to spare)?"""
        if self.ball.state is BallState.RESTING:
            return False
        if self.touching:
            return True
        data = self.data
        centre = data.geom_xpos[self.plate_geom]
        ball = self._ball_position()
        ball_speed = np.linalg.norm(self._ball_velocity())
        sphere_gap = np.linalg.norm(ball - centre) - _PLATE_CORNER - WORLD.ball_radius
        # first a bound from the joint speeds alone, which saves the plate's velocity when far
        fastest = self.plate_reach * float(np.abs(data.qvel[:6]).sum()) + ball_speed
        if sphere_gap > 2.0 * fastest * dt + slack:
            return False
        # the fastest the gap can close: the plate's centre against the ball, its corners'
        # rotation; twice that over the period, for the accelerations
        twist = np.zeros(6)  # (angular, linear) at the plate's centre, world axes
        mujoco.mj_objectVelocity(
            self.model, data, mujoco.mjtObj.mjOBJ_GEOM, self.plate_geom, twist, 0
        )
        relative = np.linalg.norm(twist[3:] - self._ball_velocity())
        reach = 2.0 * (relative + np.linalg.norm(twist[:3]) * _PLATE_CORNER) * dt + slack
        if sphere_gap > reach:
            return False  # not even the plate's bounding sphere comes within reach
        rotation = data.geom_xmat[self.plate_geom].reshape(3, 3)
        gap = plate_ball_distance(
            ball, rotation, centre, WORLD.ball_radius, WORLD.plate_half_extents
        )
        return bool(gap < reach)

    # -- one period ---------------------------------------------------------------
    def step(
        self, dt: float, qd: np.ndarray, phase: Phase, acceleration: np.ndarray | None = None
    ) -> list[Instant]:
        """Run [t, t + dt]: one servo torque, then MuJoCo's steps; the instants to record.

        It runs in the compiled core (:mod:`~flyswatter.physics.mujoco.periods`) if ``compiled``.
        """
        self._phase = phase  # what the period's instants are recorded with
        out: list[Instant] = []
        a = np.zeros(6) if acceleration is None else acceleration
        ran = self.quiet_periods.period(dt, qd, a, phase) if self.quiet_periods else None
        if ran is not None:
            return ran
        data = self.data
        self._emit(out, self._instant(self.t))
        q, v = data.qpos[:6].copy(), data.qvel[:6].copy()
        perturbation = self.perturbation
        if perturbation.joint_noise > 0.0:  # the encoders' reading
            q = q + self._noise.normal(0.0, perturbation.joint_noise, 6)
        # the drive: the torque clipped to the motors' limits, and late by the delay
        applied, ratio = self.servo.drive(q, v, self.servo.torque(q, v, qd, a, dt))
        if self.braked is None:  # braked, the motors are off: nothing is asked of them
            self.peak_torque_ratio = max(self.peak_torque_ratio or 0.0, ratio)
        data.ctrl[:] = applied if self.braked is None else 0.0
        self._steps(dt, self._near(dt), 0, out)
        self._end_period(dt)
        return out

    def hold(self, dt: float, until: float) -> tuple[Instants, list[Instant]] | None:
        """The quiet periods of the arm held at rest, at once (:meth:`Physics.hold`)."""
        return None if self.quiet_periods is None else self.quiet_periods.hold(dt, until)

    def runaway(self) -> str | None:
        """Why the arm has run away (:func:`~flyswatter.physics.mujoco.brakes.runaway`), or None."""
        return None if self.braked is not None else runaway(self.data)

    def brake(self) -> None:
        """The brakes on: the arm held where it is, its motors off, from now on.

        Every step after ends with it there, at rest (the ball still meets it).
        """
        self.braked = self.data.qpos[:6].copy()
        self.data.qvel[:6] = 0.0
        self.quiet_periods = None
        mujoco.mj_forward(self.model, self.data)

    def _resume(self, dt: float, run: QuietRun, out: list[Instant]) -> None:
        """Finish the period a compiled run handed back after its step ``run.ticks``."""
        handed: QuietRun | None = run
        while handed is not None:  # each step handed back seen here, the others compiled
            t = self.t + handed.ticks * (self.fine_step if run.fine else self.coarse_step)
            flying = self.ball.state is BallState.FLYING  # since the step's start
            self._after_step(t, handed.step, handed.before if flying else None, out)
            assert self.quiet_periods is not None
            handed = self.quiet_periods.steps(dt, handed)
        self._end_period(dt)

    def _end_period(self, dt: float) -> None:
        self.t = (self.periods + 1) * dt
        self.periods += 1
        self.q = self.data.qpos[:6].copy()

    def _steps(self, dt: float, fine: bool, k: int, out: list[Instant]) -> None:
        """MuJoCo's steps of the period from its step ``k`` on (``fine``: near the ball)."""
        model, data = self.model, self.data
        unit = self.fine_step if fine else self.coarse_step
        ticks = max(1, round(dt / unit))  # the period in steps of ``unit``
        medium = MEDIUM_TICKS * self.fine_step
        while k < ticks:
            # near the ball, the 10 us step only within a medium step's reach of a touch
            n = 1
            if fine and k + MEDIUM_TICKS <= ticks and not self._near(medium, NEAR_MEDIUM):
                n = MEDIUM_TICKS
            h = n * unit
            model.opt.timestep = h
            self._drive(self.t + k * unit)
            flying = self.ball.state is BallState.FLYING  # since the step's start
            before = (self._ball_position(), self._ball_velocity()) if flying else None
            mujoco.mj_step(model, data)
            if self.braked is not None:  # the brakes hold the joints where they were
                data.qpos[:6], data.qvel[:6] = self.braked, 0.0
            k += n
            # the contacts of the state now (mj_step's are of an RK4 stage): a link or
            # the handle may touch the ball anywhere, the plate only where it is fine
            mujoco.mj_kinematics(model, data)
            mujoco.mj_collision(model, data)
            self._after_step(self.t + k * unit, h, before, out)

    def _after_step(
        self,
        t: float,
        h: float,
        before: tuple[np.ndarray, np.ndarray] | None,
        out: list[Instant],
    ) -> None:
        """The events of the step [t - h, t]: a touch beginning or ending, a landing."""
        self._contact_events(t, out)
        if before is not None and self.ball.state is BallState.FLYING:
            self._landing(t - h, h, before, out)

    @property
    def at_rest(self) -> bool:
        """Every joint slower than REST_SPEED: a stopped arm has stopped coasting."""
        return bool(np.all(np.abs(self.data.qvel[:6]) < REST_SPEED))

    def finish(self) -> list[Instant]:
        """The instants still held back (a contact that had not ended), the ball's velocity now."""
        out: list[Instant] = []
        self._release(out)
        return out

    def _release(self, out: list[Instant]) -> None:
        """End the contact in progress: its touch (with the ball's velocity now), the rest."""
        self.touching = False
        if self._touch is not None:
            out.append(dataclasses.replace(self._touch, ball_velocity=self._ball_velocity()))
        out.extend(self._pending)
        self._touch, self._pending = None, []

    def _emit(self, out: list[Instant], instant: Instant) -> None:
        (self._pending if self._touch is not None else out).append(instant)

    def _contact_events(self, t: float, out: list[Instant]) -> None:
        """A touch beginning or ending at t (the contacts of the state at t).

        A touch is an impact if it is the ball's first, or if the arm closes on
        the ball faster than IMPACT_SPEED; slower ones are the ball resting or
        rolling on the plate, not struck again. An impact's instant is held
        back until its contact ends, to carry the velocity the ball leaves with.
        """
        if self.ball.state is BallState.RESTING:
            return
        closing = self._arm_touch()
        if closing is not None and not self.touching:
            self.touching = True
            first = self.ball.state is BallState.WAITING
            if first or closing > IMPACT_SPEED:
                self._touch = self._instant(t, impact=True)
                self.ball.impacts += 1
            if first:
                self.ball.state = BallState.FLYING
                # from now on the ball feels the scenario's gravity, the arm Earth's
                self.model.body_gravcomp[self.ball_body] = (
                    1.0 - self.scenario.gravity / EARTH_GRAVITY
                )
        elif closing is None and self.touching:
            self._release(out)

    def _landing(
        self, t: float, h: float, before: tuple[np.ndarray, np.ndarray], out: list[Instant]
    ) -> None:
        """The ball's centre crossing z = radius within the step [t, t + h]: its landing.

        The free flight from the step's start says when it reaches z = radius:
        the ground's stiff contact may bounce it back within a coarse step, so
        the state at the step's end alone could miss the touch.
        """
        r = WORLD.ball_radius
        position, velocity = before
        g = self.scenario.gravity
        if position[2] - r > abs(velocity[2]) * h - 0.5 * g * h * h:  # cannot get down there
            return
        s, landing = ballistics.landing_point(position, velocity, g, r)
        if s > h and self._ball_position()[2] > r:
            return
        s = min(s, h)
        landing = ballistics.position_at(position, velocity, self.scenario.gravity, s)
        landing[2] = r
        if self.touching:  # it lands in a contact: the contact ends with its flight
            self._release(out)
        self.ball.state = BallState.RESTING
        self.ball.landing_position = landing
        instant = Instant(
            t + s, self.data.qpos[:6].copy(), self.data.qvel[:6].copy(), landing, np.zeros(3),
            phase=self._phase,
        )  # fmt: skip
        self._emit(out, instant)
        # the basket holds it: out of the world, at rest where it landed
        self.model.body_gravcomp[self.ball_body] = 1.0
        self.data.qpos[self.ball_qpos : self.ball_qpos + 3] = landing
        self.data.qvel[self.ball_dof : self.ball_dof + 6] = 0.0
        self.model.geom_contype[self.ball_geom] = 0
