"""The waiting ball's branch and bound as it was: one exact distance per call.

The reference of :func:`~flyswatter.safety.ball_clearance.smallest_ball_clearance`,
which now asks the compiled core for the exact distances of its candidates a batch
at a time.
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.safety.ball_clearance import capsule_bounds
from flyswatter.safety.self_collision import SelfCollision


def smallest_ball_clearance(bodies: SelfCollision, qs: np.ndarray, centres: np.ndarray) -> float:
    """The smallest gap between a ball and any object over N configurations [m].

    Candidates (configuration, object) in increasing order of their capsule bound,
    each one's exact distance computed alone, until the next bound is no smaller than
    the smallest found.
    """
    qs = np.atleast_2d(np.asarray(qs, float))
    if not len(qs):
        return float("inf")
    centres = np.asarray(centres, float).reshape(len(qs), 3)
    _, placements = bodies.placements_at(qs)
    bounds = capsule_bounds(bodies, placements, centres)
    best = np.inf
    for flat in np.argsort(bounds, axis=None).tolist():
        n, k = divmod(flat, bounds.shape[1])
        if bounds[n, k] >= best:
            break
        best = min(best, bodies.ball_distance(placements[n, k], k, centres[n]))
    return float(best) - WORLD.ball_radius
