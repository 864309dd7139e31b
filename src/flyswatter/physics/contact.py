"""When does the swatter touch the ball? The two contact models.

Both look at one control period [t, t + dt] during which the joints move at
the constant commanded velocity, q(s) = q + qd s, and return the time of the
first touch in it, or None.

* :class:`SeedContact` -- the report's test at each period's start:
  per-axis |ball - tip| < ball radius + 0.1 m, during the hit sequence. The
  report runs it every period and, each time it holds, sets the ball's
  velocity to the paddle's again: the ball rides ahead of the paddle from
  the first touch until the hit sequence ends, and leaves with the paddle's
  velocity of that last period. (Tested once only, the box fires well
  before the planned contact, while the paddle is still accelerating, and
  the report's landings could not have come out as close as they did.)
* :class:`PlateContact` -- the plate box against the ball sphere, tested
  continuously: the exact swatter pose FK(q + qd s) is followed through the
  period and the first touch found by bisection on the signed distance. A
  period whose starting gap is more than the plate and the ball can close in
  it (:meth:`PlateContact.closing_bound`) is clear without a search.
"""

from __future__ import annotations

import abc

import numpy as np

from flyswatter.config import WORLD
from flyswatter.model.geometry import SWATTER_LENGTH, plate_ball_distance
from flyswatter.model.robot import SwatterRobot
from flyswatter.physics.ball import Ball, BallState, resolve_impact
from flyswatter.trajectories.trajectory import Phase

BISECTION_TOLERANCE = 1e-9  # [s] on the contact time
SUBSTEPS = 4  # distance samples per period before bisection (no tunnelling at < 6 m/s)


def seed_contact(ball_center: np.ndarray, tip_position: np.ndarray, tolerance: float) -> bool:
    """The report's test: |ball - tip|_i < tolerance on all three axes."""
    return bool(np.all(np.abs(np.asarray(ball_center) - np.asarray(tip_position)) < tolerance))


class ContactModel(abc.ABC):
    """Finds the first swatter-ball touch within a control period."""

    @abc.abstractmethod
    def first_contact(
        self,
        robot: SwatterRobot,
        q: np.ndarray,
        qd: np.ndarray,
        t: float,
        dt: float,
        ball: Ball,
        phase: Phase,
    ) -> float | None:
        """Time [s] in [t, t + dt] of the first touch, or None."""

    def ball_velocity_after(
        self, impact, ball: Ball, t: float, tip_velocity_world: np.ndarray, normal_world: np.ndarray
    ) -> np.ndarray | None:
        """The ball's velocity after a touch at t [m/s], or None if it is no impact."""
        return resolve_impact(impact, ball, t, tip_velocity_world, normal_world)


class SeedContact(ContactModel):
    """The report's per-axis tolerance box, sampled at the control period."""

    def __init__(self, tolerance: float, restrike: bool = True) -> None:
        self.tolerance = tolerance  # [m], ball radius + 0.1
        # False: the test fires once, for the waiting ball only (for comparison:
        # bench/seed_analysis.py)
        self.restrike = restrike

    def first_contact(self, robot, q, qd, t, dt, ball, phase):
        """t if the box test holds at the period's start of a hit-sequence period."""
        if phase != Phase.HIT or ball.state is BallState.RESTING:
            return None
        if not self.restrike and ball.state is not BallState.WAITING:
            return None
        tip = robot.tip_placement(q).translation
        return t if seed_contact(ball.position(t), tip, self.tolerance) else None

    def ball_velocity_after(self, impact, ball, t, tip_velocity_world, normal_world):
        """The report's transfer, whether the ball waits or already flies."""
        return impact.launch_velocity(tip_velocity_world, normal_world)


class PlateContact(ContactModel):
    """Exact plate-sphere contact, continuous over the period."""

    def __init__(self, half_extents: np.ndarray, ball_radius: float) -> None:
        self.half_extents = np.asarray(half_extents, float)
        self.ball_radius = ball_radius
        # [m]: no point of this plate is farther from a joint axis (SWATTER_LENGTH, for
        # this plate's half diagonal instead of the configured one)
        self.reach = (
            SWATTER_LENGTH - float(np.linalg.norm(WORLD.plate_half_extents))
            + float(np.linalg.norm(self.half_extents))
        )  # fmt: skip

    def distance(self, robot: SwatterRobot, q: np.ndarray, ball_center: np.ndarray) -> float:
        """Signed plate-ball distance at q [m]."""
        return self.distance_at(robot.tip_placement(q), ball_center)

    def distance_at(self, T_world_tip, ball_center: np.ndarray) -> float:
        """Signed plate-ball distance with the plate at ``T_world_tip`` (a pin.SE3) [m]."""
        return float(
            plate_ball_distance(
                ball_center, T_world_tip.rotation, T_world_tip.translation, self.ball_radius,
                self.half_extents,
            )
        )  # fmt: skip

    def _gap(self, robot, q, qd, t, s, ball) -> float:
        return self.distance(robot, q + qd * s, ball.position(t + s))

    def closing_bound(self, qd: np.ndarray, ball: Ball, t: float, dt: float) -> float:
        """How much the plate-ball gap can shrink in [t, t + dt] [m], at most.

        No plate point is farther than :attr:`reach` from a joint axis, so
        none moves faster than sum |qd_i| reach; the ball's speed in
        the period is at most its speed at t plus |g| dt (zero while it waits; a
        moving fly's own bound, :meth:`FlyPath.speed_bound
        <flyswatter.model.scenario.FlyPath.speed_bound>`, until its first touch).
        The gap outside the plate is the distance from the ball's centre to the
        nearest plate point, less the radius: it shrinks no faster than the two
        speeds added.
        """
        plate = float(np.abs(qd).sum()) * self.reach
        ball_speed = 0.0
        if ball.state is BallState.FLYING:
            ball_speed = float(np.linalg.norm(ball.velocity(t))) + abs(ball.gravity) * dt
        elif ball.state is BallState.WAITING and ball.motion is not None:
            ball_speed = ball.motion.speed_bound(t, dt)
        return (plate + ball_speed) * dt

    def first_contact(self, robot, q, qd, t, dt, ball, phase):
        """The first s in [0, dt] where the gap closes, to BISECTION_TOLERANCE."""
        if ball.state is BallState.RESTING:
            return None
        return self.first_contact_from(self.start_gap(robot, q, qd, t, ball), robot, q, qd, t, dt,
                                       ball)  # fmt: skip

    def start_gap(self, robot: SwatterRobot, q: np.ndarray, qd: np.ndarray, t: float,
                  ball: Ball) -> float:  # fmt: skip
        """The gap [m] at the start of the period [t, t + dt] from q with command qd."""
        return self._gap(robot, q, qd, t, 0.0, ball)

    def first_contact_from(
        self,
        gap: float,
        robot: SwatterRobot,
        q: np.ndarray,
        qd: np.ndarray,
        t: float,
        dt: float,
        ball: Ball,
    ) -> float | None:
        """:meth:`first_contact` of a period whose starting ``gap`` [m] is already measured.

        The ball is waiting or flying (a resting ball is never touched).
        """
        previous_s = 0.0
        if gap <= 0.0:
            # Already touching at the period start. For a flying ball that is an impact
            # only if the plate closes on it, which ball_velocity_after decides (it returns
            # None for a ball that moves away): the plate cannot pass through the ball.
            return t
        if gap > self.closing_bound(qd, ball, t, dt):
            return None  # too far to touch within the period
        for k in range(1, SUBSTEPS + 1):
            s = dt * k / SUBSTEPS
            if self._gap(robot, q, qd, t, s, ball) <= 0.0:
                lo, hi = previous_s, s
                while hi - lo > BISECTION_TOLERANCE:
                    mid = 0.5 * (lo + hi)
                    if self._gap(robot, q, qd, t, mid, ball) <= 0.0:
                        hi = mid
                    else:
                        lo = mid
                return t + hi
            previous_s = s
        return None


GAP_MARGIN = 1e-9  # [m]: a certified gap stays this far above zero (rounding's room)


class GapCertificate:
    """A plate-ball gap measured once, and the periods it proves clear of any touch.

    The gap g_c was measured at t_c with the arm at q_c. No plate point is
    farther than ``reach`` from a joint axis, so the plate has moved no more
    than reach times the joints' path since q_c (each joint's turn moves a
    point no more than its distance from the axis times the angle; the path is
    the sum of the periods' dt |qd|_1, at least |q - q_c|_1). The ball, in one
    flight, has moved no more than (t - t_c)(|v(t_c)| + |g| (t - t_c)) (its
    speed grows by |g| a second at most), and not at all while it waits. The
    gap, a distance to a convex box, shrinks no more than the two together, so
    a period whose end leaves

        g_c - reach path - ball's motion > GAP_MARGIN

    is one where every gap :meth:`PlateContact.first_contact` would measure is
    positive: it would find no touch. Valid for one flight of the ball (or its
    wait): a launch changes where the ball goes.

    Args:
        gap: g_c [m], measured at the start of the period [t, t + dt].
        qd: that period's command [rad/s] (the period it is measured for).
    """

    def __init__(self, gap: float, ball: Ball, t: float, qd: np.ndarray, dt: float) -> None:
        self.gap = gap
        self.t = t
        self.launch_time = ball.launch_time
        # [m/s]: the ball's speed at t_c (None: it waits and does not move)
        self.speed = (
            float(np.linalg.norm(ball.velocity(t))) if ball.launch_time is not None else None
        )
        self.path = dt * float(np.abs(qd).sum())  # [rad]: the joints' path to the period's end

    @classmethod
    def restored(
        cls, gap: float, t: float, launch_time: float | None, speed: float | None, path: float
    ) -> GapCertificate:
        """A certificate from its numbers (one a compiled stretch of periods measured)."""
        certificate = cls.__new__(cls)
        certificate.gap, certificate.t, certificate.launch_time = gap, t, launch_time
        certificate.speed, certificate.path = speed, path
        return certificate

    def covers(self, qd: np.ndarray, ball: Ball, t: float, dt: float, reach: float) -> bool:
        """Whether the next period, [t, t + dt] with command qd, is proven clear of a touch.

        The periods are asked in order, each once; a covered one adds its path.
        """
        if ball.launch_time != self.launch_time:
            return False
        path = self.path + dt * float(np.abs(qd).sum())
        slack = self.gap - reach * path
        if self.speed is not None:
            elapsed = t + dt - self.t
            slack -= elapsed * (self.speed + abs(ball.gravity) * elapsed)
        if slack <= GAP_MARGIN:
            return False
        self.path = path
        return True
