"""What a motion check says: the clearances it proves, why a motion fails, the verdict.

:class:`~flyswatter.planning.precise.motion_check.MotionCheck` returns a
:class:`CheckResult`; the planner, its refusals and the run-up search read it. An
accepted plan carries its numbers as :class:`PreciseDiagnostics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from flyswatter.config import PreciseConfig

# the executed torques stay below this share of what a plan may use (they are computed for
# the commands the simulator will send; its feedback correction adds a trace)
TORQUE_MARGIN = 0.995


def torque_limit(config: PreciseConfig) -> float:
    """The largest |tau_i| / limit_i a plan may reach: TORQUE_MARGIN less the headroom."""
    return TORQUE_MARGIN * (1.0 - config.torque_headroom)


class Proven(StrEnum):
    """The clearances :meth:`MotionCheck.prove` proves: the compiled core's methods."""

    GROUND = "ground"
    BASE = "base"
    SELF = "self_distance"
    WAITING_BALL = "waiting_ball"
    FLYING_BALL = "flying_ball"


class CheckFailure(StrEnum):
    """Why a candidate's motion is refused: no trajectory, or a failed check.

    The value is the wording users see.
    """

    NO_APPROACH = "no Ruckig trajectory to the hit state"
    NO_BRAKE_OR_RETURN = "no Ruckig brake and return"
    GROUND_AT_CONTACT = "arm in the ground or base at contact"
    SELF_AT_CONTACT = "arm too close to itself at contact"
    PLATE_EARLY = "plate touches the ball before contact"
    ARM_EARLY = "arm or handle touches the ball before contact"
    PLATE_NEAR = "plate within the waiting ball's margin before the final approach"
    ARM_NEAR = "arm or handle within the waiting ball's margin before the final approach"
    JOINT_LIMITS = "beyond the joint position limits"
    JOINT_SPEEDS = "beyond the joint speed limits"
    APPROACH_GROUND = "approach too close to the ground"
    AFTER_CONTACT_GROUND = "follow-through or return too close to the ground"
    BASE = "approach or return too close to the base"
    SELF = "arm too close to itself"
    CATCHES_UP = "follow-through catches up with the ball"
    FLIGHT_CROSSES_ARM = "ball's flight crosses the arm or the handle"
    TORQUE = "above a UR10 joint torque limit"  # less the headroom, where a plan keeps one


@dataclass(frozen=True)
class CheckResult:
    """The verdict on one candidate's motion: None if it passes, else why not."""

    failure: CheckFailure | None
    # max |tau_i| / limit_i of the commands; for a TORQUE failure, the first found above the
    # limit (the search for the peak stops there)
    peak_torque_ratio: float = math.nan
    min_ground: float = math.nan
    min_base: float = math.nan
    lowest: str = ""  # the collision object at min_ground
    min_self: float = math.nan  # [m], the smallest self-distance at the first samples
    final_approach: float = math.nan  # [s], the final approach's length


@dataclass(frozen=True)
class PreciseDiagnostics:
    """The precise plan's numbers.

    Attributes:
        branch: the IK branch of the hit pose (``ur_inverse.IK_BRANCH_NAMES``).
        pan: the plate's rotation about the normal [rad].
        flight_time: the planned flight [s].
        hit_speed_ratio: max |qd_i| / planning limit_i at the hit.
        approach: "direct", "via the pre-hit pose", "optimised run-up" or "continued"
            (a motion under way continued: :meth:`~flyswatter.planning.precise.planner.
            PrecisePlanner.plan_from`).
        timing: "torque-limited" (the approach's path re-timed by TOPP-RA within the
            torques), "Ruckig" (within the acceleration box) or "optimised" (the
            run-up's own, within the torques).
        ruckig_contact_time: the contact time of Ruckig's approach [s], before any
            re-timing (for an optimised run-up, Ruckig's direct approach to the
            same hit, which failed or was not checked, or the run-up's own if
            Ruckig finds none).
        peak_torque_ratio: the checked motion's max |tau_i| / limit_i.
        planned_min_ground, planned_min_base, planned_min_self: its smallest
            clearances at the check's samples [m] (a torque-limited plan's self clearance
            before it rejoins Ruckig's motion, where that motion's check measured it).
        final_approach: the final approach's length [s]: until ``contact_time`` less
            this every body keeps ``margins.waiting_ball`` from the waiting ball
            (:mod:`flyswatter.planning.precise.final_approach`).
        candidates_checked: motions checked, this one included (for an optimised
            run-up, the fine search's and the run-ups').
        run_up_lowest, run_up_torque_ratio, run_up_seconds: for an optimised run-up,
            its lowest point [m] and peak torque ratio as the optimiser measured them,
            and the run-up search's time [s]; None otherwise.
    """

    branch: str
    pan: float
    flight_time: float
    hit_speed_ratio: float
    approach: str
    timing: str
    ruckig_contact_time: float
    peak_torque_ratio: float
    planned_min_ground: float
    planned_min_base: float
    planned_min_self: float
    candidates_checked: int
    final_approach: float
    run_up_lowest: float | None = None
    run_up_torque_ratio: float | None = None
    run_up_seconds: float | None = None
