"""What the viewer shows, and when: pure functions of an episode (numpy only).

The live viewer and the offline replays draw the same things from the same
functions: the display frames of an episode (which record sample each frame
shows), the predicted ball path of a plan, the ball's trace up to a frame,
and the outcome as text.
"""

from __future__ import annotations

import math

import numpy as np

from flyswatter.config import WORLD
from flyswatter.model.ballistics import BallisticSolution, position_at
from flyswatter.model.geometry import Point
from flyswatter.simulation.record import EpisodeRecord
from flyswatter.simulation.result import EpisodeResult, Status
from flyswatter.trajectories.trajectory import Phase

DISPLAY_RATE = 30.0  # [Hz]: frames per second of the animation and the replays
PREDICTED_PATH_POINTS = 48  # dots along the predicted ball path
MAX_TRACE_POINTS = 240  # the ball trace is thinned to at most this many points
CM_PER_M = 100.0
FRAME_TIME_TOLERANCE = 1e-9  # [frames]: a duration this close to a whole frame count ends there


def frame_times(duration: float, speed: float = 1.0, rate: float = DISPLAY_RATE) -> np.ndarray:
    """Episode times shown by successive display frames [s].

    Frames are ``1 / rate`` seconds of wall time apart, so each advances the
    episode by ``speed / rate`` seconds; the last frame shows the end exactly.

    Args:
        duration: episode length [s], >= 0.
        speed: playback speed, episode seconds per wall second (> 0).
        rate: display frames per wall second [Hz].

    Returns:
        (F,) increasing times from 0 to ``duration`` [s], F >= 1.
    """
    if not (speed > 0.0 and rate > 0.0):
        raise ValueError(f"speed {speed} and rate {rate} must be positive")
    step = speed / rate
    before_end = max(1, math.ceil(duration / step - FRAME_TIME_TOLERANCE))
    times = np.arange(before_end) * step
    return np.append(times, duration) if duration > 0.0 else times


def sample_index(t: np.ndarray, time: float) -> int:
    """Index of the last record sample at or before ``time`` [s] (0 before the start)."""
    return max(0, int(np.searchsorted(t, time, side="right")) - 1)


def frame_indices(record: EpisodeRecord, speed: float = 1.0, rate: float = DISPLAY_RATE):
    """Record samples shown by successive display frames, with their times.

    The impact sample is never skipped: the frame that passes it shows it, so
    the ball visibly leaves the swatter at the contact point.

    Returns:
        (times [s], indices), two (F,) arrays.
    """
    times = frame_times(float(record.t[-1]), speed, rate)
    indices = np.array([sample_index(record.t, time) for time in times])
    if record.contact_index >= 0:
        passing = np.flatnonzero(indices >= record.contact_index)
        if passing.size and indices[passing[0]] != record.contact_index:
            indices[passing[0]] = record.contact_index
    return times, indices


def predicted_path(
    fly: Point,
    ballistic: BallisticSolution,
    gravity: float,
    points: int = PREDICTED_PATH_POINTS,
) -> np.ndarray:
    """The planned ball flight from the fly to the basket, as points [m, world].

    Args:
        fly: launch point, the fly [m].
        ballistic: the plan's launch velocity and flight time.
        gravity: z gravity [m/s^2].
        points: number of points, >= 2.

    Returns:
        (points, 3) positions at evenly spaced times over the flight.
    """
    elapsed = np.linspace(0.0, ballistic.flight_time, points)
    return position_at(np.asarray(fly, float), ballistic.launch_velocity, gravity, elapsed)


def ball_trace(record: EpisodeRecord, index: int, max_points: int = MAX_TRACE_POINTS) -> np.ndarray:
    """Where the ball has been, from the first impact to sample ``index`` [m, world].

    Returns:
        (K, 3) ball centres, thinned to at most ``max_points`` and always
        ending at sample ``index``; (0, 3) before the impact.
    """
    start = record.contact_index
    if start < 0 or index <= start:
        return np.zeros((0, 3))
    stride = max(1, math.ceil((index - start + 1) / max_points))
    picked = list(range(start, index + 1, stride))
    if picked[-1] != index:
        picked.append(index)
    return record.ball_pos[picked]


def trace_segments(points: np.ndarray) -> np.ndarray:
    """Consecutive points as line segments: (K, 3) -> (K - 1, 2, 3)."""
    return np.stack([points[:-1], points[1:]], axis=1)


def phase_name(record: EpisodeRecord, index: int) -> str:
    """The phase at sample ``index``: setup, hit, return or done."""
    return Phase(int(record.phase[index])).name.lower()


def progress_markdown(record: EpisodeRecord, index: int) -> str:
    """One line about the frame on screen: time, phase, ball height."""
    height_cm = CM_PER_M * float(record.ball_pos[index, 2])
    return (
        f"t = {record.t[index]:.2f} s of {record.t[-1]:.2f} s · phase "
        f"**{phase_name(record, index)}** · ball at z = {height_cm:.0f} cm"
    )


def _vector(values: Point) -> str:
    return "(" + ", ".join(f"{v:.2f}" for v in values) + ")"


def outcome_markdown(result: EpisodeResult) -> str:
    """The outcome of an episode for the panel: status, landing, error, basket, planning.

    The first line always reads ``Status: <status>``; the browser tests wait
    for it.
    """
    lines = [f"**Status: {result.status}** ({result.mode} mode, {result.physics} physics)", ""]
    if result.status == Status.UNREACHABLE:
        lines.append(f"- Why: {result.reason}")
        lines.append(f"- Planning time: {result.plan_time_ms:.1f} ms")
        return "\n".join(lines)
    allowed_cm = CM_PER_M * WORLD.basket_tolerance
    if result.landing is not None and result.error is not None:
        lines.append(f"- Landing: {_vector(result.landing)} m")
        lines.append(
            f"- Error: {CM_PER_M * result.error:.1f} cm (basket allows {allowed_cm:.0f} cm)"
        )
    else:
        lines.append("- Landing: none (the ball did not come down)")
    lines.append(f"- In basket: {'yes' if result.in_basket else 'no'}")
    lines.append(f"- Planning time: {result.plan_time_ms:.1f} ms")
    if result.hit and result.contact_time is not None:
        lines.append(f"- Contact at {result.contact_time:.3f} s, {result.impacts} impact(s)")
        if result.tracking_position_error is not None:
            lines.append(
                f"- At the touch the swatter was {1e3 * result.tracking_position_error:.2f} mm"
                f" and {1e3 * (result.tracking_velocity_error or 0.0):.1f} mm/s off its plan"
            )
    else:
        lines.append("- The swatter never touched the ball")
    lines.append(f"- Peak joint speed: {100 * result.peak_speed_ratio:.0f}% of the UR10 limit")
    if result.peak_torque_ratio is not None:
        lines.append(f"- Peak torque: {100 * result.peak_torque_ratio:.0f}% of the UR10 limit")
    if result.reason:
        lines.append(f"- Note: {result.reason}")
    return "\n".join(lines)


def outcome_caption(result: EpisodeResult) -> str:
    """The outcome in one line, for a label in the 3-D scene."""
    if result.status == Status.UNREACHABLE:
        return f"unreachable: {result.reason}"
    if result.error is None:
        return f"{result.status}: the ball did not land"
    verdict = "in the basket" if result.in_basket else "missed the basket"
    return f"{result.status}, {CM_PER_M * result.error:.1f} cm from the centre: {verdict}"


def problem_markdown(message: str) -> str:
    """Why the viewer cannot swat (invalid input, missing mode), for the panel."""
    return f"**Cannot swat:** {message}"
