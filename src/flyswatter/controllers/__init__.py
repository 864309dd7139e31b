"""Tracking controllers: the joint-velocity command of one control period.

A controller turns a :class:`~flyswatter.planning.base.Plan` and the measured
joints into a command with the report's task-priority step
(:mod:`flyswatter.model.control`); it plans nothing and steps no physics.

* :mod:`flyswatter.controllers.base` -- the :class:`Controller` interface;
* :mod:`flyswatter.controllers.tracking` -- the step of one period, in the
  compiled core (bit for bit the Python step of :mod:`flyswatter.model.control`);
* :mod:`flyswatter.controllers.seed` -- the report's gains, no feed-forward;
* :mod:`flyswatter.controllers.precise` -- the plan's velocity fed forward,
  the task step correcting what remains, a speed limiter.

Controllers are registered by mode in :mod:`flyswatter.simulation.registry`.
"""
