"""The candidate search's time bound as it was in NumPy, before the compiled core.

The reference of :func:`flyswatter.trajectories.time_bounds.minimum_time_bound`
(``_flyswatter_core.minimum_time_bounds``): the same bounds, to the last bit.
"""

from __future__ import annotations

import numpy as np


def minimum_time_bound(
    q_start: np.ndarray,
    q_target: np.ndarray,
    qd_target: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    jerk: np.ndarray | None = None,
) -> np.ndarray:
    """The bound of :func:`flyswatter.trajectories.time_bounds.minimum_time_bound` (its
    docstring derives it), in NumPy, vectorised over leading axes."""
    d = np.asarray(q_target, float) - np.asarray(q_start, float)
    v = np.asarray(qd_target, float) * np.where(d < 0.0, -1.0, 1.0)
    d = np.abs(d)
    V = np.broadcast_to(velocity, d.shape)
    A = np.broadcast_to(acceleration, d.shape)
    w = v / A
    cruise_distance = d - (2.0 * V * V - v * v) / (2.0 * A)
    t1 = np.sqrt(d / A + 0.5 * w * w)
    forward = np.where(
        A * t1 <= V, 2.0 * t1 - w, (2.0 * V - v) / A + cruise_distance / V
    )  # v >= 0, direct
    overshoot = np.where(
        A * t1 <= V, 2.0 * t1 + np.abs(w), (2.0 * V + np.abs(v)) / A + cruise_distance / V
    )  # v < 0
    run_up = 2.0 * np.sqrt(np.maximum(0.5 * w * w - d / A, 0.0)) + w  # v >= 0, v^2 > 2 A d
    bound = np.where(v < 0.0, overshoot, np.where(v * v <= 2.0 * A * d, forward, run_up))
    if jerk is not None:
        J = np.broadcast_to(jerk, d.shape)
        speed = np.abs(v)
        gain = np.where(
            speed >= A * A / (2.0 * J), speed / A + A / (2.0 * J), np.sqrt(2.0 * speed / J)
        )
        bound = np.maximum(bound, gain)
    return bound.max(axis=-1)
