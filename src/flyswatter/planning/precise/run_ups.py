"""Optimised run-ups: for the hits no Ruckig approach reaches.

A low fly hit from below needs the paddle to come up to it fast, and a
time-optimal approach under the acceleration box swings an elbow or a wrist
through the ground on its way. :class:`RunUpSearch` ranks the fine grid's hit
states by how low a straight run-up to them would come, has
:class:`~flyswatter.planning.precise.run_up_optimiser.RunUpOptimiser` shape a
run-up by the arm's own dynamics to the best few, and makes each one that
clears the ground a whole motion for the planner's checks: Ruckig from the
start to the run-up's rest pose, the run-up, the brake and the return
(``PreciseConfig.run_up_search`` turns it on).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from flyswatter.config import PreciseConfig
from flyswatter.errors import UnreachableError
from flyswatter.model import ur_kinematics
from flyswatter.model.robot import SwatterRobot
from flyswatter.planning.precise.candidates import Candidate, CandidateStream, SearchGrid, pans
from flyswatter.planning.precise.hit_states import hit_velocities
from flyswatter.planning.precise.run_up_optimiser import RunUp, RunUpOptimiser
from flyswatter.planning.precise.verdicts import CheckFailure, CheckResult, torque_limit
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.safety.interval_proof import Motion
from flyswatter.trajectories.path_timing import AccelerationSpline
from flyswatter.trajectories.ruckig_motion import (
    KinematicLimits,
    RuckigTrajectory,
    TrajectoryError,
    time_optimal,
    time_optimal_stop,
)
from flyswatter.trajectories.trajectory import ChainedTrajectory

if TYPE_CHECKING:
    from flyswatter.model.scenario import ImpactLaw, Scenario
    from flyswatter.planning.base import Plan
    from flyswatter.planning.precise.planner import PreciseDiagnostics, PrecisePlanner

DURATIONS = (0.3,)  # [s] the first guesses of the run-up length, per hit state (IPOPT varies it)
NULL_FRACTIONS = np.linspace(0.03, 0.97, 7)  # spin rates tried, across the feasible interval
LOOK_BACK = np.linspace(0.0, 0.12, 7)  # [s]: the ranking's straight-line look back
REST_BOX_SHRINK = 0.6  # Ruckig's box to a run-up's rest pose, shrunk by this per try
REST_BOX_TRIES = 4
TORQUE_SHARE = 0.98  # of the checks' torque limit, for the ways to and from a run-up


@dataclass(frozen=True)
class RunUpResult:
    """What a run-up search found.

    Attributes:
        best: the run-up within the torques that came least low (None if none did),
            with its hit.
        runs: optimisations run; hits: hit states tried; seconds: the time taken.
        failed: the run-ups that cleared the margin but whose whole motion failed
            a check, by the check (or by "no brake or return").
        passed: (hit, motion, verdict, run-up) of the first run-up whose whole
            motion passed the checks, or None.
    """

    best: tuple[RunUp, Candidate] | None
    runs: int
    hits: int
    seconds: float
    failed: Counter[str]
    passed: tuple[Candidate, Motion, CheckResult, RunUp] | None = None

    def describe(self, ground_margin: float) -> str:
        """The closest run-up, in words (for a refusal)."""
        searched = (
            f"{self.runs} run-ups to {self.hits} hit states by direct transcription "
            f"(IPOPT, {self.seconds:.1f} s)"
        )
        if self.best is None:
            return f"no optimised run-up ended within the torques ({searched})"
        run, _ = self.best
        checked = ""
        if self.failed:
            counts = ", ".join(f"{n} {reason}" for reason, n in self.failed.most_common())
            checked = f"; of those clear of it, {counts}"
        return (
            f"the best optimised run-up takes the {run.lowest_object} to z = "
            f"{run.lowest * 1e3:.1f} mm at {run.torque_ratio:.2f} of the torque limits "
            f"(the plan keeps {ground_margin * 1e3:.0f} mm{checked}; {searched})"
        )


class RunUpSearch:
    """Optimised run-ups to the fine grid's hit states that come least low.

    The hit states: every pose of the grid's launches and pans (``pans``), at
    ``NULL_FRACTIONS`` of its feasible spin interval, ranked by how low the arm
    would be if it had come along the hit velocity's straight line for the last
    ``LOOK_BACK`` seconds; the best ``hits`` distinct (launch, IK branch) pairs
    are optimised, at each of ``DURATIONS``.
    """

    def __init__(
        self,
        robot: SwatterRobot,
        monitor: ClearanceMonitor,
        config: PreciseConfig,
        limits: KinematicLimits,
        hits: int,
    ) -> None:
        self.monitor, self.config, self.limits, self.hits = monitor, config, limits, hits
        self.optimiser = RunUpOptimiser(robot, monitor, config, limits)
        self.dynamics = robot.dynamics

    def hit_states(self, stream: CandidateStream) -> list[Candidate]:
        """The ``hits`` hit states to optimise, the least low first."""
        found = hit_velocities(stream.poses, stream.tip_velocities, self.limits.velocity)
        found = found.take(found.null_range[:, 0] <= found.null_range[:, 1])
        if not len(found):
            return []
        lo, hi = found.null_range[:, :1], found.null_range[:, 1:]
        alphas = lo + NULL_FRACTIONS[None, :] * (hi - lo)  # (K, F)
        qd = found.qd[:, None, :] + alphas[..., None] * found.null_direction[:, None, :]
        back = found.q[:, None, None, :] - qd[:, :, None, :] * LOOK_BACK[None, None, :, None]
        links = ur_kinematics.link_placements(back.reshape(-1, 6))
        heights = self.monitor.ground_heights(links).min(axis=1).reshape(back.shape[:3])
        # a hit pose within the ground margin at contact cannot be planned, however run up to
        score = np.where(heights[:, :, :1] >= self.config.margins.ground, heights, -np.inf)
        score = score.min(axis=2)  # (K, F)
        chosen, seen = [], set()
        for flat in np.argsort(-score, axis=None, kind="stable"):
            k, f = np.unravel_index(flat, score.shape)
            if score[k, f] == -np.inf:
                break
            key = (int(found.contact[k]), int(found.branch[k]), float(found.pan[k]))
            if key in seen:
                continue
            seen.add(key)
            ratio = float(np.max(np.abs(qd[k, f]) / self.limits.velocity))
            launch = int(found.contact[k])
            hit = Candidate(
                stream.solutions[launch], stream.tips[launch], found.q[k], qd[k, f], ratio,
                float(found.pan[k]), int(found.branch[k]), math.nan,
            )  # fmt: skip
            chosen.append(hit)
            if len(chosen) == self.hits:
                break
        return chosen

    def __call__(
        self,
        stream: CandidateStream,
        gravity: float,
        check: Callable[[Candidate, Motion], CheckResult],
    ) -> RunUpResult:
        """The first run-up whose whole motion passes ``check``, and the closest one.

        Args:
            stream: the fine grid's candidate stream (its launches and poses).
            gravity: the ball's [m/s^2].
            check: the planner's checks of a hit's whole motion.
        """
        start = time.perf_counter()
        zero = np.zeros(6)
        q_start = stream.q_start
        best: tuple[RunUp, Candidate] | None = None
        runs = 0
        failed: Counter[str] = Counter()
        candidates = self.hit_states(stream)
        for candidate in candidates:
            try:
                guess = time_optimal(q_start, zero, candidate.q, candidate.qd, self.limits)
            except TrajectoryError:
                continue
            normal = candidate.ballistic.direction
            apart = self.optimiser.separation(candidate.q, candidate.qd, normal, gravity)
            tip = self.optimiser.robot.tip_jacobian(candidate.q) @ candidate.qd
            ball = (stream.scenario.fly_position, float(normal @ tip[:3]))
            for duration in DURATIONS:
                run = self.optimiser(guess, candidate.q, candidate.qd, apart, ball, duration)
                runs += 1
                if not run.within_torques:
                    continue
                if best is None or run.lowest > best[0].lowest:
                    best = (run, candidate)
                if run.lowest < self.config.margins.ground:
                    continue
                motion = self.motion(q_start, run.motion)
                if motion is None:
                    failed[str(CheckFailure.NO_BRAKE_OR_RETURN)] += 1
                    continue
                verdict = check(candidate, motion)
                if verdict.failure is None:
                    return RunUpResult(
                        best, runs, len(candidates), time.perf_counter() - start, failed,
                        (candidate, motion, verdict, run),
                    )  # fmt: skip
                failed[str(verdict.failure)] += 1
        return RunUpResult(best, runs, len(candidates), time.perf_counter() - start, failed)

    def rest_to_rest(self, q_from: np.ndarray, q_to: np.ndarray) -> RuckigTrajectory:
        """Ruckig from rest to rest, within the torques.

        Ruckig's box near the poses a run-up reaches (the arm out low) can ask more
        than the motors have: on the way to its rest pose, and back to the start after
        the brake. The box is shrunk by ``REST_BOX_SHRINK`` until the torques sampled
        every control period keep ``TORQUE_SHARE`` of the checks' limit (the last try
        is kept: the checks decide).
        """
        zero = np.zeros(6)
        limit = TORQUE_SHARE * torque_limit(self.config)
        limits = self.limits
        for _ in range(REST_BOX_TRIES):
            motion = time_optimal(q_from, zero, q_to, zero, limits)
            t = np.arange(0.0, motion.duration, self.config.control_period)
            if self.dynamics.peak(*motion.sample(t)).ratio <= limit:
                break
            limits = dataclasses.replace(
                limits, acceleration=limits.acceleration * REST_BOX_SHRINK,
                jerk=limits.jerk * REST_BOX_SHRINK,
            )  # fmt: skip
        return motion

    def motion(self, q_start: np.ndarray, run_up: AccelerationSpline) -> Motion | None:
        """The run-up's whole motion; None if Ruckig finds no part of it.

        Ruckig from the start to the run-up's rest pose, the run-up (its contact
        in a control period's middle), the brake from the hit, the return.
        """
        dt = self.config.control_period
        try:
            to_rest = self.rest_to_rest(q_start, run_up.q0)
            end = to_rest.duration + run_up.length
            hold = (math.ceil(end / dt - 0.5) + 0.5) * dt - end  # in [0, dt)
            approach = ChainedTrajectory((to_rest, run_up.held(hold)))
            q_hit, qd_hit, qdd_hit = run_up.at_time(run_up.duration)
            brake = time_optimal_stop(q_hit, qd_hit, self.limits, qdd_hit)
            q_stop = brake.at_time(brake.duration)[0]
            back = self.rest_to_rest(q_stop, q_start)
        except TrajectoryError:
            return None
        return Motion(approach, brake, back)


def plan_run_up(
    planner: PrecisePlanner,
    scenario: Scenario,
    refusal: UnreachableError,
    law: ImpactLaw | None = None,
) -> Plan:
    """The first optimised run-up whose whole motion passes ``planner``'s checks.

    Its plan's diagnostics carry the run-up's lowest point, torque ratio and the
    search's time (``run_up_lowest`` [m], ``run_up_torque_ratio``, ``run_up_seconds``).

    Raises:
        UnreachableError: ``refusal`` (the fine search's), its reason extended
            by the closest run-up found and the search that found it
            (:meth:`RunUpResult.describe`, also its number ``run_up``), its
            numbers by ``run_up_lowest`` [m], ``run_up_torque_ratio`` and
            ``run_up_seconds``.
    """
    assert planner.run_ups is not None
    q_start = planner.start_configuration(scenario)
    fine = planner.searches[-1]
    grid = SearchGrid(fine.flight_time_factors, pans(planner.config.run_ups.pan_samples), 0)
    stream = planner.candidate_stream(scenario, q_start, grid, law)
    found = planner.run_ups(
        stream, scenario.gravity, lambda hit, motion: planner.check(scenario, hit, motion)
    )
    if found.passed is None:
        said = found.describe(planner.config.margins.ground)
        numbers = dict(refusal.numbers, run_up_seconds=found.seconds, run_up=said)
        if found.best is not None:
            best, _ = found.best
            numbers.update(run_up_lowest=best.lowest, run_up_torque_ratio=best.torque_ratio)
        raise UnreachableError(f"{refusal}; {said}", refusal.kind, **numbers)
    candidate, motion, verdict, run = found.passed
    tried = refusal.numbers.get("tried", 0)
    assert isinstance(tried, int)  # checks_failed counts the candidates it tried
    try:
        ruckig_contact = planner.motions.approach(q_start, candidate, scenario.gravity)[0].duration
    except TrajectoryError:
        ruckig_contact = motion.approach.duration
    plan = planner.plan_of(
        scenario, q_start, candidate, motion, verdict,
        tried + sum(found.failed.values()) + 1,
        ruckig_contact, "optimised run-up", law or scenario.impact,
    )  # fmt: skip
    diagnostics = dataclasses.replace(
        cast("PreciseDiagnostics", plan.diagnostics), run_up_lowest=run.lowest,
        run_up_torque_ratio=run.torque_ratio, run_up_seconds=found.seconds,
    )  # fmt: skip
    return dataclasses.replace(plan, diagnostics=diagnostics)
