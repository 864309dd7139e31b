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
    """A lower bound [s] on the time of any motion from rest to (q_target, qd_target).

    The motion starts at rest (zero acceleration) at q_start and may end with
    any acceleration; the bound holds under the speed, acceleration and
    (optionally) jerk limits.

    Per joint, the exact minimum time of a double integrator (jerk limits
    only make it longer), which is bang-bang: with the travel d >= 0 (signs
    flipped otherwise), final speed v and w = v / A,

    * v >= 0, v^2 <= 2 A d (accelerate, brake to v): T = 2 t1 - w,
      t1 = sqrt(d / A + w^2 / 2), or with a cruise at V if A t1 > V;
    * v < 0 (overshoot, come back): T = 2 t1 + |w|, same t1, or with a cruise;
    * v >= 0, v^2 > 2 A d (back up for a run-up): T = 2 t1 + w,
      t1 = sqrt(w^2 / 2 - d / A) (no cruise: a lower bound);

    (the double integrator's acceleration may jump, so its final value does
    not matter) and, with a jerk limit J, at least the time to gain |v| with
    the acceleration ramping up from zero: |v| / A + A / 2J, or sqrt(2 |v| / J)
    if A is never reached (the final acceleration is free, so no ramp down is
    counted). The bound is the largest over joints. Vectorised over leading axes.
    """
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
