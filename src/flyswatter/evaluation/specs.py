"""A scenario spec: the inputs of one episode, typed but not yet validated.

A batch, a sweep or a generator makes specs in bulk; each becomes a
:class:`~flyswatter.model.scenario.Scenario` (which applies SPEC.md's rules)
only where it runs, so that a spec the rules refuse still becomes a row
(``status: invalid``) instead of stopping the batch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flyswatter.config import WORLD
from flyswatter.flight.motions import make_motion
from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import ImpactModel, Scenario, check_gravity

Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class ScenarioSpec:
    """The inputs of one episode, as given.

    Attributes:
        fly: the fly (ball centre) position [m, world].
        basket: the basket's centre [m, world].
        gravity: the z component of gravity [m/s^2].
        impact: the impact model.
        fly_motion: how the fly moves (``hover``, the default: it stays put).
        fly_velocity: a ``constant`` fly's velocity or a ``toss``' initial one [m/s].
        fly_speed: a ``levy`` fly's speed [m/s].
        seed: a ``levy`` fly's seed, and the sensor's.
        sensor: the sensor a moving fly is planned from in precise mode (its
            observations seeded by ``seed``); None: planned on its true path (the
            perfect-information reference).
    """

    fly: Vector3
    basket: Vector3
    gravity: float = WORLD.default_gravity
    impact: ImpactModel = field(default_factory=ImpactModel)
    fly_motion: str = "hover"
    fly_velocity: Vector3 | None = None
    fly_speed: float | None = None
    seed: int = 0
    sensor: Sensor | None = None

    def scenario(self) -> Scenario:
        """The validated scenario.

        Raises:
            InvalidScenarioError: SPEC.md's rules refuse these inputs.
        """
        moving = self.fly_motion != "hover" or (self.fly_velocity, self.fly_speed) != (None, None)
        if not moving:  # today's scenario, checked by its own rules alone
            return Scenario(self.fly, self.basket, self.gravity, self.impact)
        velocity = None if self.fly_velocity is None else np.array(self.fly_velocity, float)
        motion = make_motion(
            self.fly_motion, np.array(self.fly, float), velocity=velocity, speed=self.fly_speed,
            seed=self.seed, gravity=check_gravity(self.gravity),
        )  # fmt: skip
        return Scenario(self.fly, self.basket, self.gravity, self.impact, motion)
