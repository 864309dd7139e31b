"""Where precise mode chooses the launch velocity: the throws a search tries.

The ball centre is aimed at z = radius over the basket centre
(``Scenario.aim_point``, where SPEC.md measures the landing). For a flight
time T the launch velocity is the one closed-form projectile that gets there
in T (:func:`flyswatter.model.ballistics.launch_velocity`); the search tries a few
flight times around the minimum-speed one, T* (shorter: flatter and faster
throws; longer: lobs), scaled down under very weak gravity so that none is
longer than the longest flight planned.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from flyswatter.errors import Refusal, UnreachableError
from flyswatter.model import ballistics
from flyswatter.model.scenario import Scenario

MIN_LAUNCH_SPEED = 1e-6  # [m/s]: slower launches are drops, not throws


def launches(
    scenario: Scenario, flight_time_factors: Sequence[float], max_flight_time: float
) -> list[ballistics.BallisticSolution]:
    """The throws into the basket for flight times T* times ``flight_time_factors``.

    Args:
        scenario: the fly, the basket and the gravity.
        flight_time_factors: the flight times tried, in minimum-speed times T*.
        max_flight_time: the longest flight planned [s]; where the longest
            factor's flight would be longer, every time is scaled to end there.

    Returns:
        One ballistic solution per flight time, drops (a launch at nearly zero
        speed, which no hit gives) left out.

    Raises:
        UnreachableError: when every flight time tried is a drop (``NO_THROW``).
    """
    fly, aim = scenario.fly_position, scenario.aim_point
    t_star = ballistics.min_norm_flight_time(fly, aim, scenario.gravity)
    factors = np.asarray(flight_time_factors)
    scale = min(t_star, max_flight_time / factors.max())
    solutions = [
        ballistics.BallisticSolution(
            scale * f, ballistics.launch_velocity(fly, aim, scenario.gravity, scale * f)
        )
        for f in factors
    ]
    # a basket right under the fly has one flight time whose launch is a drop: the ball
    # would wait until it is struck
    solutions = [s for s in solutions if s.speed > MIN_LAUNCH_SPEED]
    if not solutions:
        raise UnreachableError(
            "no throw of the flight times tried leaves the fly", Refusal.NO_THROW
        )
    return solutions
