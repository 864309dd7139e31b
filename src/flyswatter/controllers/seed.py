"""Seed mode's tracking: the report's controller, as written.

Joint -> task -> joint with lambda = 20, gamma = 0.23, and the repulsion
(gains 0.1, decay 0.02 m, the tip-base force 0.1 / d) in the null space; no
feed-forward and no speed limit.
"""

from __future__ import annotations

from flyswatter.config import WORLD, SeedConfig
from flyswatter.controllers.base import Controller
from flyswatter.model.control import RepulsionGains
from flyswatter.model.robot import SwatterRobot


class SeedController(Controller):
    """The report's controller."""

    mode = "seed"

    def __init__(self, robot: SwatterRobot | None = None, config: SeedConfig | None = None):
        super().__init__(robot)
        self.config = config or SeedConfig()
        self.task_gain = self.config.task_gain
        self.singular_value_threshold = self.config.singular_value_threshold
        self.repulsion = RepulsionGains(
            gain=self.config.repulsion_gain,
            decay=self.config.repulsion_decay,
            base_radius=WORLD.base_radius,
            base_decay=None,  # the report's 0.1 / d
        )
