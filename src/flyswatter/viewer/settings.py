"""What the viewer's panel asks for, read when Swat is pressed, and which modes it offers.

Plain values (no viser), so that the panel's logic reads without a server.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

from flyswatter.model.scenario import ImpactKind, ImpactModel, Scenario
from flyswatter.simulation.registry import DEFAULT_PHYSICS, MODES
from flyswatter.simulation.system import System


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
    """

    fly: tuple[float, float, float]
    basket: tuple[float, float, float]
    mode: str
    gravity: float
    impact: str
    restitution: float
    physics: str = DEFAULT_PHYSICS

    def scenario(self) -> Scenario:
        """The validated scenario.

        Raises:
            InvalidScenarioError: with the reason, for input SPEC.md rules out.
        """
        return Scenario(
            self.fly,
            self.basket,
            self.gravity,
            ImpactModel(cast(ImpactKind, self.impact), self.restitution),
        )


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
