"""Shared by the tests of the motion checks: hand-made planned motions."""

from __future__ import annotations

import numpy as np

from flyswatter.interval_proof import Motion
from flyswatter.trajectory import KinematicLimits, time_optimal, time_optimal_stop


def rest_to_rest(
    limits: KinematicLimits, q_start: np.ndarray, q_hit: np.ndarray, q_end: np.ndarray
) -> Motion:
    """Rest-to-rest pieces: start -> hit (the approach), a zero-length brake, hit -> end."""
    zero = np.zeros(6)
    return Motion(
        time_optimal(q_start, zero, q_hit, zero, limits),
        time_optimal_stop(q_hit, zero, limits),
        time_optimal(q_hit, zero, q_end, zero, limits),
    )
