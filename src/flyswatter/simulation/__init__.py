"""Episodes: the system that composes them, the loop that runs a plan, its result and record.

* :mod:`~flyswatter.simulation.system` -- the System: a mode and a backend composed once; simulate;
* :mod:`~flyswatter.simulation.episode` -- the loop that runs one plan in a backend;
* :mod:`~flyswatter.simulation.stretch` -- a kinematic episode's common periods, run compiled;
* :mod:`~flyswatter.simulation.result` -- an episode's status and result;
* :mod:`~flyswatter.simulation.record` -- the episode record of SPEC.md, saved as npz;
* :mod:`~flyswatter.simulation.registry` -- the modes and physics backends, in one place.
"""
