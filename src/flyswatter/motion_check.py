"""Is a planned swat safe, within the limits and clean at the ball? Proven, not sampled.

Precise mode plans a hit as three trajectories (:class:`Motion`): the approach
to the hit state, the brake after contact (the follow-through) and the return
to the start; after the return the arm rests there. :class:`MotionCheck`
returns a :class:`CheckResult`: ``failure`` None if the motion passes, else
the first reason it does not.

Every clearance is proven over whole time intervals by *conservative
advancement* (as FCL and coal do for continuous collision): a clearance g(t)
is evaluated at samples, and between two samples t0 < t1 it cannot fall below

    min(g0, g1, (g0 + g1 - r (t1 - t0)) / 2),

where r bounds how fast g can change there. An interval whose bound is below
the required margin is split at its middle and both halves are checked again,
until every interval is proven or a sample breaks the margin (the failure) or
the interval is shorter than ``MIN_INTERVAL`` (unproven: also a failure).

The rate r comes from the joint speeds over the interval and the lengths of
the chain. With |qdd_i| <= A_i (Ruckig keeps its acceleration limits), the
speed of joint i between the samples is at most
V_i = (|qd_i(t0)| + |qd_i(t1)|) / 2 + A_i (t1 - t0) / 2. A point of body k is
never farther than ``reach[k, i]`` from joint i's axis (the chain's lengths
from joint i to the body, plus the body's extent), so it moves at most at
sum_i reach[k, i] V_i; between two bodies only the joints between them count,
the pan joint (about the vertical axis through the base) changes no height
and no distance from the base, and a flying ball adds its own speed, largest
at an end of the interval.

What is proven, each with its margin:

* every collision object of the arm and swatter above the ground, and the
  swatter outside the base sphere (``ground_margin``, ``base_margin``);
* every pair of non-adjacent bodies apart (``self_margin``,
  :mod:`flyswatter.self_collision`);
* before contact: the plate clear of the waiting ball until
  ``early_touch_window`` before the planned contact, and the handle and
  every link clear of it up to the contact;
* after contact: the handle and every link clear of the flying ball, the
  plate too once ``SEPARATION_WINDOW`` has passed, until the ball lands (the
  arm at rest after its return included).

The ball margins cover the executed motion, which interpolates the plan's
samples linearly (``execution_tolerance``). Within ``SEPARATION_WINDOW`` after
the contact the plate leaves the ball with no relative velocity (the
``transfer`` impact) and a first-order bound proves nothing; there the plate's
gap is sampled every ``SEPARATION_PERIOD`` and must stay open, and the episode
itself is compared with the plan (:mod:`flyswatter.promise`). Joint
positions are checked on Ruckig's exact position extrema; torques by inverse
dynamics (Earth gravity) of the commands the simulator will execute, every
control period, as the episode measures them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from flyswatter import ballistics, geometry, ur_kinematics
from flyswatter.config import UR10, WORLD, PreciseConfig
from flyswatter.robot import HANDLE_NAME, PLATE_NAME, SwatterRobot
from flyswatter.safety import ClearanceMonitor
from flyswatter.scenario import Scenario
from flyswatter.self_collision import SelfCollision
from flyswatter.trajectory import ChainedTrajectory, KinematicLimits, RuckigTrajectory

EARTH_GRAVITY = 9.81  # [m/s^2]: the arm's own dynamics (the ball's gravity is the scenario's)
EXACT_CLEARANCE_BELOW = 0.10  # [m]: meshes higher than this are bounded by their spheres
SEPARATION_PERIOD = 5e-4  # [s], sampling of the plate-ball gap just after contact
SEPARATION_WINDOW = 0.04  # [s] after contact sampled so; proven from then on
HOLD_PERIOD = 0.05  # [s], first sampling of the arm at rest while the ball still flies
ANCHOR_STRIDE = 8  # samples between exact distances of a close pair (self-collision)
MIN_INTERVAL = 1e-6  # [s]: an interval this short that is still not proven fails
ACCELERATION_SLACK = 1e-6  # relative: Ruckig's accelerations may exceed the limit by rounding
# the executed torques stay below this share of the limits (they are computed for the
# commands the simulator will send; its feedback correction adds a trace)
TORQUE_MARGIN = 0.995
# [m]: no plate point is farther than this from a joint axis, or from the shoulder_lift
# joint's origin (the arm's lengths after the shoulder height, the handle and the plate's
# half diagonal, end to end)
_DH = ur_kinematics.UR10_DH
SWATTER_LENGTH = (
    abs(_DH.a2) + abs(_DH.a3) + _DH.d4 + _DH.d5 + _DH.d6 + WORLD.tip_offset
    + float(np.linalg.norm(WORLD.plate_half_extents))
)  # fmt: skip
# [m/s]: so no plate point moves faster than this within the UR10 speed limits
MAX_PLATE_SPEED = float(np.sum(UR10.speed)) * SWATTER_LENGTH
APPROACH_GROUND = "approach too close to the ground"
_FAR = 1e3  # [m]: a clearance that does not apply at a sample (the ball not yet flying)


@dataclass(frozen=True)
class Motion:
    """The three trajectories of a planned hit, each starting at its own t = 0."""

    # from the start to the hit state (contact at its end)

    approach: RuckigTrajectory | ChainedTrajectory
    brake: RuckigTrajectory  # the follow-through: from the hit state to rest
    back: RuckigTrajectory  # from there to the start


@dataclass(frozen=True)
class CheckResult:
    """The verdict on one candidate's motion: None if it passes, else why not."""

    failure: str | None
    peak_torque_ratio: float = math.nan
    min_ground: float = math.nan
    min_base: float = math.nan
    lowest: str = ""  # the collision object at min_ground
    min_self: float = math.nan


class Timeline:
    """The planned motion in time from the start: approach, brake, return, then at rest."""

    def __init__(self, motion: Motion) -> None:
        self.motion = motion
        self.contact = motion.approach.duration  # [s]
        self.pieces = (
            (0.0, motion.approach),
            (self.contact, motion.brake),
            (self.contact + motion.brake.duration, motion.back),
        )
        self.end = self.contact + motion.brake.duration + motion.back.duration  # [s]
        self.q_end = motion.back.at_time(motion.back.duration)[0]

    def state(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd), each (N, 6), at times [s]; at rest at the start pose after the end.

        The contact instant belongs to the approach (the hit state)."""
        times = np.asarray(times, float)
        q = np.repeat(self.q_end[None], len(times), axis=0)
        qd = np.zeros_like(q)
        brake_start, back_start = self.pieces[1][0], self.pieces[2][0]
        spans = (
            times <= brake_start,
            (times > brake_start) & (times < back_start),
            (times >= back_start) & (times <= self.end),
        )
        for (start, piece), span in zip(self.pieces, spans, strict=True):
            rows = np.nonzero(span)[0]
            if len(rows):
                q[rows], qd[rows] = piece.sample(times[rows] - start)[:2]
        return q, qd


@dataclass(frozen=True)
class Clearance:
    """One family of clearances proven over a time span.

    Attributes:
        failure: the reason if it does not hold.
        margin: the smallest clearance allowed [m].
        rates: (C, 6) the clearance's speed per joint speed [m/rad], per column.
        gaps: the clearances at given times, (times, placements) -> (N, C) [m];
            lower bounds are allowed (a proof on them holds for the real ones).
        ball_speed: ``ball_speed(t0, t1)`` bounds the flying ball's speed on
            intervals [m/s], or None when the obstacle does not move.
        exact: if ``gaps`` gives loose bounds, ``exact(t, placements, column)``
            the exact clearance of one column at one sample, for where the bounds
            cannot prove an interval.
        loose: (C,) which columns of ``gaps`` are such bounds (default: all, if
            ``exact`` is given).
    """

    failure: str
    margin: float
    rates: np.ndarray
    gaps: Callable[[np.ndarray, np.ndarray], np.ndarray]
    ball_speed: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    exact: Callable[[float, np.ndarray, int], float] | None = None
    loose: np.ndarray | None = None

    def loose_columns(self, columns: list[int]) -> np.ndarray:
        """(len(columns),) whether each is a bound that ``exact`` can sharpen."""
        if self.exact is None:
            return np.zeros(len(columns), dtype=bool)
        if self.loose is None:
            return np.ones(len(columns), dtype=bool)
        return self.loose[columns]


class MotionCheck:
    """The checks of a planned motion, for one robot model, configuration and limits.

    Args:
        robot: the model (its data is used for the inverse dynamics).
        monitor: the ground and base clearances of the same model.
        config: margins and sampling periods.
        limits: the planning limits (their accelerations bound the joint speeds
            between samples).
        position_lower, position_upper: (6,) joint limits [rad].
    """

    def __init__(
        self,
        robot: SwatterRobot,
        monitor: ClearanceMonitor,
        config: PreciseConfig,
        limits: KinematicLimits,
        position_lower: np.ndarray,
        position_upper: np.ndarray,
    ) -> None:
        self.robot, self.monitor, self.config, self.limits = robot, monitor, config, limits
        self.lower, self.upper = position_lower, position_upper
        self.bodies = SelfCollision(robot)
        self.acceleration = np.asarray(limits.acceleration) * (1.0 + ACCELERATION_SLACK)
        names = self.bodies.names
        self.plate, self.handle = names.index(PLATE_NAME), names.index(HANDLE_NAME)
        self.capsule_columns = np.array([k != self.plate for k in range(len(names))])
        reach = self.bodies.reach[:, 1:]  # (K, 6): joints 1..6
        no_pan = reach.copy()
        no_pan[:, 0] = 0.0
        # ground: every object but the base link; base: the swatter
        self.ground_objects = np.arange(1, len(names))
        self.ground_rates = no_pan[self.ground_objects]
        self.base_objects = np.array([self.handle, self.plate])
        self.base_rates = no_pan[self.base_objects]
        self.reach = reach
        # self: joints between the two bodies of each pair move one against the other
        joints = self.bodies.joints
        self.self_rates = np.zeros((len(self.bodies.pairs), 6))
        for p, (a, b) in enumerate(self.bodies.pairs):
            low, high = sorted((a, b), key=lambda k: joints[k])
            self.self_rates[p, joints[low] : joints[high]] = reach[high, joints[low] : joints[high]]
        # each link mesh's hull vertices in its own frame, and a sphere around them
        hulls = {}
        for _, name, vertices in monitor.meshes:
            centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
            hulls[name] = (vertices, centre, float(np.linalg.norm(vertices - centre, axis=1).max()))
        self.hulls = [hulls.get(name) for name in names]
        # the ball's exact clearance to the plate and the executed motion's deviation
        # from the plan (linear interpolation between samples one control period apart)
        dt = config.control_period
        deviation = float(self.reach[self.plate] @ self.acceleration) * dt * dt / 8.0
        self.execution_tolerance = deviation  # [m]

    def __call__(
        self, scenario: Scenario, q_hit: np.ndarray, launch_velocity: np.ndarray, motion: Motion
    ) -> CheckResult:
        """Is the whole motion safe, within the limits, and clean at the ball?

        The checks, cheapest and most often failing first: the hit pose clear
        of the ground and base; the plate and arm clear of the waiting ball;
        the joint positions within their limits; the ground, base and self
        clearances; the ball's flight clear of the swatter and the arm;
        inverse-dynamics torques within the UR10's (see the module's text).

        Args:
            scenario: the fly (waiting ball) and the gravity of its flight.
            q_hit: the joints at contact [rad].
            launch_velocity: the ball's velocity after contact [m/s, world].
            motion: the approach, brake and return.
        """
        cfg = self.config
        at_hit = self.monitor.clearance(q_hit)
        if at_hit.ground < cfg.ground_margin or at_hit.base < cfg.base_margin:
            return CheckResult(
                "arm in the ground or base at contact",
                min_ground=at_hit.ground,
                min_base=at_hit.base,
                lowest=at_hit.lowest,
            )
        timeline = Timeline(motion)
        contact = timeline.contact
        fly = scenario.fly_position
        flight = ballistics.time_to_height(
            fly, launch_velocity, scenario.gravity, WORLD.ball_radius
        )
        landing = contact + flight
        period = cfg.check_period
        # the samples every check proves from: the motion every check period, the arm at
        # rest after it while the ball still flies, and the instants that bound the spans
        times = np.unique(
            np.concatenate(
                [
                    np.linspace(0.0, timeline.end, max(2, math.ceil(timeline.end / period) + 1)),
                    np.arange(timeline.end, landing, HOLD_PERIOD),
                    [contact - cfg.early_touch_window, contact, min(landing, 1e9)],
                ]
            )
        )
        times = times[times >= 0.0]
        q, qd = timeline.state(times)
        links = ur_kinematics.link_placements(q)
        placements = self.bodies.placements(links)
        # 1. the waiting ball: the plate until shortly before contact, the rest until then
        before = times <= contact
        waiting = self._waiting_ball(fly)
        failure = self._prove(
            timeline,
            waiting,
            times[before & (times <= contact - cfg.early_touch_window)],
            qd[before & (times <= contact - cfg.early_touch_window)],
            placements[before & (times <= contact - cfg.early_touch_window)],
            columns=[self.plate],
        )
        if failure is not None:
            return CheckResult("plate touches the ball before contact")
        failure = self._prove(
            timeline,
            waiting,
            times[before],
            qd[before],
            placements[before],
            columns=[k for k in range(len(self.bodies.names)) if k != self.plate],
        )
        if failure is not None:
            return CheckResult("arm or handle touches the ball before contact")
        # 2. joint positions, on Ruckig's exact extrema
        if not self._within_position_limits(motion):
            return CheckResult("beyond the joint position limits")
        # 3. ground and base
        moving = times <= timeline.end
        t_arm, qd_arm, p_arm = times[moving], qd[moving], placements[moving]
        ground = self._ground()
        ground_gaps = ground.gaps(t_arm, p_arm)
        min_ground = float(ground_gaps.min())
        failure = self._prove(timeline, ground, t_arm, qd_arm, p_arm, gaps=ground_gaps)
        if failure is not None:
            k = int(np.argmin(np.abs(t_arm - failure)))
            lowest = self.monitor.clearance(timeline.state(np.array([failure]))[0][0])
            return CheckResult(
                APPROACH_GROUND
                if failure < contact
                else "follow-through or return too close to the ground",
                min_ground=min(min_ground, lowest.ground, float(ground_gaps[k].min())),
                lowest=lowest.lowest,
            )
        base = self._base()
        base_gaps = base.gaps(t_arm, p_arm)
        min_base = float(base_gaps.min())
        if self._prove(timeline, base, t_arm, qd_arm, p_arm, gaps=base_gaps) is not None:
            return CheckResult("approach or return too close to the base", min_base=min_base)
        # 4. self-collision
        own = self._self(t_arm, p_arm)
        own_gaps = own.gaps(t_arm, p_arm)
        if self._prove(timeline, own, t_arm, qd_arm, p_arm, gaps=own_gaps) is not None:
            return CheckResult("arm too close to itself", min_ground=min_ground, min_base=min_base)
        min_self = float(own_gaps.min())
        # 5. the flying ball
        after = (times >= contact) & (times <= landing)
        flying = self._flying_ball(scenario, launch_velocity, contact, landing)
        # the plate just after contact: sampled densely, the gap must stay open
        close = contact + np.arange(1, round(SEPARATION_WINDOW / SEPARATION_PERIOD) + 1) * (
            SEPARATION_PERIOD
        )
        close = close[close < min(landing, timeline.end)]
        q_close = timeline.state(close)[0]
        plate_close = self.bodies.placements(ur_kinematics.link_placements(q_close))
        if len(close) and np.any(flying.gaps(close, plate_close)[:, self.plate] < 0.0):
            return CheckResult("follow-through catches up with the ball")
        later = after & (times >= contact + SEPARATION_WINDOW)
        failure = self._prove(
            timeline, flying, times[later], qd[later], placements[later], columns=[self.plate]
        )
        if failure is not None:
            return CheckResult("follow-through catches up with the ball")
        failure = self._prove(
            timeline,
            flying,
            times[after],
            qd[after],
            placements[after],
            columns=[k for k in range(len(self.bodies.names)) if k != self.plate],
        )
        if failure is not None:
            return CheckResult("ball's flight crosses the arm or the handle")
        # 6. torques
        torque_ratio = self._peak_torque_ratio(timeline, motion.brake.at_time(0.0)[1])
        if torque_ratio > TORQUE_MARGIN:
            return CheckResult(
                "above a UR10 joint torque limit",
                peak_torque_ratio=torque_ratio,
            )
        return CheckResult(None, torque_ratio, min_ground, min_base, min_self=min_self)

    # --- conservative advancement ----------------------------------------------------

    def _prove(
        self,
        timeline: Timeline,
        clearance: Clearance,
        times: np.ndarray,
        qd: np.ndarray,
        placements: np.ndarray,
        gaps: np.ndarray | None = None,
        columns: list[int] | None = None,
    ) -> float | None:
        """None if ``clearance`` holds over [times[0], times[-1]], else a time [s] where
        it fails (a sample below the margin, or an interval it cannot prove).

        Args:
            timeline: the motion, to sample where an interval is split.
            clearance: what to prove.
            times, qd, placements: the first samples, their joint velocities and
                the objects' placements there.
            gaps: the clearances at those samples, if already computed.
            columns: the clearance's columns to prove (default: all).
        """
        if len(times) == 0:
            return None
        columns = list(range(clearance.rates.shape[0])) if columns is None else columns
        rates = clearance.rates[columns]
        margin = clearance.margin
        g = clearance.gaps(times, placements)[:, columns] if gaps is None else gaps[:, columns]
        loose = clearance.loose_columns(columns)
        exact = np.broadcast_to(~loose, g.shape).copy()
        t, v, p = times, np.abs(qd), placements
        # intervals as pairs of sample indices into the growing arrays
        first, second = np.arange(len(t) - 1), np.arange(1, len(t))
        while True:
            below = g < margin
            bad = np.nonzero(below.any(axis=1))[0]
            if len(bad):
                sharpen = below & ~exact
                if not sharpen.any():
                    return float(t[bad[0]])
                self._tighten(clearance, columns, g, exact, t, p, sharpen)
                continue
            if not len(first):
                return None
            h = t[second] - t[first]
            moving = (t[first] < timeline.end)[:, None]
            speed = 0.5 * (v[first] + v[second])
            speed = speed + np.where(moving, 0.5 * self.acceleration * h[:, None], 0.0)
            rate = speed @ rates.T
            if clearance.ball_speed is not None:
                rate = rate + clearance.ball_speed(t[first], t[second])[:, None]
            g0, g1 = g[first], g[second]
            lower = np.minimum(np.minimum(g0, g1), 0.5 * (g0 + g1 - rate * h[:, None]))
            risky = lower < margin
            rows = np.nonzero(risky.any(axis=1))[0]
            if not len(rows):
                return None
            first, second, risky = first[rows], second[rows], risky[rows]
            # an inexact end of a risky column first becomes exact, then the interval is
            # looked at again
            sharpen = np.zeros_like(exact)
            sharpen[first] |= risky & ~exact[first]
            sharpen[second] |= risky & ~exact[second]
            if sharpen.any():
                self._tighten(clearance, columns, g, exact, t, p, sharpen)
                continue
            if np.any(t[second] - t[first] < MIN_INTERVAL):
                return float(t[first][np.argmin(t[second] - t[first])])
            mid = 0.5 * (t[first] + t[second])
            q_mid, qd_mid = timeline.state(mid)
            p_mid = self.bodies.placements(ur_kinematics.link_placements(q_mid))
            g_mid = clearance.gaps(mid, p_mid)[:, columns]
            start = len(t)
            new = np.arange(start, start + len(mid))
            t = np.concatenate([t, mid])
            v = np.concatenate([v, np.abs(qd_mid)])
            p = np.concatenate([p, p_mid])
            g = np.concatenate([g, g_mid])
            exact = np.concatenate([exact, np.broadcast_to(~loose, g_mid.shape)])
            first, second = np.concatenate([first, new]), np.concatenate([new, second])

    @staticmethod
    def _tighten(clearance, columns, g, exact, times, placements, which: np.ndarray) -> None:
        """Replace the bounds where ``which`` (samples, columns) by exact values."""
        for n, c in zip(*np.nonzero(which), strict=True):
            g[n, c] = clearance.exact(float(times[n]), placements[n], columns[c])
            exact[n, c] = True

    # --- the clearances ----------------------------------------------------------------

    def _lowest(self, placements: np.ndarray, k: int) -> np.ndarray:
        """(N,) a lower bound on object k's lowest point, exact below EXACT_CLEARANCE_BELOW."""
        T = placements[:, k]
        if k == self.plate:
            corners = self.monitor.plate_corners
            return np.einsum("nj,vj->nv", T[:, 2, :3], corners).min(axis=1) + T[:, 2, 3]
        if k == self.handle:
            axis = T[:, :3, 2]
            return (
                T[:, 2, 3]
                - self.monitor.handle_half_length * np.abs(axis[:, 2])
                - self.monitor.handle_radius * np.sqrt(np.clip(1.0 - axis[:, 2] ** 2, 0.0, None))
            )
        local, centre, radius = self.hulls[k]
        bound = T[:, 2, :3] @ centre + T[:, 2, 3] - radius
        near = np.nonzero(bound < EXACT_CLEARANCE_BELOW)[0]
        if len(near):
            Tn = T[near]
            bound[near] = (np.einsum("nj,vj->nv", Tn[:, 2, :3], local) + Tn[:, 2, 3][:, None]).min(
                axis=1
            )
        return bound

    def _ground(self) -> Clearance:
        def gaps(times, placements):
            return np.stack([self._lowest(placements, k) for k in self.ground_objects], axis=1)

        return Clearance(
            "too close to the ground", self.config.ground_margin, self.ground_rates, gaps
        )

    def _base(self) -> Clearance:
        radius = WORLD.base_radius

        def gaps(times, placements):
            plate = geometry.point_box_distance(
                np.zeros(3), placements[:, self.plate], self.monitor.plate_half_extents
            )
            T = placements[:, self.handle]
            ends = np.einsum("nij,ej->nei", T[:, :3, :3], self.bodies.capsules[self.handle])
            ends = ends + T[:, None, :3, 3]
            handle = geometry.point_segment_distance(np.zeros(3), ends[:, 0], ends[:, 1])
            handle = handle - self.bodies.capsule_radii[self.handle]
            return np.stack([handle, plate], axis=1) - radius

        return Clearance("too close to the base", self.config.base_margin, self.base_rates, gaps)

    def _self(self, times: np.ndarray, placements: np.ndarray) -> Clearance:
        """The self clearance, its bounds sharpened for the pairs that come close.

        Capsules bound every pair. For a pair whose capsules come within the
        margin, coal's exact distance at every ``ANCHOR_STRIDE``-th sample gives
        the direction between the nearest points, fixed in the first body; at
        every other time the extents of both hulls along the nearest anchor's
        direction give a bound as well (:meth:`SelfCollision.separating_bounds`).
        """
        margin = self.config.self_margin
        bodies = self.bodies
        capsules = bodies.capsule_distances(placements)
        close = np.nonzero((capsules < margin).any(axis=0))[0]
        rows = np.unique(np.r_[np.arange(0, len(times), ANCHOR_STRIDE), len(times) - 1])
        anchors = times[rows]
        directions = np.zeros((len(rows), len(close), 3))
        for i, n in enumerate(rows):
            for j, pair in enumerate(close):
                directions[i, j] = bodies.witness_direction(placements[n], int(pair))[1]

        def gaps(t, placed):
            g = bodies.capsule_distances(placed)
            if len(close):
                nearest = np.abs(t[:, None] - anchors[None, :]).argmin(axis=1)
                sharper = bodies.separating_bounds(placed, close, directions[nearest])
                g[:, close] = np.maximum(g[:, close], sharper)
            return g

        return Clearance(
            "arm too close to itself",
            margin,
            self.self_rates,
            gaps,
            exact=lambda t, placed, pair: bodies.pair_distance(placed, pair),
        )

    def _ball_gaps(self, ball: np.ndarray, placements: np.ndarray) -> np.ndarray:
        """(N, K): the ball's clearance to every object (the plate exact, the others
        their bounding capsules) [m]."""
        R, t = placements[..., :3, :3], placements[..., :3, 3]
        ends = np.einsum("nkij,kej->nkei", R, self.bodies.capsules) + t[:, :, None, :]
        out = geometry.point_segment_distance(ball[:, None, :], ends[:, :, 0], ends[:, :, 1])
        out = out - self.bodies.capsule_radii
        out[:, self.plate] = geometry.point_box_distance(
            ball, placements[:, self.plate], self.monitor.plate_half_extents
        )
        return out - WORLD.ball_radius

    def _waiting_ball(self, fly: np.ndarray) -> Clearance:
        def gaps(times, placements):
            return self._ball_gaps(np.broadcast_to(fly, (len(placements), 3)), placements)

        return Clearance(
            "plate touches the ball before contact",
            self.execution_tolerance,
            self.reach,
            gaps,
            exact=lambda t, placed, k: (
                self.bodies.ball_distance(placed[k], k, fly) - WORLD.ball_radius
            ),
            loose=self.capsule_columns,
        )

    def _flying_ball(
        self, scenario: Scenario, launch: np.ndarray, contact: float, landing: float
    ) -> Clearance:
        fly, gravity = scenario.fly_position, scenario.gravity

        def gaps(times, placements):
            elapsed = np.clip(times - contact, 0.0, None)
            ball = ballistics.position_at(fly, launch, gravity, elapsed)
            out = self._ball_gaps(ball, placements)
            out[(times < contact) | (times > landing)] = _FAR
            return out

        def ball_speed(t0, t1):
            v0 = ballistics.velocity_at(launch, gravity, np.clip(t0 - contact, 0.0, None))
            v1 = ballistics.velocity_at(launch, gravity, np.clip(t1 - contact, 0.0, None))
            return np.maximum(np.linalg.norm(v0, axis=1), np.linalg.norm(v1, axis=1))

        def exact(t, placed, k):
            if t < contact or t > landing:
                return _FAR
            ball = ballistics.position_at(fly, launch, gravity, t - contact)
            return self.bodies.ball_distance(placed[k], k, ball) - WORLD.ball_radius

        return Clearance(
            "ball's flight crosses the arm or the swatter",
            POST_CONTACT_TOLERANCE_FACTOR * self.execution_tolerance,
            self.reach,
            gaps,
            ball_speed,
            exact=exact,
            loose=self.capsule_columns,
        )

    # --- limits ------------------------------------------------------------------------

    def _within_position_limits(self, motion: Motion) -> bool:
        """Every joint inside its limits over the whole motion (Ruckig's exact extrema)."""
        for segment in (motion.approach, motion.brake, motion.back):
            for piece in getattr(segment, "pieces", (segment,)):
                for i, bound in enumerate(piece.position_extrema()):
                    if bound[0] < self.lower[i] - 1e-9 or bound[1] > self.upper[i] + 1e-9:
                        return False
        return True

    def _peak_torque_ratio(self, timeline: Timeline, qd_hit: np.ndarray) -> float:
        """max |tau_i| / limit_i of the motion as the simulator executes it and the
        episode measures it: one joint velocity per control period (the plan's
        average over it; the hit velocity in the period that holds the contact),
        inverse dynamics (Earth gravity) at each period's state with the change of
        velocity from the previous period (``simulation.peak_torque_ratio``)."""
        dt = self.config.control_period
        n = math.ceil(timeline.end / dt) + 1
        q = timeline.state(np.arange(n + 1) * dt)[0]
        qd = np.diff(q, axis=0) / dt  # (n, 6): the command of each period
        qd[int(timeline.contact // dt)] = qd_hit
        qd = np.concatenate([qd, np.zeros((1, 6))])  # at rest after the motion
        qdd = np.diff(qd, axis=0) / dt
        model, data = self.robot.model, self.robot.data
        peak = 0.0
        for k in range(len(qdd)):
            tau = pin.rnea(model, data, q[k + 1], qd[k + 1], qdd[k])
            peak = max(peak, float(np.max(np.abs(tau) / UR10.torque)))
        return peak


# the post-contact ball margin, in execution tolerances: after contact the executed arm is
# also offset from the plan by the contact period's constant velocity
POST_CONTACT_TOLERANCE_FACTOR = 8.0

_PLATE_RADIUS = float(np.linalg.norm(WORLD.plate_half_extents))  # [m], tip to plate corners
T_TOOL0_TIP = np.eye(4)
T_TOOL0_TIP[2, 3] = WORLD.tip_offset
T_TIP_TOOL0 = np.linalg.inv(T_TOOL0_TIP)


def plate_gap(T_world_tip: np.ndarray, ball: np.ndarray, ball_radius: float) -> np.ndarray:
    """Signed plate-ball distance for each tip placement (N, 4, 4) [m]; ball (N, 3) or (1, 3)."""
    if len(T_world_tip) == 0:
        return np.zeros(0) + np.inf
    return (
        geometry.point_box_distance(
            np.broadcast_to(ball, (len(T_world_tip), 3)), T_world_tip, WORLD.plate_half_extents
        )
        - ball_radius
    )
