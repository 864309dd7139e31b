"""Why precise mode refuses a scenario, in words with numbers and as a kind.

Two refusals need no search (:func:`refuse_without_search`); a search that
finds no candidate says why in :func:`no_candidate`, and one whose every
candidate's motion fails ends in :func:`checks_failed`.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from flyswatter.config import JOINT_NAMES, UR10
from flyswatter.errors import Refusal, UnreachableError
from flyswatter.model import ballistics
from flyswatter.model.geometry import (
    BALL_REACH,
    CONTACT_OFFSET,
    SHOULDER,
    SWATTER_LENGTH,
    plate_speed_bound,
)
from flyswatter.model.scenario import ImpactLaw, Scenario
from flyswatter.planning.precise.verdicts import CheckFailure, CheckResult
from flyswatter.trajectories.ruckig_motion import KinematicLimits

# relative: joints whose speed ratios are this close to the largest are tied with it
TIED_RATIO = 1e-9

APPROACH_GROUND = CheckFailure.APPROACH_GROUND
# the number of a search stopped on a waiting ball within its margin of the arm at the start pose
ARM_IN_BALL_AT_START = "arm_in_ball_at_start"


def failure_label(failure: str, via_pre_hit: bool) -> str:
    """How a failed candidate is counted in the unreachable reason.

    A detour through the pre-hit pose is tried only after a direct approach too
    close to the ground.
    """
    if not via_pre_hit:
        return str(failure)
    if failure == APPROACH_GROUND:
        return f"{APPROACH_GROUND}, directly and through the pre-hit pose"
    return f"{APPROACH_GROUND} directly, and through the pre-hit pose: {failure}"


def refuse_without_search(scenario: Scenario, law: ImpactLaw | None = None) -> None:
    """UnreachableError for a fly at the aim point, out of reach, or a throw too fast.

    Three necessary conditions for a hit, proven and cheap, tried before any
    search (a fly they pass may still be refused by it):

    * out of reach: the ball's centre at the touch is ``CONTACT_OFFSET`` from
      the plate, and no plate point is farther than ``SWATTER_LENGTH`` from the
      shoulder;
    * too fast: the slowest throw into the basket (over every flight time)
      needs the swatter's tip faster than it can move within the joint speed
      limits at any hit the search tries (:func:`~flyswatter.model.geometry.plate_speed_bound`
      of the points ``CONTACT_OFFSET`` from the fly, where its hits put the tip).

    The tip speed a throw needs is the impact ``law``'s (default: the scenario's model).
    """
    fly = scenario.fly_position
    aim = scenario.aim_point
    if np.allclose(fly, aim, rtol=0.0, atol=1e-12):
        raise UnreachableError(
            "the fly already rests on the basket's centre, where a throw would end: "
            "there is nothing to throw",
            Refusal.NOTHING_TO_THROW,
        )
    distance = float(np.linalg.norm(fly - SHOULDER))
    if distance > BALL_REACH:
        raise UnreachableError(
            f"out of reach: the fly is {distance:.2f} m from the shoulder, and no point of "
            f"the paddle is farther than {SWATTER_LENGTH:.2f} m from it "
            f"(+ {CONTACT_OFFSET * 1e3:.0f} mm to the ball's centre)",
            Refusal.OUT_OF_REACH,
            distance=distance,
        )
    slowest = ballistics.min_norm_flight(fly, aim, scenario.gravity)
    tip_speed = float(
        np.linalg.norm((law or scenario.impact).tip_velocity_for(slowest.launch_velocity))
    )
    # the swatter's velocity at a hit is its tip's, and the planner's hits put the tip on
    # the fly's normal, CONTACT_OFFSET from its centre
    fastest = plate_speed_bound(fly, CONTACT_OFFSET)
    if tip_speed > fastest:
        raise UnreachableError(
            f"too fast for the UR10: the slowest throw into the basket leaves at "
            f"{slowest.speed:.3g} m/s, which needs the swatter at {tip_speed:.3g} m/s, and "
            f"within its joint speed limits no point of the swatter at the fly moves faster "
            f"than {fastest:.3g} m/s",
            Refusal.TOO_FAST,
            slowest_launch=slowest.speed,
            swatter_speed=tip_speed,
            fastest_plate_point=fastest,
        )


def checks_failed(
    failures: Counter[str],
    kinds: Counter[CheckFailure],
    deepest: CheckResult | None,
    ground_margin: float,
    at_start: bool = False,
) -> UnreachableError:
    """The refusal of a search whose every motion failed its checks.

    Args:
        failures: how many candidates failed, by the wording of their reason.
        kinds: the same, by the check that failed.
        deepest: the failed check whose arm came least far below the ground
            margin, if any failed there.
        ground_margin: the planner's ground margin [m].
        at_start: whether the search stopped because the waiting ball is within its
            margin of the arm at the start pose, where every motion starts (then the number
            ``ARM_IN_BALL_AT_START`` is True).
    """
    counts = ", ".join(f"{n} {reason}" for reason, n in failures.most_common())
    detail = ""
    if deepest is not None:
        detail = (
            f"; closest to the ground: the {deepest.lowest} at "
            f"z = {deepest.min_ground * 1e3:.1f} mm (the plan keeps "
            f"{ground_margin * 1e3:.0f} mm)"
        )
    if at_start:
        detail += (
            "; the ball is within the waiting ball's margin of the arm at the start pose, "
            "where every approach begins, so no other hit was tried"
        )
    return UnreachableError(
        f"no hit within the speed limits passes the checks ({sum(failures.values())} "
        f"tried: {counts}){detail}",
        Refusal.CHECKS_FAILED,
        tried=sum(failures.values()),
        failures=dict(kinds),
        **({"closest_to_ground": deepest.min_ground} if deepest is not None else {}),
        **({ARM_IN_BALL_AT_START: True} if at_start else {}),
    )


def no_candidate(
    scenario: Scenario,
    best: tuple[float, np.ndarray | None],
    limits: KinematicLimits,
    in_the_ground: bool,
    ground_margin: float,
) -> UnreachableError:
    """Why a search found no candidate.

    In the ground at contact (every hit within the speed limits), out of reach,
    or too fast (with the least demanding hit's joint and speed).

    Args:
        scenario: the fly and the basket.
        best: (the smallest speed ratio found, that hit's joint velocity [rad/s]),
            (inf, None) if no pose puts the plate on the fly.
        limits: the planning limits.
        in_the_ground: whether hits within the speed limits existed, every one of
            them in the ground.
        ground_margin: the planner's ground margin [m].
    """
    if in_the_ground:
        return UnreachableError(
            "every hit within the speed limits puts the arm or swatter into the ground "
            f"at contact (below {ground_margin * 100:.0f} cm)",
            Refusal.GROUND_AT_CONTACT,
            ground_margin=ground_margin,
        )
    ratio, qd = best
    if qd is None:
        distance = float(np.linalg.norm(scenario.fly_position - SHOULDER))
        return UnreachableError(
            f"out of reach: no arm pose puts the paddle on the fly, {distance:.2f} m "
            f"from the shoulder, at any orientation along the launch directions tried",
            Refusal.OUT_OF_REACH,
            distance=distance,
        )
    if ratio > 1.0:
        planning = limits.velocity
        # the least demanding hit is a minimax: two or more joints share its largest ratio,
        # and the first of them is named (rounding alone would choose among them)
        ratios = np.abs(qd) / planning
        joint = int(np.flatnonzero(ratios >= ratios.max() * (1.0 - TIED_RATIO))[0])
        fly = scenario.fly_position
        aim = scenario.aim_point
        slowest = ballistics.min_norm_flight(fly, aim, scenario.gravity).speed
        return UnreachableError(
            f"too fast for the UR10: the slowest throw into the basket leaves at "
            f"{slowest:.2f} m/s, and the least demanding hit for the throws tried needs "
            f"{abs(qd[joint]):.2f} rad/s on the {JOINT_NAMES[joint].removesuffix('_joint')}"
            f" (UR10 limit {UR10.speed[joint]:.2f} rad/s; plans keep within "
            f"{planning[joint] / UR10.speed[joint]:.0%} of it, {planning[joint]:.2f})",
            Refusal.TOO_FAST,
            slowest_launch=slowest,
            joint=JOINT_NAMES[joint],
            joint_speed=abs(float(qd[joint])),
            limit=float(UR10.speed[joint]),
        )
    return UnreachableError(
        "every hit pose within the speed limits puts the arm too close to the ground or base",
        Refusal.NO_CLEAR_POSE,
    )
