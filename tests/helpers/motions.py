"""Shared by the tests of the motion checks: hand-made planned motions."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.optimize

from flyswatter.model import ur_kinematics
from flyswatter.model.geometry import T_TOOL0_TIP, plate_ball_distance
from flyswatter.planning.precise.verdicts import Proven
from flyswatter.safety.interval_proof import Motion, Samples, Timeline
from flyswatter.trajectories.ruckig_motion import KinematicLimits, time_optimal, time_optimal_stop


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


def assert_proof_brackets_the_plate_distance(checker, timeline: Timeline, k: int) -> None:
    """The proof that the plate stays farther than m from a fixed point (6 cm off the
    face at fine sample k, every 0.1 ms) fails just above the true minimum distance (it
    cannot miss) and passes 1 mm below it."""
    fine = np.arange(0.0, timeline.end, 1e-4)
    tips = ur_kinematics.forward_kinematics(timeline.state(fine)[0]) @ T_TOOL0_TIP
    fly = tips[k, :3, 3] + 0.06 * tips[k, :3, 0]
    true_min = float(plate_ball_distance(fly, tips[:, :3, :3], tips[:, :3, 3]).min())
    samples = Samples.of(timeline, np.linspace(0.0, timeline.end, 40), checker.bodies)

    def prove(margin):
        plate = [checker.plate]
        return checker.prove(Proven.WAITING_BALL, timeline, samples, margin, plate, (fly,))[0]

    assert prove(true_min + 1e-4) is not None
    assert prove(true_min - 1e-3) is None


def on_segment(
    q_from: np.ndarray, q_to: np.ndarray, value: Callable[[np.ndarray], float], target: float
) -> np.ndarray:
    """The configuration on the joint-space segment q_from -> q_to where ``value`` is ``target``.

    ``value - target`` must change sign between the ends (found by Brent's method, to 1e-12
    of the segment).
    """
    q_from, q_to = np.asarray(q_from, float), np.asarray(q_to, float)

    def at(s: float) -> np.ndarray:
        return q_from + s * (q_to - q_from)

    s = scipy.optimize.brentq(lambda s: value(at(s)) - target, 0.0, 1.0, xtol=1e-12)
    return at(s)
