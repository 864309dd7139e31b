"""The waiting ball's capsule bounds and branch and bound as they were.

The references of :func:`~flyswatter.safety.ball_clearance.capsule_bounds`, whose
capsule ends are now turned without einsum's general loop, and of
:func:`~flyswatter.safety.ball_clearance.smallest_ball_clearance`, which now asks the
compiled core for the exact distances of its candidates a batch at a time.
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.safety.self_collision import SelfCollision


def capsule_bounds(
    bodies: SelfCollision, placements: np.ndarray, centres: np.ndarray
) -> np.ndarray:
    """(N, K): each centre's distance to each object's bounding capsule [m], with einsum."""
    rotation, origin = placements[..., :3, :3], placements[..., :3, 3]
    ends = [np.einsum("nkij,kj->nki", rotation, bodies.capsules[:, e]) + origin for e in (0, 1)]
    axis = ends[1] - ends[0]
    offset = centres[:, None, :] - ends[0]
    length = np.einsum("nki,nki->nk", axis, axis)
    along = np.einsum("nki,nki->nk", offset, axis) / np.where(length > 0.0, length, 1.0)
    nearest = ends[0] + np.clip(along, 0.0, 1.0)[..., None] * axis
    return np.linalg.norm(centres[:, None, :] - nearest, axis=-1) - bodies.capsule_radii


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
