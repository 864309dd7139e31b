"""Ballistics: the launch velocity that carries the ball into the basket.

A ball launched from ``start`` with velocity v0 under constant gravity g is at

    p(t) = start + v0 t + g t^2 / 2

so reaching ``target`` after a flight time T needs

    v0(T) = (target - start - g T^2 / 2) / T.

The report picks T by minimising the weighted norm ||v0(T)||_w with
``scipy.optimize.minimize`` from T = 1 s (:func:`seed_flight`). Writing
d = target - start, the objective is

    ||v0||_w^2 = A / T^2 - C + B T^2 / 4,   A = sum w_i d_i^2,  B = sum w_i g_i^2,

a quadratic in 1/T^2 and T^2, so the minimiser is closed form,
T* = (4 A / B)^(1/4) (:func:`min_norm_flight`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.optimize

from flyswatter.errors import InvalidScenarioError

MIN_FLIGHT_TIME = 1e-6  # [s]: the report's guard against division by zero
DEFAULT_WEIGHTS = (1.0, 1.0, 1.0)


class BallisticSolution(NamedTuple):
    """A launch that reaches the target.

    Attributes:
        flight_time: T [s] from launch to the target.
        launch_velocity: v0 [m/s, world].
    """

    flight_time: float
    launch_velocity: np.ndarray

    @property
    def speed(self) -> float:
        """|v0| [m/s]."""
        return float(np.linalg.norm(self.launch_velocity))

    @property
    def direction(self) -> np.ndarray:
        """v0 / |v0|, the plate normal the ball must be hit with."""
        return self.launch_velocity / self.speed


def gravity_vector(gravity: float) -> np.ndarray:
    """(0, 0, g) [m/s^2]."""
    return np.array([0.0, 0.0, gravity])


def launch_velocity(
    start: np.ndarray, target: np.ndarray, gravity: float, flight_time: float
) -> np.ndarray:
    """v0 that reaches ``target`` from ``start`` in ``flight_time`` [m/s, world]."""
    T = max(float(flight_time), MIN_FLIGHT_TIME)
    d = np.asarray(target, float) - np.asarray(start, float)
    return (d - 0.5 * gravity_vector(gravity) * T**2) / T


def weighted_norm(v: np.ndarray, weights=DEFAULT_WEIGHTS) -> float:
    """sqrt(sum w_i v_i^2)."""
    return float(np.sqrt(np.dot(np.asarray(weights, float), np.square(v))))


def seed_flight(
    start: np.ndarray,
    target: np.ndarray,
    gravity: float,
    weights=DEFAULT_WEIGHTS,
    initial_flight_time: float = 1.0,
) -> BallisticSolution:
    """The report's ballistic optimisation, as written.

    ``scipy.optimize.minimize`` (its default method, BFGS) over the flight time
    from ``initial_flight_time``, of ||v0(T)||_w; T is kept positive by the
    report's guard inside the objective.
    """

    def objective(x: np.ndarray) -> float:
        T = max(abs(float(x[0])), MIN_FLIGHT_TIME)
        return weighted_norm(launch_velocity(start, target, gravity, T), weights)

    result = scipy.optimize.minimize(objective, x0=np.array([initial_flight_time]))
    T = max(abs(float(result.x[0])), MIN_FLIGHT_TIME)
    return BallisticSolution(T, launch_velocity(start, target, gravity, T))


def min_norm_flight_time(
    start: np.ndarray, target: np.ndarray, gravity: float, weights=DEFAULT_WEIGHTS
) -> float:
    """T* = (4 A / B)^(1/4), the minimiser of ||v0(T)||_w [s]."""
    w = np.asarray(weights, float)
    d = np.asarray(target, float) - np.asarray(start, float)
    A = float(np.dot(w, d**2))
    B = float(np.dot(w, gravity_vector(gravity) ** 2))
    if A <= 0.0:
        raise InvalidScenarioError("the ball is already at the target; nothing to throw")
    return (4.0 * A / B) ** 0.25


def min_norm_flight(
    start: np.ndarray, target: np.ndarray, gravity: float, weights=DEFAULT_WEIGHTS
) -> BallisticSolution:
    """The closed-form minimum weighted-norm launch."""
    T = min_norm_flight_time(start, target, gravity, weights)
    return BallisticSolution(T, launch_velocity(start, target, gravity, T))


def position_at(
    start: np.ndarray, velocity: np.ndarray, gravity: float, elapsed: np.ndarray | float
) -> np.ndarray:
    """Closed-form projectile position after ``elapsed`` seconds [m, world].

    ``elapsed`` may be an array of shape (N,); the result is then (N, 3).
    """
    tau = np.asarray(elapsed, float)[..., None]
    return start + velocity * tau + 0.5 * gravity_vector(gravity) * tau**2


def velocity_at(velocity: np.ndarray, gravity: float, elapsed: np.ndarray | float) -> np.ndarray:
    """Closed-form projectile velocity after ``elapsed`` seconds [m/s, world]."""
    tau = np.asarray(elapsed, float)[..., None]
    return velocity + gravity_vector(gravity) * tau


def time_to_height(start: np.ndarray, velocity: np.ndarray, gravity: float, height: float) -> float:
    """First time [s] >= 0 at which the ball comes *down* to z = ``height``.

    Solves z0 + vz t + g t^2 / 2 = height for its later root (g < 0).
    """
    z0, vz = float(start[2]), float(velocity[2])
    discriminant = vz * vz - 2.0 * gravity * (z0 - height)
    if discriminant < 0.0:  # only if start is below height and the throw never gets up
        return 0.0
    return max(0.0, (-vz - math.sqrt(discriminant)) / gravity)


def landing_point(
    start: np.ndarray, velocity: np.ndarray, gravity: float, height: float
) -> tuple[float, np.ndarray]:
    """(time [s], position [m]) where the ball comes down to z = ``height``."""
    t = time_to_height(start, velocity, gravity, height)
    return t, position_at(start, velocity, gravity, t)
