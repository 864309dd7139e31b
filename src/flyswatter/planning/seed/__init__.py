"""Seed mode's planner: the report's system, as written.

* :mod:`~flyswatter.planning.seed.hit` -- the report's Newton-Raphson hit pose and 5-task velocity;
* :mod:`~flyswatter.planning.seed.planner` -- the report's plan, with its constants.
"""
