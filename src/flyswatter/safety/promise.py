"""Did an episode keep its plan's promise?

An accepted precise plan promises (the documentation's "Promise" page): exactly one
impact, at the planned time, with the planned launch velocity, a landing on
the basket centre, and no clearance, speed or torque limit broken on the way.
:func:`breaches` compares an episode's result with that promise and gives
every part it broke, with its size and the tolerance it broke; the simulator
stores their names in ``EpisodeResult.departures`` (empty: the promise was
kept) and the breaches themselves in ``EpisodeResult.departure_sizes``.

The tolerances are not the planner's internals: they are what a user may rely
on for every accepted plan in a backend, and each backend states its own
(:attr:`flyswatter.physics.base.Physics.tolerances`; :data:`CONTRACT` by default).
"""

from __future__ import annotations

import math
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
    # a body nearer the waiting ball than the plan's margin before its final approach
    WAITING_BALL = "waiting_ball"
    STOPPED = "stopped"  # the safety filter changed a command or stopped the arm


@dataclass(frozen=True)
class Tolerances:
    """How far an episode may stray from its plan and still keep the promise.

    Each physics backend states the tolerances it is judged by
    (:attr:`flyswatter.physics.base.Physics.tolerances`); :data:`CONTRACT` is the
    contract's.

    Attributes:
        contact_time: the impact's time against the plan's [s].
        launch_velocity: the ball's launch velocity against the plan's [m/s], Euclidean.
        landing: the landing's distance from the basket centre [m].
        clearance: how much closer than the plan's margin the executed motion may
            come to an obstacle [m] (it follows the plan's samples exactly and
            interpolates linearly between them).
    """

    contact_time: float = 1e-3
    launch_velocity: float = 1e-3
    landing: float = 1e-3
    clearance: float = 5e-4


CONTRACT = Tolerances()


@dataclass(frozen=True)
class Breach:
    """One departure with its size: how far the episode went, and how far it could.

    Attributes:
        departure: which part of the promise.
        size: the episode's value, in SI units: [s] off the planned contact time,
            [m/s] off the planned launch, [m] from the basket centre, the speed or
            torque ratio to the UR10 limit, [m] closer than the plan's margin,
            the number of impacts, of filtered periods; None where there is none
            to measure (no impact, no landing, a protective stop).
        tolerance: the largest value that keeps the promise, in the same unit.
    """

    departure: Departure
    size: float | None
    tolerance: float

    def __str__(self) -> str:
        """E.g. ``landing 2.1 mm from the basket centre (tolerance 1 mm)``."""
        if self.size is None:
            return f"{self.departure}: {_MISSING.get(self.departure, 'not measured')}"
        scale, text = _SHOWN[self.departure]
        return f"{self.departure} " + text.format(
            size=self.size * scale, tolerance=self.tolerance * scale
        )


# how a breach reads: (factor from SI to the unit shown, its text)
_INSIDE_MARGIN = (1e3, "{size:.3g} mm inside the plan's margin (tolerance {tolerance:.3g} mm)")
_SHOWN = {
    Departure.IMPACTS: (1.0, "{size:g} (one promised)"),
    Departure.CONTACT_TIME: (1e3, "{size:.3g} ms off the plan (tolerance {tolerance:.3g} ms)"),
    Departure.LAUNCH_VELOCITY: (
        1e3,
        "{size:.3g} mm/s off the plan (tolerance {tolerance:.3g} mm/s)",
    ),
    Departure.LANDING: (1e3, "{size:.3g} mm from the basket centre (tolerance {tolerance:.3g} mm)"),
    Departure.SPEED: (100.0, "{size:.4g}% of the UR10 limit"),
    Departure.TORQUE: (100.0, "{size:.4g}% of the UR10 limit"),
    Departure.GROUND: _INSIDE_MARGIN,
    Departure.BASE: _INSIDE_MARGIN,
    Departure.SELF: _INSIDE_MARGIN,
    Departure.WAITING_BALL: _INSIDE_MARGIN,
    Departure.STOPPED: (1.0, "{size:g} periods filtered by the safety filter"),
}
_MISSING = {
    Departure.CONTACT_TIME: "no impact",
    Departure.LAUNCH_VELOCITY: "no launch",
    Departure.LANDING: "no landing",
    Departure.STOPPED: "a protective stop",
}


@dataclass(frozen=True)
class Promise:
    """The margins an accepted plan keeps [m] (the planner's configuration).

    ``waiting_ball``: every body's from the waiting ball until the plan's final approach.
    """

    ground: float
    base: float
    self_distance: float
    waiting_ball: float = 0.0

    @classmethod
    def of(cls, config: PreciseConfig) -> Promise:
        """The promise of plans made with ``config``."""
        margins = config.margins
        return cls(margins.ground, margins.base, margins.self_distance, margins.waiting_ball)


def departures(
    result, promise: Promise, tolerances: Tolerances = CONTRACT
) -> tuple[Departure, ...]:
    """Every part of the promise an episode broke (empty: it kept its plan).

    Args:
        result: an :class:`~flyswatter.simulation.episode.EpisodeResult` of an accepted plan.
        promise: the margins of the planner that made the plan.
        tolerances: those of the backend that ran it.
    """
    return tuple(breach.departure for breach in breaches(result, promise, tolerances))


def breaches(result, promise: Promise, tolerances: Tolerances = CONTRACT) -> tuple[Breach, ...]:
    """Every part of the promise an episode broke, with its size and tolerance.

    Args:
        result: an :class:`~flyswatter.simulation.episode.EpisodeResult` of an accepted plan.
        promise: the margins of the planner that made the plan.
        tolerances: those of the backend that ran it.
    """
    found: list[Breach] = []

    def check(departure: Departure, size: float | None, tolerance: float) -> None:
        if size is None or size > tolerance:
            found.append(Breach(departure, size, tolerance))

    if result.impacts != 1:
        found.append(Breach(Departure.IMPACTS, float(result.impacts), 1.0))
    contact = result.contact_time
    check(
        Departure.CONTACT_TIME,
        None if contact is None else abs(contact - result.planned_contact_time),
        tolerances.contact_time,
    )
    launch, planned = result.launch_velocity, result.planned_launch_velocity
    check(
        Departure.LAUNCH_VELOCITY,
        None if launch is None or planned is None else math.dist(launch, planned),
        tolerances.launch_velocity,
    )
    check(Departure.LANDING, result.error, tolerances.landing)
    check(Departure.SPEED, result.peak_speed_ratio, 1.0)
    if result.peak_torque_ratio is not None:
        check(Departure.TORQUE, result.peak_torque_ratio, 1.0)
    for departure, clearance, margin in (
        (Departure.GROUND, result.min_ground_clearance, promise.ground),
        (Departure.BASE, result.min_base_clearance, promise.base),
        (Departure.SELF, result.min_self_clearance, promise.self_distance),
        (Departure.WAITING_BALL, result.min_waiting_ball_clearance, promise.waiting_ball),
    ):
        # inclusive, in the contract's own arithmetic: kept down to margin - tolerance
        if clearance is None or clearance < margin - tolerances.clearance:
            size = None if clearance is None else margin - clearance
            found.append(Breach(departure, size, tolerances.clearance))
    if result.protective_stop:
        found.append(Breach(Departure.STOPPED, None, 0.0))
    elif result.filtered_periods:
        found.append(Breach(Departure.STOPPED, float(result.filtered_periods), 0.0))
    return tuple(found)
