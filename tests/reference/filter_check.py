"""The safety filter's exact check as it was in Python.

The reference of the compiled ``FilterCheck`` (``cpp/filter_check.cpp``) that
:meth:`flyswatter.safety.safety_filter.SafetyFilter._after` measures with: the objects
placed by Pinocchio, their clearances by :meth:`ClearanceMonitor.object_clearances
<flyswatter.safety.clearance.ClearanceMonitor.object_clearances>`, the pairs' capsule
bounds and exact distances, and the base pairs' distances to the revolved base.
"""

from __future__ import annotations

import coal
import numpy as np

from flyswatter.safety.pair_bounds import RevolvedBase
from flyswatter.safety.safety_filter import CERTIFIED_SELF_DISTANCE, SafetyFilter
from flyswatter.safety.self_collision import SelfCollision


def measure(safety: SafetyFilter, q: np.ndarray) -> tuple[np.ndarray, ...]:
    """(ground (G,), base (2,), pairs (P,), revolved (R,), placements (K, 4, 4)) at q."""
    monitor, bodies = safety.monitor, safety.self_collision
    ground, base = monitor.object_clearances(q)  # places the objects at q
    placements = bodies.placements_from_geometry(monitor.robot.collision_data.oMg)
    pairs = bodies.capsule_distances(placements[None])[0]
    # the pairs whose capsules come close: their exact distances, in one call
    close = np.flatnonzero(pairs < CERTIFIED_SELF_DISTANCE)
    pairs[close] = bodies.pair_distances(
        np.broadcast_to(placements, (len(close), *placements.shape)), close
    )
    revolved = safety._revolved
    measured = pairs[revolved.pairs] < CERTIFIED_SELF_DISTANCE
    around = revolved_distances(revolved, bodies, placements, measured)
    return ground, base, pairs, around, placements


def revolved_distances(
    revolved: RevolvedBase, bodies: SelfCollision, placements: np.ndarray, measured: np.ndarray
) -> np.ndarray:
    """(R,) each base pair's distance to the revolved base [m], for the pairs in ``measured``.

    The others are -inf (no bound). ``placements``: (K, 4, 4) the bodies'. A fresh result
    for each distance (coal keeps a penetration's depth in a result it is handed again).
    """
    out = np.full(len(revolved.pairs), -np.inf)
    for j in np.flatnonzero(measured):
        other = revolved.others[j]
        M = placements[other]
        placed = coal.Transform3s(M[:3, :3], M[:3, 3])
        out[j] = coal.distance(
            revolved.cylinder, revolved.placement, bodies.shapes[other], placed,
            coal.DistanceRequest(), coal.DistanceResult(),
        )  # fmt: skip
    return out
