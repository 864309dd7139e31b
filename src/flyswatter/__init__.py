"""flyswatter: a UR10 with a swatter hits a stationary fly into a basket.

The data flow is one way (see the README):

    Scenario -> BallisticSolution -> HitState -> trajectory -> controller
             -> simulator -> EpisodeRecord / EpisodeResult

The public entry point is :func:`flyswatter.simulate`.
"""

from flyswatter.errors import FlyswatterError, InvalidScenarioError, UnreachableError
from flyswatter.scenario import ImpactModel, Scenario

__all__ = [
    "FlyswatterError",
    "ImpactModel",
    "InvalidScenarioError",
    "Scenario",
    "UnreachableError",
    "simulate",
]

__version__ = "0.1.0"


def simulate(*args, **kwargs):
    from flyswatter.simulation import simulate as _simulate

    return _simulate(*args, **kwargs)


simulate.__doc__ = "Run one episode; see :func:`flyswatter.simulation.simulate`."
