"""Bounds of pair distances that hold whatever some joints do: the base pairs' pan-free
bounds with the upper arm's tighter shoulder rate, and the pairs kept apart along a joint's
axis at every configuration, checked against coal's exact distances."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.safety.pair_bounds import REVOLVED_MARGIN, constant_gaps, slab_reach
from flyswatter.safety.safety_filter import SafetyFilter
from reference.filter_check import revolved_distances


@pytest.fixture(scope="module")
def safety(robot) -> SafetyFilter:
    """A safety filter of the session's robot."""
    return SafetyFilter(ClearanceMonitor(robot))


def _upper_arm_pair(safety: SafetyFilter) -> int:
    """The row in the revolved bounds of the base's pair with the upper arm."""
    bodies, revolved = safety.self_collision, safety._revolved
    (row,) = np.flatnonzero(bodies.joints[revolved.others] == 2)
    return int(row)


def test_the_shoulder_rate_is_tighter_than_the_pairs_own(safety):
    """The upper arm's rate for the shoulder is its slab's reach, below the reach of the
    whole body, and the other base pairs keep their rates without the pan's column."""
    bodies, revolved = safety.self_collision, safety._revolved
    row = _upper_arm_pair(safety)
    own = bodies.pair_rates[revolved.pairs]
    assert 0.0 < revolved.rates[row, 1] < 0.5 * own[row, 1]
    np.testing.assert_array_equal(np.delete(revolved.rates, row, 0)[:, 1:],
                                  np.delete(own, row, 0)[:, 1:])  # fmt: skip
    assert not revolved.rates[:, 0].any()


def test_slab_reach_is_the_farthest_point_of_the_hull_in_the_slab(rng):
    """On random point clouds, the reach is the largest distance from the y axis over
    dense samples of the hull's points within the slab (along every segment between two
    vertices, and inside): no sample beyond it, and the farthest samples close to it."""
    import scipy.spatial

    for _ in range(50):
        points = rng.normal(size=(30, 3))
        hull = points[scipy.spatial.ConvexHull(points).vertices]
        along = hull[:, 1]
        width = float(rng.uniform(0.1, 1.0))
        reach = slab_reach(hull, along, width)
        a, b = np.triu_indices(len(hull), 1)  # points along every segment between vertices
        share = np.linspace(0.0, 1.0, 101)[:, None, None]
        along_segments = (hull[a] + share * (hull[b] - hull[a])).reshape(-1, 3)
        inner = rng.dirichlet(np.full(len(hull), 0.2), size=20_000) @ hull
        samples = np.concatenate([along_segments, inner])
        inside = np.abs(samples[:, 1]) <= width
        sampled = np.hypot(samples[inside, 0], samples[inside, 2])
        assert np.all(sampled <= reach + 1e-12) and sampled.max() > 0.99 * reach
        assert reach <= np.hypot(hull[:, 0], hull[:, 2]).max() + 1e-12
    assert slab_reach(np.array([[0.0, 2.0, 1.0]]), np.array([2.0]), 1.0) == 0.0


def test_the_shoulder_rate_bounds_the_upper_arms_distance_to_the_base(safety, rng):
    """10,000 random motions from random configurations: where the pan-free bound with the
    tighter rate proves the upper arm apart from the base (at least REVOLVED_MARGIN), coal's
    exact distance of the pair after the motion is no less than REVOLVED_MARGIN; and
    wherever it stands, the distance is no less than the bound or REVOLVED_MARGIN, whichever
    is smaller (coal's tolerance aside)."""
    bodies, revolved = safety.self_collision, safety._revolved
    row = _upper_arm_pair(safety)
    pair = int(revolved.pairs[row])
    only = np.zeros(len(revolved.pairs), dtype=bool)
    only[row] = True
    start = rng.uniform(-np.pi, np.pi, (10_000, 6))
    moved = rng.normal(scale=0.1, size=start.shape) * rng.uniform(0.0, 1.0, (len(start), 1))
    moved[:, 0] = rng.uniform(-np.pi, np.pi, len(start))  # any turn of the pan
    end = start + moved
    placed = bodies.placements_at(start)[1]
    after = bodies.pair_distances(bodies.placements_at(end)[1], np.full(len(end), pair))
    proven = 0
    for k in range(len(start)):
        around = revolved_distances(revolved, bodies, placed[k], only)[row]
        bound = around - revolved.rates[row] @ np.abs(moved[k])
        assert after[k] >= min(bound, REVOLVED_MARGIN) - 1e-6
        proven += bound >= REVOLVED_MARGIN
    assert proven > 1000


def test_the_constant_gaps_hold_at_every_configuration(safety, rng):
    """10,000 random configurations: every pair a constant gap proves apart is no nearer
    than that gap by coal's exact distance (to its tolerance), the wrist_1-wrist_3 pair
    among them, and the filter floors exactly those slacks above REVOLVED_MARGIN."""
    bodies = safety.self_collision
    gaps = constant_gaps(bodies)
    proven = np.flatnonzero(gaps > 0.0)
    names = {frozenset((bodies.names[a], bodies.names[b])) for a, b in bodies.pairs[proven]}
    assert frozenset(("wrist_1_link_0", "wrist_3_link_0")) in names
    qs = rng.uniform(-2 * np.pi, 2 * np.pi, (10_000, 6))
    placements = bodies.placements_at(qs)[1]
    nearest = np.inf
    for p in proven:
        exact = bodies.pair_distances(placements, np.full(len(qs), p))
        assert exact.min() >= gaps[p] - 1e-6
        nearest = min(nearest, float((exact - gaps[p]).min()))
    assert nearest < 0.02  # and a gap within 2 cm of the distance its pair comes to
    floors = safety.slack_floors
    pairs = floors[len(floors) - len(bodies.pairs) :]
    np.testing.assert_array_equal(pairs, np.where(gaps > REVOLVED_MARGIN, gaps, -np.inf))
    assert np.all(floors[: len(floors) - len(bodies.pairs)] == -np.inf)
