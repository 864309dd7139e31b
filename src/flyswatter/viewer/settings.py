"""What the viewer's panel asks for, read when Swat is pressed, and which modes it offers.

Plain values (no viser), so that the panel's logic reads without a server.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import ImpactKind, ImpactModel, Scenario, check_gravity
from flyswatter.simulation.registry import DEFAULT_PHYSICS, MODES
from flyswatter.simulation.system import System

FLY_MOTIONS = ("hover", "constant", "toss")  # the panel's: the motions planned from a sensor


@dataclass(frozen=True)
class Settings:
    """What the panel asks for, read at the moment Swat is pressed.

    Attributes:
        fly: fly position [m, world].
        basket: basket centre [m, world], z = 0.
        mode: the mode's name (flyswatter.simulation.registry.MODES).
        gravity: z gravity [m/s^2].
        impact: "transfer" or "mirror".
        restitution: restitution of the mirror model.
        physics: the backend's name (flyswatter.simulation.registry.PHYSICS).
        fly_motion: ``hover``, or a ``constant`` or ``toss`` fly (:data:`FLY_MOTIONS`),
            planned from what the default sensor sees of it.
        fly_velocity: a moving fly's velocity at t = 0 [m/s, world].
    """

    fly: tuple[float, float, float]
    basket: tuple[float, float, float]
    mode: str
    gravity: float
    impact: str
    restitution: float
    physics: str = DEFAULT_PHYSICS
    fly_motion: str = "hover"
    fly_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def scenario(self) -> Scenario:
        """The validated scenario.

        Raises:
            InvalidScenarioError: with the reason, for input SPEC.md rules out.
        """
        motion = None
        if self.fly_motion != "hover":
            from flyswatter.flight.motions import make_motion

            velocity = np.array(self.fly_velocity, float)
            motion = make_motion(self.fly_motion, np.array(self.fly, float), velocity=velocity,
                                 gravity=check_gravity(self.gravity))  # fmt: skip
        return Scenario(
            self.fly,
            self.basket,
            self.gravity,
            ImpactModel(cast(ImpactKind, self.impact), self.restitution),
            motion,
        )

    def sensor(self) -> Sensor | None:
        """The sensor a moving fly is planned from (the default one); None for a hover."""
        return None if self.fly_motion == "hover" else Sensor()


def mode_availability() -> dict[str, str | None]:
    """For each mode of the CLI, None if it can be used, else why not."""
    available: dict[str, str | None] = {}
    for mode in MODES:
        try:
            System(mode)
        except ImportError as exc:
            available[mode] = f"{mode} mode is not available in this installation ({exc})"
        else:
            available[mode] = None
    return available
