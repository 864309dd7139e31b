"""The motion interface, the volume a flying fly keeps to, and the checks of inputs.

A :class:`FlyMotion` is the fly's true path: its position and velocity at any time
t >= 0 after the motion starts, in the world frame [m, m/s]. It is a pure function of
its parameters and its seed, so that an episode, its replay and a test all see the same
fly; every motion accepts a single time or an array of times.

The checks raise :class:`~flyswatter.errors.InvalidScenarioError` with one line, as
every input of the scenario does, so that the command line can print it and exit 2.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.model.scenario import MAX_FLY_VELOCITY, finite_vector


def check_number(name: str, value: object, *, unit: str) -> float:
    """``value`` as a finite float.

    Raises:
        InvalidScenarioError: not a number, or NaN or infinite.
    """
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InvalidScenarioError(f"{name} must be a number [{unit}], got {value!r}") from exc
    if not math.isfinite(number):
        raise InvalidScenarioError(f"{name} must be finite [{unit}], got {number}")
    return number


def check_positive(name: str, value: object, *, unit: str) -> float:
    """``value`` as a finite float > 0 (a rate, a speed of a levy fly)."""
    number = check_number(name, value, unit=unit)
    if number <= 0.0:
        raise InvalidScenarioError(f"{name} must be positive [{unit}], got {number:g}")
    return number


def check_non_negative(name: str, value: object, *, unit: str) -> float:
    """``value`` as a finite float >= 0 (a noise, a latency)."""
    number = check_number(name, value, unit=unit)
    if number < 0.0:
        raise InvalidScenarioError(f"{name} must not be negative [{unit}], got {number:g}")
    return number


def check_start(position: object) -> np.ndarray:
    """The fly's start position: three finite numbers with the ball above the ground."""
    start = finite_vector("fly position", position, "m")
    r = WORLD.ball_radius
    if start[2] < r:
        raise InvalidScenarioError(
            f"fly z={start[2]:g} m puts the ball (radius {r:g} m) into the ground: its "
            f"centre must be at z >= {r:g} m"
        )
    return start


def check_velocity(name: str, velocity: object) -> np.ndarray:
    """A moving fly's velocity [m/s]: three finite numbers within +-:data:`MAX_FLY_VELOCITY`.

    Raises:
        InvalidScenarioError: not three finite numbers, or a component beyond the bound.
    """
    array = finite_vector(name, velocity, "m/s")
    if np.any(np.abs(array) > MAX_FLY_VELOCITY):
        raise InvalidScenarioError(
            f"{name} {array.tolist()} m/s is too fast: each component must be within "
            f"+-{MAX_FLY_VELOCITY:g} m/s"
        )
    return array


def check_times(t: object) -> np.ndarray:
    """``t`` as an array of finite times >= 0 [s] (any shape; a scalar stays 0-d).

    Raises:
        InvalidScenarioError: a time is NaN, infinite or negative (before the motion).
    """
    times = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(times)):
        raise InvalidScenarioError("a motion's times must be finite [s]")
    if np.any(times < 0.0):
        raise InvalidScenarioError(
            f"a motion starts at t = 0; got t = {float(times.min()):g} s [s]"
        )
    return times


@dataclass(frozen=True)
class Volume:
    """An axis-aligned box of the world a fly keeps to [m, world].

    Attributes:
        low: the box's lowest corner (x, y, z).
        high: its highest corner; every side must be longer than zero, and the
            bottom at least the ball's radius above the ground.
    """

    low: tuple[float, float, float]
    high: tuple[float, float, float]

    def __post_init__(self) -> None:
        low = finite_vector("volume's low corner", self.low, "m")
        high = finite_vector("volume's high corner", self.high, "m")
        if not np.all(high > low):
            raise InvalidScenarioError(
                f"volume {low.tolist()} to {high.tolist()} is empty: each high coordinate "
                "must exceed the low one"
            )
        if low[2] < WORLD.ball_radius:
            raise InvalidScenarioError(
                f"volume's bottom z={low[2]:g} m is below the ball's radius "
                f"{WORLD.ball_radius:g} m above the ground"
            )
        object.__setattr__(self, "low", tuple(float(v) for v in low))
        object.__setattr__(self, "high", tuple(float(v) for v in high))

    @property
    def sides(self) -> np.ndarray:
        """The box's side lengths (x, y, z) [m]."""
        return np.subtract(self.high, self.low)

    def contains(self, points: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
        """Whether each point of ``points`` (..., 3) lies in the box.

        A point at most ``tolerance`` [m] outside counts as in.
        """
        p = np.asarray(points, dtype=float)
        low, high = np.asarray(self.low), np.asarray(self.high)
        return np.all((p >= low - tolerance) & (p <= high + tolerance), axis=-1)


# In front of the UR10 (+x) and about its reach (1.3 m): where a fly the arm could swat
# flies, and large enough for a saccade at the fastest tier of a levy fly
DEFAULT_VOLUME = Volume(low=(0.3, -0.8, 0.2), high=(1.5, 0.8, 1.4))


class FlyMotion(ABC):
    """The fly's true path from t = 0 [s] on, seeded and reproducible.

    Subclasses define :meth:`state`; :meth:`position` and :meth:`velocity` are its parts.
    A scalar time gives arrays of shape (3,), an array of times of shape (N,) gives
    (N, 3).
    """

    kind: str  # the motion's name, as ``--fly-motion`` will take it

    @abstractmethod
    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """(position [m], velocity [m/s]) at time(s) ``t`` [s, >= 0], world frame."""

    @abstractmethod
    def speed_bound(self, t: float, dt: float) -> float:
        """An upper bound on the fly's speed over [t, t + dt] [m/s] (a contact search's)."""

    def position(self, t: np.ndarray | float) -> np.ndarray:
        """The fly's position at time(s) ``t`` [m, world]."""
        return self.state(t)[0]

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """The fly's velocity at time(s) ``t`` [m/s, world]."""
        return self.state(t)[1]
