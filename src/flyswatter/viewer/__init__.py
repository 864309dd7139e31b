"""The browser viewer: watch, place and replay a swat in 3-D (needs the ``viewer`` extra).

One module per concern, so that importing this package costs nothing:

* :mod:`flyswatter.viewer.playback` -- what to show when: display frames of an
  episode, the predicted ball path, the ball trace, the outcome text (numpy only);
* :mod:`flyswatter.viewer.plots` -- joint speeds against the UR10 limits and the
  tip speed against the planned launch speed, as images (matplotlib);
* :mod:`flyswatter.viewer.figures` -- a figure of a saved record (``flyswatter plot``):
  joints against the UR10 limits, the tip's speed, the ball's height (matplotlib);
* :mod:`flyswatter.viewer.scene` -- the 3-D world in a viser server: the UR10
  of :class:`flyswatter.model.robot.SwatterRobot` through Pinocchio's
  ``ViserVisualizer``, ball, basket, ground, base sphere, paths;
* :mod:`flyswatter.viewer.sightings` -- a sensor-planned fly's true path, observations,
  estimates with their bound, and each planning call's aim, in the 3-D scene;
* :mod:`flyswatter.viewer.settings` -- what the panel asks for, and which modes it
  offers (no viser);
* :mod:`flyswatter.viewer.app` -- the live viewer's panel, gizmos and animation;
* :mod:`flyswatter.viewer.server` -- serving it (``flyswatter view``): bind, print the
  address, block until Ctrl-C;
* :mod:`flyswatter.viewer.replay` -- offline replays: one self-contained HTML
  file, or viser's own recording format.

Only this package imports viser; the core never does.
"""

from flyswatter.errors import require_extra

require_extra("viewer", "the viewer (view, swat --html, swat --viser)", "viser")
