"""Joint trajectories: the report's splines and phases, Ruckig motions, exact time scalings.

* :mod:`~flyswatter.trajectories.cubic` -- the report's cubic splines and its time rule;
* :mod:`~flyswatter.trajectories.path_timing` -- a path's time scaling, a tail, an
  acceleration spline, each with exact bounds;
* :mod:`~flyswatter.trajectories.ruckig_motion` -- time-optimal, jerk-limited Ruckig
  motions, sampled exactly from their phases;
* :mod:`~flyswatter.trajectories.time_bounds` -- lower bounds on a motion's time under
  the joint limits;
* :mod:`~flyswatter.trajectories.trajectory` -- the trajectory interfaces, the phase
  sequence and chained trajectories.
"""
