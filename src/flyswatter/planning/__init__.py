"""Planners: a scenario in, a :class:`~flyswatter.planning.base.Plan` out.

* :mod:`flyswatter.planning.base` -- the :class:`Planner` interface and the plan;
* :mod:`flyswatter.planning.seed` -- the report's planner, as written;
* :mod:`flyswatter.planning.precise` -- the soonest hit that passes the proven
  checks of :mod:`flyswatter.planning.precise.motion_check`.

Planners are registered by mode in :mod:`flyswatter.simulation.registry`.
"""
