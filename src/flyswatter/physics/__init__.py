"""The world the plan runs in: the arm's joints, the ball, their contact.

* :mod:`flyswatter.physics.base` -- the :class:`Physics` interface a
  backend implements (one control period at a time);
* :mod:`flyswatter.physics.kinematic` -- the kinematic backend: joints that
  follow the command exactly, the ball in closed form;
* :mod:`flyswatter.physics.ball` -- the ball's flight, impact and rest;
* :mod:`flyswatter.physics.contact` -- when the swatter touches the ball;
* :mod:`flyswatter.physics.perturbation` -- how an executed MuJoCo world
  differs from the model the plans are made on (``--perturb``);
* :mod:`flyswatter.physics.mujoco` -- the MuJoCo backend: a torque-controlled
  UR10 and a ball that is a body (the ``mujoco`` extra).

Backends are registered by name in :mod:`flyswatter.simulation.registry`.
"""
