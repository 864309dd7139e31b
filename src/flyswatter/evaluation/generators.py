"""Scenario specs in bulk: one generator per distribution the project is measured on.

* :func:`report_specs` -- the report's cases (:func:`~flyswatter.evaluation.report.report_cases`);
* :func:`random_scenarios` -- the random set precise mode is measured on (the README's);
* :func:`workspace_scenarios` -- the whole workspace, gravity and impact drawn too
  (the promise campaign's);
* :func:`moving_scenarios` -- the workspace's flies set moving (constant flies and
  tosses), each planned from a sensor (the moving-fly campaign's);
* :func:`sweep_scenarios` -- flies drawn or on a lattice over the arm's reach, in a
  :class:`Workspace` cylinder (``flyswatter sweep``).

Every generator is seeded; the workspace's and the sweep's draw each spec from
its own generator (seed, index), so a spec does not depend on how many are drawn.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.report import report_cases
from flyswatter.evaluation.specs import ScenarioSpec, Vector3
from flyswatter.flight.base import DEFAULT_VOLUME
from flyswatter.flight.sensor import Sensor
from flyswatter.model.geometry import BALL_REACH, SHOULDER
from flyswatter.model.scenario import (
    MIN_BASKET_DISTANCE,
    ImpactModel,
    Scenario,
    basket_clear_of_base,
)

SHOULDER_HEIGHT = float(SHOULDER[2])  # [m], the shoulder_lift axis above the base
REACH = BALL_REACH  # [m] about the shoulder: the farthest ball centre
DEFAULT_BASKET = (2.0, -2.0, 0.0)  # the report's
REACH_MARGIN = 1.08  # sweep flies are placed out to this times the reach


def report_specs(gravity: float = WORLD.default_gravity) -> list[ScenarioSpec]:
    """The report's cases as specs, in its order, under ``gravity`` [m/s^2]."""
    return [ScenarioSpec(case.fly, case.basket, gravity) for case in report_cases()]


def random_scenarios(
    n: int,
    seed: int = 0,
    fly_radius: tuple[float, float] = (0.45, 1.05),
    fly_height: tuple[float, float] = (0.35, 1.1),
    basket_distance: tuple[float, float] = (1.5, 4.5),
    gravity: float = WORLD.default_gravity,
) -> list[ScenarioSpec]:
    """Random specs: the fly at a horizontal radius and height, the basket on the ground.

    The fly's radius is from the base axis; the basket's distance is from the
    origin, both uniform; azimuths uniform. One generator for the whole set.
    """
    rng = np.random.default_rng(seed)
    specs = []
    for _ in range(n):
        r = rng.uniform(*fly_radius)
        a = rng.uniform(-np.pi, np.pi)
        z = rng.uniform(*fly_height)
        d = rng.uniform(*basket_distance)
        b = rng.uniform(-np.pi, np.pi)
        fly = (float(r * np.cos(a)), float(r * np.sin(a)), float(z))
        basket = (float(d * np.cos(b)), float(d * np.sin(b)), 0.0)
        specs.append(ScenarioSpec(fly, basket, gravity))
    return specs


def workspace_scenarios(
    n: int,
    seed: int = 0,
    fly_radius: tuple[float, float] = (0.3, 1.35),
    fly_height: tuple[float, float] = (0.05, 1.4),
    basket_distance: tuple[float, float] = (0.6, 8.0),
    gravity: tuple[float, float] = (-12.0, -0.5),
    restitution: tuple[float, float] = (0.5, 1.0),
) -> list[ScenarioSpec]:
    """Random specs across the whole workspace (the promise campaign's).

    The fly at a uniform horizontal radius from the base axis, azimuth and
    height; the basket on the ground at a uniform distance from the fly, in
    any direction; gravity uniform; half the specs (at random) with the
    ``transfer`` impact, the others ``mirror`` with a uniform restitution. A
    basket that would overlap the robot's base (which :class:`Scenario`
    refuses) is drawn again in a new direction.
    """
    specs = []
    for index in range(n):
        rng = np.random.default_rng([seed, index])
        r = rng.uniform(*fly_radius)
        a = rng.uniform(-np.pi, np.pi)
        fly = (float(r * np.cos(a)), float(r * np.sin(a)), float(rng.uniform(*fly_height)))
        d = rng.uniform(*basket_distance)
        while True:
            b = rng.uniform(-np.pi, np.pi)
            basket = (fly[0] + float(d * np.cos(b)), fly[1] + float(d * np.sin(b)), 0.0)
            if basket_clear_of_base(basket):
                break
        g = float(rng.uniform(*gravity))
        if rng.uniform() < 0.5:
            impact = ImpactModel()
        else:
            impact = ImpactModel("mirror", float(rng.uniform(*restitution)))
        specs.append(ScenarioSpec(fly, basket, g, impact))
    return specs


def moving_scenarios(
    n: int,
    seed: int = 0,
    speed: tuple[float, float] = (0.1, 1.0),
    throw_time: tuple[float, float] = (0.5, 1.0),
    throw_distance: tuple[float, float] = (0.5, 1.5),
    sensor: Sensor | None = None,
    motions: tuple[str, ...] = ("constant", "toss"),
) -> list[ScenarioSpec]:
    """Random moving flies across the whole workspace, each planned from a sensor.

    The scenarios of :func:`workspace_scenarios` (the same seed gives the same fly,
    basket, gravity and impact), each fly set moving by ``motions`` in turn (the
    i-th by ``motions[i % len(motions)]``): a ``constant`` fly from there at a
    uniform speed in a uniformly random direction; a ``toss`` thrown from a uniform
    distance beyond it, horizontally in a random direction and up to half a metre
    higher or lower, under the scenario's gravity, so as to pass it a uniform time
    after the throw; a ``levy`` fly at a uniform speed from the point of the levy
    flight's default volume (in front of the robot) nearest to it, its flight seeded by
    its index. Each spec carries ``sensor`` (the default one when None), seeded by
    its index.

    Raises:
        ValueError: a motion other than these three, or none.
    """
    unknown = set(motions) - {"constant", "toss", "levy"}
    if unknown or not motions:
        raise ValueError(f"moving_scenarios moves flies by constant, toss or levy, not {motions}")
    sensing = Sensor() if sensor is None else sensor
    specs = []
    for index, spec in enumerate(workspace_scenarios(n, seed)):
        rng = np.random.default_rng([seed, index, 1])
        fly = np.array(spec.fly)
        kind = motions[index % len(motions)]
        if kind == "levy":  # from the point of its volume nearest the workspace's fly
            start = np.clip(fly, DEFAULT_VOLUME.low, DEFAULT_VOLUME.high)
            specs.append(
                ScenarioSpec(
                    (float(start[0]), float(start[1]), float(start[2])), spec.basket,
                    spec.gravity, spec.impact, "levy",
                    fly_speed=float(rng.uniform(*speed)), seed=index, sensor=sensing,
                )
            )  # fmt: skip
            continue
        if kind == "constant":
            heading = rng.normal(size=3)
            velocity = rng.uniform(*speed) * heading / np.linalg.norm(heading)
            start = fly
        else:
            azimuth = rng.uniform(-np.pi, np.pi)
            offset = rng.uniform(*throw_distance) * np.array([np.cos(azimuth), np.sin(azimuth), 0])
            start = fly + offset + np.array([0.0, 0.0, rng.uniform(-0.5, 0.5)])
            start[2] = max(float(start[2]), WORLD.ball_radius)
            t = rng.uniform(*throw_time)
            drop = np.array([0.0, 0.0, 0.5 * spec.gravity * t * t])
            velocity = (fly - start - drop) / t
        specs.append(
            ScenarioSpec(
                (float(start[0]), float(start[1]), float(start[2])), spec.basket, spec.gravity,
                spec.impact, kind,
                (float(velocity[0]), float(velocity[1]), float(velocity[2])),
                seed=index, sensor=sensing,
            )
        )  # fmt: skip
    return specs


@dataclass(frozen=True)
class Workspace:
    """The cylinder about the base axis a sweep's flies are placed in.

    It holds everything the swatter can reach -- the sphere of radius
    :data:`REACH` about the shoulder -- and a margin beyond, so that the maps
    show where the reach ends.

    Attributes:
        radius: largest horizontal distance from the base axis [m].
        bottom, top: heights [m] (the lowest a ball's centre can rest, and
            above the reach).
    """

    radius: float = REACH_MARGIN * REACH
    bottom: float = WORLD.ball_radius
    top: float = SHOULDER_HEIGHT + REACH_MARGIN * REACH

    def contains(self, fly: Sequence[float]) -> bool:
        """Whether ``fly`` is inside and a valid fly (outside the base sphere)."""
        return (
            math.hypot(fly[0], fly[1]) <= self.radius
            and self.bottom <= fly[2] <= self.top
            and math.dist(fly, (0.0, 0.0, 0.0)) >= WORLD.base_radius + WORLD.ball_radius
        )


def sweep_scenarios(
    n: int,
    seed: int = 0,
    *,
    grid: bool = False,
    basket: Sequence[float] | None = DEFAULT_BASKET,
    basket_ring: tuple[float, float] | None = None,
    gravity: float = WORLD.default_gravity,
    impact: ImpactModel | None = None,
    workspace: Workspace | None = None,
) -> list[ScenarioSpec]:
    """Specs over the workspace: ``n`` drawn flies, or a lattice of about ``n``.

    Drawn: uniform in the cylinder's volume (radius as sqrt of a uniform).
    Grid: a cubic lattice whose spacing gives about ``n`` points inside (the
    count is the lattice's, not exactly n).

    Args:
        n: the number of flies (>= 1).
        seed: the draws' seed.
        grid: a lattice instead of draws.
        basket: the basket of every spec (ignored with ``basket_ring``).
        basket_ring: (min, max) [m]: a basket for each fly, on the ground at a
            uniform distance from the base axis and any azimuth (clipped to
            where a basket clears the base).
        gravity: every spec's [m/s^2].
        impact: every spec's impact model (default transfer).
        workspace: the cylinder (default :class:`Workspace`).

    Raises:
        InvalidScenarioError: n < 1, a bad basket or ring.
    """
    if n < 1:
        raise InvalidScenarioError(f"--n {n}: must be >= 1")
    space = workspace or Workspace()
    impact = impact or ImpactModel()
    if basket_ring is not None:
        low, high = basket_ring
        if not 0.0 <= low <= high or high <= MIN_BASKET_DISTANCE:
            raise InvalidScenarioError(
                f"basket ring {low:g}..{high:g} m: need 0 <= min <= max and max beyond "
                f"{MIN_BASKET_DISTANCE:g} m (the base and the basket's radius)"
            )
        basket_ring = (max(low, MIN_BASKET_DISTANCE), high)  # clear of the base
        x, y, z = high, 0.0, 0.0
    else:
        x, y, z = (float(v) for v in (basket or DEFAULT_BASKET))
    Scenario((space.radius, 0.0, 1.0), (x, y, z), gravity, impact)  # the rules, once
    flies = _lattice(n, space) if grid else [_drawn_fly(seed, i, space) for i in range(n)]
    specs = []
    for index, fly in enumerate(flies):
        where = (x, y, z) if basket_ring is None else _drawn_basket(seed, index, basket_ring)
        specs.append(ScenarioSpec(fly, where, gravity, impact))
    return specs


def _drawn_fly(seed: int, index: int, space: Workspace) -> Vector3:
    rng = np.random.default_rng([seed, index, 0])
    while True:
        r = space.radius * math.sqrt(rng.uniform())
        a = rng.uniform(-math.pi, math.pi)
        fly = (r * math.cos(a), r * math.sin(a), float(rng.uniform(space.bottom, space.top)))
        if space.contains(fly):
            return fly


def _drawn_basket(seed: int, index: int, ring: tuple[float, float]) -> Vector3:
    rng = np.random.default_rng([seed, index, 1])
    while True:
        d = rng.uniform(*ring)
        a = rng.uniform(-math.pi, math.pi)
        basket = (d * math.cos(a), d * math.sin(a), 0.0)
        if basket_clear_of_base(basket):
            return basket


def _lattice(n: int, space: Workspace) -> list[Vector3]:
    """A cubic lattice in the cylinder with about n points (the spacing from its volume)."""
    height = space.top - space.bottom
    volume = math.pi * space.radius**2 * height
    step = (volume / n) ** (1.0 / 3.0)
    axis = np.arange(-space.radius + step / 2, space.radius, step)
    heights = np.arange(space.bottom + step / 2, space.top, step)
    if len(heights) == 0:
        heights = np.array([space.bottom + height / 2])
    points = [
        (float(x), float(y), float(z))
        for z in heights
        for y in axis
        for x in axis
        if space.contains((x, y, z))
    ]
    return points or [(space.radius / 2, 0.0, space.bottom + height / 2)]
