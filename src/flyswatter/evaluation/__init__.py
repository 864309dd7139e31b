"""Scenarios in bulk: the report's table, CSV batches, sweeps, where they run, maps.

* :mod:`~flyswatter.evaluation.executors` -- this machine's cores, or a Ray cluster;
* :mod:`~flyswatter.evaluation.map_views` -- the maps' projections and the robot drawn on them;
* :mod:`~flyswatter.evaluation.maps` -- workspace maps of a sweep (needs matplotlib);
* :mod:`~flyswatter.evaluation.runs` -- the report's cases, CSV batches, random scenario sets;
* :mod:`~flyswatter.evaluation.sweep` -- flies drawn or gridded over the arm's reach;
* :mod:`~flyswatter.evaluation.sweep_summary` -- a sweep's rows as numbers, and its summary.
"""
