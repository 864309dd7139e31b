"""Did an episode keep its plan's promise?

An accepted precise plan promises (the documentation's "Promise" page): exactly one
impact, at the planned time, with the planned launch velocity, a landing on
the basket centre, and no clearance, speed or torque limit broken on the way.
:func:`departures` compares an episode's result with that promise and names
every part it broke; the simulator stores the names in
``EpisodeResult.departures`` (empty: the promise was kept).

The tolerances are the contract's, not the planner's internals: they are what
a user may rely on for every accepted plan.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

from flyswatter.config import PreciseConfig


class Departure(StrEnum):
    """One way an episode can depart from its plan (the value is its JSON name)."""

    IMPACTS = "impacts"  # not exactly one swatter-ball impact
    CONTACT_TIME = "contact_time"  # the impact more than CONTACT_TIME_TOLERANCE off the plan
    LAUNCH_VELOCITY = "launch_velocity"  # the ball left off the planned velocity
    LANDING = "landing"  # the ball came down off the basket centre, or not at all
    SPEED = "speed"  # a joint above its UR10 speed limit
    TORQUE = "torque"  # a joint above its UR10 torque limit
    GROUND = "ground"  # arm or swatter closer to the ground than the plan's margin
    BASE = "base"  # swatter closer to the base sphere than the plan's margin
    SELF = "self"  # two non-adjacent bodies closer than the plan's margin
    STOPPED = "stopped"  # the safety filter changed a command or stopped the arm


CONTACT_TIME_TOLERANCE = 1e-3  # [s]
LAUNCH_VELOCITY_TOLERANCE = 1e-3  # [m/s], Euclidean
LANDING_TOLERANCE = 1e-3  # [m] from the basket centre
# [m]: the executed motion may come this much closer to an obstacle than the plan's
# margin (it follows the plan's samples exactly and interpolates linearly between them)
CLEARANCE_TOLERANCE = 5e-4


@dataclass(frozen=True)
class Promise:
    """The margins an accepted plan keeps [m] (the planner's configuration)."""

    ground: float
    base: float
    self_distance: float

    @classmethod
    def of(cls, config: PreciseConfig) -> Promise:
        """The promise of plans made with ``config``."""
        margins = config.margins
        return cls(margins.ground, margins.base, margins.self_distance)


def departures(result, promise: Promise) -> tuple[Departure, ...]:
    """Every part of the promise an episode broke (empty: it kept its plan).

    Args:
        result: an :class:`~flyswatter.simulation.episode.EpisodeResult` of an accepted plan.
        promise: the margins of the planner that made the plan.
    """
    broken: list[Departure] = []
    if result.impacts != 1:
        broken.append(Departure.IMPACTS)
    if (
        result.contact_time is None
        or abs(result.contact_time - result.planned_contact_time) > CONTACT_TIME_TOLERANCE
    ):
        broken.append(Departure.CONTACT_TIME)
    if (
        result.launch_velocity is None
        or _distance(result.launch_velocity, result.planned_launch_velocity)
        > LAUNCH_VELOCITY_TOLERANCE
    ):
        broken.append(Departure.LAUNCH_VELOCITY)
    if result.error is None or result.error > LANDING_TOLERANCE:
        broken.append(Departure.LANDING)
    if result.peak_speed_ratio > 1.0:
        broken.append(Departure.SPEED)
    if result.peak_torque_ratio is not None and result.peak_torque_ratio > 1.0:
        broken.append(Departure.TORQUE)
    if _below(result.min_ground_clearance, promise.ground):
        broken.append(Departure.GROUND)
    if _below(result.min_base_clearance, promise.base):
        broken.append(Departure.BASE)
    if _below(result.min_self_clearance, promise.self_distance):
        broken.append(Departure.SELF)
    if result.protective_stop or result.filtered_periods:
        broken.append(Departure.STOPPED)
    return tuple(broken)


def _below(value: float | None, margin: float) -> bool:
    return value is None or value < margin - CLEARANCE_TOLERANCE


def _distance(a: Sequence[float], b: Sequence[float] | None) -> float:
    if b is None:
        return math.inf
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b, strict=True)))
