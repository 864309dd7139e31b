"""A scenario: where the fly is, where the basket is, and the physics used.

Validation happens here, once, so that nothing downstream sees input that
SPEC.md rules out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError

ImpactKind = Literal["transfer", "mirror"]
IMPACT_KINDS: tuple[str, ...] = ("transfer", "mirror")
BASKET_HEIGHT_TOLERANCE = 1e-9  # [m]: the basket stands on the ground, z = 0
# Physically meaningful inputs only: beyond these the arithmetic of a throw overflows.
MAX_COORDINATE = 1e3  # [m] from the base, any axis
# [m/s] a moving fly's velocity, any axis: about three times the speed of sound, far
# beyond any fly or throw, as the coordinates' bound is beyond any reach; the squares
# the estimators form overflow from about 1e154 m/s
MAX_FLY_VELOCITY = 1e3
GRAVITY_RANGE = (1e-6, 1e4)  # [m/s^2], |g|


class FlyPath(Protocol):
    """The fly's true path before the swatter touches it (a :mod:`flyswatter.flight` motion).

    The scenario holds one when its fly moves; the backends move the ball along it until
    the first touch, and the perfect-information planner plans on it.

    Attributes:
        kind: the motion's name (``hover``, ``constant``, ``levy``, ``toss``).
    """

    kind: str

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """(position [m], velocity [m/s]) at time(s) ``t`` [s, >= 0], world frame."""
        ...

    def speed_bound(self, t: float, dt: float) -> float:
        """An upper bound on the fly's speed over [t, t + dt] [m/s]."""
        ...


class ImpactLaw(Protocol):
    """How the swatter's velocity becomes the ball's: what a planner plans with.

    The user's :class:`ImpactModel` is one; a physics backend can offer its own
    (the MuJoCo backend's measured law), which the system hands to the planner.
    """

    def launch_velocity(
        self, tip_velocity_world: np.ndarray, normal_world: np.ndarray
    ) -> np.ndarray:
        """The ball's velocity just after the impact [m/s, world]."""
        ...

    def tip_velocity_for(self, launch_velocity_world: np.ndarray) -> np.ndarray:
        """The tip velocity, along the launch direction, that gives this launch [m/s]."""
        ...


@dataclass(frozen=True)
class ImpactModel:
    """How the swatter's velocity becomes the ball's (SPEC.md, "impact model").

    Attributes:
        kind: ``"transfer"`` -- the ball leaves with the tip's velocity (the
            report's model); ``"mirror"`` -- v_out = (1 + e)(v_tip . n) n for a
            ball at rest, n the plate normal.
        restitution: e in [0, 1], used by ``"mirror"`` only.
    """

    kind: ImpactKind = "transfer"
    restitution: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in IMPACT_KINDS:
            raise InvalidScenarioError(
                f"impact model {self.kind!r} is unknown; use one of {', '.join(IMPACT_KINDS)}"
            )
        if not (math.isfinite(self.restitution) and 0.0 <= self.restitution <= 1.0):
            raise InvalidScenarioError(f"restitution {self.restitution} is outside [0, 1]")

    def launch_velocity(
        self, tip_velocity_world: np.ndarray, normal_world: np.ndarray
    ) -> np.ndarray:
        """The ball's velocity just after the impact [m/s, world].

        Args:
            tip_velocity_world: the swatter's velocity at the contact point [m/s].
            normal_world: the plate's unit normal (the tip's +x axis).
        """
        if self.kind == "transfer":
            return np.array(tip_velocity_world, dtype=float)
        n = np.asarray(normal_world, dtype=float)
        return (1.0 + self.restitution) * float(np.dot(tip_velocity_world, n)) * n

    def tip_velocity_for(self, launch_velocity_world: np.ndarray) -> np.ndarray:
        """The tip velocity, along the launch direction, that gives this launch."""
        if self.kind == "transfer":
            return np.array(launch_velocity_world, dtype=float)
        return np.asarray(launch_velocity_world, dtype=float) / (1.0 + self.restitution)


def number_from_text(text: str) -> float:
    """``float(text)``, but without the underscores Python takes between digits.

    ``float("0_5")`` is 5.0: a typo of 0.5 read as another number.

    Raises:
        ValueError: not a number, or an underscore in it.
    """
    if "_" in text:
        raise ValueError(f"could not convert string to float: {text!r}")
    return float(text)


def finite_vector(name: str, values: object, unit: str = "") -> np.ndarray:
    """``values`` as three finite floats, shape (3,); ``unit`` names them in the error.

    Raises:
        InvalidScenarioError: not three numbers, or one of them NaN or infinite.
    """
    what = f"three numbers [{unit}]" if unit else "three numbers"
    try:
        array = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidScenarioError(f"{name} must be {what}, got {values!r}") from exc
    if array.shape != (3,):
        raise InvalidScenarioError(f"{name} must be {what}, got {array.size}")
    if not np.all(np.isfinite(array)):
        raise InvalidScenarioError(f"{name} has a non-finite coordinate: {array.tolist()}")
    return array


def _vector3(name: str, values) -> tuple[float, float, float]:
    array = finite_vector(name, values)
    if np.any(np.abs(array) > MAX_COORDINATE):
        raise InvalidScenarioError(
            f"{name} {array.tolist()} is too far out: each coordinate must be within "
            f"+-{MAX_COORDINATE:g} m of the base"
        )
    return (float(array[0]), float(array[1]), float(array[2]))


def check_gravity(value: object) -> float:
    """``value`` as a gravity [m/s^2] the scenario's rules allow.

    Raises:
        InvalidScenarioError: not a number, not negative and finite, or out of
            :data:`GRAVITY_RANGE`.
    """
    try:
        gravity = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InvalidScenarioError(f"gravity must be a number, got {value!r}") from exc
    if not math.isfinite(gravity) or gravity >= 0.0:
        raise InvalidScenarioError(
            f"gravity {gravity} m/s^2 must be negative and finite (along world z)"
        )
    weakest, strongest = GRAVITY_RANGE
    if not weakest <= -gravity <= strongest:
        raise InvalidScenarioError(
            f"gravity {gravity:g} m/s^2 is out of range: it must be between "
            f"{-strongest:g} and {-weakest:g} m/s^2"
        )
    return gravity


@dataclass(frozen=True)
class Scenario:
    """One swat: the inputs of an episode, validated against SPEC.md.

    Attributes:
        fly: the fly (ball centre) position [m, world].
        basket: the basket's centre on the ground [m, world], z = 0.
        gravity: the z component of gravity [m/s^2], negative.
        impact: the impact model.
        motion: the fly's path until the first touch (:class:`FlyPath`, starting at
            ``fly``); None, the default, is the hovering fly of every scenario so far.
            A ``hover`` motion is stored as None, so that a hovering fly is one scenario
            whichever way it is given.
    """

    fly: tuple[float, float, float]
    basket: tuple[float, float, float]
    gravity: float = WORLD.default_gravity
    impact: ImpactModel = field(default_factory=ImpactModel)
    motion: FlyPath | None = None

    def __post_init__(self) -> None:
        fly = _vector3("fly", self.fly)
        basket = _vector3("basket", self.basket)
        object.__setattr__(self, "fly", fly)
        object.__setattr__(self, "basket", basket)
        object.__setattr__(self, "gravity", check_gravity(self.gravity))

        r = WORLD.ball_radius
        if fly[2] < r:
            raise InvalidScenarioError(
                f"fly z={fly[2]:g} m puts the ball (radius {r:g} m) into the ground: its "
                f"centre must be at z >= {r:g} m"
            )
        min_distance = WORLD.base_radius + r
        if math.dist(fly, (0.0, 0.0, 0.0)) < min_distance:
            raise InvalidScenarioError(
                f"fly {list(fly)} is inside the robot's base sphere; its distance from the "
                f"origin must be >= {min_distance:g} m"
            )
        if abs(basket[2]) > BASKET_HEIGHT_TOLERANCE:
            raise InvalidScenarioError(
                f"basket z={basket[2]:g} m: the basket stands on the ground, z must be 0"
            )
        if not basket_clear_of_base(basket):
            raise InvalidScenarioError(
                f"basket {list(basket)} overlaps the robot's base; its horizontal distance "
                f"from the origin must be >= {MIN_BASKET_DISTANCE:g} m"
            )
        motion = self.motion
        if motion is not None and motion.kind == "hover":
            object.__setattr__(self, "motion", None)
        elif motion is not None:
            start = np.asarray(motion.state(0.0)[0], dtype=float)
            if not np.array_equal(start, np.asarray(fly)):
                raise InvalidScenarioError(
                    f"the fly's {motion.kind} motion starts at {start.tolist()}, not at the "
                    f"fly {list(fly)}"
                )

    @property
    def fly_motion(self) -> str:
        """The fly motion's name: ``hover`` unless the scenario's fly moves."""
        return "hover" if self.motion is None else self.motion.kind

    @property
    def fly_position(self) -> np.ndarray:
        """The fly position as an array [m, world]."""
        return np.array(self.fly)

    @property
    def basket_position(self) -> np.ndarray:
        """The basket centre as an array [m, world]."""
        return np.array(self.basket)

    @property
    def aim_point(self) -> np.ndarray:
        """Where the ball centre must come down: z = radius over the basket centre.

        SPEC.md measures the landing there [m, world].
        """
        return np.array([self.basket[0], self.basket[1], WORLD.ball_radius])


MIN_BASKET_DISTANCE = WORLD.base_radius + WORLD.basket_radius  # [m] from the base axis


def basket_clear_of_base(basket: Sequence[float]) -> bool:
    """Whether a basket at ``basket`` [m] stands clear of the robot's base (SPEC.md)."""
    return math.hypot(basket[0], basket[1]) >= MIN_BASKET_DISTANCE


def landing_error(
    landing: np.ndarray | Sequence[float], basket: np.ndarray | Sequence[float]
) -> float:
    """Horizontal distance from the landing point to the basket centre [m] (SPEC.md)."""
    return float(math.hypot(landing[0] - basket[0], landing[1] - basket[1]))


def in_basket(error: float | None) -> bool:
    """Whether a landing ``error`` [m] (None: no landing) is in the basket.

    In the basket means at most ``WORLD.basket_tolerance``, the basket's radius
    less the ball's (SPEC.md).
    """
    return bool(error is not None and error <= WORLD.basket_tolerance)
