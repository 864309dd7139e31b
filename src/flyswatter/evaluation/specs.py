"""A scenario spec: the inputs of one episode, typed but not yet validated.

A batch, a sweep or a generator makes specs in bulk; each becomes a
:class:`~flyswatter.model.scenario.Scenario` (which applies SPEC.md's rules)
only where it runs, so that a spec the rules refuse still becomes a row
(``status: invalid``) instead of stopping the batch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from flyswatter.config import WORLD
from flyswatter.model.scenario import ImpactModel, Scenario

Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class ScenarioSpec:
    """The inputs of one episode, as given.

    Attributes:
        fly: the fly (ball centre) position [m, world].
        basket: the basket's centre [m, world].
        gravity: the z component of gravity [m/s^2].
        impact: the impact model.
    """

    fly: Vector3
    basket: Vector3
    gravity: float = WORLD.default_gravity
    impact: ImpactModel = field(default_factory=ImpactModel)

    def scenario(self) -> Scenario:
        """The validated scenario.

        Raises:
            InvalidScenarioError: SPEC.md's rules refuse these inputs.
        """
        return Scenario(self.fly, self.basket, self.gravity, self.impact)
