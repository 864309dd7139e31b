"""Interception with perfect information: a hit on a moving fly's true future path.

The honest reference of issue 25: the precise planner given the fly's own motion
(:class:`~flyswatter.model.scenario.FlyPath`) says whether, and how, the arm can
meet it. It plans on ``constant`` and ``toss`` flies, whose paths before contact are
straight or ballistic, so that the motion check proves the arm clear of the moving
ball with the compiled flying-ball proof, and on ``levy`` flies, whose saccades are
not: their flight is proven against in straight pieces, a saccade's arc cut into
chords each with a bound on the fly's distance from it, by which the margins against
that chord are widened (:meth:`~flyswatter.flight.levy.LevyFlight.pieces`). A levy
fly is aimed at only where it has flown straight for ``early_touch_window`` (the
plate may touch it that soon), so that it meets the plate at the velocity planned
for.

**The contact time T and place p(T): the earliest the arm can make.** A fixed point
on T. Aim at p(T) (first T = 0, where the fly starts), plan the soonest hit there as
for a ball arriving at p(T) with the path's velocity v(T) under the impact law
(:mod:`flyswatter.planning.precise.incoming`), and take the plan's own contact time
R(T), the soonest the arm can be there. If R(T) <= T the arm can make it: the arm
waits at its start pose for T - R(T) and then runs the plan, so that contact is at
T exactly, where the ball is. Otherwise the aim moves on to T = R(T) + ``AIM_SLACK``,
where the fly will be when the arm could first arrive, with some slack for the arm to
wait; an aim the planner refuses moves on by ``AIM_STEP`` (the fly may come into
reach). The earliest rather than the one with most margin: the prediction a sensor
gives degrades with the horizon, so the soonest contact is the one a real
interception can best aim at, and it is the rule the planner already follows for a
waiting ball (the soonest feasible hit); the margins are those of every precise plan.

**The proof.** The whole motion, the wait included, is checked again as every precise
motion is (:class:`~flyswatter.planning.precise.motion_check.MotionCheck`), against
the moving ball on its true path: every body by ``margins.waiting_ball`` from it until
the final approach (a path predicted from a sensor's: the margin widened by the bound
on the true ball's distance from it, :mod:`~flyswatter.planning.precise.replanning`),
the plate clear of it until ``early_touch_window`` before contact, the rest up to
contact; then the flying ball as ever. The plan's promise
(:mod:`flyswatter.safety.promise`) compares the episode with it as with any plan: the
episode records the moving ball where it was, and the waiting ball's clearance is
measured on those positions.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from flyswatter.errors import InvalidScenarioError, Refusal, UnreachableError
from flyswatter.flight.levy import LevyFlight
from flyswatter.flight.motions import ConstantVelocity, Toss
from flyswatter.model.scenario import ImpactLaw, Scenario
from flyswatter.planning.base import Plan
from flyswatter.planning.precise.incoming import AimedScenario, IncomingLaw
from flyswatter.planning.precise.motions import MovingStart
from flyswatter.safety.interval_proof import Motion
from flyswatter.trajectories.ruckig_motion import time_optimal
from flyswatter.trajectories.trajectory import ChainedTrajectory, MotionSequence, Phase, Segment

if TYPE_CHECKING:
    from flyswatter.planning.precise.planner import PrecisePlanner

AIM_SLACK = 0.02  # [s]: the next aim this much after the soonest the arm could arrive
AIM_STEP = 0.1  # [s]: after a refused aim, the next this much later along the path
MAX_AIMS = 16  # aims tried before the fly is declared out of the arm's reach
HORIZON = 2.0  # [s]: no contact planned later than this after the start
MIN_WAIT = 1e-6  # [s]: a shorter wait at the start pose is no wait
# [s]: a plan that continues a motion under way meets the fly no later than this after the
# committed contact (a correction, not a chase along the predicted path)
CONTINUATION_DELAY = 0.1


def ballistic_path(motion: object, gravity: float) -> tuple[float, float]:
    """(the path's vertical acceleration [m/s^2], the time it reaches the ground [s]).

    A ``levy`` fly's path is neither straight nor ballistic: it is planned on in pieces
    (:meth:`Interception.aimed`), and it never comes down (0, inf).

    Raises:
        UnreachableError: a motion the interception does not know.
    """
    if isinstance(motion, ConstantVelocity):
        return 0.0, motion.ground_time
    if isinstance(motion, Toss):
        return gravity, motion.ground_time
    if isinstance(motion, LevyFlight):
        return 0.0, math.inf
    kind = getattr(motion, "kind", type(motion).__name__)
    raise UnreachableError(
        f"no interception planned for a {kind} fly: the interception plans on constant, "
        "toss and levy flies",
        Refusal.NO_INTERCEPTION,
        aims=0,
    )


class Interception:
    """The perfect-information interception of one precise planner (see the module).

    Args:
        planner: the precise planner whose search, checks and margins it uses.
    """

    def __init__(self, planner: PrecisePlanner) -> None:
        self.planner = planner

    def aimed(
        self,
        scenario: Scenario,
        t: float,
        path_gravity: float,
        uncertainty: float = 0.0,
        proven_from: float = 0.0,
    ) -> AimedScenario:
        """The scenario of the fly's path at time ``t`` [s]: the ball arriving at p(t).

        ``uncertainty`` [m]: the bound on the true ball's distance from this path before
        contact, which widens the waiting ball's margin (0: the true path);
        ``proven_from`` [s]: the path is proven against from then on (a motion under way).
        """
        motion = scenario.motion
        assert motion is not None
        position, velocity = motion.state(t)
        vx, vy, vz = (float(v) for v in velocity)
        pieces = tuple(motion.pieces(t)) if isinstance(motion, LevyFlight) else ()
        return AimedScenario(
            tuple(position), scenario.basket, scenario.gravity, scenario.impact,
            incoming=(vx, vy, vz), path_gravity=path_gravity, uncertainty=uncertainty,
            aim_time=float(t), pieces=pieces, proven_from=proven_from,
        )  # fmt: skip

    def plan(self, scenario: Scenario, law: ImpactLaw) -> Plan:
        """The earliest proven hit on the moving fly's own path, timed to meet it.

        Raises:
            UnreachableError: ``no interception of the moving fly`` (see :meth:`intercept`).
        """
        return self.intercept(scenario, law)[0]

    def intercept(
        self,
        scenario: Scenario,
        law: ImpactLaw,
        earliest_start: float = 0.0,
        uncertainty: Callable[[float], float] | None = None,
        first_aim: float = 0.0,
    ) -> tuple[Plan, float]:
        """The earliest proven hit timed to meet the fly, and when the arm leaves its start [s].

        Args:
            scenario: the scenario, its ``motion`` the path planned on.
            law: the impact law planned for.
            earliest_start: the arm leaves its start pose no sooner than this [s]: a
                plan made while it waits takes effect only then
                (:mod:`flyswatter.planning.precise.replanning`); 0, the reference's.
            uncertainty: for a predicted path, the bound [m] on the true ball's distance
                from it before a contact at the given time [s], which widens the
                waiting ball's margin of that aim's proofs; None, the reference's (the
                path is the true one).
            first_aim: the scan of aims starts no sooner than this contact time [s]
                (replanning's: an aim step before where the last estimate's earliest
                plan was found); 0, the reference's (from ``earliest_start``).

        Raises:
            UnreachableError: ``no interception of the moving fly``, with the aims
                tried and the last refusal's reason.
        """
        path_gravity, ground_time = ballistic_path(scenario.motion, scenario.gravity)
        end = min(HORIZON, ground_time)
        aim, aims, last = max(earliest_start, first_aim), 0, "no aim before the fly came down"
        while aims < MAX_AIMS and aim < end:
            if isinstance(scenario.motion, LevyFlight):  # a contact on a straight segment
                aim = scenario.motion.on_segment(aim, self.planner.config.early_touch_window)
                if not aim < end:
                    break
            aims += 1
            try:
                bound = 0.0 if uncertainty is None else uncertainty(aim)
                aimed = self.aimed(scenario, aim, path_gravity, bound)
                incoming = IncomingLaw(law, np.asarray(aimed.incoming))
                plan = self.planner.plan(aimed, incoming)
            except (InvalidScenarioError, UnreachableError) as refusal:
                last = f"at t = {aim:.3f} s: {refusal}"
                aim += AIM_STEP
                continue
            arrival = earliest_start + plan.contact_time
            if arrival > aim:  # the arm is later than the fly: aim later
                last = f"at t = {aim:.3f} s the arm needs {plan.contact_time:.3f} s"
                aim = arrival + AIM_SLACK
                continue
            timed = self.timed(aimed, plan, aim)
            if timed is not None:
                return timed, aim - plan.contact_time
            last = f"at t = {aim:.3f} s: the wait at the start pose fails its check"
            aim += AIM_STEP
        raise UnreachableError(
            f"no interception of the moving {scenario.fly_motion} fly within "
            f"{end:.2f} s ({aims} aims; last {last})",
            Refusal.NO_INTERCEPTION,
            aims=aims,
        )

    def continue_plan(
        self,
        scenario: Scenario,
        law: ImpactLaw,
        plan: Plan,
        effect: float,
        uncertainty: Callable[[float], float] | None = None,
    ) -> Plan:
        """:meth:`continued` from ``plan``'s approach at ``effect`` [s], aiming at its contact."""
        approach = plan.motion.segments[0].trajectory
        start = MovingStart.of(approach, effect, plan.contact_time)
        return self.continued(scenario, law, start, uncertainty)

    def continued(
        self,
        scenario: Scenario,
        law: ImpactLaw,
        start: MovingStart,
        uncertainty: Callable[[float], float] | None = None,
    ) -> Plan:
        """A proven hit on the fly's path that continues the motion under way at ``start``.

        The aims from ``start.contact`` on, each moved to the middle of its control
        period (where an approach ends): the first hit the planner proves from the arm's
        state at ``start.time`` (:meth:`~flyswatter.planning.precise.planner.
        PrecisePlanner.plan_from`), timed to the aim by Ruckig's minimum duration (no
        wait: the arm is moving); if its contact is later than the aim, the aim moves
        there. The path is proven against from ``start.time`` on.

        Raises:
            UnreachableError: ``no interception of the moving fly`` from the motion
                under way, with the aims tried and the last refusal's reason.
        """
        path_gravity, ground_time = ballistic_path(scenario.motion, scenario.gravity)
        end = min(HORIZON, ground_time)
        dt = self.planner.config.control_period
        aim, aims, last = start.contact, 0, "no aim before the fly came down"
        end = min(end, start.contact + CONTINUATION_DELAY)
        while aims < MAX_AIMS and aim < end:
            aim = (math.ceil(aim / dt - 0.5 - 1e-9) + 0.5) * dt  # a control period's middle
            if isinstance(scenario.motion, LevyFlight):  # on a straight segment, as above
                window = self.planner.config.early_touch_window
                while scenario.motion.on_segment(aim, window) != aim and aim < end:
                    aim = scenario.motion.on_segment(aim, window)
                    aim = (math.ceil(aim / dt - 0.5 - 1e-9) + 0.5) * dt
                if not aim < end:
                    break
            aims += 1
            try:
                bound = 0.0 if uncertainty is None else uncertainty(aim)
                aimed = self.aimed(scenario, aim, path_gravity, bound, proven_from=start.time)
                incoming = IncomingLaw(law, np.asarray(aimed.incoming))
                plan = self.planner.plan_from(
                    aimed, incoming, dataclasses.replace(start, contact=aim)
                )
            except (InvalidScenarioError, UnreachableError) as refusal:
                last = f"at t = {aim:.3f} s: {refusal}"
                aim += AIM_STEP
                continue
            if plan.contact_time <= aim + MIN_WAIT:
                return plan
            last = f"at t = {aim:.3f} s the arm needs until {plan.contact_time:.3f} s"
            aim = plan.contact_time
        raise UnreachableError(
            f"no interception of the moving {scenario.fly_motion} fly from the motion under "
            f"way ({aims} aims; last {last})",
            Refusal.NO_INTERCEPTION,
            aims=aims,
        )

    def timed(self, aimed: AimedScenario, plan: Plan, contact: float) -> Plan | None:
        """``plan`` after a wait at its start pose, so that contact is at ``contact`` [s].

        The whole motion is checked again against the ball on its way in (the wait is
        new, and the ball moves through it); None if it fails.
        """
        approach, brake, back = (segment.trajectory for segment in plan.motion.segments)
        wait = contact - plan.contact_time
        if wait > MIN_WAIT:
            q = plan.q_start
            hold = time_optimal(q, np.zeros_like(q), q, np.zeros_like(q), self.planner.limits,
                                minimum_duration=wait)  # fmt: skip
            approach = ChainedTrajectory((hold, *getattr(approach, "pieces", (approach,))))
        motion = Motion(approach, brake, back)  # type: ignore[arg-type]  # the plan's own
        launch = plan.ballistic.launch_velocity
        verdict = self.planner.checker(aimed, plan.hit.q, launch, motion)
        if verdict.failure is not None:
            return None
        sequence = MotionSequence(
            (Segment(Phase.HIT, approach), Segment(Phase.RETURN, brake),
             Segment(Phase.RETURN, back))
        )  # fmt: skip
        diagnostics = plan.diagnostics
        if dataclasses.is_dataclass(diagnostics) and not isinstance(diagnostics, type):
            diagnostics = dataclasses.replace(
                diagnostics,
                final_approach=verdict.final_approach,
                planned_min_ground=verdict.min_ground,
                planned_min_base=verdict.min_base,
                planned_min_self=verdict.min_self,
                peak_torque_ratio=verdict.peak_torque_ratio,
            )
        return dataclasses.replace(
            plan, motion=sequence, contact_time=approach.duration, diagnostics=diagnostics
        )
