"""The self-collision broad phase as it was in numpy: the bodies' placements, their
capsules' distances and the separating-direction bounds of their hulls.

The reference of :meth:`~flyswatter.safety.self_collision.SelfCollision.placements`,
:meth:`~flyswatter.safety.self_collision.SelfCollision.capsule_distances` and
:meth:`~flyswatter.safety.self_collision.SelfCollision.separating_bounds`, which
the compiled core (``SelfBodies``) now computes; each takes the
:class:`~flyswatter.safety.self_collision.SelfCollision` whose numbers it uses.
"""

from __future__ import annotations

import numpy as np

_EPSILON = 1e-12  # [m^2]: a segment shorter than this is a point


def segment_segment_distance(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
) -> np.ndarray:
    """Distance between segments p1-q1 and p2-q2 [m]; all (..., 3), broadcast.

    The clamped closest-point computation of Ericson, *Real-Time Collision
    Detection*, 5.1.9, with both degenerate cases (a segment that is a point).
    """
    p1, q1, p2, q2 = np.broadcast_arrays(p1, q1, p2, q2)
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    f = np.einsum("...i,...i->...", d2, r)
    c = np.einsum("...i,...i->...", d1, r)
    b = np.einsum("...i,...i->...", d1, d2)
    denom = a * e - b * b
    safe_a = np.maximum(a, _EPSILON)
    safe_e = np.maximum(e, _EPSILON)
    # s on the first segment for the lines' closest points (any value if parallel)
    s = np.where(denom > _EPSILON * np.maximum(a * e, _EPSILON), (b * f - c * e), 0.0)
    s = np.clip(s / np.maximum(denom, _EPSILON), 0.0, 1.0)
    t = (b * s + f) / safe_e
    # t outside [0, 1]: clamp it and recompute s for the clamped t
    t_clamped = np.clip(t, 0.0, 1.0)
    s = np.where(t != t_clamped, np.clip((b * t_clamped - c) / safe_a, 0.0, 1.0), s)
    t = t_clamped
    # degenerate segments
    point1, point2 = a <= _EPSILON, e <= _EPSILON
    s = np.where(point1, 0.0, s)
    t = np.where(point1, np.clip(f / safe_e, 0.0, 1.0), t)
    t = np.where(point2, 0.0, t)
    s = np.where(point2 & ~point1, np.clip(-c / safe_a, 0.0, 1.0), s)
    closest1 = p1 + s[..., None] * d1
    closest2 = p2 + t[..., None] * d2
    return np.linalg.norm(closest1 - closest2, axis=-1)


def placements(bodies, links: dict[str, np.ndarray]) -> np.ndarray:
    """(N, K, 4, 4) world placements of every object, from closed-form link placements."""
    n = len(links["tool0"])
    frames = np.stack(
        [
            links[name] if name != "base_link" else np.broadcast_to(np.eye(4), (n, 4, 4))
            for name in bodies.link_frames
        ],
        axis=1,
    )
    return frames @ bodies.M_link_object


def capsule_distances(bodies, placements: np.ndarray) -> np.ndarray:
    """(N, P) lower bounds on each pair's distance: capsule to capsule [m]."""
    R, t = placements[..., :3, :3], placements[..., :3, 3]
    ends = np.einsum("nkij,kej->nkei", R, bodies.capsules) + t[:, :, None, :]  # (N, K, 2, 3)
    a, b = bodies.pairs[:, 0], bodies.pairs[:, 1]
    d = segment_segment_distance(ends[:, a, 0], ends[:, a, 1], ends[:, b, 0], ends[:, b, 1])
    return d - bodies.capsule_radii[a] - bodies.capsule_radii[b]


def separating_bounds(
    bodies, placements: np.ndarray, pairs: np.ndarray, directions: np.ndarray
) -> np.ndarray:
    """(N, len(pairs)) lower bounds on pair distances from separating directions [m].

    For any unit direction u, no point of body a is nearer to body b than
    min_{x in a} u.x - max_{y in b} u.y (the bodies' extents along u, from
    their hulls' vertices). ``directions`` (N, len(pairs), 3) are in the frame of
    each pair's first body.
    """
    out = np.empty((len(placements), len(pairs)))
    for j, p in enumerate(pairs):
        a, b = bodies.pairs[p]
        R_a = placements[:, a, :3, :3]
        u = np.einsum("nij,nj->ni", R_a, directions[:, j])  # world
        low_a = np.einsum("ni,ni->n", u, placements[:, a, :3, 3]) + (
            np.einsum("nji,nj->ni", R_a, u) @ bodies.vertices[a].T
        ).min(axis=1)
        R_b = placements[:, b, :3, :3]
        high_b = np.einsum("ni,ni->n", u, placements[:, b, :3, 3]) + (
            np.einsum("nji,nj->ni", R_b, u) @ bodies.vertices[b].T
        ).max(axis=1)
        out[:, j] = low_a - high_b
    return out


def episode_minimum(bodies, qs: np.ndarray) -> float:
    """``SelfCollision.episode_minimum`` as it was: the branch and bound on capsule bounds
    alone (``HullDistances.nearest``), every candidate below the nearest found measured."""
    from flyswatter.model import ur_kinematics
    from flyswatter.model.dynamics import doubles, indices

    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    if not len(qs):
        return float("inf")
    representatives, spreads = _representatives(bodies, qs)
    reps, index = np.unique(qs[representatives], axis=0, return_inverse=True)
    spread = np.zeros(len(reps))
    np.maximum.at(spread, index.reshape(-1), spreads)
    placements = doubles(bodies.placements(ur_kinematics.link_placements(reps)))
    bounds = bodies.capsule_distances(placements) - spread[:, None]
    order = indices(np.argsort(bounds, axis=None))
    _, hulls = bodies.compiled
    best, _, _ = hulls.nearest(placements, doubles(bounds), order, spread, np.inf)
    return float(best)


def episode_minimum_fully_sorted(bodies, qs: np.ndarray) -> float:
    """``SelfCollision.episode_minimum`` as it was before it sorted only the candidates its
    search can reach: the separating directions' branch and bound
    (``HullDistances.nearest_distance``) on every candidate of the representatives, sorted."""
    from flyswatter.model.dynamics import doubles, indices
    from flyswatter.safety.self_collision import SEPARATION_ROUNDING

    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    if not len(qs):
        return float("inf")
    representatives, spreads = _representatives(bodies, qs)
    spread = np.array(spreads)
    placements = doubles(bodies.placements_at(qs[representatives])[1])
    bounds = bodies.capsule_distances(placements) - spread[:, None]
    order = indices(np.argsort(bounds, axis=None))
    broad_phase, hulls = bodies.compiled
    return float(
        hulls.nearest_distance(
            broad_phase, placements, doubles(bounds), order, spread, SEPARATION_ROUNDING
        )
    )


def _representatives(bodies, qs: np.ndarray) -> tuple[list[int], list[float]]:
    """The episode's representative configurations and how far the pairs move from each
    before the next (``EPISODE_SPREAD`` at the most), as ``episode_minimum`` groups them."""
    from flyswatter.safety.self_collision import EPISODE_SPREAD

    steps = (np.abs(np.diff(qs, axis=0)) @ bodies.pair_rates.T).max(axis=1)
    representatives, spreads, moved = [0], [0.0], 0.0
    for m, step in enumerate(steps.tolist(), start=1):
        moved += step
        if moved <= EPISODE_SPREAD:
            spreads[-1] = moved
        else:
            representatives.append(m)
            spreads.append(0.0)
            moved = 0.0
    return representatives, spreads
