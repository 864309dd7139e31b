"""The MuJoCo backend (the ``mujoco`` extra): a torque-controlled UR10, a ball that is a body.

* :mod:`~flyswatter.physics.mujoco.backend` -- the backend, one control period at a time;
* :mod:`~flyswatter.physics.mujoco.brakes` -- when the arm has run away from its commands;
* :mod:`~flyswatter.physics.mujoco.impact` -- the impact law of the engine's contact, measured;
* :mod:`~flyswatter.physics.mujoco.model` -- the same UR10 and swatter, a ball and the ground;
* :mod:`~flyswatter.physics.mujoco.periods` -- the control periods, in the compiled core;
* :mod:`~flyswatter.physics.mujoco.stretch` -- the plan's periods, many in one compiled call;
* :mod:`~flyswatter.physics.mujoco.servo` -- the arm's joint controller (computed torque, PD, a
  disturbance observer).
"""
