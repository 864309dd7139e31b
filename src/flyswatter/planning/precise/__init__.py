"""Precise mode's planner, in three parts.

* :mod:`~flyswatter.planning.precise.candidates` -- the launches and hit
  states of a search grid, and their time bounds;
* :mod:`~flyswatter.planning.precise.motions` -- approach, follow-through and
  return as Ruckig trajectories;
* :mod:`~flyswatter.planning.precise.planner` -- the best-first search for the
  soonest candidate whose motion passes :mod:`flyswatter.motion_check`.
"""

from flyswatter.planning.precise.planner import PreciseDiagnostics, PrecisePlanner

__all__ = ["PreciseDiagnostics", "PrecisePlanner"]
