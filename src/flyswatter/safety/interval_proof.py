"""Conservative advancement: a clearance proven over whole time intervals.

A clearance g(t) of a planned motion (:class:`Timeline`; the check's clearances are
listed by :meth:`MotionCheck.prove
<flyswatter.planning.precise.motion_check.MotionCheck.prove>`) is evaluated at samples
(:class:`Samples`), and between two samples
t0 < t1 it cannot fall below

    min(g0, g1, (g0 + g1 - r (t1 - t0)) / 2),

where r bounds how fast g can change there (as FCL and coal bound it for
continuous collision). An interval whose bound is below the required margin
is split at its middle and both halves are checked again, until every
interval is proven or a sample breaks the margin (the failure) or the
interval is shorter than 1e-6 s (unproven: also a failure).

The rate r comes from the joint speeds over the interval and the lengths of
the chain. With |qdd_i| <= A_i (Ruckig keeps its acceleration limits; a
re-timed approach has its own bound over its whole length), the
speed of joint i between the samples is at most
V_i = (|qd_i(t0)| + |qd_i(t1)|) / 2 + A_i (t1 - t0) / 2. A point of body k is
never farther than ``reach[k, i]`` from joint i's axis (the chain's lengths
from joint i to the body, plus the body's extent), so it moves at most at
sum_i reach[k, i] V_i; a moving obstacle (the flying ball) adds its own
speed, largest at an end of the interval. :mod:`flyswatter.planning.precise.motion_check`
says what is proven this way.

The refinement runs whole in the compiled core (``MotionProof``, one call per proof: the
midpoints sampled there too); this module holds what it is built from: the planned
:class:`Motion`, its :class:`Timeline` and the first :class:`Samples` (the motion check
takes its samples in the compiled core, ``MotionChecks``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flyswatter.model.dynamics import _compiled_core
from flyswatter.safety.self_collision import SelfCollision
from flyswatter.trajectories.ruckig_motion import RuckigTrajectory
from flyswatter.trajectories.trajectory import ChainedTrajectory, TrajectoryHead


@dataclass(frozen=True)
class Motion:
    """The three trajectories of a planned hit, each starting at its own t = 0."""

    # from the start to the hit state (contact at its end)

    # Ruckig's, or its path re-timed within the torques (a chain: [Ruckig's motion to
    # the pre-hit pose,] a PathTiming, Ruckig's tail), or an optimised run-up (a chain:
    # Ruckig's motion to its rest pose, an AccelerationSpline)
    approach: RuckigTrajectory | ChainedTrajectory
    brake: RuckigTrajectory  # the follow-through: from the hit state to rest
    back: RuckigTrajectory  # from there to the start


def acceleration_bound(trajectory, default: np.ndarray) -> np.ndarray:
    """(6,) a bound on a trajectory's |qdd| over its whole length [rad/s^2].

    A trajectory with its own ``acceleration_bound()`` (a re-timed path) gives it;
    a chain, the largest of its pieces'; a Ruckig trajectory keeps its limits,
    ``default``.
    """
    if hasattr(trajectory, "acceleration_bound"):
        return np.maximum(np.asarray(trajectory.acceleration_bound(), float), 0.0)
    limit = getattr(trajectory, "acceleration_limit", None)
    if isinstance(trajectory, RuckigTrajectory) and limit is not None:  # not the planning's
        return np.maximum(np.asarray(limit, float), np.asarray(default, float))
    if isinstance(trajectory, TrajectoryHead):  # a part of it: the whole one's bound
        return acceleration_bound(trajectory.trajectory, default)
    if isinstance(trajectory, ChainedTrajectory):
        return np.max([acceleration_bound(p, default) for p in trajectory.pieces], axis=0)
    return np.asarray(default, float)


class Timeline:
    """The planned motion in time from the start: approach, brake, return, then at rest.

    Ruckig's trajectories keep the planning limits on |qdd|; a re-timed
    approach brings its own bound (:func:`acceleration_bound`).
    """

    def __init__(self, motion: Motion) -> None:
        self.contact = motion.approach.duration  # [s]
        self.pieces = (
            (0.0, motion.approach),
            (self.contact, motion.brake),
            (self.contact + motion.brake.duration, motion.back),
        )
        self.end = self.contact + motion.brake.duration + motion.back.duration  # [s]
        self.q_end = motion.back.at_time(motion.back.duration)[0]
        self._motion = motion
        self._core: Any = None
        self._spans = (
            np.array([start for start, _ in self.pieces]),
            np.array([self.pieces[1][0], self.pieces[2][0], self.end]),
        )
        self._bounds: dict[bytes, np.ndarray] = {}
        self._proven: dict[bytes, Any] = {}

    def piece_bounds(self, limits: np.ndarray) -> np.ndarray:
        """(3, 6) each piece's bound on |qdd| [rad/s^2] (``limits`` for Ruckig's).

        Computed once per ``limits``: a proof asks for them at every refinement.
        """
        key = np.asarray(limits, float).tobytes()
        if key not in self._bounds:
            self._bounds[key] = np.array(
                [acceleration_bound(piece, limits) for _, piece in self.pieces]
            )
        return self._bounds[key]

    def acceleration(self, t0: np.ndarray, t1: np.ndarray, limits: np.ndarray) -> np.ndarray:
        """(N, 6) bounds on |qdd| over the intervals [t0, t1] [rad/s^2].

        The largest bound of the pieces each interval overlaps (``limits`` for
        Ruckig's), and never below zero; zero at rest after the end. One call into
        the compiled core (``interval_bounds``).
        """
        starts, ends = self._spans
        return _compiled_core().interval_bounds(
            np.asarray(t0, dtype=float, order="C"),
            np.asarray(t1, dtype=float, order="C"),
            starts,
            ends,
            np.asarray(self.piece_bounds(limits), dtype=float, order="C"),
        )

    def peak_acceleration(self, limits: np.ndarray) -> np.ndarray:
        """(6,) the largest bound on |qdd| of any piece [rad/s^2] (``limits`` for Ruckig's)."""
        return self.piece_bounds(limits).max(axis=0)

    def state(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd), each (N, 6), at times [s]; at rest at the start pose after the end.

        The contact instant belongs to the approach (the hit state). One call
        into the compiled core, which holds the three pieces (built on first use).
        """
        return self.compiled().state(np.asarray(times, dtype=float, order="C"))

    def compiled(self) -> Any:
        """The compiled core's ``Timeline`` of the three pieces (built on first use)."""
        if self._core is None:
            motion = self._motion
            self._core = _compiled_core().Timeline(
                motion.approach.compiled(),
                motion.brake.compiled(),
                motion.back.compiled(),
                np.ascontiguousarray(self.q_end, float),
            )
        return self._core

    def proven(self, limits: np.ndarray) -> Any:
        """The compiled core's ``ProofTimeline``, as the compiled proofs sample it.

        The timeline with its pieces' spans and bounds on |qdd| (``limits`` for Ruckig's).

        Built once per ``limits``: every proof of a check takes it.
        """
        key = np.asarray(limits, float).tobytes()
        if key not in self._proven:
            starts, ends = self._spans
            self._proven[key] = _compiled_core().ProofTimeline(
                self.compiled(),
                starts,
                ends,
                np.ascontiguousarray(self.piece_bounds(limits), float),
                float(self.end),
            )
        return self._proven[key]


@dataclass(frozen=True)
class Samples:
    """The motion at some times, with what every clearance is computed from.

    Attributes:
        t: (N,) [s]; qd: (N, 6) [rad/s];
        links: (N, 7, 4, 4) the link frames (``ur_dh.LINK_NAMES``) there, as the compiled
            core takes them;
        placements: (N, K, 4, 4) every collision object of :class:`SelfCollision`.
    """

    t: np.ndarray
    qd: np.ndarray
    links: np.ndarray
    placements: np.ndarray

    @classmethod
    def of(cls, timeline: Timeline, times: np.ndarray, bodies: SelfCollision) -> Samples:
        """The timeline sampled at ``times``."""
        q, qd = timeline.state(times)
        links, placements = bodies.placements_at(q)
        return cls(np.asarray(times, float), qd, links, placements)

    def where(self, mask: np.ndarray) -> Samples:
        """The samples where ``mask`` holds."""
        return Samples(self.t[mask], self.qd[mask], self.links[mask], self.placements[mask])
