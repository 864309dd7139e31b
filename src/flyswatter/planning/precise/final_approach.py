"""The waiting ball's margin and the final approach; the joint limits over a whole motion.

A planned swat keeps every body ``margins.waiting_ball`` from the waiting ball
until its *final approach*: the last stretch before contact, in which the
plate closes in on the ball along its normal. It lasts as long as the plate,
at its hit speed along the normal, takes to cover ``margins.final_approach``;
within it only a touch is ruled out
(:class:`~flyswatter.planning.precise.motion_check.MotionCheck`), and the
episode measures the margin up to its start
(:attr:`~flyswatter.planning.precise.planner.PreciseDiagnostics.final_approach`).

The joint limits: the positions on a motion's exact extrema, the speeds of a
re-timed approach or a run-up on their exact bounds.
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import MarginsConfig
from flyswatter.model.robot import NORMAL_AXIS, SwatterRobot
from flyswatter.safety.interval_proof import Motion
from flyswatter.trajectories.trajectory import TrajectoryHead


def final_approach_time(
    robot: SwatterRobot,
    q_hit: np.ndarray,
    qd_hit: np.ndarray,
    margins: MarginsConfig,
    contact: float,
    shortest: float,
) -> float:
    """The final approach's length [s], between ``shortest`` and the whole approach.

    Args:
        robot: the model.
        q_hit: the joints at contact [rad].
        qd_hit: their speeds at contact [rad/s].
        margins: ``final_approach`` [m] is the plate's travel along its normal in it.
        contact: the contact time [s]: the approach's length.
        shortest: the least length [s] (the early-touch window).
    """
    return final_approach_length(
        plate_normal_speed(robot, q_hit, qd_hit), margins, contact, shortest
    )


def plate_normal_speed(robot: SwatterRobot, q_hit: np.ndarray, qd_hit: np.ndarray) -> float:
    """The plate's speed along its normal at the hit state [m/s]: the hit's alone."""
    normal = robot.tip_placement(q_hit).rotation[:, NORMAL_AXIS]
    return float(normal @ (robot.tip_jacobian(q_hit)[:3] @ qd_hit))


def final_approach_length(
    speed: float, margins: MarginsConfig, contact: float, shortest: float, widening: float = 0.0
) -> float:
    """:func:`final_approach_time` from the plate's speed along its normal [m/s].

    ``widening`` [m]: how much the waiting ball's margin is widened before the final
    approach (a path predicted from a sensor's); the plate's travel in it grows by as
    much, so that it starts as far from the ball as the widened margin asks.
    """
    travel = margins.final_approach + widening
    if not speed * contact > travel:  # NaN too: the whole approach
        return contact
    return min(contact, max(shortest, travel / speed))


def within_position_limits(motion: Motion, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Every joint inside its limits over the whole motion (the exact extrema)."""
    for segment in (motion.approach, motion.brake, motion.back):
        for i, (low, high) in enumerate(segment.position_extrema()):
            if not (low >= lower[i] - 1e-9 and high <= upper[i] + 1e-9):  # NaN too
                return False
    return True


def within_speed_limits(motion: Motion, speed: np.ndarray) -> bool:
    """A re-timed approach's or a run-up's exact speed bound within the planning limits."""
    pieces = getattr(motion.approach, "pieces", (motion.approach,))
    # a committed motion's head: the bound of the trajectory it is cut from
    pieces = [piece.trajectory if isinstance(piece, TrajectoryHead) else piece for piece in pieces]
    return all(
        np.all(piece.speed_bound() <= speed * (1.0 + 1e-12))
        for piece in pieces
        if hasattr(piece, "speed_bound")
    )
