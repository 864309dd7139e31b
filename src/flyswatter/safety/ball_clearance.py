"""How near the arm and swatter came to the waiting ball, measured over an episode.

An accepted precise plan keeps every body ``margins.waiting_ball`` from the
waiting ball until its final approach (proven by
:class:`~flyswatter.planning.precise.motion_check.MotionCheck`);
:func:`smallest_ball_clearance` measures what an episode kept, on its recorded
configurations and ball positions, independently of the proof: exact distances
to the collision meshes' convex hulls (coal), taken in increasing order of a
capsule bound until the next bound is above the smallest found (computed a batch
of candidates at a time, in the compiled core).
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.safety.self_collision import SelfCollision


def capsule_bounds(
    bodies: SelfCollision, placements: np.ndarray, centres: np.ndarray
) -> np.ndarray:
    """(N, K): each centre's distance to each object's bounding capsule [m] (<= the hull's).

    Args:
        bodies: the objects and their capsules (in each object's frame).
        placements: (N, K, 4, 4) every object's placement at each of N instants.
        centres: (N, 3) the points [m, world].
    """
    rotation, origin = placements[..., :3, :3], placements[..., :3, 3]
    ends = [_rotated(rotation, bodies.capsules[:, e]) + origin for e in (0, 1)]
    axis = ends[1] - ends[0]
    offset = centres[:, None, :] - ends[0]
    length = np.einsum("nki,nki->nk", axis, axis)
    along = np.einsum("nki,nki->nk", offset, axis) / np.where(length > 0.0, length, 1.0)
    nearest = ends[0] + np.clip(along, 0.0, 1.0)[..., None] * axis
    return np.linalg.norm(centres[:, None, :] - nearest, axis=-1) - bodies.capsule_radii


def _rotated(rotation: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N, K, 3): ``rotation[n, k] @ points[k]``, each object's point turned at each instant.

    The sum einsum("nkij,kj->nki") makes, to the bit, without its general loop over a
    broadcast operand: each row's three products added as its vector loop adds them,
    the first and the third, then the second.
    """
    x, y, z = (points[:, None, j] for j in range(3))
    return (rotation[..., 0] * x + rotation[..., 2] * z) + rotation[..., 1] * y


def smallest_ball_clearance(
    bodies: SelfCollision,
    qs: np.ndarray,
    centres: np.ndarray,
    placements: np.ndarray | None = None,
) -> float:
    """The smallest gap between a ball and any object over N configurations [m].

    The exact minimum over every (configuration, object) of the distance from the
    ball's centre to the object's hull less the ball's radius (negative: they
    overlap); infinite for no configurations.

    Args:
        bodies: the arm's and swatter's objects.
        qs: (N, 6) joint configurations [rad].
        centres: (N, 3) the ball's centre at each [m, world].
        placements: (N, K, 4, 4) every object's placement at each configuration, if
            already computed (as :meth:`SelfCollision.placements_at
            <flyswatter.safety.self_collision.SelfCollision.placements_at>` gives them).
    """
    qs = np.atleast_2d(np.asarray(qs, float))
    if not len(qs):
        return float("inf")
    centres = np.asarray(centres, float).reshape(len(qs), 3)
    if placements is None:
        placements = bodies.placements_at(qs)[1]
    bounds = capsule_bounds(bodies, placements, centres)
    order = np.argsort(bounds, axis=None)
    rows, objects = np.divmod(order, bounds.shape[1])
    ordered = bounds.ravel()[order].tolist()
    best, start, batch = np.inf, 0, _FIRST_BATCH
    while start < len(order):
        # the exact distances of the next candidates in one call; taken one by one as the
        # branch and bound takes them, those after its stop unused
        taken = slice(start, start + batch)
        distances = bodies.ball_distances(
            placements[rows[taken], objects[taken]], objects[taken], centres[rows[taken]]
        ).tolist()
        for bound, distance in zip(ordered[taken], distances, strict=True):
            if bound >= best:
                return float(best) - WORLD.ball_radius
            best = min(best, distance)
        start, batch = start + batch, 2 * batch
    return float(best) - WORLD.ball_radius


# the candidates whose exact distances the first call computes (doubled for each next one)
_FIRST_BATCH = 8
