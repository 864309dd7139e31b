"""The re-timing's path spline in the compiled core (``retiming.path_spline``) against scipy's
CubicSpline (the reference): the same coefficients to the last bit on random paths, the
same refusals."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.planning.precise.retiming import path_spline
from reference import retiming as reference

PATHS = 10_000  # random paths compared with the reference


def _random_path(rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knots on [0, 1] from 2 to 250, evenly spread or bunched (steps over many decades, so
    that the solver exchanges rows where one step is over twice the one before), random
    waypoints and end slope."""
    n = int(rng.integers(2, 251))
    steps = 10.0 ** rng.uniform(-6, 0, n - 1) if rng.uniform() < 0.7 else np.ones(n - 1)
    knots = np.concatenate([[0.0], np.cumsum(steps)])
    knots /= knots[-1]
    knots[-1] = 1.0
    waypoints = rng.uniform(-3.0, 3.0, (n, 6)) * (rng.uniform() < 0.9)
    end_slope = rng.uniform(-5.0, 5.0, 6) * 10.0 ** rng.uniform(-3, 3)
    return knots, waypoints, end_slope


def test_coefficients_are_cubic_splines_bit_for_bit():
    """10,000 random paths: breakpoints and coefficients equal scipy's, and so do the spline,
    its derivatives and their values between the knots."""
    rng = np.random.default_rng(3)
    for k in range(PATHS):
        knots, waypoints, end_slope = _random_path(rng)
        got = path_spline(knots, waypoints, end_slope)
        expected = reference.path_spline(knots, waypoints, end_slope)
        assert np.array_equal(got.x, expected.x)
        assert got.c.shape == expected.c.shape
        assert np.array_equal(got.c, expected.c)
        if k % 100 == 0:
            s = rng.uniform(-0.1, 1.1, 50)
            for order in range(3):
                assert np.array_equal(got(s, order), expected(s, order))


@pytest.mark.parametrize(
    ("knots", "waypoints", "end_slope"),
    [
        (np.array([0.0, 0.5, 0.5, 1.0]), np.zeros((4, 6)), np.zeros(6)),  # not increasing
        (np.array([0.0, np.nan, 1.0]), np.zeros((3, 6)), np.zeros(6)),
        (np.array([0.0, 0.5, 1.0]), np.full((3, 6), np.inf), np.zeros(6)),
        (np.array([0.0, 0.5, 1.0]), np.zeros((4, 6)), np.zeros(6)),  # one waypoint too many
        (np.array([0.0, 0.5, 1.0]), np.zeros((3, 6)), np.zeros(5)),  # a slope too few
        (np.array([0.0]), np.zeros((1, 6)), np.zeros(6)),  # one knot
    ],
)
def test_what_cubic_spline_refuses_is_refused(knots, waypoints, end_slope):
    """Knots that are not finite and increasing, values that are not finite, shapes that do
    not agree: a ValueError, as scipy's."""
    with pytest.raises(ValueError):
        reference.path_spline(knots, waypoints, end_slope)
    with pytest.raises(ValueError):
        path_spline(knots, waypoints, end_slope)
