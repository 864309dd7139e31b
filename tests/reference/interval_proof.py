"""The interval proofs of the motion checks as they were in NumPy.

The reference of the compiled ``MotionProof`` (through
:meth:`flyswatter.planning.precise.motion_check.MotionCheck.prove`): the refinement loop
(:class:`IntervalProof`, on any :class:`Clearance`), the check's five clearances built
for it (:func:`ground`, :func:`base`, :func:`self_distance`, :func:`waiting_ball`,
:func:`flying_ball`) and the whole check on them (:func:`check`, ``MotionCheck.__call__``
as it was). They compute on the same kernels of the compiled core (the timeline's
samples, the placements, the gaps and exact distances), which their own tests compare
with their references.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from flyswatter.config import WORLD
from flyswatter.model import ballistics
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.final_approach import (
    final_approach_time,
    within_position_limits,
    within_speed_limits,
)
from flyswatter.planning.precise.motion_check import (
    _FAR,
    ANCHOR_STRIDE,
    EXACT_CLEARANCE_BELOW,
    HOLD_PERIOD,
    POST_CONTACT_TOLERANCE_FACTOR,
    SEPARATION_WINDOW,
    MotionCheck,
)
from flyswatter.planning.precise.verdicts import CheckFailure, CheckResult, torque_limit
from flyswatter.safety.interval_proof import Motion, Samples, Timeline
from flyswatter.safety.self_collision import SelfCollision
from reference.motion_check import peak_torque_ratio

MIN_INTERVAL = 1e-6  # [s]: an interval this short that is still not proven fails


@dataclass(frozen=True)
class Clearance:
    """One family of clearances proven over a time span.

    Attributes:
        margin: the smallest clearance allowed [m].
        rates: (C, 6) the clearance's speed per joint speed [m/rad], per column.
        gaps: the clearances at some :class:`Samples`, (N, C) [m]; lower bounds
            are allowed (a proof on them holds for the real ones).
        ball_speed: ``ball_speed(t0, t1)`` bounds the flying ball's speed on
            intervals [m/s], or None when the obstacle does not move.
        exact: if ``gaps`` gives loose bounds, ``exact(times, placements, columns)``
            the exact clearances (m,) of column ``columns[i]`` at the sample of time
            ``times[i]`` and placements ``placements[i]`` ((m, K, 4, 4)), for where the
            bounds cannot prove an interval: every value one sharpening needs, in one
            call.
        loose: (C,) which columns of ``gaps`` are such bounds (default: all, if
            ``exact`` is given).
    """

    margin: float
    rates: np.ndarray
    gaps: Callable[[Samples], np.ndarray]
    ball_speed: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    exact: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None
    loose: np.ndarray | None = None

    def loose_columns(self, columns: list[int]) -> np.ndarray:
        """(len(columns),) whether each is a bound that ``exact`` can sharpen."""
        if self.exact is None:
            return np.zeros(len(columns), dtype=bool)
        if self.loose is None:
            return np.ones(len(columns), dtype=bool)
        return self.loose[columns]


class IntervalProof:
    """Proves clearances of motions of one model over whole time spans.

    Args:
        bodies: the collision objects whose placements the samples hold.
        acceleration: (6,) bounds on |qdd| [rad/s^2] of every motion proven.
    """

    def __init__(self, bodies: SelfCollision, acceleration: np.ndarray) -> None:
        self.bodies, self.acceleration = bodies, acceleration

    def prove(
        self,
        timeline: Timeline,
        clearance: Clearance,
        samples: Samples,
        gaps: np.ndarray | None = None,
        columns: list[int] | None = None,
    ) -> float | None:
        """None if ``clearance`` holds over the samples' span, else a time [s] where it fails.

        It fails at a sample below the margin, or at an interval it cannot prove.

        Args:
            timeline: the motion, to sample where an interval is split.
            clearance: what to prove.
            samples: the first samples, in time order.
            gaps: ``clearance.gaps(samples)``, if already computed.
            columns: the clearance's columns to prove (default: all).
        """
        if len(samples.t) == 0:
            return None
        columns = list(range(clearance.rates.shape[0])) if columns is None else columns
        rates = clearance.rates[columns]
        margin = clearance.margin
        g = (clearance.gaps(samples) if gaps is None else gaps)[:, columns]
        loose = clearance.loose_columns(columns)
        exact = np.broadcast_to(~loose, g.shape).copy()
        t, v, p = samples.t, np.abs(samples.qd), samples.placements
        # intervals as pairs of sample indices into the growing arrays
        first, second = np.arange(len(t) - 1), np.arange(1, len(t))
        while True:
            below = ~(g >= margin)  # NaN, a clearance that cannot be measured, fails too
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
            bound = timeline.acceleration(t[first], t[second], self.acceleration)
            speed = speed + np.where(moving, 0.5 * bound * h[:, None], 0.0)
            rate = speed @ rates.T
            if clearance.ball_speed is not None:
                rate = rate + clearance.ball_speed(t[first], t[second])[:, None]
            g0, g1 = g[first], g[second]
            lower = np.minimum(np.minimum(g0, g1), 0.5 * (g0 + g1 - rate * h[:, None]))
            unbounded = np.isnan(lower).any(axis=1)  # no rate to bound it by: splitting can't help
            if unbounded.any():
                return float(t[first][unbounded].min())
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
            middle = Samples.of(timeline, 0.5 * (t[first] + t[second]), self.bodies)
            new = np.arange(len(t), len(t) + len(middle.t))
            t = np.concatenate([t, middle.t])
            v = np.concatenate([v, np.abs(middle.qd)])
            p = np.concatenate([p, middle.placements])
            g_mid = clearance.gaps(middle)[:, columns]
            g = np.concatenate([g, g_mid])
            exact = np.concatenate([exact, np.broadcast_to(~loose, g_mid.shape)])
            first, second = np.concatenate([first, new]), np.concatenate([new, second])

    @staticmethod
    def _tighten(
        clearance: Clearance,
        columns: list[int],
        g: np.ndarray,
        exact: np.ndarray,
        times: np.ndarray,
        placements: np.ndarray,
        which: np.ndarray,
    ) -> None:
        """Replace the bounds where ``which`` (samples, columns) by exact values."""
        distance = clearance.exact
        if distance is None:  # only loose columns are sharpened, and they have one
            raise ValueError("a clearance without exact values has no bounds to sharpen")
        rows, cells = np.nonzero(which)
        g[rows, cells] = distance(times[rows], placements[rows], np.asarray(columns)[cells])
        exact[rows, cells] = True


# --- the clearances of MotionCheck ----------------------------


def ground(checker: MotionCheck) -> Clearance:
    """Every collision object's lowest point (``ClearanceMonitor.ground_heights``)."""
    return Clearance(
        checker.config.margins.ground,
        checker.ground_rates,
        lambda s: checker.monitor.ground_heights(s.links, EXACT_CLEARANCE_BELOW),
    )


def base(checker: MotionCheck) -> Clearance:
    """The swatter's distance to the base sphere (``ClearanceMonitor.base_clearances``)."""
    return Clearance(
        checker.config.margins.base,
        checker.base_rates,
        lambda s: checker.monitor.base_clearances(s.links),
    )


def self_distance(
    checker: MotionCheck, samples: Samples, margin: float | None = None
) -> tuple[Clearance, np.ndarray]:
    """The self clearance and its values at ``samples``.

    Its bounds are sharpened for the pairs that come close.

    Capsules bound every pair. For a pair whose capsules come within the
    margin, coal's exact distance at every ``ANCHOR_STRIDE``-th sample gives
    the direction between the nearest points, fixed in the first body; at
    every other time the extents of both hulls along the nearest anchor's
    direction give a bound as well (:meth:`SelfCollision.separating_bounds`).
    """
    if margin is None:
        margin = checker.config.margins.self_distance
    bodies = checker.bodies
    capsules = bodies.capsule_distances(samples.placements)
    near = capsules < margin
    close = np.nonzero(near.any(axis=0))[0]
    rows = np.arange(0, len(samples.t), ANCHOR_STRIDE)
    anchors = samples.t[rows]
    # an anchor's direction serves the samples nearer to it than to any other: computed
    # only where one of them has the pair's capsules within the margin (elsewhere the
    # capsules bound the pair already, and the direction stays a zero vector: no bound)
    serves = np.abs(samples.t[:, None] - anchors[None, :]).argmin(axis=1)
    needed = np.zeros((len(rows), len(close)), dtype=bool)
    np.logical_or.at(needed, serves, near[:, close])
    directions = np.zeros((len(rows), len(close), 3))
    anchor, pair = np.nonzero(needed)
    if len(anchor):  # every needed direction in one call into the compiled core
        placed = samples.placements[rows[anchor]]
        directions[anchor, pair] = bodies.witness_directions(placed, close[pair])[1]

    def sharpen(times: np.ndarray, placements: np.ndarray, g: np.ndarray) -> np.ndarray:
        if len(close):
            nearest = np.abs(times[:, None] - anchors[None, :]).argmin(axis=1)
            bound = bodies.separating_bounds(placements, close, directions[nearest])
            bound[~needed[nearest]] = -np.inf  # no direction there: no bound
            g[:, close] = np.maximum(g[:, close], bound)
        return g

    clearance = Clearance(
        margin,
        checker.self_rates,
        lambda s: sharpen(s.t, s.placements, bodies.capsule_distances(s.placements)),
        exact=lambda t, placed, pairs: bodies.pair_distances(placed, pairs),
    )
    return clearance, sharpen(samples.t, samples.placements, capsules)


def waiting_ball(checker: MotionCheck, fly: np.ndarray, margin: float) -> Clearance:
    """The waiting ball's clearance to every object, beyond ``margin`` [m]."""
    return Clearance(
        margin,
        checker.reach,
        lambda s: checker._ball_gaps(np.broadcast_to(fly, (len(s.t), 3)), s.placements),
        exact=lambda t, placed, k: _exact_ball_gaps(
            checker, placed, k, np.broadcast_to(fly, (len(k), 3))
        ),
        loose=checker.capsule_columns,
    )


def flying_ball(
    checker: MotionCheck,
    scenario: Scenario,
    launch: np.ndarray,
    contact: float,
    landing: float,
    tolerance: float,
) -> Clearance:
    """The flying ball's clearance to every object, from contact to landing.

    Its margin is the execution tolerance [m] times ``POST_CONTACT_TOLERANCE_FACTOR``.
    """
    fly, gravity = scenario.fly_position, scenario.gravity

    def gaps(s: Samples) -> np.ndarray:
        ball = ballistics.position_at(fly, launch, gravity, np.clip(s.t - contact, 0.0, None))
        out = checker._ball_gaps(ball, s.placements)
        out[(s.t < contact) | (s.t > landing)] = _FAR
        return out

    def ball_speed(t0, t1):
        v0 = ballistics.velocity_at(launch, gravity, np.clip(t0 - contact, 0.0, None))
        v1 = ballistics.velocity_at(launch, gravity, np.clip(t1 - contact, 0.0, None))
        return np.maximum(np.linalg.norm(v0, axis=1), np.linalg.norm(v1, axis=1))

    def exact(t, placed, k):
        out = np.full(len(t), _FAR)
        flying = ~((t < contact) | (t > landing))  # as the samples' gaps: NaN is measured
        ball = ballistics.position_at(fly, launch, gravity, t[flying] - contact)
        out[flying] = _exact_ball_gaps(checker, placed[flying], k[flying], ball)
        return out

    return Clearance(
        POST_CONTACT_TOLERANCE_FACTOR * tolerance,
        checker.reach,
        gaps,
        ball_speed,
        exact=exact,
        loose=checker.capsule_columns,
    )


def _exact_ball_gaps(
    checker: MotionCheck, placements: np.ndarray, k: np.ndarray, ball: np.ndarray
) -> np.ndarray:
    """(M,): the ball's exact clearance to object k[i] at placements[i] (M, K, 4, 4) [m]."""
    placed = placements[np.arange(len(k)), k]
    return checker.bodies.ball_distances(placed, k, ball) - WORLD.ball_radius


# --- the check as it was, on the proofs above ------------------------------------------


def check(
    checker: MotionCheck,
    scenario: Scenario,
    q_hit: np.ndarray,
    launch_velocity: np.ndarray,
    motion: Motion,
    repeats_from: float | None = None,
) -> CheckResult:
    """``MotionCheck.__call__`` on the reference proofs: is the whole motion safe?

    The checks, cheapest and most often failing first: the hit pose clear
    of the ground, the base and itself; the plate and arm clear of the waiting ball;
    the joint positions within their limits; the ground and base clearances;
    inverse-dynamics torques within the UR10's; the self clearance; the
    ball's flight clear of the swatter and the arm (see the module's text).

    Args:
        scenario: the fly (waiting ball) and the gravity of its flight.
        q_hit: the joints at contact [rad].
        launch_velocity: the ball's velocity after contact [m/s, world].
        motion: the approach, brake and return.
        repeats_from: the self clearance is proven only up to the first sample after it [s]
            (the motion repeats, from then on, the configurations of one that passed).
    """
    cfg = checker.config
    proof = IntervalProof(checker.bodies, checker.acceleration)
    at_hit = checker.clearance_at(q_hit)
    if at_hit.ground < cfg.margins.ground or at_hit.base < cfg.margins.base:
        return CheckResult(
            CheckFailure.GROUND_AT_CONTACT,
            min_ground=at_hit.ground,
            min_base=at_hit.base,
            lowest=at_hit.lowest,
        )
    if checker.bodies.nearest(q_hit, below=cfg.margins.self_distance) is not None:
        return CheckResult(
            CheckFailure.SELF_AT_CONTACT, min_ground=at_hit.ground, min_base=at_hit.base
        )
    timeline = Timeline(motion)
    contact = timeline.contact
    # the executed motion's deviation from the plan: linear interpolation between
    # samples one control period apart, |q - q_plan| <= A dt^2 / 8 per joint
    acceleration = timeline.peak_acceleration(checker.acceleration)
    tolerance = float(checker.reach[checker.plate] @ acceleration) * cfg.control_period**2 / 8
    fly = scenario.fly_position
    flight = ballistics.time_to_height(fly, launch_velocity, scenario.gravity, WORLD.ball_radius)
    landing = contact + flight
    separated = contact + SEPARATION_WINDOW  # the plate's gap proven from then on
    qd_hit = motion.brake.at_time(0.0)[1]
    length = final_approach_time(
        checker.robot, q_hit, qd_hit, cfg.margins, contact, cfg.early_touch_window
    )
    final = contact - length
    period = cfg.check_period
    # the samples every check proves from: the motion every check period, the arm at
    # rest after it while the ball still flies, and the instants that bound the spans
    times = np.unique(
        np.concatenate(
            [
                np.linspace(0.0, timeline.end, max(2, math.ceil(timeline.end / period) + 1)),
                np.arange(timeline.end, landing, HOLD_PERIOD),
                [final, contact - cfg.early_touch_window, contact, separated, landing],
            ]
        )
    )
    samples = Samples.of(timeline, times[times >= 0.0], checker.bodies)
    t = samples.t
    others = [k for k in range(len(checker.bodies.names)) if k != checker.plate]
    # 1. the waiting ball: every body by its margin until the final approach, then the
    # plate until shortly before contact, the rest until contact
    touching = waiting_ball(checker, fly, tolerance)
    near = waiting_ball(checker, fly, max(tolerance, cfg.margins.waiting_ball))
    before = samples.where(t <= final)
    for columns, end, touch, close in (
        ([checker.plate], contact - cfg.early_touch_window, "PLATE_EARLY", "PLATE_NEAR"),
        (others, contact, "ARM_EARLY", "ARM_NEAR"),
    ):
        if proof.prove(timeline, near, before, columns=columns) is not None:
            touched = proof.prove(timeline, touching, before, columns=columns)
            return CheckResult(CheckFailure[close if touched is None else touch])
        closing = samples.where((t >= final) & (t <= end))
        if proof.prove(timeline, touching, closing, columns=columns) is not None:
            return CheckResult(CheckFailure[touch])
    # 2. joint positions, on the exact extrema; a re-timed approach's speeds, on its
    # exact bound
    if not within_position_limits(motion, checker.lower, checker.upper):
        return CheckResult(CheckFailure.JOINT_LIMITS)
    if not within_speed_limits(motion, checker.speed):
        return CheckResult(CheckFailure.JOINT_SPEEDS)
    # 3. ground and base
    arm = samples.where(t <= timeline.end)
    heights = ground(checker)
    ground_gaps = heights.gaps(arm)
    min_ground = float(ground_gaps.min())
    failure = proof.prove(timeline, heights, arm, gaps=ground_gaps)
    if failure is not None:
        lowest = checker.clearance_at(timeline.state(np.array([failure]))[0][0])
        return CheckResult(
            CheckFailure.APPROACH_GROUND
            if failure < contact
            else CheckFailure.AFTER_CONTACT_GROUND,
            min_ground=min(min_ground, lowest.ground),
            lowest=lowest.lowest,
        )
    off_base = base(checker)
    base_gaps = off_base.gaps(arm)
    min_base = float(base_gaps.min())
    if proof.prove(timeline, off_base, arm, gaps=base_gaps) is not None:
        return CheckResult(CheckFailure.BASE, min_base=min_base)
    # 4. torques: one compiled call over the motion's control periods, far cheaper than
    # the proofs that follow
    torque_ratio = peak_torque_ratio(checker, timeline, qd_hit)
    if not torque_ratio <= torque_limit(checker.config):  # NaN, unevaluated torques, too
        return CheckResult(
            CheckFailure.TORQUE,
            peak_torque_ratio=torque_ratio,
        )
    # 5. self-collision, up to the first sample past repeats_from
    mine = arm
    if repeats_from is not None:
        mine = arm.where(np.arange(len(arm.t)) <= np.searchsorted(arm.t, repeats_from, "right"))
    own, own_gaps = self_distance(checker, mine)
    if proof.prove(timeline, own, mine, gaps=own_gaps) is not None:
        return CheckResult(CheckFailure.SELF, min_ground=min_ground, min_base=min_base)
    # 6. the flying ball
    flying = flying_ball(checker, scenario, launch_velocity, contact, landing, tolerance)
    # the plate just after contact, to second order, then by its margin
    window = ((motion.brake, motion.back), contact, min(separated, landing))
    if checker.separation.prove(*window, fly, launch_velocity, scenario.gravity) is not None:
        return CheckResult(CheckFailure.CATCHES_UP)
    after = (t >= contact) & (t <= landing)
    later = samples.where(after & (t >= separated))
    if proof.prove(timeline, flying, later, columns=[checker.plate]) is not None:
        return CheckResult(CheckFailure.CATCHES_UP)
    if proof.prove(timeline, flying, samples.where(after), columns=others) is not None:
        return CheckResult(CheckFailure.FLIGHT_CROSSES_ARM)
    min_self = float(own_gaps.min())
    return CheckResult(None, torque_ratio, min_ground, min_base, "", min_self, length)
