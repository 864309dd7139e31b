"""Scenarios in bulk: specs, their rows, where they run, the report's table, sweeps, maps.

* :mod:`~flyswatter.evaluation.batch` -- a batch CSV read into jobs, one per line;
* :mod:`~flyswatter.evaluation.executors` -- this machine's cores, or a Ray cluster;
* :mod:`~flyswatter.evaluation.generators` -- specs in bulk, one generator per distribution;
* :mod:`~flyswatter.evaluation.map_views` -- the maps' projections and the robot drawn on them;
* :mod:`~flyswatter.evaluation.maps` -- workspace maps of a sweep (needs matplotlib);
* :mod:`~flyswatter.evaluation.report` -- the report's test cases and its outcomes;
* :mod:`~flyswatter.evaluation.rows` -- one episode as one CSV row, and the row writer;
* :mod:`~flyswatter.evaluation.runner` -- specs run through the System on an executor;
* :mod:`~flyswatter.evaluation.specs` -- a scenario's inputs, typed but not yet validated;
* :mod:`~flyswatter.evaluation.statistics` -- medians, percentiles and counts of results;
* :mod:`~flyswatter.evaluation.sweep` -- a sweep's specs run into a folder with maps;
* :mod:`~flyswatter.evaluation.sweep_summary` -- a sweep's rows as numbers, and its summary;
* :mod:`~flyswatter.evaluation.table` -- the report beside our modes (``flyswatter table``).
"""
