"""Precise mode's planner: the soonest hit whose whole motion is proven safe.

1. *ballistics* -- the ball centre is aimed at z = radius over the basket
   centre (where SPEC.md measures the landing), for several flight times
   around the minimum-speed one;
2. *hit states* -- the candidates of :mod:`flyswatter.planning.precise.candidates`;
3. *trajectories* -- for the candidates in order of a lower bound on their
   time to contact, the motions of :mod:`flyswatter.planning.precise.motions`.
   The first candidate whose whole motion passes the checks
   (:mod:`flyswatter.planning.precise.motion_check`) and whose contact time no other
   candidate can beat wins: the soonest feasible hit of the grid, under
   Ruckig's acceleration box. A coarse
   grid is searched first, a fine one only if it finds nothing. On the fine
   grid, a candidate whose direct approach swings too close to the ground
   is also tried through a pre-hit pose on its own line, at its later
   contact time;
4. *torque-limited timing* -- the winner's approach path re-timed within the
   motors' torques (:mod:`flyswatter.planning.precise.retiming`), kept if
   its whole motion passes the same checks;
5. *optimised run-ups* (``PreciseConfig.run_up_search``) -- where every hit
   of the fine grid fails and some approach came too close to the ground, a
   direct transcription within the torques to a few of its hit states
   (:mod:`flyswatter.planning.precise.run_ups`), checked the same way; a
   refusal then names the closest run-up it found.

A fly that moves (the scenario's motion) is planned by the perfect-information
interception (:mod:`flyswatter.planning.precise.intercept`), which runs this search
on points of its true path.
"""

from __future__ import annotations

import heapq
import math
from collections import Counter
from collections.abc import Sequence

import numpy as np

from flyswatter.config import UR10, WORLD, PreciseConfig
from flyswatter.errors import UnreachableError
from flyswatter.model import ur_inverse
from flyswatter.model.robot import SwatterRobot
from flyswatter.model.scenario import ImpactLaw, Scenario
from flyswatter.planning.base import HitState, Plan, Planner
from flyswatter.planning.precise.candidates import (
    Candidate,
    CandidateStream,
    SearchGrid,
    candidate_stream,
)
from flyswatter.planning.precise.incoming import launch_normals
from flyswatter.planning.precise.intercept import Interception
from flyswatter.planning.precise.motion_check import MotionCheck
from flyswatter.planning.precise.motions import HitMotions, MovingStart
from flyswatter.planning.precise.refusals import (
    APPROACH_GROUND,
    ARM_IN_BALL_AT_START,
    checks_failed,
    failure_label,
    refuse_without_search,
)
from flyswatter.planning.precise.retiming import TorqueRetiming, rejoins
from flyswatter.planning.precise.run_ups import RunUpSearch, plan_run_up
from flyswatter.planning.precise.verdicts import CheckFailure, CheckResult, PreciseDiagnostics
from flyswatter.safety.interval_proof import Motion
from flyswatter.safety.promise import Promise
from flyswatter.trajectories.path_timing import AccelerationSpline, PathTiming
from flyswatter.trajectories.ruckig_motion import KinematicLimits, RuckigTrajectory, TrajectoryError
from flyswatter.trajectories.trajectory import (
    ChainedTrajectory,
    MotionSequence,
    Phase,
    Segment,
    TrajectoryHead,
)


class PrecisePlanner(Planner):
    """Exact contact, aimed ballistics, IK-branch search, Ruckig motions, proven checks."""

    mode = "precise"
    adapts_to_physics = True
    reference = True

    def __init__(self, robot: SwatterRobot | None = None, config: PreciseConfig | None = None):
        super().__init__(robot)
        self.config = config or PreciseConfig()
        cfg = self.config
        self.limits = KinematicLimits(
            velocity=UR10.speed * cfg.limits.speed_margin,
            acceleration=np.asarray(cfg.limits.max_acceleration),
            jerk=np.asarray(cfg.limits.max_jerk),
        )
        self.lower = np.asarray(UR10.position_lower)
        self.upper = np.asarray(UR10.position_upper)
        self.searches = (SearchGrid.of(cfg.coarse), SearchGrid.of(cfg.fine, pre_hit=True))
        self.motions = HitMotions(self.robot, cfg, self.limits)
        self.checker = MotionCheck(
            self.robot, self.monitor, cfg, self.limits, self.lower, self.upper, self.bodies
        )
        self.retiming = TorqueRetiming(self.robot, cfg, self.limits) if cfg.torque_timing else None
        self.run_ups = (
            RunUpSearch(self.robot, self.monitor, cfg, self.limits, cfg.run_ups.hits)
            if cfg.run_up_search
            else None
        )

    def start_configuration(self, scenario: Scenario) -> np.ndarray:
        """The start pose of the configuration (the report's +y home pose) [rad]."""
        return np.array(self.config.start_pose)

    def promise(self) -> Promise:
        """An accepted plan's promise, with this planner's margins."""
        return Promise.of(self.config)

    def warm_up(self) -> None:
        """Build the torque timing's compiled time scaling before the first plan."""
        if self.retiming is not None:
            self.retiming.load()

    # --- planning -------------------------------------------------------------------

    def plan(self, scenario: Scenario, law: ImpactLaw | None = None) -> Plan:
        """The soonest feasible hit; raises UnreachableError with the reason if none.

        The hit is planned for the impact ``law`` (default: the scenario's own
        model); the plan records it.

        The coarse search grid first; if it finds nothing, the fine one; then,
        if the configuration asks for it and some approach came too close to the
        ground, the optimised run-ups (:meth:`plan_run_up`), unless the fine search
        stopped on a waiting ball within its margin of the arm at the start pose, where
        every run-up starts too. Two scenarios need no search, and are refused once,
        before either grid.
        """
        law = law or scenario.impact
        if scenario.motion is not None:  # a moving fly: the perfect-information interception
            return Interception(self).plan(scenario, law)
        refuse_without_search(scenario, law)
        for grid in self.searches[:-1]:
            try:
                return self.plan_on(scenario, grid, law)
            except UnreachableError:
                pass
        try:
            return self.plan_on(scenario, self.searches[-1], law)
        except UnreachableError as refusal:
            failures = refusal.numbers.get("failures")
            low = isinstance(failures, dict) and CheckFailure.APPROACH_GROUND in failures
            # every run-up starts at the start pose too
            at_start = refusal.numbers.get(ARM_IN_BALL_AT_START, False)
            if self.run_ups is None or not low or at_start:
                raise
            return self.plan_run_up(scenario, refusal, law)

    def plan_run_up(
        self, scenario: Scenario, refusal: UnreachableError, law: ImpactLaw | None = None
    ) -> Plan:
        """The first optimised run-up whose whole motion passes the checks.

        See :func:`~flyswatter.planning.precise.run_ups.plan_run_up`.
        """
        assert self.run_ups is not None
        return plan_run_up(self, scenario, refusal, law)

    def plan_from(self, scenario: Scenario, law: ImpactLaw, start: MovingStart) -> Plan:
        """The first proven hit that continues the motion under way at ``start``.

        The grids in turn, as :meth:`plan` searches them, each from the arm's state at
        ``start.time`` (:meth:`plan_on`); no run-up, pre-hit pose or re-timing: the arm
        is moving, and the committed motion until then is kept as it is.

        Raises:
            UnreachableError: no grid's candidate gives a proven continuation.
        """
        for grid in self.searches[:-1]:
            try:
                return self.plan_on(scenario, grid, law, start)
            except UnreachableError:
                pass
        return self.plan_on(scenario, self.searches[-1], law, start)

    def plan_on(
        self,
        scenario: Scenario,
        grid: SearchGrid,
        law: ImpactLaw | None = None,
        start: MovingStart | None = None,
    ) -> Plan:
        """The soonest feasible hit among one search grid's candidates.

        Best-first: candidates (from a :class:`CandidateStream`, whose
        velocities are computed in batches in order of a travel-time bound)
        wait in ``pending`` by their time bound; the most promising is timed
        with Ruckig (its approach ending at the hit's braking acceleration)
        into ``computed``; the soonest timed approach is checked once no
        pending bound and no unprocessed batch could be sooner. The bounds are
        double-integrator minimum times under the same speed and acceleration
        limits: no trajectory to the hit state within those limits is faster,
        whatever its final acceleration (Ruckig's jerk-limited ones included).
        So the first candidate that passes is the soonest feasible hit of the
        grid. A candidate whose direct approach is too low is put back through
        the pre-hit pose, at its later time, where the grid allows it. A checked
        candidate's hit pose is checked first (the ground, the base and itself at
        contact, :meth:`MotionCheck.hit_pose`): a pose that fails fails every motion to
        it, whose brake and return are then never computed.

        The search stops at its first motion whose arm or handle comes too near the
        waiting ball if the ball is already within its margin of them at the start pose
        (:meth:`MotionCheck.arm_in_waiting_ball_at_start`): every motion of the grid
        starts there, at rest, so none can pass. The refusal counts the candidates
        tried until then and says why it stopped.

        From a ``start`` under way (:meth:`plan_from`) the candidates' time bounds and
        poses are taken from the arm's position then, as if at rest there, counted from
        the cut and no sooner than the aim: the bounds order the search but no longer
        bound a moving arm's times, so the first that passes is a proven hit, not
        necessarily the soonest.
        """
        q_start = self.start_configuration(scenario)
        q_search = q_start if start is None else start.q
        stream = self.candidate_stream(scenario, q_search, grid, law)
        motions = self.motions
        pending: list[tuple[float, int]] = []  # (time bound, candidate index)
        # (contact time, candidate index, approach, its acceleration at the hit, whether
        # the approach goes through the pre-hit pose)
        computed: list[
            tuple[float, int, RuckigTrajectory | ChainedTrajectory, np.ndarray, bool]
        ] = []
        failures: Counter[str] = Counter()  # by the wording of the reason
        kinds: Counter[CheckFailure] = Counter()  # the checks' own failures
        checked = 0
        deepest: CheckResult | None = None
        start_tested = False  # whether the waiting ball was tested at the start pose

        def when(bound: float) -> float:
            """A candidate's time bound as a contact time.

            From the start; under way, after the motion's cut and no sooner than the aim
            (every contact is).
            """
            return bound if start is None else max(start.time + bound, start.contact)

        while checked < grid.max_checks:
            untimed = pending[0][0] if pending else math.inf
            if when(stream.frontier) < min(untimed, computed[0][0] if computed else math.inf):
                for k in stream.next_batch():
                    heapq.heappush(pending, (when(float(stream.bounds[k])), k))
                continue
            if pending and (not computed or untimed < computed[0][0]):
                _, k = heapq.heappop(pending)
                try:
                    direct, qdd_hit = motions.approach(q_start, stream[k], scenario.gravity, start)
                except TrajectoryError:
                    failures[CheckFailure.NO_APPROACH] += 1
                    kinds[CheckFailure.NO_APPROACH] += 1
                    continue
                heapq.heappush(computed, (direct.duration, k, direct, qdd_hit, False))
                continue
            if not computed:
                break
            _, k, approach, qdd_hit, via_pre_hit = heapq.heappop(computed)
            candidate = stream[k]
            checked += 1
            # the hit pose's own checks first: a pose that fails them fails every motion to
            # it, which then needs no brake, return or proof
            at_hit = self.checker.hit_pose(candidate.q)
            if at_hit is not None:
                verdict = at_hit
            else:
                try:
                    motion = motions.motion(q_start, candidate, approach, qdd_hit)
                except TrajectoryError:
                    failures[CheckFailure.NO_BRAKE_OR_RETURN] += 1
                    kinds[CheckFailure.NO_BRAKE_OR_RETURN] += 1
                    continue
                verdict = self.check(scenario, candidate, motion)
            if verdict.failure is None:
                ruckig_contact = motion.approach.duration
                if start is None:
                    motion, verdict = self.torque_timed(scenario, candidate, motion, verdict)
                kind = "via the pre-hit pose" if via_pre_hit else "direct"
                return self.plan_of(
                    scenario, q_start, candidate, motion, verdict, checked, ruckig_contact,
                    kind if start is None else "continued", law or scenario.impact,
                )  # fmt: skip
            if verdict.lowest and (deepest is None or verdict.min_ground > deepest.min_ground):
                deepest = verdict  # the least bad ground clearance, for the reason
            kinds[verdict.failure] += 1
            failure = str(verdict.failure)
            moving = start is not None
            if verdict.failure == APPROACH_GROUND and grid.pre_hit and not (via_pre_hit or moving):
                detour = motions.pre_hit_approach(q_start, candidate, qdd_hit)
                if detour is not None:  # back in line, at its own (later) contact time
                    heapq.heappush(computed, (detour.duration, k, detour, qdd_hit, True))
                    continue
                failure += " (and no usable pre-hit pose)"
            failures[failure_label(failure, via_pre_hit)] += 1
            if verdict.failure in (CheckFailure.ARM_EARLY, CheckFailure.ARM_NEAR) and not (
                start_tested or moving
            ):
                # the same answer for every motion of the search: they all start there
                start_tested = True
                if self.checker.arm_in_waiting_ball_at_start(scenario, motion):
                    margin = self.config.margins.ground
                    raise checks_failed(failures, kinds, deepest, margin, at_start=True)
        if not failures:
            stream.exhaust()
            raise stream.refusal()
        raise checks_failed(failures, kinds, deepest, self.config.margins.ground)

    def torque_timed(
        self, scenario: Scenario, candidate: Candidate, motion: Motion, verdict: CheckResult
    ) -> tuple[Motion, CheckResult]:
        """The passing motion with its approach re-timed within the torques, if that passes too.

        The approach's path is kept and run as fast as the motors allow
        (:class:`~flyswatter.planning.precise.retiming.TorqueRetiming`) and the motion checked
        again, its self clearance only until it rejoins Ruckig's passing motion (``rejoins``).
        Ruckig's motion (and its verdict) is kept when the configuration turns re-timing off,
        when no sooner timing is found, or when the re-timed motion fails a check.
        """
        if self.retiming is None:
            return motion, verdict
        approach = self.retiming(motion.approach)
        if approach is None:
            return motion, verdict
        timed = Motion(approach, motion.brake, motion.back)
        launch = candidate.ballistic.launch_velocity
        timed_verdict = self.checker(scenario, candidate.q, launch, timed, rejoins(approach))
        if timed_verdict.failure is not None:
            return motion, verdict
        return timed, timed_verdict

    def candidate_stream(
        self,
        scenario: Scenario,
        q_start: np.ndarray,
        grid: SearchGrid,
        law: ImpactLaw | None = None,
    ) -> CandidateStream:
        """The hit states of a grid's launches, to be processed batch by batch.

        See :func:`~flyswatter.planning.precise.candidates.candidate_stream`.
        """
        cfg = self.config
        return candidate_stream(
            scenario, q_start, grid, self.limits, self.monitor, cfg.margins.ground,
            cfg.max_flight_time, law or scenario.impact,
        )  # fmt: skip

    def candidates(
        self,
        scenario: Scenario,
        q_start: np.ndarray,
        grid: SearchGrid,
        law: ImpactLaw | None = None,
    ) -> tuple[Sequence[Candidate], tuple[float, np.ndarray | None]]:
        """Every hit state within the speed limits over the flight times tried.

        All batches of :meth:`candidate_stream` at once.

        Returns:
            The candidates (``.bounds`` their time bounds), and (best speed ratio
            found, its joint velocity).
        """
        stream = self.candidate_stream(scenario, q_start, grid, law)
        stream.exhaust()
        return stream, stream.best

    def check(self, scenario: Scenario, candidate: Candidate, motion: Motion) -> CheckResult:
        """Is the whole motion safe, within the limits, and clean at the ball?

        See :class:`~flyswatter.planning.precise.motion_check.MotionCheck`.
        """
        return self.checker(scenario, candidate.q, candidate.ballistic.launch_velocity, motion)

    def plan_of(
        self,
        scenario: Scenario,
        q_start: np.ndarray,
        candidate: Candidate,
        motion: Motion,
        verdict: CheckResult,
        checked: int,
        ruckig_contact: float,
        approach: str,
        law: ImpactLaw,
    ) -> Plan:
        """The plan of a candidate whose ``motion`` passed the checks (``verdict``)."""
        ballistic = candidate.ballistic
        normal = launch_normals(law, [ballistic.direction], [ballistic.launch_velocity])[0]
        pieces = getattr(motion.approach, "pieces", (motion.approach,))
        # a committed motion's head is timed as the trajectory it is cut from
        pieces = [p.trajectory if isinstance(p, TrajectoryHead) else p for p in pieces]
        timing = "Ruckig"
        if any(isinstance(piece, PathTiming) for piece in pieces):
            timing = "torque-limited"
        elif any(isinstance(piece, AccelerationSpline) for piece in pieces):
            timing = "optimised"
        hit = HitState(
            candidate.q, candidate.qd, scenario.fly_position - WORLD.ball_radius * normal, normal
        )
        sequence = MotionSequence(
            (
                Segment(Phase.HIT, motion.approach),
                Segment(Phase.RETURN, motion.brake),
                Segment(Phase.RETURN, motion.back),
            )
        )
        return Plan(
            ballistic=candidate.ballistic,
            hit=hit,
            motion=sequence,
            contact_time=motion.approach.duration,
            q_start=q_start,
            impact_law=law,
            diagnostics=PreciseDiagnostics(
                branch=ur_inverse.IK_BRANCH_NAMES[candidate.branch],
                pan=candidate.pan,
                flight_time=candidate.ballistic.flight_time,
                hit_speed_ratio=candidate.speed_ratio,
                approach=approach,
                timing=timing,
                ruckig_contact_time=ruckig_contact,
                peak_torque_ratio=verdict.peak_torque_ratio,
                planned_min_ground=verdict.min_ground,
                planned_min_base=verdict.min_base,
                planned_min_self=verdict.min_self,
                candidates_checked=checked,
                final_approach=verdict.final_approach,
            ),
        )
