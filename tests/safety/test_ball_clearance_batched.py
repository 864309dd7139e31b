"""The waiting ball's capsule bounds (the capsule ends turned without einsum) and its
smallest clearance (its exact distances taken a batch at a time) against what they
replaced (tests/reference/ball_clearance.py): the same numbers to the bit, on random
arms and balls near and far, and on arbitrary matrices for the bounds."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.safety.ball_clearance import capsule_bounds, smallest_ball_clearance
from flyswatter.safety.self_collision import SelfCollision
from reference import ball_clearance as reference

ROWS = 10_000  # random (configuration, ball centre) rows over all the sets


@pytest.fixture(scope="module")
def bodies(robot) -> SelfCollision:
    return SelfCollision(robot)


def _sets(rng: np.random.Generator):
    """Random sets of 1 to 400 rows, ROWS in all: configurations in the joint limits, or
    a slow motion's (near-repeated rows); the ball anywhere around the arm, or at one place."""
    low, high = np.array(UR10.position_lower), np.array(UR10.position_upper)
    left = ROWS
    while left > 0:
        n = min(left, int(rng.integers(1, 400)))
        left -= n
        if rng.random() < 0.5:
            qs = rng.uniform(low, high, (n, 6))
        else:
            start = rng.uniform(low, high)
            qs = start + np.cumsum(rng.normal(0.0, 0.01, (n, 6)), axis=0)
        if rng.random() < 0.5:
            centres = rng.uniform([-1.4, -1.4, -0.2], [1.4, 1.4, 1.6], (n, 3))
        else:
            centres = np.tile(rng.uniform([-1.0, -1.0, 0.0], [1.0, 1.0, 1.4]), (n, 1))
        yield qs, centres


def test_the_batched_branch_and_bound_is_the_one_at_a_time_one(bodies):
    rng = np.random.default_rng(24)
    sets = 0
    for qs, centres in _sets(rng):
        assert smallest_ball_clearance(bodies, qs, centres) == reference.smallest_ball_clearance(
            bodies, qs, centres
        )
        sets += 1
    assert sets > 20


def test_given_placements_are_the_ones_it_computes(bodies, rng):
    qs = rng.uniform(UR10.position_lower, UR10.position_upper, (50, 6))
    centres = rng.uniform([-1.0, -1.0, 0.0], [1.0, 1.0, 1.4], (50, 3))
    _, placements = bodies.placements_at(qs)
    given = smallest_ball_clearance(bodies, qs, centres, placements)
    assert given == smallest_ball_clearance(bodies, qs, centres)


def test_the_capsule_bounds_are_einsums_to_the_bit(bodies):
    """On the bodies' placements at random configurations, and on arbitrary matrices (any
    entries, some of them NaN or infinite) in their place."""
    rng = np.random.default_rng(7)
    K = len(bodies.names)
    qs = rng.uniform(UR10.position_lower, UR10.position_upper, (ROWS, 6))
    centres = rng.uniform([-1.4, -1.4, -0.2], [1.4, 1.4, 1.6], (ROWS, 3))
    _, placements = bodies.placements_at(qs)
    assert np.array_equal(
        capsule_bounds(bodies, placements, centres),
        reference.capsule_bounds(bodies, placements, centres),
    )
    arbitrary = rng.normal(0.0, 3.0, (ROWS, K, 4, 4)) * 10.0 ** rng.integers(-8, 8, (ROWS, K, 1, 1))
    arbitrary.reshape(-1)[rng.integers(0, arbitrary.size, 200)] = np.nan
    arbitrary.reshape(-1)[rng.integers(0, arbitrary.size, 200)] = np.inf
    with np.errstate(invalid="ignore", over="ignore"):
        turned = capsule_bounds(bodies, arbitrary, centres)
        expected = reference.capsule_bounds(bodies, arbitrary, centres)
    assert np.isnan(turned).any()
    assert np.array_equal(turned, expected, equal_nan=True)
