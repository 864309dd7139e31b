"""The safety net: clearances, self-distance, interval proofs, the safety filter, the promise.

* :mod:`~flyswatter.safety.clearance` -- the arm's clearance from the ground and the base
  at one configuration, and the points that set it;
* :mod:`~flyswatter.safety.clearance_geometry` -- the collision geometry the clearances
  are measured on, and its batch queries;
* :mod:`~flyswatter.safety.excluded_pairs` -- the pairs the self-collision check leaves
  out, and why;
* :mod:`~flyswatter.safety.interval_proof` -- a clearance proven over whole time intervals;
* :mod:`~flyswatter.safety.pair_bounds` -- how far a joint motion moves the bodies;
  bounds of pair distances that hold whatever some joints do (the safety filter's);
* :mod:`~flyswatter.safety.ball_clearance` -- how near an episode's arm came to the
  waiting ball;
* :mod:`~flyswatter.safety.promise` -- did an episode keep its plan's promise;
* :mod:`~flyswatter.safety.safety_filter` -- the filter that keeps every command clear;
* :mod:`~flyswatter.safety.self_collision` -- distances between the arm's non-adjacent bodies;
* :mod:`~flyswatter.safety.separation` -- the plate clear of the flying ball just after
  contact, proven to second order.
"""
