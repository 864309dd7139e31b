"""The candidate search's time bound in the compiled core (``minimum_time_bounds``)
against its NumPy form (tests/reference/time_bounds.py): random targets of every case
(direct, cruising, overshooting, backing up for a run-up, at rest, NaN), with and
without a jerk limit, in the search's shapes, bit for bit; and its errors."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10, PreciseConfig
from flyswatter.model.dynamics import _compiled_core
from flyswatter.trajectories.time_bounds import minimum_time_bound
from reference import time_bounds as reference

ROWS = 12_000  # random targets compared with the reference
LIMITS = PreciseConfig().limits
VELOCITY = np.asarray(UR10.speed) * LIMITS.speed_margin
ACCELERATION = np.asarray(LIMITS.max_acceleration)
JERK = np.asarray(LIMITS.max_jerk)


def _targets(rng, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A start (6,), and n targets and target speeds (n, 6): travels from nothing to 6 rad
    (short ones reached with speed to spare, long ones cruising), speeds up to beyond the
    limits of either sign, some joints exactly at rest or at the start, a few NaN."""
    start = rng.uniform(-3.0, 3.0, 6)
    travel = rng.uniform(-1.0, 1.0, (n, 6)) * 10.0 ** rng.uniform(-4.0, 0.8, (n, 1))
    speed = rng.uniform(-1.3, 1.3, (n, 6)) * VELOCITY
    travel[rng.uniform(size=(n, 6)) < 0.05] = 0.0
    speed[rng.uniform(size=(n, 6)) < 0.1] = 0.0
    target = start + travel
    for array in (target, speed):
        array[rng.uniform(size=(n, 6)) < 0.002] = np.nan
    return start, target, speed


@pytest.mark.parametrize("jerk", [JERK, None], ids=["jerk-limited", "no-jerk-limit"])
def test_bounds_are_the_references_to_the_bit(jerk):
    """12,000 random targets: the compiled bounds are the NumPy form's, bit for bit (NaN
    where it gives NaN), and every case of the bang-bang bound occurs among them."""
    rng = np.random.default_rng(3)
    start, target, speed = _targets(rng, ROWS)
    got = minimum_time_bound(start, target, speed, VELOCITY, ACCELERATION, jerk)
    expected = reference.minimum_time_bound(start, target, speed, VELOCITY, ACCELERATION, jerk)
    assert got.shape == (ROWS,)
    assert np.array_equal(got, expected, equal_nan=True)
    assert 0 < np.isnan(got).sum() < ROWS // 20
    v = speed * np.sign(target - start)
    d = np.abs(target - start)
    cases = {
        "overshoot": v < 0.0,
        "direct": (v >= 0.0) & (v * v <= 2.0 * ACCELERATION * d),
        "run-up": (v >= 0.0) & (v * v > 2.0 * ACCELERATION * d),
        "cruise": d > VELOCITY**2 / ACCELERATION,
    }
    assert all(mask.sum() > 1000 for mask in cases.values()), {k: m.sum() for k, m in cases.items()}


def test_bounds_broadcast_as_the_search_asks_for_them():
    """The search's shapes: the hit poses (K, 1, 6) against their hit velocities along the
    null direction (K, S, 6) give (K, S) bounds, and one target a number; both the
    reference's to the bit."""
    rng = np.random.default_rng(5)
    start, target, _ = _targets(rng, 40)
    speed = rng.uniform(-1.0, 1.0, (40, 11, 6)) * VELOCITY
    arguments = (start, target[:, None, :], speed, VELOCITY, ACCELERATION, JERK)
    got = minimum_time_bound(*arguments)
    assert got.shape == (40, 11)
    assert np.array_equal(got, reference.minimum_time_bound(*arguments), equal_nan=True)
    one = minimum_time_bound(start, target[0], speed[0, 0], VELOCITY, ACCELERATION, JERK)
    wanted = reference.minimum_time_bound(
        start, target[0], speed[0, 0], VELOCITY, ACCELERATION, JERK
    )
    assert np.ndim(one) == 0 and (one == wanted or (np.isnan(one) and np.isnan(wanted)))


def test_shapes_that_do_not_agree_are_refused():
    """A ValueError, never a crash: a start that is not one configuration, targets, speeds
    or limits of other joint counts, no joints at all."""
    core = _compiled_core()
    start, target = np.zeros(6), np.ones((3, 6))
    with pytest.raises(ValueError, match="one configuration"):
        minimum_time_bound(np.zeros((3, 6)), target, target, VELOCITY, ACCELERATION)
    with pytest.raises(ValueError):
        minimum_time_bound(start, np.ones((3, 5)), np.ones((3, 5)), VELOCITY, ACCELERATION)
    for arguments in (
        (start, np.ones((3, 5)), np.ones((3, 5)), VELOCITY, ACCELERATION, None),
        (start, target, np.ones((2, 6)), VELOCITY, ACCELERATION, None),
        (start, target, target, VELOCITY[:5], ACCELERATION, None),
        (start, target, target, VELOCITY, ACCELERATION, JERK[:4]),
        (np.zeros(0), np.ones((3, 0)), np.ones((3, 0)), np.zeros(0), np.zeros(0), None),
    ):
        with pytest.raises(ValueError, match="must agree"):
            core.minimum_time_bounds(*arguments)
