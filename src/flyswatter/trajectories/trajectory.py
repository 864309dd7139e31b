"""Joint trajectories: the interfaces, the phase sequence, and chains of trajectories.

The phase sequence (setup, hit, return) is the one both modes' plans follow.

Every trajectory of this package answers ``at_time(t) -> (q, qd, qdd)`` over
``[0, duration]`` and holds its end state after that, as Ruckig's offline
``Trajectory.at_time`` does.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Any, Protocol

import numpy as np

from flyswatter.model.dynamics import _compiled_core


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

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, dofs), at many times [s]."""
        ...


class BoundedTrajectory(JointTrajectory, Protocol):
    """A joint trajectory that knows the extrema of its positions (for the limit checks)."""

    def position_extrema(self) -> list[tuple[float, float]]:
        """Per joint, (min, max) bounds of the position over the whole trajectory [rad]."""
        ...


class CompiledTrajectory(BoundedTrajectory, Protocol):
    """A bounded trajectory with a form in the compiled core, which samples it."""

    def compiled(self) -> Any:
        """The ``_flyswatter_core.Trajectory`` that samples this trajectory."""
        ...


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

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(phase (N,), q, qd, qdd (N, 6)) at many times [s]: :meth:`at_time` for each."""
        times = np.asarray(times, float)
        q_end, _, _ = self.segments[-1].trajectory.at_time(np.inf)
        phase = np.full(len(times), int(Phase.DONE))
        q = np.tile(q_end, (len(times), 1))
        qd, qdd = np.zeros_like(q), np.zeros_like(q)
        start = 0.0
        left = np.ones(len(times), dtype=bool)
        for segment in self.segments:
            end = start + segment.trajectory.duration
            rows = np.flatnonzero(left & (times < end))
            if len(rows):
                q[rows], qd[rows], qdd[rows] = segment.trajectory.sample(times[rows] - start)
                phase[rows] = int(segment.phase)
                left[rows] = False
            start = end
        return phase, q, qd, qdd


class ChainedTrajectory:
    """Trajectories run one after the other, as one trajectory.

    Each piece starts where (and in the state that) the previous one ends;
    precise mode's approach through a pre-hit pose is two pieces, and a
    torque-limited approach is a chain too
    (:mod:`flyswatter.trajectories.path_timing`).
    """

    def __init__(self, pieces: tuple[CompiledTrajectory, ...]) -> None:
        self.pieces = pieces
        self._starts = np.concatenate([[0.0], np.cumsum([p.duration for p in pieces])])
        self._core: Any = None

    @property
    def duration(self) -> float:
        """Length [s]."""
        return float(self._starts[-1])

    def _piece(self, times: np.ndarray) -> np.ndarray:
        index = np.searchsorted(self._starts, times, side="right") - 1
        return np.clip(index, 0, len(self.pieces) - 1)

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t, held at the end state after the duration."""
        t = min(max(float(t), 0.0), self.duration)
        k = int(self._piece(np.array([t]))[0])
        return self.pieces[k].at_time(t - self._starts[k])

    def position_extrema(self) -> list[tuple[float, float]]:
        """Per joint, the exact (min, max) position over all pieces [rad]."""
        bounds = [piece.position_extrema() for piece in self.pieces]
        return [
            (min(b[i][0] for b in bounds), max(b[i][1] for b in bounds))
            for i in range(len(bounds[0]))
        ]

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, 6), at many times [s], clamped to [0, duration].

        Each time by the piece running then, in one call into the compiled core.
        """
        return self.compiled().sample(np.asarray(times, dtype=float, order="C"))

    def compiled(self) -> Any:
        """The compiled core's form of the chain, on its pieces' own."""
        if self._core is None:
            self._core = _compiled_core().Chain([piece.compiled() for piece in self.pieces])
        return self._core


class TrajectoryHead:
    """The start of a trajectory, until ``end`` [s], as a trajectory of its own.

    The part of a committed motion the arm runs before a plan made while it moves takes
    over (:func:`head_of`). Its extrema and bounds are the whole trajectory's: they hold
    for any part of it.
    """

    def __init__(self, trajectory: CompiledTrajectory, end: float) -> None:
        if not 0.0 <= end <= trajectory.duration:
            raise ValueError(f"a head ends inside its trajectory: {end} s of {trajectory.duration}")
        self.trajectory, self.end = trajectory, float(end)
        self._core: Any = None

    @property
    def duration(self) -> float:
        """Length [s]."""
        return self.end

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t, held at the head's end state after it."""
        return self.trajectory.at_time(min(max(float(t), 0.0), self.end))

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, 6), at many times [s], clamped to [0, end]."""
        return self.compiled().sample(np.asarray(times, dtype=float, order="C"))

    def compiled(self) -> Any:
        """The compiled core's form of the head, on the trajectory's own."""
        if self._core is None:
            self._core = _compiled_core().TrajectoryHead(self.trajectory.compiled(), self.end)
        return self._core

    def position_extrema(self) -> list[tuple[float, float]]:
        """Per joint, bounds on the position [rad]: the whole trajectory's exact extrema."""
        return self.trajectory.position_extrema()


def head_of(trajectory: Any, end: float) -> tuple[Any, ...]:
    """The pieces of ``trajectory`` until ``end`` [s], to chain a continuation after.

    A chain's pieces wholly before ``end`` as they are and the one running at ``end`` cut
    there (:class:`TrajectoryHead`); any other trajectory, cut. A piece the cut leaves no
    time is left out.
    """
    if not isinstance(trajectory, ChainedTrajectory):
        return (TrajectoryHead(trajectory, end),) if end > 0.0 else ()
    out: list[Any] = []
    for start, piece in zip(trajectory._starts, trajectory.pieces, strict=False):
        if start >= end:
            break
        if start + piece.duration <= end:
            out.append(piece)
        else:
            out.extend(head_of(piece, end - start))
    return tuple(out)
