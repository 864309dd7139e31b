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

from typing import TYPE_CHECKING

import numpy as np

from flyswatter.config import MarginsConfig
from flyswatter.model.dynamics import doubles
from flyswatter.model.robot import NORMAL_AXIS, SwatterRobot
from flyswatter.safety.interval_proof import Motion, SampleRuns, Timeline

if TYPE_CHECKING:
    from flyswatter.planning.precise.motion_check import CheckFailure, MotionCheck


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
    normal = robot.tip_placement(q_hit).rotation[:, NORMAL_AXIS]
    speed = float(normal @ (robot.tip_jacobian(q_hit)[:3] @ qd_hit))
    if not speed * contact > margins.final_approach:  # NaN too: the whole approach
        return contact
    return min(contact, max(shortest, margins.final_approach / speed))


def waiting_ball_failure(
    check: MotionCheck,
    timeline: Timeline,
    runs: SampleRuns,
    tolerance: float,
    fly: np.ndarray,
    final: float,
) -> CheckFailure | None:
    """The waiting ball's clearances: None if they hold, else the first that fails.

    Until ``final`` (the final approach's start) every body keeps the waiting ball's
    margin beyond the execution tolerance ``tolerance`` [m] (where one does not, the
    same proof without the margin tells a near pass from a touch); from then on the
    plate may not touch the ball until ``early_touch_window`` before contact, nor the
    other bodies until contact.
    """
    from flyswatter.planning.precise.motion_check import CheckFailure, Proven

    cfg = check.config
    contact, waiting = timeline.contact, (doubles(fly),)
    near = tolerance + cfg.margins.waiting_ball
    before = runs.span(0, runs.upto(final))
    for columns, end, touch, close in (
        ([check.plate], contact - cfg.early_touch_window, "PLATE_EARLY", "PLATE_NEAR"),
        (check.others, contact, "ARM_EARLY", "ARM_NEAR"),
    ):
        if (
            check.prove(Proven.WAITING_BALL, timeline, before, near, columns, waiting)[0]
            is not None
        ):
            touched = check.prove(
                Proven.WAITING_BALL, timeline, before, tolerance, columns, waiting
            )
            return CheckFailure[close if touched[0] is None else touch]
        closing = runs.span(runs.since(final), runs.upto(end))
        if (
            check.prove(Proven.WAITING_BALL, timeline, closing, tolerance, columns, waiting)[0]
            is not None
        ):
            return CheckFailure[touch]
    return None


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
    return all(
        np.all(piece.speed_bound() <= speed * (1.0 + 1e-12))
        for piece in pieces
        if hasattr(piece, "speed_bound")
    )
