"""SwatterRobot.peak_torque_ratio, which computes a period repeating the previous one to
the bit only once, against the inverse dynamics of every period: the same ratio to the
bit, on random command sequences (10,000 periods in all) held still for stretches, with
signed zeros and NaN."""

from __future__ import annotations

import numpy as np

from flyswatter.config import UR10
from flyswatter.model.robot import _command_accelerations

PERIODS = 10_000  # over all the sequences
DT = 0.002  # [s]


def _every_period(robot, q, qd, t) -> float:
    return robot.dynamics.peak(q[1:], qd[1:], _command_accelerations(qd, t)).ratio


def _sequences(rng: np.random.Generator):
    """Commands held for random runs of periods, then at rest (an arm held still)."""
    left = PERIODS
    while left > 0:
        n = min(left, int(rng.integers(2, 800)))
        left -= n
        runs = np.repeat(rng.uniform(-1.0, 1.0, (n, 6)), rng.integers(1, 40, n), axis=0)[:n]
        qd = runs * UR10.speed
        qd[int(rng.integers(0, n)) :] = 0.0  # at rest from some period on
        t = np.arange(n) * DT
        q = rng.uniform(UR10.position_lower, UR10.position_upper) + np.cumsum(qd * DT, axis=0)
        yield q, qd, t


def test_repeated_periods_are_not_computed_again_and_change_nothing(robot):
    rng = np.random.default_rng(240)
    sequences = 0
    for q, qd, t in _sequences(rng):
        assert robot.peak_torque_ratio(q, qd, t) == _every_period(robot, q, qd, t)
        sequences += 1
    assert sequences > 10


def test_signed_zeros_and_nan_are_taken_as_they_are(robot, rng):
    q = np.tile(rng.uniform(UR10.position_lower, UR10.position_upper), (12, 1))
    qd = np.zeros((12, 6))
    qd[5:8] = -0.0
    t = np.arange(12) * DT
    assert robot.peak_torque_ratio(q, qd, t) == _every_period(robot, q, qd, t)
    qd[9, 3] = np.nan
    found, expected = robot.peak_torque_ratio(q, qd, t), _every_period(robot, q, qd, t)
    assert np.isnan(found) and np.isnan(expected)
