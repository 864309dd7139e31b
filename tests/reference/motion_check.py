"""The motion check as it was in Python: the proofs called one by one on the compiled core.

The reference of the compiled ``MotionChecks`` (through
:meth:`flyswatter.planning.precise.motion_check.MotionCheck.__call__`): :func:`check` is
``MotionCheck.__call__`` as it was, with what it was built from: the samples taken run by
run (:class:`SampleRuns`), the waiting ball's clearances (:func:`waiting_ball_failure`) and
the torques' peak (:func:`peak_torque_ratio`). Each proof is the compiled ``MotionProof``'s
(``MotionCheck.prove``), whose own reference is :mod:`reference.interval_proof`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from flyswatter.config import WORLD
from flyswatter.model import ballistics
from flyswatter.model.dynamics import doubles
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.final_approach import (
    final_approach_length,
    within_position_limits,
    within_speed_limits,
)
from flyswatter.planning.precise.incoming import AimedScenario
from flyswatter.planning.precise.motion_check import (
    HOLD_PERIOD,
    POST_CONTACT_TOLERANCE_FACTOR,
    SEPARATION_WINDOW,
    MotionCheck,
)
from flyswatter.planning.precise.verdicts import CheckFailure, CheckResult, Proven, torque_limit
from flyswatter.safety.interval_proof import Motion, Samples, Timeline
from flyswatter.safety.self_collision import SelfCollision


class SampleRuns:
    """A motion's samples at sorted times, taken run by run as a check needs them.

    Each sample is of its own instant, so the samples of a run are those of all the
    times sampled at once; a check that fails on its first run never samples the rest.
    A check's span of times (t <= bound, t >= bound) is a run of consecutive samples.
    """

    def __init__(self, timeline: Timeline, times: np.ndarray, bodies: SelfCollision) -> None:
        self.timeline, self.times, self.bodies = timeline, np.asarray(times, float), bodies
        self._taken: Samples | None = None

    def upto(self, bound: float) -> int:
        """How many samples are at t <= bound."""
        return int(np.searchsorted(self.times, bound, side="right"))

    def since(self, bound: float) -> int:
        """The index of the first sample at t >= bound."""
        return int(np.searchsorted(self.times, bound, side="left"))

    def span(self, start: int, stop: int) -> Samples:
        """Samples ``start`` to ``stop`` (excluded), those not yet taken sampled now."""
        stop = min(stop, len(self.times))
        taken = self._taken
        have = 0 if taken is None else len(taken.t)
        if taken is None or stop > have:
            more = Samples.of(self.timeline, self.times[have:stop], self.bodies)
            if taken is not None:
                more = Samples(
                    np.concatenate([taken.t, more.t]),
                    np.concatenate([taken.qd, more.qd]),
                    np.concatenate([taken.links, more.links]),
                    np.concatenate([taken.placements, more.placements]),
                )
            self._taken = taken = more
        return Samples(
            taken.t[start:stop],
            taken.qd[start:stop],
            taken.links[start:stop],
            taken.placements[start:stop],
        )


def waiting_ball_failure(
    prove: Callable[[Samples, float, list[int]], float | None],
    runs: SampleRuns,
    bodies: tuple[list[int], list[int]],
    ends: tuple[float, float],
    final: float,
    tolerance: float,
    margin: float,
) -> str | None:
    """The waiting ball's clearances: None if they hold, else the first that fails.

    Its name in ``CheckFailure``: ``PLATE_NEAR`` or ``ARM_NEAR`` where a body comes
    within ``margin`` of the waiting ball before ``final`` (the final approach's start)
    but does not touch it (the same proof with the touch's margin, the execution
    tolerance ``tolerance`` [m], tells the two apart); ``PLATE_EARLY`` or ``ARM_EARLY``
    where it touches it before then, or from then on before ``ends[0]`` (the plate) or
    ``ends[1]`` (the other bodies).
    """
    before = runs.span(0, runs.upto(final))
    for body, columns, end in zip(("PLATE", "ARM"), bodies, ends, strict=True):
        if prove(before, max(tolerance, margin), columns) is not None:
            touched = prove(before, tolerance, columns) is not None
            return f"{body}_EARLY" if touched else f"{body}_NEAR"
        if prove(runs.span(runs.since(final), runs.upto(end)), tolerance, columns) is not None:
            return f"{body}_EARLY"
    return None


def peak_torque_ratio(checker: MotionCheck, timeline: Timeline, qd_hit: np.ndarray) -> float:
    """max |tau_i| / limit_i of the motion as the simulator executes it (one compiled call).

    Above the torque limit, the first ratio found (the motion is refused).
    """
    dt = checker.config.control_period
    periods = math.ceil(timeline.end / dt) + 1
    contact = int(timeline.contact // dt)
    limit = torque_limit(checker.config)
    return checker.robot.dynamics.command_peak(
        timeline.compiled(), dt, periods, contact, qd_hit, limit
    )


def check(
    checker: MotionCheck,
    scenario: Scenario,
    q_hit: np.ndarray,
    launch_velocity: np.ndarray,
    motion: Motion,
    repeats_from: float | None = None,
) -> CheckResult:
    """``MotionCheck.__call__`` as it was: one compiled proof per clearance, run by run."""
    cfg = checker.config
    at_hit = checker.hit_pose(q_hit)
    if at_hit is not None:
        return at_hit
    timeline = Timeline(motion)
    contact = timeline.contact
    acceleration = timeline.peak_acceleration(checker.acceleration)
    tolerance = float(checker.reach[checker.plate] @ acceleration) * cfg.control_period**2 / 8
    fly = scenario.fly_position
    flight = ballistics.time_to_height(fly, launch_velocity, scenario.gravity, WORLD.ball_radius)
    landing = contact + flight
    separated = contact + SEPARATION_WINDOW
    qd_hit = motion.brake.at_time(0.0)[1]
    widening = scenario.uncertainty if isinstance(scenario, AimedScenario) else 0.0
    final = final_approach_length(
        checker.plate_normal_speed(q_hit, qd_hit), cfg.margins, contact,
        cfg.early_touch_window, widening,
    )  # fmt: skip
    period = cfg.check_period
    pieces = scenario.before_contact(contact) if isinstance(scenario, AimedScenario) else None
    spans = [] if pieces is None else [t for piece in pieces for t in piece[3:5]]
    times = np.unique(
        np.concatenate(
            [
                np.linspace(0.0, timeline.end, max(2, math.ceil(timeline.end / period) + 1)),
                np.arange(timeline.end, landing, HOLD_PERIOD),
                [contact - final, contact - cfg.early_touch_window, contact],
                [separated, landing],
                spans,
            ]
        )
    )
    runs = SampleRuns(timeline, times[times >= 0.0], checker.bodies)
    others = checker.others

    def waiting_ball(samples: Samples, margin: float, columns: list[int]) -> float | None:
        # the waiting ball, or each piece of a moving fly's path with its margin widened
        # by the piece's bound (the spans' ends are samples: each interval is one piece's)
        if pieces is None:
            return checker.prove(
                Proven.WAITING_BALL, timeline, samples, margin, columns, (doubles(fly),)
            )[0]
        for *path, bound in pieces:
            failure = checker.prove(
                Proven.FLYING_BALL, timeline, samples, margin + bound, columns, tuple(path)
            )[0]
            if failure is not None:
                return failure
        return None

    near = waiting_ball_failure(
        waiting_ball,
        runs, ([checker.plate], others), (contact - cfg.early_touch_window, contact),
        contact - final, tolerance, cfg.margins.waiting_ball + widening,
    )  # fmt: skip
    if near is not None:
        return CheckResult(CheckFailure[near])
    if not within_position_limits(motion, checker.lower, checker.upper):
        return CheckResult(CheckFailure.JOINT_LIMITS)
    if not within_speed_limits(motion, checker.speed):
        return CheckResult(CheckFailure.JOINT_SPEEDS)
    arm = runs.span(0, runs.upto(timeline.end))
    failure, min_ground = checker.prove(Proven.GROUND, timeline, arm, cfg.margins.ground)
    if failure is not None:
        lowest = checker.clearance_at(timeline.state(np.array([failure]))[0][0])
        return CheckResult(
            CheckFailure.APPROACH_GROUND
            if failure < contact
            else CheckFailure.AFTER_CONTACT_GROUND,
            min_ground=min(min_ground, lowest.ground),
            lowest=lowest.lowest,
        )
    failure, min_base = checker.prove(Proven.BASE, timeline, arm, cfg.margins.base)
    if failure is not None:
        return CheckResult(CheckFailure.BASE, min_base=min_base)
    torque_ratio = peak_torque_ratio(checker, timeline, qd_hit)
    if not torque_ratio <= torque_limit(cfg):
        return CheckResult(CheckFailure.TORQUE, peak_torque_ratio=torque_ratio)
    own = arm
    if repeats_from is not None:
        own = runs.span(0, min(runs.upto(repeats_from) + 1, len(arm.t)))
    failure, min_self = checker.prove(Proven.SELF, timeline, own, cfg.margins.self_distance)
    if failure is not None:
        return CheckResult(CheckFailure.SELF, min_ground=min_ground, min_base=min_base)
    flying = (doubles(fly), doubles(launch_velocity), float(scenario.gravity), contact, landing)
    margin = POST_CONTACT_TOLERANCE_FACTOR * tolerance
    window = ((motion.brake, motion.back), contact, min(separated, landing))
    if checker.separation.prove(*window, fly, launch_velocity, scenario.gravity) is not None:
        return CheckResult(CheckFailure.CATCHES_UP)
    later = runs.span(runs.since(separated), runs.upto(landing))
    if (
        checker.prove(Proven.FLYING_BALL, timeline, later, margin, [checker.plate], flying)[0]
        is not None
    ):
        return CheckResult(CheckFailure.CATCHES_UP)
    flown = runs.span(runs.since(contact), runs.upto(landing))
    if checker.prove(Proven.FLYING_BALL, timeline, flown, margin, others, flying)[0] is not None:
        return CheckResult(CheckFailure.FLIGHT_CROSSES_ARM)
    return CheckResult(None, torque_ratio, min_ground, min_base, "", min_self, final)
