"""Lower bounds on the time of a joint motion under speed, acceleration and jerk limits.

The candidate search ranks and prunes hit states by them before any motion is
planned: no motion within the limits can be faster.
"""

from __future__ import annotations

import numpy as np

from flyswatter.model.dynamics import _compiled_core, doubles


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
    counted). The bound is the largest over joints (NaN if a joint's is).

    ``q_start`` is one configuration (dofs,); the targets and their speeds
    broadcast together over leading axes, the limits to (dofs,). One call into
    the compiled core (``minimum_time_bounds``), with the NumPy form's operations
    in its order (``tests/reference/time_bounds.py``).
    """
    start = np.asarray(q_start, float)
    if start.ndim != 1:
        raise ValueError("q_start must be one configuration (dofs,)")
    target, speed = np.broadcast_arrays(np.asarray(q_target, float), np.asarray(qd_target, float))
    shape = np.broadcast_shapes(target.shape, start.shape)
    dofs = shape[-1]

    def rows(x: np.ndarray) -> np.ndarray:
        return doubles(np.broadcast_to(x, shape).reshape(-1, dofs))

    def limit(x: np.ndarray) -> np.ndarray:
        return doubles(np.broadcast_to(np.asarray(x, float), (dofs,)))

    bounds = _compiled_core().minimum_time_bounds(
        doubles(start),
        rows(target),
        rows(speed),
        limit(velocity),
        limit(acceleration),
        None if jerk is None else limit(jerk),
    )
    out = np.asarray(bounds).reshape(shape[:-1])
    return out[()] if out.ndim == 0 else out  # one target: a number, as NumPy's max gives


def travel_time_bound(
    q_start: np.ndarray, q_target: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
) -> np.ndarray:
    """A lower bound on the time from rest at q_start to q_target, whatever the final velocity [s].

    Each joint accelerates flat out (sqrt(2 d / A), or d / V + V / 2A once at its
    speed limit), and the bound is the largest over joints; hence also a lower
    bound on :func:`minimum_time_bound` for any final velocity. Vectorised over
    leading axes.
    """
    d = np.abs(np.asarray(q_target, float) - np.asarray(q_start, float))
    V = np.broadcast_to(velocity, d.shape)
    A = np.broadcast_to(acceleration, d.shape)
    t = np.where(d <= V * V / (2.0 * A), np.sqrt(2.0 * d / A), d / V + V / (2.0 * A))
    return t.max(axis=-1)
