"""flyswatter: a UR10 with a swatter hits a stationary fly into a basket.

The data flow is one way (see the documentation's architecture page)::

    Scenario -> System(mode, physics, config)
                  .plan(scenario) -> Planned (a Plan: ballistics, hit state, trajectory)
                  .run(scenario, planned) -> EpisodeResult (and its EpisodeRecord)

:class:`System` composes a mode's planner and controller with a physics backend;
:func:`simulate` is the one-call convenience. Both, and the result types, are
imported on first use, so that ``import flyswatter`` stays light.
"""

from flyswatter.errors import FlyswatterError, InvalidScenarioError, Refusal, UnreachableError
from flyswatter.model.scenario import ImpactModel, Scenario

__all__ = [
    "EpisodeResult",
    "FlyswatterError",
    "ImpactModel",
    "InvalidScenarioError",
    "Refusal",
    "Scenario",
    "Status",
    "System",
    "UnreachableError",
    "simulate",
]

__version__ = "0.1.0"

_LAZY = {
    "System": "flyswatter.simulation.system",
    "simulate": "flyswatter.simulation.system",
    "EpisodeResult": "flyswatter.simulation.result",
    "Status": "flyswatter.simulation.result",
}


def __getattr__(name: str) -> object:
    """The lazily imported names of :data:`__all__` (the model loads on first use)."""
    if name not in _LAZY:
        raise AttributeError(f"module 'flyswatter' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
