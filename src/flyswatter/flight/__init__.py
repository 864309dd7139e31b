"""The moving fly: how it flies, what a sensor sees of it, what an estimator predicts.

Everything here is in the world frame of SPEC.md (metres, seconds, z up, the ground at
z = 0) and seeded: the same seed gives the same flight and the same observations. The
layer reads the model (gravity, the ball's radius, ballistics) and nothing above it; the
interception that will plan against a moving fly reads this layer.

* :mod:`~flyswatter.flight.base` -- the motion interface, the flight volume, the checks of inputs;
* :mod:`~flyswatter.flight.motions` -- ``hover``, ``constant`` and ``toss``, and the motion by name;
* :mod:`~flyswatter.flight.levy` -- a fly's flight: straight segments broken by saccades;
* :mod:`~flyswatter.flight.sensor` -- noisy, late, sometimes dropped position observations;
* :mod:`~flyswatter.flight.estimators` -- filterpy's Kalman and IMM filters and their predictions;
* :mod:`~flyswatter.flight.sightings` -- what a sensor-planned fly's planning saw and aimed at.
"""
