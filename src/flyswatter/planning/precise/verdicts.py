"""What a motion check says: the clearances it proves, why a motion fails, the verdict.

:class:`~flyswatter.planning.precise.motion_check.MotionCheck` returns a
:class:`CheckResult`; the planner, its refusals and the run-up search read it.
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
