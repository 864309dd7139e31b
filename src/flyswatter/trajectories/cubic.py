"""The report's joint trajectory: per-joint cubic splines, timed by its rule."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CubicSpline:
    """Per-joint cubic q(t) = a0 + a1 t + a2 t^2 + a3 t^3 (the report's joint trajectory).

    Its boundary positions and velocities are given.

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

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, 6), at many times [s]: :meth:`at_time` for each."""
        states = [self.at_time(float(t)) for t in np.asarray(times, float)]
        if not states:
            empty = np.zeros((0, len(self.q_end)))
            return empty, empty.copy(), empty.copy()
        q, qd, qdd = (np.array(column) for column in zip(*states, strict=True))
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
