"""Joint trajectories: the report's cubic splines and time rule, and the
phase sequence (setup, hit, return) that both controllers follow.

Every trajectory here answers ``at_time(t) -> (q, qd, qdd)`` over
``[0, duration]`` and holds its end state after that, as Ruckig's offline
``Trajectory.at_time`` does.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Protocol

import numpy as np


class Phase(IntEnum):
    """The episode phases of the record (SPEC.md, ``phase``)."""

    SETUP = 0
    HIT = 1
    RETURN = 2
    DONE = 3


class JointTrajectory(Protocol):
    """Anything that gives a joint state over time."""

    @property
    def duration(self) -> float:
        """Length [s]."""
        ...

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q [rad], qd [rad/s], qdd [rad/s^2]) at time t [s] from its start."""
        ...


@dataclass(frozen=True)
class CubicSpline:
    """Per-joint cubic q(t) = a0 + a1 t + a2 t^2 + a3 t^3 with given boundary
    positions and velocities (the report's joint trajectory).

    A zero duration is a hold at the end position.
    """

    q_start: np.ndarray
    qd_start: np.ndarray
    q_end: np.ndarray
    qd_end: np.ndarray
    duration: float

    def _coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        T = self.duration
        dq = self.q_end - self.q_start
        a2 = (3.0 * dq - (2.0 * self.qd_start + self.qd_end) * T) / T**2
        a3 = (-2.0 * dq + (self.qd_start + self.qd_end) * T) / T**3
        return self.q_start, self.qd_start, a2, a3

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t, clamped to [0, duration]."""
        if self.duration <= 0.0:
            return self.q_end.copy(), self.qd_end.copy(), np.zeros_like(self.q_end)
        if t >= self.duration:
            return self.q_end.copy(), self.qd_end.copy(), np.zeros_like(self.q_end)
        t = max(t, 0.0)
        a0, a1, a2, a3 = self._coefficients()
        q = a0 + a1 * t + a2 * t**2 + a3 * t**3
        qd = a1 + 2.0 * a2 * t + 3.0 * a3 * t**2
        qdd = 2.0 * a2 + 6.0 * a3 * t
        return q, qd, qdd


def seed_sequence_time(
    q_start: np.ndarray,
    q_end: np.ndarray,
    factor: float,
    max_joint_speed: float,
    max_time: float,
) -> float:
    """The report's time rule [s]: min(max_time, factor sqrt(max|dq|) / v_max).

    The report: "Sequence time = 3 * (max joint diff) ** 0.5 / max joint
    velocity", capped at 5 s, with every max joint velocity 2.5 (not enforced).
    """
    largest = float(np.max(np.abs(np.asarray(q_end) - np.asarray(q_start))))
    return min(max_time, factor * largest**0.5 / max_joint_speed)


@dataclass(frozen=True)
class Segment:
    """One phase of a motion: a joint trajectory labelled with its phase."""

    phase: Phase
    trajectory: JointTrajectory


@dataclass(frozen=True)
class MotionSequence:
    """Consecutive segments; ``at_time`` finds the one running at t."""

    segments: tuple[Segment, ...]

    @property
    def duration(self) -> float:
        """Total length [s]."""
        return float(sum(s.trajectory.duration for s in self.segments))

    def start_time(self, phase: Phase) -> float:
        """When the first segment of ``phase`` starts [s]."""
        t = 0.0
        for segment in self.segments:
            if segment.phase == phase:
                return t
            t += segment.trajectory.duration
        raise KeyError(phase)

    def at_time(self, t: float) -> tuple[Phase, np.ndarray, np.ndarray, np.ndarray]:
        """(phase, q, qd, qdd) at t; after the end, DONE and the last state."""
        start = 0.0
        for segment in self.segments:
            end = start + segment.trajectory.duration
            if t < end:
                return (segment.phase, *segment.trajectory.at_time(t - start))
            start = end
        q, _, _ = self.segments[-1].trajectory.at_time(np.inf)
        return Phase.DONE, q, np.zeros_like(q), np.zeros_like(q)
