"""flyswatter: a UR10 with a swatter hits a stationary fly into a basket.

The data flow is one way (see the README):

    Scenario -> Planner -> Plan (ballistics, hit state, trajectory)
             -> Controller (one command per period) -> Physics (arm, ball, contact)
             -> EpisodeRecord / EpisodeResult

The public entry point is :func:`flyswatter.simulate`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from flyswatter.config import WORLD
from flyswatter.errors import FlyswatterError, InvalidScenarioError, Refusal, UnreachableError
from flyswatter.model.scenario import ImpactModel, Scenario

if TYPE_CHECKING:
    from flyswatter.physics.base import Physics
    from flyswatter.planning.base import Plan, Planned, Planner
    from flyswatter.simulation.episode import EpisodeResult

__all__ = [
    "FlyswatterError",
    "ImpactModel",
    "InvalidScenarioError",
    "Refusal",
    "Scenario",
    "UnreachableError",
    "simulate",
]

__version__ = "0.1.0"


def simulate(
    scenario: Scenario,
    mode: str | None = None,
    *,
    physics: str | Physics = "kinematic",
    plan: Plan | Planned | None = None,
    planner: Planner | None = None,
    dt: float = WORLD.control_period,
    max_time: float = WORLD.max_episode_time,
    safety_filter: bool = True,
) -> EpisodeResult:
    """Plan (unless a plan is given) and run one swat.

    See :func:`flyswatter.simulation.episode.simulate`, which this calls (importing the
    model and the planners only when first used).
    """
    from flyswatter.simulation.episode import simulate as _simulate

    return _simulate(
        scenario, mode, physics=physics, plan=plan, planner=planner, dt=dt,
        max_time=max_time, safety_filter=safety_filter,
    )  # fmt: skip
