"""The exact hull distances as they were in Python: one call to coal's Python API per pair.

The reference of the compiled :class:`HullDistances` behind
:meth:`SelfCollision.pair_distance <flyswatter.safety.self_collision.SelfCollision.pair_distance>`,
``ball_distance``, ``witness_direction``, ``nearest`` and ``episode_minimum``. It measures
with the Python side's own coal shapes (``SelfCollision.shapes``), from which the compiled
core copies its hulls.
"""

from __future__ import annotations

import coal
import numpy as np

from flyswatter.model import ur_kinematics
from flyswatter.safety import self_collision
from flyswatter.safety.self_collision import SelfCollision, SelfDistance


class Distances:
    """coal's Python distances between the objects of ``bodies``, one pair at a time."""

    def __init__(self, bodies: SelfCollision) -> None:
        self.bodies = bodies
        self._point = coal.Sphere(1e-9)
        self._request = coal.DistanceRequest()
        self._result = coal.DistanceResult()

    def pair_distance(self, placements: np.ndarray, pair: int) -> float:
        a, b = self.bodies.pairs[pair]
        return self._distance(a, placements[a], b, placements[b])

    def _distance(self, a: int, M_a: np.ndarray, b: int, M_b: np.ndarray) -> float:
        self._result.clear()
        shapes = self.bodies.shapes
        return float(
            coal.distance(
                shapes[a],
                coal.Transform3s(M_a[:3, :3], M_a[:3, 3]),
                shapes[b],
                coal.Transform3s(M_b[:3, :3], M_b[:3, 3]),
                self._request,
                self._result,
            )
        )

    def ball_distance(self, placement: np.ndarray, k: int, centre: np.ndarray) -> float:
        self._result.clear()
        return float(
            coal.distance(
                self.bodies.shapes[k],
                coal.Transform3s(placement[:3, :3], placement[:3, 3]),
                self._point,
                coal.Transform3s(np.eye(3), np.asarray(centre, float)),
                self._request,
                self._result,
            )
        )

    def witnesses(self) -> tuple[np.ndarray, np.ndarray]:
        """The nearest points of the last distance computed [m, world]."""
        result = self._result
        return np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2())

    def witness_direction(self, placements: np.ndarray, pair: int) -> tuple[float, np.ndarray]:
        a, b = self.bodies.pairs[pair]
        distance = self.pair_distance(placements, pair)
        first, second = self.witnesses()
        gap = first - second
        norm = float(np.linalg.norm(gap))
        if norm < 1e-9:  # no nearest points to go by: from the second origin to the first
            gap = placements[a, :3, 3] - placements[b, :3, 3]
            norm = max(float(np.linalg.norm(gap)), 1e-12)
        elif distance < 0.0:  # penetration: the nearest points are swapped
            gap = -gap
        return distance, placements[a, :3, :3].T @ (gap / norm)

    def nearest(
        self,
        q: np.ndarray | None = None,
        placements: np.ndarray | None = None,
        below: float = np.inf,
    ) -> SelfDistance | None:
        bodies = self.bodies
        if placements is None:
            links = ur_kinematics.link_placements(np.asarray(q, float)[None])
            placements = bodies.placements(links)[0]
        bounds = bodies.capsule_distances(placements[None])[0]
        best, best_pair = below, -1
        for p in np.argsort(bounds):
            if bounds[p] >= best:
                break
            d = self.pair_distance(placements, int(p))
            if d < best:
                best, best_pair = d, int(p)
        if best_pair < 0:
            return None
        self.pair_distance(placements, best_pair)  # its witnesses in the result
        a, b = bodies.pairs[best_pair]
        return SelfDistance(best, (bodies.names[a], bodies.names[b]), self.witnesses())

    def episode_minimum(self, qs: np.ndarray) -> float:
        bodies = self.bodies
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        if not len(qs):
            return float("inf")
        steps = (np.abs(np.diff(qs, axis=0)) @ bodies.pair_rates.T).max(axis=1)
        representatives, spreads, moved = [0], [0.0], 0.0
        for m, step in enumerate(steps.tolist(), start=1):
            moved += step
            if moved <= self_collision.EPISODE_SPREAD:
                spreads[-1] = moved
            else:
                representatives.append(m)
                spreads.append(0.0)
                moved = 0.0
        reps, index = np.unique(qs[representatives], axis=0, return_inverse=True)
        spread = np.zeros(len(reps))
        np.maximum.at(spread, index.reshape(-1), spreads)
        placements = bodies.placements(ur_kinematics.link_placements(reps))
        bounds = bodies.capsule_distances(placements) - spread[:, None]
        order = np.argsort(bounds, axis=None)
        best = np.inf
        for flat in order:
            n, p = np.unravel_index(flat, bounds.shape)
            if bounds[n, p] >= best:
                break
            best = min(best, self.pair_distance(placements[n], int(p)) - float(spread[n]))
        return float(best)
