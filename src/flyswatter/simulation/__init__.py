"""Episodes: the registry of modes and backends, the loop that runs a plan, the record.

* :mod:`~flyswatter.simulation.episode` -- one episode: planner, controller and backend composed;
* :mod:`~flyswatter.simulation.record` -- the episode record of SPEC.md, saved as npz;
* :mod:`~flyswatter.simulation.registry` -- the modes and physics backends, in one place.
"""
