"""Joint trajectories: the report's splines and phases, Ruckig motions, exact time scalings.

* :mod:`~flyswatter.trajectories.path_timing` -- a path's time scaling, a tail, an
  acceleration spline, each with exact bounds;
* :mod:`~flyswatter.trajectories.trajectory` -- the report's cubic splines and time rule,
  Ruckig motions and the phase sequence.
"""
