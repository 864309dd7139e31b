"""The motions of a precise plan: approach, follow-through and return.

For a hit candidate, Ruckig's time-optimal, jerk-limited motion from the
start to the hit state (position, velocity and a braking acceleration that
makes the plate fall behind the ball), its end moved to the middle of a
control period; a time-optimal brake after the contact (the follow-through);
and the return to the start. A low hit from below can also be approached
through a pre-hit pose on the hit's own line (:meth:`HitMotions.pre_hit_approach`).

A plan made while the arm runs a committed motion (:class:`MovingStart`) keeps that
motion until the plan takes effect and continues from the state it is in then: Ruckig
from that position, velocity and acceleration to the hit state, its contact no sooner
than the aim.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flyswatter.config import UR10, PreciseConfig
from flyswatter.model import ur_inverse
from flyswatter.model.dynamics import _compiled_core, doubles
from flyswatter.model.geometry import T_TIP_TOOL0
from flyswatter.model.robot import SwatterRobot, rotation_exp
from flyswatter.planning.precise.candidates import Candidate
from flyswatter.planning.precise.hit_states import unwrap_towards
from flyswatter.safety.interval_proof import Motion
from flyswatter.trajectories.ruckig_motion import (
    KinematicLimits,
    RuckigTrajectory,
    TrajectoryError,
    time_optimal,
    trajectory_errors,
)
from flyswatter.trajectories.trajectory import ChainedTrajectory, head_of

ACCELERATION_MARGIN = 0.9  # the hit's joint accelerations stay below this share of the limits
HIT_ACCELERATION_SCALES = (1.0, 0.5, 0.25)  # braking at the hit tried in turn, then none
# The pre-hit pose's line stretch, as a share of the time the fastest joint needs to reach
# its hit speed at its acceleration limit: a longer stretch starts lower (the line comes
# from below), a shorter one leaves Ruckig's run-up less of the line to follow. On the
# report's fly (-1.3, 0, 0.3), 0.25, 0.5 and 0.75 each give a clear approach, 1.0 none.
PRE_HIT_SHARE = 0.5
ALIGNMENT_TRIES = 3  # control-period middles tried for the contact
ALIGNMENT_TOLERANCE = 1e-9  # [s]
PEAK_SLACK = 1e-12  # relative: a continued piece's exact peaks may reach its limits by rounding


@dataclass(frozen=True)
class MovingStart:
    """The arm under way: a committed approach kept until ``time``, and the arm's state then.

    Attributes:
        head: the committed approach's pieces until ``time`` (:func:`head_of`).
        time: when the new plan takes effect [s, from the motion's start].
        q, qd, qdd: the arm's planned state then [rad, rad/s, rad/s^2].
        contact: the new plan's contact is no sooner than this [s] (its aim).
    """

    head: tuple[Any, ...]
    time: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    contact: float

    @classmethod
    def of(cls, approach: Any, time: float, contact: float) -> MovingStart:
        """The start of a plan taking over ``approach`` at ``time`` [s], aiming at ``contact``."""
        q, qd, qdd = approach.at_time(time)
        return cls(head_of(approach, time), float(time), q, qd, qdd, float(contact))


class HitMotions:
    """The trajectories of a hit, for one robot model, configuration and limits.

    Args:
        robot: the model (its Jacobians and accelerations at the hit).
        config: the control period and the separation acceleration.
        limits: Ruckig's speed, acceleration and jerk limits.
    """

    def __init__(self, robot: SwatterRobot, config: PreciseConfig, limits: KinematicLimits) -> None:
        self.robot, self.config, self.limits = robot, config, limits
        self.lower = np.asarray(UR10.position_lower)
        self.upper = np.asarray(UR10.position_upper)
        self._acceleration = doubles(limits.acceleration)

    def hit_acceleration(self, candidate: Candidate, gravity: float) -> np.ndarray:
        """Joint accelerations at the hit [rad/s^2] that make the plate fall behind the ball.

        The tip's linear acceleration is the ball's (gravity) minus
        ``separation_acceleration`` along the normal, with no tilt/roll
        acceleration: the five hit tasks once more, at the acceleration level,
        ``J5 qdd = a5 - J5dot qd`` (min-norm), scaled into the acceleration limits;
        in the compiled core (``TipAcceleration.hit_acceleration``; the NumPy form is
        ``tests/reference/hit_accelerations.py``).
        """
        normal = candidate.ballistic.direction
        # a ball thrown downwards gains speed along the normal: the plate brakes the more
        separation = self.config.separation_acceleration + max(0.0, gravity * normal[2])
        a_tip = np.array([0.0, 0.0, gravity]) - separation * normal
        return self.robot.tip_accelerations.hit_acceleration(
            doubles(candidate.q), doubles(candidate.qd), doubles(a_tip), self._acceleration,
            ACCELERATION_MARGIN,
        )  # fmt: skip

    def approach(
        self,
        q_start: np.ndarray,
        candidate: Candidate,
        gravity: float,
        start: MovingStart | None = None,
    ) -> tuple[RuckigTrajectory | ChainedTrajectory, np.ndarray]:
        """The time-optimal motion to the hit state, and the hit's joint acceleration.

        Its duration is stretched to the middle of the next control period
        (:meth:`aligned`). Ruckig refuses a target whose acceleration would push a joint
        past its speed limit; then a weaker one is tried (``HIT_ACCELERATION_SCALES``), then
        none (the follow-through check says whether it suffices): one call into the
        compiled core (``hit_approach``). From a ``start`` under way: its head, then
        Ruckig from its state, the contact no sooner than its aim.
        """
        if start is not None:
            return self._continued(start, candidate, gravity)
        braking = self.hit_acceleration(candidate, gravity)
        dt = self.config.control_period
        with trajectory_errors():
            motion, qdd_hit = _compiled_core().hit_approach(
                doubles(q_start), doubles(candidate.q), doubles(candidate.qd), braking,
                HIT_ACCELERATION_SCALES, *self.limits.core(), dt, ALIGNMENT_TOLERANCE,
                ALIGNMENT_TRIES,
            )  # fmt: skip
        return RuckigTrajectory(motion), qdd_hit

    def _continued(
        self, start: MovingStart, candidate: Candidate, gravity: float
    ) -> tuple[ChainedTrajectory, np.ndarray]:
        """The head of ``start``, then Ruckig from its state to the hit state (see approach)."""
        braking = self.hit_acceleration(candidate, gravity)
        least = start.contact - start.time
        # a head re-timed within the torques may be accelerating beyond the planning
        # limits: Ruckig may keep that acceleration, which the proofs then bound it by
        limits = KinematicLimits(
            self.limits.velocity,
            np.maximum(self.limits.acceleration, np.abs(start.qdd)),
            self.limits.jerk,
        )
        for scale in (*HIT_ACCELERATION_SCALES, 0.0):
            qdd_hit = scale * braking
            try:
                rest = self.aligned(
                    (start.q, start.qd, start.qdd), (candidate.q, candidate.qd, qdd_hit),
                    limits, offset=start.time, least=least,
                )  # fmt: skip
            except TrajectoryError:
                continue
            speed, acceleration = rest.peak_rates()
            slack = 1.0 + PEAK_SLACK
            if np.any(speed > limits.velocity * slack) or np.any(
                acceleration > limits.acceleration * slack
            ):
                continue  # Ruckig braked through its limits from this state
            rest.acceleration_limit = limits.acceleration * slack  # what the peaks keep to
            return ChainedTrajectory((*start.head, rest)), qdd_hit
        raise TrajectoryError("no approach within the limits from the motion under way")

    def aligned(
        self,
        start: tuple[np.ndarray, np.ndarray, np.ndarray],
        target: tuple[np.ndarray, np.ndarray, np.ndarray],
        limits: KinematicLimits,
        offset: float = 0.0,
        least: float | None = None,
    ) -> RuckigTrajectory:
        """Ruckig's motion between two states, its end moved to the middle of a control period.

        ``start`` and ``target`` are each (q, qd, qdd). The end is the contact, at
        ``offset`` [s] plus the trajectory's duration.

        The simulator commands one joint velocity per period, and the period
        that holds the contact runs at the hit velocity itself. With the
        contact in its middle, the touch of the executed motion stays inside
        that period (the executed arm is off the plan there by at most
        A (dt/2)^2 / 2), and the accelerations the episode measures around it
        are the plan's. Ruckig's ``minimum_duration`` stretches the
        time-optimal motion to it (at most one period later); if Ruckig
        cannot end exactly there, the next middles are tried
        (``ALIGNMENT_TRIES``). The motion lasts at least ``least`` [s] if given.
        In the compiled core (``ruckig_aligned``; the Python form is
        ``tests/reference/hit_motions.py``).

        Raises:
            TrajectoryError: no aligned trajectory.
        """
        with trajectory_errors():
            motion = _compiled_core().ruckig_aligned(
                *map(doubles, start), *map(doubles, target), *limits.core(),
                self.config.control_period, float(offset), ALIGNMENT_TOLERANCE, ALIGNMENT_TRIES,
                None if least is None else float(least),
            )  # fmt: skip
        return RuckigTrajectory(motion)

    def pre_hit_approach(
        self, q_start: np.ndarray, candidate: Candidate, qdd_hit: np.ndarray
    ) -> ChainedTrajectory | None:
        """An approach that stops at a pre-hit pose on the hit's own line first.

        A time-optimal approach from afar to a low hit that comes from below
        can swing the wrist through the ground on its way. This one first
        brings the arm to rest where the swatter would be a time T before
        contact if its last motion were the hit's own screw (the tip's
        velocity along the normal, the spin about it) decelerating uniformly
        backwards, i.e. the hit placement moved back by the hit twist times
        T / 2; then Ruckig's run-up from there to the hit state. T is
        ``PRE_HIT_SHARE`` times max_i |qd_i| / A_i, the time the joints need
        to gain their hit speeds at their acceleration limits. The stop makes
        it slower, so the planner tries it only for a candidate whose direct
        approach fails the ground check, and puts it back in line at its own
        contact time.

        Returns:
            The two-piece approach, or None when the pre-hit pose has no IK
            solution on the hit's branch, or one that is farther from the
            linear guess ``q - qd T / 2`` than that guess is from the hit pose
            (the line crosses a singularity or leaves the branch), or Ruckig
            finds no trajectory.
        """
        q, qd = candidate.q, candidate.qd
        duration = PRE_HIT_SHARE * float(np.max(np.abs(qd) / self.limits.acceleration))
        twist = self.robot.tip_jacobian(q) @ qd  # [v; omega], world axes at the tip
        tip = self.robot.tip_placement(q)
        T_world_tip = np.eye(4)
        T_world_tip[:3, :3] = rotation_exp(-0.5 * duration * twist[3:]) @ tip.rotation
        T_world_tip[:3, 3] = tip.translation - 0.5 * duration * twist[:3]
        solutions, valid = ur_inverse.inverse_kinematics(T_world_tip @ T_TIP_TOOL0)
        if not valid[candidate.branch]:
            return None
        q_pre = unwrap_towards(solutions[candidate.branch], q, self.lower, self.upper)
        step = 0.5 * duration * qd
        if np.max(np.abs(q_pre - (q - step))) > np.max(np.abs(step)):
            return None
        zero = np.zeros_like(q)
        try:
            to_pre = time_optimal(q_start, zero, q_pre, zero, self.limits)
            run_up = self.aligned(
                (q_pre, zero, zero), (q, qd, qdd_hit), self.limits, offset=to_pre.duration
            )
            return ChainedTrajectory((to_pre, run_up))
        except TrajectoryError:
            return None

    def motion(
        self,
        q_start: np.ndarray,
        candidate: Candidate,
        approach: RuckigTrajectory | ChainedTrajectory,
        qdd_hit: np.ndarray,
    ) -> Motion:
        """The approach, the brake after contact (the follow-through) and the return.

        The brake is Ruckig's time-optimal stop from the hit state, the return Ruckig's
        motion from where it stops to rest at the start: one call into the compiled core
        (``brake_and_return``).
        """
        with trajectory_errors():
            brake, back = _compiled_core().brake_and_return(
                doubles(candidate.q), doubles(candidate.qd), doubles(qdd_hit), doubles(q_start),
                *self.limits.core(),
            )  # fmt: skip
        return Motion(approach, RuckigTrajectory(brake), RuckigTrajectory(back))
