"""Time-optimal, jerk-limited motions from Ruckig, behind the trajectory interface.

:func:`time_optimal` reaches a state, :func:`time_optimal_stop` comes to rest; both
return a :class:`RuckigTrajectory`. Ruckig runs in the compiled core, built from
Ruckig's own C++ sources (``_flyswatter_core.ruckig_reach`` and ``ruckig_stop``,
``cpp/ruckig_motion.cpp``): the motion stays there, as Ruckig's trajectory and as its
phases, which the proofs sample in closed form (``RuckigPhases``,
``cpp/trajectories.cpp``). The same calls through Ruckig's Python wheel are the
reference (``tests/reference/ruckig_motion.py``), which they equal bit for bit.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

from flyswatter.model.dynamics import _compiled_core, doubles


@dataclass(frozen=True)
class KinematicLimits:
    """Per-joint bounds for Ruckig [rad/s, rad/s^2, rad/s^3]."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    def core(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(velocity, acceleration, jerk) as the compiled core takes them."""
        return doubles(self.velocity), doubles(self.acceleration), doubles(self.jerk)


class TrajectoryError(RuntimeError):
    """Ruckig found no trajectory for the input.

    For example, a target state that must leave the velocity limits.
    """


class RuckigTrajectory:
    """A Ruckig offline trajectory behind the ``JointTrajectory`` interface.

    Built by :func:`time_optimal` (position interface: reach a state) or
    :func:`time_optimal_stop` (velocity interface: come to rest), around the compiled
    core's ``RuckigMotion``.
    """

    def __init__(self, motion: Any) -> None:
        self._motion = motion
        self._core: Any = None
        self._extrema: list[tuple[float, float]] | None = None
        # (6,) the |qdd| bound it was computed for where that is not the planning limits'
        # (a motion continued from a state under way), else None
        self.acceleration_limit: np.ndarray | None = None

    def peak_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """(6,) max |qd| and (6,) max |qdd| over the whole trajectory [rad/s, rad/s^2], exact.

        From the phases (the brake pre-trajectory's too): in a phase of constant jerk j,
        qdd is linear, so |qdd| is largest at an end, and qd is quadratic, largest at an
        end or where qdd = a + j tau vanishes inside. Ruckig keeps its limits from a state
        inside them that it can keep inside them; from one it cannot (an acceleration that
        carries a joint past its speed limit before the jerk can turn it) it brakes through
        them, which this measures.
        """
        return self._motion.peak_rates()

    @property
    def duration(self) -> float:
        """Length [s]."""
        return float(self._motion.duration)

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t, held at the end state after the duration (Ruckig's own)."""
        return self._motion.at_time(float(t))

    def position_extrema(
        self, start: float = 0.0, end: float | None = None
    ) -> list[tuple[float, float]]:
        """Per joint, the exact (min, max) position over [start, end] [rad] (default: all).

        Computed from the phases, not taken from Ruckig's ``Trajectory.position_extrema``,
        which is sometimes off (by 0.135 rad on one joint of one precise approach; a known
        issue of the open-source Ruckig). Each phase has constant jerk, so qd is quadratic
        in it: the extrema are at the span's ends, the phases' ends, or where qd = 0
        (evaluated by the compiled core; a span that holds no time is refused).
        """
        whole = start <= 0.0 and end is None
        if whole and self._extrema is not None:
            return list(self._extrema)
        last = self.duration if end is None else float(end)
        extrema = [
            (float(low), float(high))
            for low, high in self.compiled().position_extrema(float(start), last)
        ]
        if whole:  # a motion is checked again when its approach is re-timed
            self._extrema = extrema
        return extrema

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, dofs), at many times [s], clamped to [0, duration].

        Vectorised over the times: each joint's profile is seven phases of constant jerk
        (after an optional brake pre-trajectory of two), and the state is integrated from
        the start of the phase that holds t, as Ruckig's ``Trajectory.at_time`` does
        (``state_to_integrate_from``, one section); a test compares the two.
        """
        return self.compiled().sample(np.asarray(times, dtype=float, order="C"))

    def compiled(self) -> Any:
        """The compiled core's form of this trajectory's phases (``RuckigPhases``)."""
        if self._core is None:
            self._core = self._motion.phases
        return self._core


@contextmanager
def trajectory_errors() -> Iterator[None]:
    """Ruckig's failures in the compiled core (``RuckigFailure``) as :class:`TrajectoryError`."""
    try:
        yield
    except _compiled_core().RuckigFailure as exc:
        raise TrajectoryError(str(exc)) from None


def _calculate(compute, *args) -> RuckigTrajectory:
    with trajectory_errors():
        return RuckigTrajectory(compute(*args))


def time_optimal(
    q_start: np.ndarray,
    qd_start: np.ndarray,
    q_target: np.ndarray,
    qd_target: np.ndarray,
    limits: KinematicLimits,
    qdd_target: np.ndarray | None = None,
    minimum_duration: float | None = None,
    qdd_start: np.ndarray | None = None,
) -> RuckigTrajectory:
    """The time-optimal, jerk-limited motion from a state to a target.

    The state's acceleration is zero unless ``qdd_start`` is given (a motion under way);
    the target is a position, velocity and acceleration (zero unless given). The
    motion lasts at least ``minimum_duration`` [s] if given (Ruckig's own input).
    """
    zero = np.zeros(len(q_start))
    return _calculate(
        _compiled_core().ruckig_reach,
        doubles(q_start), doubles(qd_start), zero if qdd_start is None else doubles(qdd_start),
        doubles(q_target), doubles(qd_target), zero if qdd_target is None else doubles(qdd_target),
        *limits.core(), None if minimum_duration is None else float(minimum_duration),
    )  # fmt: skip


def time_optimal_stop(
    q_start: np.ndarray,
    qd_start: np.ndarray,
    limits: KinematicLimits,
    qdd_start: np.ndarray | None = None,
) -> RuckigTrajectory:
    """The time-optimal brake to rest from a moving state (Ruckig's velocity interface)."""
    zero = np.zeros(len(q_start))
    return _calculate(
        _compiled_core().ruckig_stop,
        doubles(q_start), doubles(qd_start), zero if qdd_start is None else doubles(qdd_start),
        *limits.core(),
    )  # fmt: skip
