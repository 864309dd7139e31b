"""A hit's approach, brake and return as ``HitMotions`` computed them in Python.

The reference of the compiled core's ``hit_approach``, ``ruckig_aligned`` and
``brake_and_return`` (``cpp/ruckig_motion.cpp``): the same Ruckig motions, each
computed by its own call from Python (:func:`aligned`, :func:`approach`,
:func:`brake_and_return`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from flyswatter.planning.precise.motions import (
    ALIGNMENT_TOLERANCE,
    ALIGNMENT_TRIES,
    HIT_ACCELERATION_SCALES,
)
from flyswatter.trajectories.ruckig_motion import (
    KinematicLimits,
    RuckigTrajectory,
    TrajectoryError,
    time_optimal,
    time_optimal_stop,
)


def aligned(
    make: Callable[[float | None], RuckigTrajectory], dt: float, offset: float = 0.0
) -> RuckigTrajectory:
    """``make(minimum_duration)``'s trajectory, its end moved to the middle of a period."""
    natural = make(None)
    end = offset + natural.duration
    first = math.ceil(end / dt - 0.5 - ALIGNMENT_TOLERANCE / dt)
    for k in range(ALIGNMENT_TRIES):
        target = (first + k + 0.5) * dt
        trajectory = natural if abs(target - end) <= ALIGNMENT_TOLERANCE else make(target - offset)
        if abs(offset + trajectory.duration - target) <= ALIGNMENT_TOLERANCE:
            return trajectory
    raise TrajectoryError("no approach ends in the middle of a control period")


def aligned_between(start, target, limits: KinematicLimits, dt: float, offset: float = 0.0,
                    least: float | None = None) -> RuckigTrajectory:  # fmt: skip
    """:func:`aligned` of Ruckig's motion between two (q, qd, qdd) states."""
    (q0, qd0, qdd0), (q1, qd1, qdd1) = start, target

    def make(duration: float | None) -> RuckigTrajectory:
        if least is not None:
            duration = least if duration is None else max(duration, least)
        return time_optimal(q0, qd0, q1, qd1, limits, qdd1, duration, qdd0)

    return aligned(make, dt, offset)


def approach(
    q_start: np.ndarray, q: np.ndarray, qd: np.ndarray, braking: np.ndarray,
    limits: KinematicLimits, dt: float,
) -> tuple[RuckigTrajectory, np.ndarray]:  # fmt: skip
    """The hit's aligned approach from rest, braking at the first scale Ruckig can end on."""
    zero = np.zeros_like(q_start)
    for scale in HIT_ACCELERATION_SCALES:
        try:
            qdd_hit = scale * braking

            def make(duration: float | None, qdd: np.ndarray = qdd_hit) -> RuckigTrajectory:
                return time_optimal(q_start, zero, q, qd, limits, qdd, duration)

            return aligned(make, dt), qdd_hit
        except TrajectoryError:
            continue
    trajectory = aligned(
        lambda duration: time_optimal(q_start, zero, q, qd, limits, None, duration), dt
    )
    return trajectory, zero


def brake_and_return(
    q: np.ndarray, qd: np.ndarray, qdd_hit: np.ndarray, q_start: np.ndarray,
    limits: KinematicLimits,
) -> tuple[RuckigTrajectory, RuckigTrajectory]:  # fmt: skip
    """The brake to rest after the hit, and the return from where it stops to the start."""
    brake = time_optimal_stop(q, qd, limits, qdd_hit)
    q_stop, _, _ = brake.at_time(brake.duration)
    back = time_optimal(q_stop, np.zeros_like(q_start), q_start, np.zeros_like(q_start), limits)
    return brake, back
