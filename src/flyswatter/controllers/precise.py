"""Precise mode: the report's task structure, made exact and limit-respecting.

Planning (scenario in, :class:`~flyswatter.controllers.base.Plan` out):

1. *ballistics* -- the ball centre is aimed at z = radius over the basket
   centre (where SPEC.md measures the landing), for several flight times
   around the minimum-speed one (:class:`SearchGrid`);
2. *hit states* -- for each launch, the plate's face on the ball with its
   normal along the launch, every pan angle about the normal and every IK
   branch, with a 5-task hit velocity inside the joint speed limits where
   the null space allows one (:mod:`flyswatter.hit_search`);
3. *trajectories* -- for the candidates in order of a lower bound on their
   time to contact, Ruckig's time-optimal motion from the start to the hit
   state (position, velocity and a braking acceleration), a time-optimal
   brake after the contact (the follow-through) and the return to the start.
   The first candidate whose whole motion passes the checks
   (:mod:`flyswatter.motion_check`) and whose contact time no other
   candidate can beat wins: the soonest feasible hit of the grid. A coarse
   grid is searched first, a fine one only if it finds nothing. On the fine
   grid, a candidate whose direct approach swings too close to the ground
   is also tried through a pre-hit pose on its own line
   (:meth:`PreciseController.pre_hit_approach`), at its later contact time.

Control: the planned joint velocity is fed forward (its average over each
control period, so that the commanded motion integrates exactly to the plan),
and the report's task-priority step only corrects the remaining task error,
with the repulsion in its null space; a velocity limiter scales any command
above the UR10's speed limits back onto them.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from flyswatter import ballistics, ur_kinematics
from flyswatter.config import JOINT_NAMES, UR10, WORLD, PreciseConfig, SeedConfig
from flyswatter.contact import PlateContact
from flyswatter.control import RepulsionGains
from flyswatter.controllers.base import Controller, Plan
from flyswatter.errors import UnreachableError
from flyswatter.hit import HitState
from flyswatter.hit_search import (
    HitCandidates,
    HitPoses,
    hit_poses,
    hit_velocities,
    unwrap_towards,
)
from flyswatter.motion_check import (
    APPROACH_GROUND,
    MAX_PLATE_SPEED,
    SWATTER_LENGTH,
    T_TIP_TOOL0,
    CheckResult,
    Motion,
    MotionCheck,
)
from flyswatter.promise import Promise
from flyswatter.robot import SwatterRobot, adjusted_angular_velocity, adjusted_jacobian
from flyswatter.safety import ClearanceMonitor
from flyswatter.scenario import Scenario
from flyswatter.trajectory import (
    ChainedTrajectory,
    KinematicLimits,
    MotionSequence,
    Phase,
    RuckigTrajectory,
    Segment,
    TrajectoryError,
    minimum_time_bound,
    time_optimal,
    time_optimal_stop,
    travel_time_bound,
)

ACCELERATION_MARGIN = 0.9  # the hit's joint accelerations stay below this share of the limits
BATCH = 32  # poses per batch of the candidate stream
NULL_SAMPLES = 9  # spin rates tried per hit state
NULL_EDGE = 0.05  # share of the feasible spin interval left out at each end
HIT_ACCELERATION_SCALES = (1.0, 0.5, 0.25)  # braking at the hit tried in turn, then none
# The pre-hit pose's line stretch, as a share of the time the fastest joint needs to reach
# its hit speed at its acceleration limit: a longer stretch starts lower (the line comes
# from below), a shorter one leaves Ruckig's run-up less of the line to follow. On the
# report's fly (-1.3, 0, 0.3), 0.25, 0.5 and 0.75 each give a clear approach, 1.0 none.
PRE_HIT_SHARE = 0.5
MIN_LAUNCH_SPEED = 1e-6  # [m/s]: slower launches are drops, not throws
ALIGNMENT_TRIES = 3  # control-period middles tried for the contact
ALIGNMENT_TOLERANCE = 1e-9  # [s]


@dataclass(frozen=True)
class SearchGrid:
    """The launches and paddle rotations one search tries."""

    flight_time_factors: tuple[float, ...]  # times the minimum-speed flight time
    pans: np.ndarray  # [rad] about the normal
    max_checks: int  # full motion checks before giving up
    # approaches through a pre-hit pose for candidates whose direct one is too low: only
    # in the last search, so that a slow detour found on the coarse grid does not stand
    # in for a sooner direct hit on the fine one
    pre_hit: bool = False


class CandidateStream(Sequence):
    """The hit states of one search, their velocities computed batch by batch.

    The IK stage (every pose) is done up front; the rest -- the hit tasks'
    velocities, the speed-limit filter, the certainly-in-the-ground filter and
    the soonest spin rate -- runs on ``BATCH`` poses at a time, in order of a
    travel-time bound that is below every time bound the batch can produce.
    ``frontier`` is that bound for the next batch (inf when none is left): no
    candidate yet to come can be sooner. A :class:`Candidate` is built only for
    the few the planner looks at.
    """

    def __init__(
        self,
        controller: PreciseController,
        scenario: Scenario,
        q_start: np.ndarray,
        solutions: list[ballistics.BallisticSolution],
        tips: np.ndarray,
        tip_velocities: np.ndarray,
        poses: HitPoses,
    ) -> None:
        self.controller, self.scenario, self.q_start = controller, scenario, q_start
        self.solutions, self.tips, self.tip_velocities = solutions, tips, tip_velocities
        limits = controller.limits
        travel = travel_time_bound(q_start, poses.q, limits.velocity, limits.acceleration)
        order = np.argsort(travel, kind="stable")
        self.poses, self.travel = poses.take(order), travel[order]
        self.done = 0  # poses processed
        self.found: list[HitCandidates] = []
        self.bound_batches: list[np.ndarray] = []
        self.bounds = np.zeros(0)
        self.best: tuple[float, np.ndarray | None] = (math.inf, None)
        self.within_speed = 0  # candidates within the speed limits, in the ground or not

    @property
    def frontier(self) -> float:
        """A lower bound on the time bound of every candidate still to come [s]."""
        return float(self.travel[self.done]) if self.done < len(self.travel) else math.inf

    def next_batch(self) -> range:
        """Process the next batch of poses; returns the indices of its candidates."""
        controller = self.controller
        rows = np.arange(self.done, min(self.done + BATCH, len(self.travel)))
        self.done = int(rows[-1]) + 1 if len(rows) else self.done
        found = hit_velocities(
            self.poses.take(rows),
            self.tip_velocities,
            controller.limits.velocity,
            WORLD.tip_offset,
            least_demanding=self.within_speed == 0,
        )
        if len(found):
            k = int(np.argmin(found.speed_ratio))
            if found.speed_ratio[k] < self.best[0]:
                self.best = (float(found.speed_ratio[k]), found.qd[k])
        found = found.take(found.speed_ratio <= 1.0)
        self.within_speed += len(found)
        if len(found):
            # drop the hit poses certainly in the ground (the exact test is in motion_check)
            links = ur_kinematics.link_placements(found.q)
            upper = controller.monitor.ground_upper_bound(links)
            found = found.take(upper >= controller.config.ground_margin)
        if not len(found):
            return range(len(self.bounds), len(self.bounds))
        found, bounds = controller.soonest_null_velocity(self.q_start, found)
        first = len(self.bounds)
        self.found.append(found)
        self.bound_batches.append(bounds)
        self.bounds = np.concatenate([self.bounds, bounds])
        self._offsets = np.cumsum([0] + [len(f) for f in self.found])
        return range(first, len(self.bounds))

    def exhaust(self) -> None:
        """Process every batch left."""
        while self.done < len(self.travel):
            self.next_batch()

    def reason(self) -> str:
        """Why no candidate exists (after :meth:`exhaust`)."""
        if self.within_speed and not len(self.bounds):
            margin = self.controller.config.ground_margin
            return (
                "every hit within the speed limits puts the arm or swatter into the ground "
                f"at contact (below {margin * 100:.0f} cm)"
            )
        return self.controller._no_candidate_reason(self.scenario, self.best)

    def __len__(self) -> int:
        return len(self.bounds)

    def __getitem__(self, i: int) -> Candidate:
        if not 0 <= i < len(self.bounds):
            raise IndexError(i)
        batch = int(np.searchsorted(self._offsets, i, side="right")) - 1
        found, j = self.found[batch], i - int(self._offsets[batch])
        return Candidate(
            self.solutions[found.contact[j]],
            self.tips[found.contact[j]],
            found.q[j],
            found.qd[j],
            float(found.speed_ratio[j]),
            float(found.pan[j]),
            int(found.branch[j]),
            float(self.bounds[i]),
        )


def _failure_label(failure: str, via_pre_hit: bool) -> str:
    """How a failed candidate is counted in the unreachable reason: a detour through
    the pre-hit pose is tried only after a direct approach too close to the ground."""
    if not via_pre_hit:
        return failure
    if failure == APPROACH_GROUND:
        return f"{APPROACH_GROUND}, directly and through the pre-hit pose"
    return f"{APPROACH_GROUND} directly, and through the pre-hit pose: {failure}"


def _pans(n: int) -> np.ndarray:
    return np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)


@dataclass(frozen=True)
class Candidate:
    """One hit option: a launch and a hit state."""

    ballistic: ballistics.BallisticSolution
    tip_position: np.ndarray  # [m, world] at contact
    q: np.ndarray  # [rad]
    qd: np.ndarray  # [rad/s]
    speed_ratio: float
    pan: float  # [rad]
    branch: int
    time_bound: float  # [s], lower bound on the time to contact


class PreciseController(Controller):
    """Exact contact, aimed ballistics, IK-branch search, Ruckig motions."""

    mode = "precise"
    use_feedforward = True

    def __init__(self, robot: SwatterRobot | None = None, config: PreciseConfig | None = None):
        super().__init__(robot)
        self.config = config or PreciseConfig()
        cfg = self.config
        self.task_gain = cfg.task_gain
        self.singular_value_threshold = cfg.singular_value_threshold
        # The report's gains, with the tip-base force fading like the ground forces
        # (the report's 0.1/d never fades and would push on the arm everywhere).
        self.repulsion = RepulsionGains(
            gain=SeedConfig.repulsion_gain,
            decay=SeedConfig.repulsion_decay,
            base_radius=WORLD.base_radius,
            base_decay=SeedConfig.repulsion_decay,
        )
        self.limits = KinematicLimits(
            velocity=UR10.speed * cfg.speed_margin,
            acceleration=np.asarray(cfg.max_acceleration),
            jerk=np.asarray(cfg.max_jerk),
        )
        self.monitor = ClearanceMonitor(self.robot)
        self.lower = np.asarray(UR10.position_lower)
        self.upper = np.asarray(UR10.position_upper)
        self.searches = (
            SearchGrid(cfg.flight_time_factors, _pans(cfg.pan_samples), cfg.max_candidates_checked),
            SearchGrid(
                cfg.refine_flight_time_factors,
                _pans(cfg.refine_pan_samples),
                cfg.refine_max_candidates_checked,
                pre_hit=True,
            ),
        )
        self.contact_offset = WORLD.ball_radius + 0.5 * WORLD.plate_thickness
        self.checker = MotionCheck(
            self.robot, self.monitor, cfg, self.limits, self.lower, self.upper
        )

    # --- the Controller interface -------------------------------------------------

    def contact_model(self) -> PlateContact:
        """The plate box against the ball sphere, continuous over each period."""
        return PlateContact(WORLD.plate_half_extents, WORLD.ball_radius)

    def start_configuration(self, scenario: Scenario) -> np.ndarray:
        """The same start as the seed controller (the report's +y home pose) [rad]."""
        return np.array(SeedConfig().home_positive_y)

    def reference(self, plan: Plan, t: float, dt: float) -> tuple[Phase, np.ndarray, np.ndarray]:
        """The planned position at t and the average planned velocity over [t, t + dt].

        The average integrates exactly to the plan at the period's end. The
        period that contains the contact instead runs at the hit velocity
        itself, so that the swatter meets the ball with exactly the planned
        velocity (the plan's acceleration there would bias an average).
        """
        phase, q_now, _, _ = plan.motion.at_time(t)
        if t <= plan.contact_time < t + dt:
            return phase, q_now, plan.hit.qd.copy()
        _, q_next, _, _ = plan.motion.at_time(t + dt)
        return phase, q_now, (q_next - q_now) / dt

    def limit_velocity(self, qd: np.ndarray) -> np.ndarray:
        """Scale the command down uniformly if any joint is above its UR10 limit."""
        ratio = float(np.max(np.abs(qd) / UR10.speed))
        return qd / ratio if ratio > 1.0 else qd

    def promise(self) -> Promise:
        """An accepted plan's promise, with this planner's margins."""
        return Promise.of(self.config)

    # --- planning -------------------------------------------------------------------

    def plan(self, scenario: Scenario) -> Plan:
        """The soonest feasible hit; raises UnreachableError with the reason if none.

        The coarse search grid first; if it finds nothing, the fine one. Two
        scenarios need no search, and are refused once, before either grid.
        """
        self._refuse_without_search(scenario)
        for grid in self.searches[:-1]:
            try:
                return self.plan_on(scenario, grid)
            except UnreachableError:
                pass
        return self.plan_on(scenario, self.searches[-1])

    def _refuse_without_search(self, scenario: Scenario) -> None:
        """UnreachableError for a fly already at the aim point, and for a throw faster
        than any point of the swatter can move (a fly beyond every pose's reach is left
        to the search, which says so)."""
        fly = scenario.fly_position
        aim = np.array([scenario.basket[0], scenario.basket[1], WORLD.ball_radius])
        if np.allclose(fly, aim, rtol=0.0, atol=1e-12):
            raise UnreachableError(
                "the fly already rests on the basket's centre, where a throw would end: "
                "there is nothing to throw"
            )
        shoulder = np.array([0.0, 0.0, ur_kinematics.UR10_DH.d1])
        if np.linalg.norm(fly - shoulder) > SWATTER_LENGTH + self.contact_offset:
            return
        slowest = ballistics.min_norm_flight(fly, aim, scenario.gravity)
        tip_speed = float(np.linalg.norm(scenario.impact.tip_velocity_for(slowest.launch_velocity)))
        if tip_speed > MAX_PLATE_SPEED:
            raise UnreachableError(
                f"too fast for the UR10: the slowest throw into the basket leaves at "
                f"{slowest.speed:.3g} m/s, which needs the swatter at {tip_speed:.3g} m/s, and "
                f"within its joint speed limits no point of the swatter moves faster than "
                f"{MAX_PLATE_SPEED:.0f} m/s"
            )

    def plan_on(self, scenario: Scenario, grid: SearchGrid) -> Plan:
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
        the pre-hit pose, at its later time, where the grid allows it.
        """
        q_start = self.start_configuration(scenario)
        stream = self.candidate_stream(scenario, q_start, grid)
        pending: list[tuple[float, int]] = []  # (time bound, candidate index)
        # (contact time, candidate index, approach, its acceleration at the hit, whether
        # the approach goes through the pre-hit pose)
        computed: list[
            tuple[float, int, RuckigTrajectory | ChainedTrajectory, np.ndarray, bool]
        ] = []
        failures: Counter[str] = Counter()
        checked = 0
        deepest: CheckResult | None = None
        while checked < grid.max_checks:
            untimed = pending[0][0] if pending else math.inf
            if stream.frontier < min(untimed, computed[0][0] if computed else math.inf):
                for k in stream.next_batch():
                    heapq.heappush(pending, (float(stream.bounds[k]), k))
                continue
            if pending and (not computed or untimed < computed[0][0]):
                _, k = heapq.heappop(pending)
                try:
                    approach, qdd_hit = self.approach(q_start, stream[k], scenario.gravity)
                except TrajectoryError:
                    failures["no Ruckig trajectory to the hit state"] += 1
                    continue
                heapq.heappush(computed, (approach.duration, k, approach, qdd_hit, False))
                continue
            if not computed:
                break
            _, k, approach, qdd_hit, via_pre_hit = heapq.heappop(computed)
            candidate = stream[k]
            checked += 1
            try:
                motion = self.motion(q_start, candidate, approach, qdd_hit)
            except TrajectoryError:
                failures["no Ruckig brake and return"] += 1
                continue
            verdict = self.check(scenario, candidate, motion)
            if verdict.failure is None:
                return self._plan(scenario, q_start, candidate, motion, verdict, checked)
            if verdict.lowest and (deepest is None or verdict.min_ground > deepest.min_ground):
                deepest = verdict  # the least bad ground clearance, for the reason
            failure = verdict.failure
            if failure == APPROACH_GROUND and grid.pre_hit and not via_pre_hit:
                detour = self.pre_hit_approach(q_start, candidate, qdd_hit)
                if detour is not None:  # back in line, at its own (later) contact time
                    heapq.heappush(computed, (detour.duration, k, detour, qdd_hit, True))
                    continue
                failure += " (and no usable pre-hit pose)"
            failures[_failure_label(failure, via_pre_hit)] += 1
        if not failures:
            stream.exhaust()
            raise UnreachableError(stream.reason())
        counts = ", ".join(f"{n} {reason}" for reason, n in failures.most_common())
        detail = ""
        if deepest is not None:
            detail = (
                f"; closest to the ground: the {deepest.lowest} at "
                f"z = {deepest.min_ground * 1e3:.1f} mm (the plan keeps "
                f"{self.config.ground_margin * 1e3:.0f} mm)"
            )
        raise UnreachableError(
            f"no hit within the speed limits passes the checks ({sum(failures.values())} "
            f"tried: {counts}){detail}"
        )

    def candidate_stream(
        self, scenario: Scenario, q_start: np.ndarray, grid: SearchGrid
    ) -> CandidateStream:
        """The hit states of a grid's launches, to be processed batch by batch."""
        fly = scenario.fly_position
        aim = np.array([scenario.basket[0], scenario.basket[1], WORLD.ball_radius])
        t_star = ballistics.min_norm_flight_time(fly, aim, scenario.gravity)
        factors = np.asarray(grid.flight_time_factors)
        scale = min(t_star, self.config.max_flight_time / factors.max())
        solutions = [
            ballistics.BallisticSolution(
                scale * f, ballistics.launch_velocity(fly, aim, scenario.gravity, scale * f)
            )
            for f in factors
        ]
        # a launch at (nearly) zero speed is a drop, which no hit gives: the ball waits
        # until it is struck (a basket right under the fly has one such flight time)
        solutions = [s for s in solutions if s.speed > MIN_LAUNCH_SPEED]
        if not solutions:
            raise UnreachableError("no throw of the flight times tried leaves the fly")
        normals = np.array([s.direction for s in solutions])
        tips = fly - self.contact_offset * normals
        tip_velocities = np.array(
            [scenario.impact.tip_velocity_for(s.launch_velocity) for s in solutions]
        )
        poses = hit_poses(
            tips, normals, q_start, self.lower, self.upper, WORLD.tip_offset, grid.pans
        )
        return CandidateStream(self, scenario, q_start, solutions, tips, tip_velocities, poses)

    def candidates(
        self, scenario: Scenario, q_start: np.ndarray, grid: SearchGrid
    ) -> tuple[Sequence[Candidate], tuple[float, np.ndarray | None]]:
        """Every hit state within the speed limits over the flight times tried (all
        batches of :meth:`candidate_stream` at once).

        Returns:
            The candidates (``.bounds`` their time bounds), and (best speed ratio
            found, its joint velocity).
        """
        stream = self.candidate_stream(scenario, q_start, grid)
        stream.exhaust()
        return stream, stream.best

    def soonest_null_velocity(
        self, q_start: np.ndarray, found: HitCandidates
    ) -> tuple[HitCandidates, np.ndarray]:
        """Use the null space to hit sooner: for each candidate, the spin rate about
        the normal (α along the null direction, inside the speed limits) whose
        hit velocity has the smallest lower bound on the time to reach it.

        α is sampled across the feasible interval (its ends excluded, so that no
        joint arrives exactly at its limit) and at the current choice.

        Returns:
            The candidates with their new hit velocities, and those bounds [s].
        """
        # finite: the null direction is a unit vector, so some joint's limits bound α
        lo, hi = found.null_range[:, 0], found.null_range[:, 1]
        fractions = np.linspace(NULL_EDGE, 1.0 - NULL_EDGE, NULL_SAMPLES)
        alphas = np.concatenate(
            [np.zeros((len(found), 1)), lo[:, None] + fractions[None, :] * (hi - lo)[:, None]],
            axis=1,
        )  # (K, 1 + NULL_SAMPLES): the current choice, then across the interval
        qd = found.qd[:, None, :] + alphas[..., None] * found.null_direction[:, None, :]
        bounds = minimum_time_bound(
            q_start,
            found.q[:, None, :],
            qd,
            self.limits.velocity,
            self.limits.acceleration,
            self.limits.jerk,
        )  # (K, S)
        best = np.argmin(bounds, axis=1)
        rows = np.arange(len(found))
        chosen = qd[rows, best]
        ratio = np.abs(chosen / self.limits.velocity).max(axis=1)
        found = dataclasses.replace(found, qd=chosen, speed_ratio=ratio)
        return found, bounds[rows, best]

    def hit_acceleration(self, candidate: Candidate, gravity: float) -> np.ndarray:
        """Joint accelerations at the hit [rad/s^2] that make the plate fall behind the ball.

        The tip's linear acceleration is the ball's (gravity) minus
        ``separation_acceleration`` along the normal, with no tilt/roll
        acceleration: the five hit tasks once more, at the acceleration level,
        ``J5 qdd = a5 - J5dot qd`` (min-norm), scaled into the acceleration limits.
        """
        model, data = self.robot.model, self.robot.data
        q, qd = candidate.q, candidate.qd
        pin.forwardKinematics(model, data, q, qd, np.zeros_like(q))
        bias = pin.getFrameClassicalAcceleration(
            model, data, self.robot.tip_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        pin.updateFramePlacement(model, data, self.robot.tip_frame_id)
        J = pin.computeFrameJacobian(
            model, data, q, self.robot.tip_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        R = data.oMf[self.robot.tip_frame_id].rotation
        J5 = adjusted_jacobian(R, J)
        normal = candidate.ballistic.direction
        # a ball thrown downwards gains speed along the normal: the plate brakes the more
        separation = self.config.separation_acceleration + max(0.0, gravity * normal[2])
        a_tip = np.array([0.0, 0.0, gravity]) - separation * normal
        a5 = np.concatenate([a_tip - bias.linear, -adjusted_angular_velocity(R, bias.angular)])
        qdd = np.linalg.pinv(J5) @ a5
        ratio = float(np.max(np.abs(qdd) / self.limits.acceleration))
        return qdd / ratio * ACCELERATION_MARGIN if ratio > ACCELERATION_MARGIN else qdd

    def approach(
        self, q_start: np.ndarray, candidate: Candidate, gravity: float
    ) -> tuple[RuckigTrajectory, np.ndarray]:
        """The time-optimal motion to the hit state, and the hit's joint acceleration.

        Its duration is stretched to the middle of the next control period
        (:meth:`aligned`)."""
        zero = np.zeros_like(q_start)
        braking = self.hit_acceleration(candidate, gravity)
        # Ruckig refuses a target whose acceleration would push a joint past its speed
        # limit; then a weaker one (the follow-through check says whether it suffices).
        for scale in HIT_ACCELERATION_SCALES:
            try:
                qdd_hit = scale * braking
                trajectory = self.aligned(
                    lambda duration, qdd=qdd_hit: time_optimal(
                        q_start, zero, candidate.q, candidate.qd, self.limits, qdd, duration
                    )
                )
                return trajectory, qdd_hit
            except TrajectoryError:
                continue
        trajectory = self.aligned(
            lambda duration: time_optimal(
                q_start, zero, candidate.q, candidate.qd, self.limits, None, duration
            )
        )
        return trajectory, zero

    def aligned(self, make, offset: float = 0.0) -> RuckigTrajectory:
        """``make(minimum_duration)``'s trajectory, its end (the contact, at ``offset``
        [s] plus its duration) moved to the middle of a control period.

        The simulator commands one joint velocity per period, and the period
        that holds the contact runs at the hit velocity itself. With the
        contact in its middle, the touch of the executed motion stays inside
        that period (the executed arm is off the plan there by at most
        A (dt/2)^2 / 2), and the accelerations the episode measures around it
        are the plan's. Ruckig's ``minimum_duration`` stretches the
        time-optimal motion to it (at most one period later); if Ruckig
        cannot end exactly there, the next middles are tried.

        Raises:
            TrajectoryError: no aligned trajectory.
        """
        dt = self.config.control_period
        natural = make(None)
        end = offset + natural.duration
        first = math.ceil(end / dt - 0.5 - ALIGNMENT_TOLERANCE / dt)
        for k in range(ALIGNMENT_TRIES):
            target = (first + k + 0.5) * dt
            trajectory = (
                natural if abs(target - end) <= ALIGNMENT_TOLERANCE else make(target - offset)
            )
            if abs(offset + trajectory.duration - target) <= ALIGNMENT_TOLERANCE:
                return trajectory
        raise TrajectoryError("no approach ends in the middle of a control period")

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
        T_world_tip[:3, :3] = pin.exp3(-0.5 * duration * twist[3:]) @ tip.rotation
        T_world_tip[:3, 3] = tip.translation - 0.5 * duration * twist[:3]
        solutions, valid = ur_kinematics.inverse_kinematics(T_world_tip @ T_TIP_TOOL0)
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
                lambda duration: time_optimal(q_pre, zero, q, qd, self.limits, qdd_hit, duration),
                offset=to_pre.duration,
            )
            return ChainedTrajectory((to_pre, run_up))
        except TrajectoryError:
            return None

    def motion(
        self,
        q_start: np.ndarray,
        candidate: Candidate,
        approach: RuckigTrajectory,
        qdd_hit: np.ndarray,
    ) -> Motion:
        """The approach, the brake after contact (the follow-through) and the return."""
        brake = time_optimal_stop(candidate.q, candidate.qd, self.limits, qdd_hit)
        q_stop, _, _ = brake.at_time(brake.duration)
        back = time_optimal(
            q_stop, np.zeros_like(q_start), q_start, np.zeros_like(q_start), self.limits
        )
        return Motion(approach, brake, back)

    def check(self, scenario: Scenario, candidate: Candidate, motion: Motion) -> CheckResult:
        """Is the whole motion safe, within the limits, and clean at the ball?
        (:class:`~flyswatter.motion_check.MotionCheck`)"""
        return self.checker(scenario, candidate.q, candidate.ballistic.launch_velocity, motion)

    def _no_candidate_reason(
        self, scenario: Scenario, best: tuple[float, np.ndarray | None]
    ) -> str:
        ratio, qd = best
        if qd is None:
            shoulder = np.array([0.0, 0.0, ur_kinematics.UR10_DH.d1])
            distance = float(np.linalg.norm(scenario.fly_position - shoulder))
            return (
                f"out of reach: no arm pose puts the paddle on the fly, {distance:.2f} m "
                f"from the shoulder, at any orientation along the launch directions tried"
            )
        if ratio > 1.0:
            planning = self.limits.velocity
            joint = int(np.argmax(np.abs(qd) / planning))
            fly = scenario.fly_position
            aim = np.array([scenario.basket[0], scenario.basket[1], WORLD.ball_radius])
            slowest = ballistics.min_norm_flight(fly, aim, scenario.gravity).speed
            return (
                f"too fast for the UR10: the slowest throw into the basket leaves at "
                f"{slowest:.2f} m/s, and the least demanding hit for the throws tried needs "
                f"{abs(qd[joint]):.2f} rad/s on the {JOINT_NAMES[joint].removesuffix('_joint')}"
                f" (UR10 limit {UR10.speed[joint]:.2f} rad/s; plans keep within "
                f"{self.config.speed_margin:.0%} of it, {planning[joint]:.2f})"
            )
        return "every hit pose within the speed limits puts the arm too close to the ground or base"

    def _plan(
        self,
        scenario: Scenario,
        q_start: np.ndarray,
        candidate: Candidate,
        motion: Motion,
        verdict: CheckResult,
        checked: int,
    ) -> Plan:
        normal = candidate.ballistic.direction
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
            diagnostics={
                "branch": ur_kinematics.IK_BRANCH_NAMES[candidate.branch],
                "pan": candidate.pan,
                "flight_time": candidate.ballistic.flight_time,
                "hit_speed_ratio": candidate.speed_ratio,
                "approach": "direct"
                if isinstance(motion.approach, RuckigTrajectory)
                else "via the pre-hit pose",
                "peak_torque_ratio": verdict.peak_torque_ratio,
                "planned_min_ground": verdict.min_ground,
                "planned_min_base": verdict.min_base,
                "planned_min_self": verdict.min_self,
                "candidates_checked": checked,
            },
        )
