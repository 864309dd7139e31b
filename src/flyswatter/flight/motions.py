"""The fly's motions by name: ``hover``, ``constant``, ``levy`` and ``toss``.

* ``hover`` -- today's fly: it stays where it is (the default; nothing changes).
* ``constant`` -- a constant velocity from the fly's position.
* ``levy`` -- a fly's own flight (:class:`~flyswatter.flight.levy.LevyFlight`).
* ``toss`` -- a ball thrown from the fly's position, ballistic under the scenario's
  gravity (:mod:`flyswatter.model.ballistics`' closed form).

A ``constant`` or ``toss`` fly that comes down to the ground stops there: its centre
rests at the ball's radius above z = 0 from then on, so that no motion puts the ball
into the ground. :func:`make_motion` builds a motion from the names and values the
command line will take, and refuses what does not belong to the motion (a velocity given
to ``hover``, a speed given to ``toss``).
"""

from __future__ import annotations

import math

import numpy as np

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.flight.base import (
    DEFAULT_VOLUME,
    FlyMotion,
    Volume,
    check_start,
    check_times,
    check_velocity,
)
from flyswatter.flight.levy import DEFAULT_LEVY_SPEED, LevyFlight
from flyswatter.model import ballistics
from flyswatter.model.scenario import check_gravity

MOTION_KINDS: tuple[str, ...] = ("hover", "constant", "levy", "toss")


class Hover(FlyMotion):
    """The still fly of every scenario so far: its start position at every time.

    Args:
        start: the fly's position [m, world], the ball above the ground.
    """

    kind = "hover"

    def __init__(self, start: np.ndarray) -> None:
        self.start = check_start(start)

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The start position and zero velocity, at every time ``t``."""
        times = check_times(t)
        shape = (*times.shape, 3)
        return np.broadcast_to(self.start, shape).copy(), np.zeros(shape)

    def speed_bound(self, t: float, dt: float) -> float:
        """Zero: a hovering fly does not move."""
        return 0.0


class ConstantVelocity(FlyMotion):
    """A straight flight at a constant velocity, until the ball comes down to the ground.

    Args:
        start: the fly's position at t = 0 [m, world].
        velocity: its constant velocity [m/s, world].
    """

    kind = "constant"

    def __init__(self, start: np.ndarray, velocity: np.ndarray) -> None:
        self.start = check_start(start)
        self.initial_velocity = check_velocity("fly velocity", velocity)
        drop = self.start[2] - WORLD.ball_radius
        vz = float(self.initial_velocity[2])
        self.ground_time = drop / -vz if vz < 0.0 else math.inf  # [s]: when it lands

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """start + v min(t, landing), and v before the landing, zero after it."""
        times = check_times(t)
        flying = (times < self.ground_time)[..., None]
        tau = np.minimum(times, self.ground_time)[..., None]
        position = self.start + self.initial_velocity * tau
        velocity = np.where(flying, self.initial_velocity, 0.0)
        return position, velocity

    def speed_bound(self, t: float, dt: float) -> float:
        """|v|: the speed is constant until the landing, zero after it."""
        return float(np.linalg.norm(self.initial_velocity))


class Toss(FlyMotion):
    """A ball thrown from the fly's position, in free flight until it lands.

    The closed form of :mod:`flyswatter.model.ballistics` (``position_at``,
    ``velocity_at``): start + v0 t + g t^2 / 2, with g the scenario's gravity along z.
    From the time it comes down to z = the ball's radius it rests there.

    Args:
        start: the throw's start [m, world].
        velocity: its initial velocity v0 [m/s, world].
        gravity: the z component of gravity [m/s^2], as the scenario checks it.
    """

    kind = "toss"

    def __init__(self, start: np.ndarray, velocity: np.ndarray, gravity: float) -> None:
        self.start = check_start(start)
        self.initial_velocity = check_velocity("toss velocity", velocity)
        self.gravity = check_gravity(gravity)
        self.ground_time = ballistics.time_to_height(  # [s]
            self.start, self.initial_velocity, self.gravity, WORLD.ball_radius
        )

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The ballistic position and velocity; the landing point and rest after it lands."""
        times = check_times(t)
        tau = np.minimum(times, self.ground_time)
        position = ballistics.position_at(self.start, self.initial_velocity, self.gravity, tau)
        velocity = ballistics.velocity_at(self.initial_velocity, self.gravity, tau)
        velocity = np.where((times < self.ground_time)[..., None], velocity, 0.0)
        return position, velocity

    def speed_bound(self, t: float, dt: float) -> float:
        """|v(t)| + |g| dt: gravity changes the speed by no more than |g| a second."""
        return float(np.linalg.norm(self.velocity(t))) + abs(self.gravity) * dt


def make_motion(
    kind: str,
    start: np.ndarray,
    *,
    velocity: np.ndarray | None = None,
    speed: float | None = None,
    seed: int = 0,
    gravity: float = WORLD.default_gravity,
    volume: Volume = DEFAULT_VOLUME,
) -> FlyMotion:
    """The motion ``kind`` from the fly's position ``start`` [m, world].

    Args:
        kind: one of :data:`MOTION_KINDS`.
        start: the fly's position at t = 0.
        velocity: ``constant``'s velocity or ``toss``' initial velocity [m/s]; required
            by those two, refused by the others.
        speed: a ``levy`` fly's speed [m/s] (default ``DEFAULT_LEVY_SPEED``); refused by
            the others.
        seed: the ``levy`` fly's seed (the others are deterministic).
        gravity: the scenario's gravity [m/s^2] (``toss``).
        volume: the box a ``levy`` fly keeps to.

    Raises:
        InvalidScenarioError: an unknown kind, or a value the motion does not take or
            misses.
    """
    if kind not in MOTION_KINDS:
        raise InvalidScenarioError(
            f"fly motion {kind!r} is unknown; use one of {', '.join(MOTION_KINDS)}"
        )
    moving = ("constant", "toss")
    if velocity is not None and kind not in moving:
        raise InvalidScenarioError(
            f"a fly velocity needs a moving motion ({' or '.join(moving)}), not {kind}"
        )
    if speed is not None and kind != "levy":
        raise InvalidScenarioError(f"a fly speed is the levy motion's, not {kind}'s")
    if kind in moving and velocity is None:
        raise InvalidScenarioError(f"the {kind} motion needs a fly velocity [m/s]")
    if kind == "hover":
        return Hover(start)
    if kind == "constant":
        return ConstantVelocity(start, velocity)  # type: ignore[arg-type]
    if kind == "toss":
        return Toss(start, velocity, gravity)  # type: ignore[arg-type]
    return LevyFlight(
        start, DEFAULT_LEVY_SPEED if speed is None else speed, seed=seed, volume=volume
    )
