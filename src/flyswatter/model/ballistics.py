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
        """|v0| [m/s] (math.hypot: no overflow for huge speeds)."""
        return math.hypot(*self.launch_velocity)

    @property
    def direction(self) -> np.ndarray:
        """v0 / |v0|, the plate normal the ball must be hit with.

        A drop (v0 = 0, a basket right under the fly) has no v0 / |v0|; the ball
        leaves along gravity, so its direction is straight down.
        """
        if self.speed == 0.0:
            return np.array([0.0, 0.0, -1.0])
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
    """sqrt(sum w_i v_i^2), without overflow for huge v (math.hypot)."""
    return math.hypot(*(np.sqrt(np.asarray(weights, float)) * np.asarray(v, float)))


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
    """T* = (4 A / B)^(1/4), the minimiser of ||v0(T)||_w [s].

    Computed as sqrt(2 sqrt(A) / sqrt(B)) with sqrt(B) = sqrt(w_z) |g|, so that
    no square of g under- or overflows (|g| = 1e-300 gives T* ~ 1e150 s).

    Raises:
        InvalidScenarioError: the target is the start (no throw has a flight time).
    """
    w = np.asarray(weights, float)
    d = np.asarray(target, float) - np.asarray(start, float)
    root_A = weighted_norm(d, w)
    if root_A <= 0.0:
        raise InvalidScenarioError("the ball is already at the target; nothing to throw")
    root_B = math.sqrt(w[2]) * abs(gravity)
    return math.sqrt(2.0 * root_A / root_B)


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
    drop = z0 - height
    discriminant = vz * vz - 2.0 * gravity * drop
    if discriminant < 0.0:  # only if start is below height and the throw never gets up
        return 0.0
    root = math.sqrt(discriminant)
    if vz >= 0.0:
        return max(0.0, (vz + root) / -gravity)
    # Thrown downwards: vz + root cancels (badly when |g| is tiny); the same root as
    # 2 drop / (root - vz), from (vz + root)(root - vz) = -2 g drop.
    return max(0.0, 2.0 * drop / (root - vz))


def landing_point(
    start: np.ndarray, velocity: np.ndarray, gravity: float, height: float
) -> tuple[float, np.ndarray]:
    """(time [s], position [m]) where the ball comes down to z = ``height``."""
    t = time_to_height(start, velocity, gravity, height)
    return t, position_at(start, velocity, gravity, t)
