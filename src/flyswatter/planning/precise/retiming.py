"""Torque-limited time scaling: the chosen approach path, run as fast as the motors allow.

Precise mode's approach is Ruckig's time-optimal motion under a box of
accelerations (15 rad/s^2 on every joint). That box is not the UR10's limit;
its torques are, and what they allow depends on the pose. :class:`TorqueRetiming`
keeps the approach's path (the same configurations, so the same places for
the arm and the swatter) and re-times it with TOPP-RA, from rest to the hit
state exactly, under

* the joint speeds, ``VELOCITY_SHARE`` of the planning limits;
* the motors' torques, ``TORQUE_SHARE`` of what a plan may use (the UR10's less the
  feedback's headroom), from Pinocchio's
  inverse dynamics (RNEA: the swatter and the rotor inertia, Earth gravity).
  The drives' viscous friction D qd is first order in the path speed, which
  TOPP-RA's second-order torque form cannot hold; it is taken off the limits
  at the planning speeds (D_i times the speed limit i), which is conservative.

The path is the approach sampled at ``PATH_SAMPLES`` instants and
parametrised by its joint-space arc length (the approach's own time would
make the path's tangent vanish at the start, where Ruckig leaves rest with
zero acceleration, and TOPP-RA's grid cannot then leave rest at all). Its
end tangent is the hit velocity's direction, so the path speed
|qd_hit| / length there gives the hit velocity. A short rest before the
motion puts the contact in the middle of a control period, as
:meth:`~flyswatter.planning.precise.motions.HitMotions.aligned` does for
Ruckig's.

The result (:class:`~flyswatter.trajectories.path_timing.PathTiming`) is a motion like any
other: the planner checks it with the same proofs (its own acceleration bound
between samples, its exact speed bound and position extrema) and the same
torque measurement as the episode's, and keeps Ruckig's approach when the
re-timed one fails a check or is not sooner.

The time scaling is TOPP-RA's as the ``toppra`` package computes it, in the
compiled core (:class:`~flyswatter.planning.precise.time_scaling.TorqueTimeScaling`):
one call per path, with the same speeds.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import PPoly

from flyswatter.config import UR10, PreciseConfig
from flyswatter.model.dynamics import InverseDynamics, _compiled_core, doubles
from flyswatter.model.robot import SwatterRobot
from flyswatter.planning.precise.time_scaling import TorqueTimeScaling
from flyswatter.trajectories.path_timing import PathTiming, TrajectoryTail
from flyswatter.trajectories.ruckig_motion import KinematicLimits, RuckigTrajectory
from flyswatter.trajectories.trajectory import ChainedTrajectory, JointTrajectory

PATH_SAMPLES = 200  # of the approach, for the path's spline
GRIDPOINTS = 200  # TOPP-RA's grid on the path
# TOPP-RA holds its constraints at the grid points; between them the exact bounds of
# PathTiming are checked against the full planning limits, which this share leaves room for
VELOCITY_SHARE = 0.99
# of the torques a plan may use (the UR10's less the feedback's headroom); the checks allow
# 0.995 of them as the episode measures them
TORQUE_SHARE = 0.97
MIN_GAIN = 1e-3  # [s]: a re-timing that is not this much sooner is not used
END_TOLERANCE = 1e-9  # [rad/s]: the re-timed end velocity is the planned one
# [s] of Ruckig's approach kept at its end: the hit state is reached with Ruckig's
# acceleration there (the plate's braking at contact), which a torque-driven arm's
# feed-forward needs continuous through the contact period
TAIL = 0.04
REJOIN_SLACK = 1e-9  # [s]: see rejoins


def path_spline(knots: np.ndarray, waypoints: np.ndarray, end_slope: np.ndarray) -> PPoly:
    """The path's cubic spline: natural at its start, of slope ``end_slope`` at its end.

    Through ``waypoints`` (n, 6) at ``knots`` (n,), with no second derivative at the
    start and the slope ``end_slope`` (6,) at the end: scipy's
    ``CubicSpline(knots, waypoints, bc_type=("natural", (1, end_slope)))``, the same
    coefficients to the last bit, computed in the compiled core
    (``natural_clamped_spline``: its tridiagonal system solved as LAPACK's dgtsv solves it)
    without CubicSpline's checks and conversions around it; scipy's ``PPoly`` evaluates it.
    """
    knots = doubles(knots)
    coefficients = _compiled_core().natural_clamped_spline(
        knots, doubles(waypoints), doubles(end_slope)
    )
    return PPoly.construct_fast(coefficients, knots)


def rejoins(approach: ChainedTrajectory) -> float:
    """When a re-timed approach has rejoined the motion it was re-timed from [s].

    From its tail's start on, the re-timed motion runs through that motion's
    configurations: Ruckig's tail, then the same brake, return and rest. The time given is
    ``REJOIN_SLACK`` after that start, past the rounding of the sums of the pieces' lengths.
    """
    return approach.duration - approach.pieces[-1].duration + REJOIN_SLACK


class TorqueRetiming:
    """Re-times approaches for one robot model, configuration and planning limits."""

    def __init__(self, robot: SwatterRobot, config: PreciseConfig, limits: KinematicLimits):
        self.robot, self.config, self.limits = robot, config, limits
        self.velocity = np.asarray(limits.velocity, float)
        damping = np.asarray(UR10.joint_damping) * self.velocity
        share = TORQUE_SHARE * (1.0 - config.torque_headroom)
        self.torque = share * np.asarray(UR10.torque, float) - damping
        # the links' and rotors' torques alone: the friction is taken off the limits above
        self.rigid = InverseDynamics(robot.model, np.zeros(robot.model.nv), UR10.torque)
        self._time_scaling: TorqueTimeScaling | None = None

    def load(self) -> None:
        """Build the time scaling now rather than at the first re-timing."""
        self._scaling()

    def __call__(self, approach: JointTrajectory) -> ChainedTrajectory | None:
        """The approach re-timed within the torques, to the same hit state; None if not.

        Its path up to ``TAIL`` before contact is re-timed, and its last ``TAIL``
        kept as it is (:class:`~flyswatter.trajectories.path_timing.TrajectoryTail`). A direct
        approach is re-timed from its start. One through a pre-hit pose stops
        there, a corner of its path: only its run-up from the pre-hit pose is
        re-timed, after the same Ruckig motion to that pose. The result is a
        chain: [the motion to the pre-hit pose,] the re-timed part, the tail.

        None when TOPP-RA finds no time scaling, when the result is not at least
        ``MIN_GAIN`` sooner, or when its exact speed bound exceeds the planning
        limits or its end misses the hit velocity.
        """
        before: tuple = ()
        run_up = approach
        if isinstance(approach, ChainedTrajectory):
            *earlier, run_up = approach.pieces
            before = tuple(earlier)
        offset = float(sum(piece.duration for piece in before))
        junction = run_up.duration - TAIL
        if junction <= 0.0 or not isinstance(run_up, RuckigTrajectory):
            return None
        q_junction, qd_junction, _ = run_up.at_time(junction)
        tail = TrajectoryTail(run_up, junction)
        timed = self.retime(run_up, junction, q_junction, qd_junction, offset + tail.duration)
        if timed is None:
            return None
        return ChainedTrajectory((*before, timed, tail))

    def retime(
        self,
        approach: JointTrajectory,
        duration: float,
        q_end: np.ndarray,
        qd_end: np.ndarray,
        after: float = 0.0,
    ) -> PathTiming | None:
        """The approach's first ``duration`` [s], rest to (q_end, qd_end), re-timed.

        Its end plus ``after`` [s] (the rest of the approach, before and after it)
        falls in the middle of a control period.
        """
        times = np.linspace(0.0, duration, PATH_SAMPLES)
        q = approach.sample(times)[0]
        q[-1] = q_end
        steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
        keep = np.concatenate([[True], steps > 1e-12])
        q = q[keep]
        arc = np.concatenate([[0.0], np.cumsum(steps[keep[1:]])])
        length, end_speed_norm = float(arc[-1]), float(np.linalg.norm(qd_end))
        if length <= 0.0 or end_speed_norm <= 0.0 or len(arc) < 4:
            return None
        s = arc / length
        s[-1] = 1.0
        tangent = np.asarray(qd_end, float) * (length / end_speed_norm)
        # the spline that toppra's SplineInterpolator built from the same knots and ends
        path = path_spline(s, q, tangent)
        gridpoints = self._grid(s)
        end_speed = end_speed_norm / length
        speeds = self._scaling().speeds(path, gridpoints, end_speed)
        if speeds is None or not np.all(np.isfinite(speeds)):
            return None
        speeds = np.maximum(np.asarray(speeds, float), 0.0)
        speeds[0], speeds[-1] = 0.0, end_speed
        try:
            timing = PathTiming(path, gridpoints, speeds)
        except ValueError:
            return None
        dt = self.config.control_period
        end = after + timing.duration
        target = (math.ceil(end / dt - 0.5) + 0.5) * dt
        timing = PathTiming(path, gridpoints, speeds, hold=target - end)
        if timing.duration > duration - MIN_GAIN:
            return None
        if np.any(timing.speed_bound() > self.velocity * (1.0 + 1e-12)):
            return None
        _, qd_timed, _ = timing.at_time(timing.duration)
        if np.max(np.abs(qd_timed - qd_end)) > END_TOLERANCE:
            return None
        return timing

    def _scaling(self) -> TorqueTimeScaling:
        """The time scaling of the speed and torque limits, built once.

        It holds the limits only: each path has its own grid and coefficients.
        """
        if self._time_scaling is None:
            velocity = VELOCITY_SHARE * self.velocity
            self._time_scaling = TorqueTimeScaling(
                self.rigid,
                np.stack([-velocity, velocity], axis=1),
                np.stack([-self.torque, self.torque], axis=1),
            )
        return self._time_scaling

    @staticmethod
    def _grid(knots: np.ndarray) -> np.ndarray:
        """TOPP-RA's grid: the path's knots and ``GRIDPOINTS`` even steps together.

        The knots are dense where the approach moved slowly (leaving rest), which
        is where its path bends most per unit of length; even steps cover the rest.
        """
        return np.union1d(knots, np.linspace(0.0, 1.0, GRIDPOINTS))
