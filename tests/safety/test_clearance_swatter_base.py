"""The swatter's distances to the base sphere in scalars (ClearanceMonitor's, which every
exact check of the safety filter measures) against the NumPy form they replaced
(tests/reference/clearance.py): bit for bit on random arms, boxes and segments."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from flyswatter.model import geometry
from flyswatter.safety import clearance
from reference import clearance as reference

SAMPLES = 10_000


@pytest.fixture(scope="module")
def monitor(robot):
    return clearance.ClearanceMonitor(robot)


def test_the_arms_base_clearances_are_numpys_to_the_bit(monitor, rng):
    """Random arms, some folded onto the base (the plate inside the base sphere)."""
    for _ in range(SAMPLES):
        q = rng.uniform(-np.pi, np.pi, 6)
        placements = monitor.robot.geometry_placements(q)
        np.testing.assert_array_equal(
            monitor._swatter_base_clearances(placements),
            reference.swatter_base_clearances(monitor, placements),
        )


def test_the_origins_box_and_segment_distances_are_numpys_to_the_bit(rng):
    """Random placed boxes (the origin outside, on a face's plane, inside) and segments
    (long, short, of no length), and NaN, against NumPy's geometry functions."""
    origin = np.zeros(3)
    for _ in range(SAMPLES):
        M = pin.SE3.Random()
        scale = rng.choice([1e-3, 0.05, 1.0])
        centre = rng.normal(size=3) * scale
        half = rng.uniform(0.001, 0.1, 3)
        if rng.random() < 0.05:
            centre[rng.integers(3)] = np.nan
        expected = float(geometry.point_box_distance(origin, M.rotation, centre, half))
        got = clearance._origin_box_distance(M.rotation, centre, half)
        assert got == expected or (np.isnan(got) and np.isnan(expected))
        a = rng.normal(size=3) * scale
        b = a if rng.random() < 0.05 else a + rng.normal(size=3) * rng.choice([1e-7, 0.1])
        expected = float(geometry.point_segment_distance(origin, a, b))
        got = clearance._origin_segment_distance(a, b)
        assert got == expected or (np.isnan(got) and np.isnan(expected))
