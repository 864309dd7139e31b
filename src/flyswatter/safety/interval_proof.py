"""Conservative advancement: a clearance proven over whole time intervals.

A clearance g(t) (:class:`Clearance`) of a planned motion (:class:`Timeline`)
is evaluated at samples (:class:`Samples`), and between two samples
t0 < t1 it cannot fall below

    min(g0, g1, (g0 + g1 - r (t1 - t0)) / 2),

where r bounds how fast g can change there (as FCL and coal bound it for
continuous collision). An interval whose bound is below the required margin
is split at its middle and both halves are checked again, until every
interval is proven or a sample breaks the margin (the failure) or the
interval is shorter than ``MIN_INTERVAL`` (unproven: also a failure).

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
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from flyswatter.model.dynamics import _compiled_core
from flyswatter.safety.self_collision import SelfCollision
from flyswatter.trajectories.ruckig_motion import RuckigTrajectory
from flyswatter.trajectories.trajectory import ChainedTrajectory

MIN_INTERVAL = 1e-6  # [s]: an interval this short that is still not proven fails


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
        if self._core is None:
            motion = self._motion
            self._core = _compiled_core().Timeline(
                motion.approach.compiled(),
                motion.brake.compiled(),
                motion.back.compiled(),
                np.ascontiguousarray(self.q_end, float),
            )
        return self._core.state(np.asarray(times, dtype=float, order="C"))


@dataclass(frozen=True)
class Samples:
    """The motion at some times, with what every clearance is computed from.

    Attributes:
        t: (N,) [s]; qd: (N, 6) [rad/s];
        links: ``ur_kinematics.link_placements`` there;
        placements: (N, K, 4, 4) every collision object of :class:`SelfCollision`.
    """

    t: np.ndarray
    qd: np.ndarray
    links: dict[str, np.ndarray]
    placements: np.ndarray

    @classmethod
    def of(cls, timeline: Timeline, times: np.ndarray, bodies: SelfCollision) -> Samples:
        """The timeline sampled at ``times``."""
        q, qd = timeline.state(times)
        links, placements = bodies.placements_at(q)
        return cls(np.asarray(times, float), qd, links, placements)

    def where(self, mask: np.ndarray) -> Samples:
        """The samples where ``mask`` holds."""
        return Samples(
            self.t[mask],
            self.qd[mask],
            {name: T[mask] for name, T in self.links.items()},
            self.placements[mask],
        )


@dataclass(frozen=True)
class Clearance:
    """One family of clearances proven over a time span.

    Attributes:
        margin: the smallest clearance allowed [m].
        rates: (C, 6) the clearance's speed per joint speed [m/rad], per column.
        gaps: the clearances at some :class:`Samples`, (N, C) [m]; lower bounds
            are allowed (a proof on them holds for the real ones).
        ball_speed: ``ball_speed(t0, t1)`` bounds the flying ball's speed on
            intervals [m/s], or None when the obstacle does not move.
        exact: if ``gaps`` gives loose bounds, ``exact(times, placements, columns)``
            the exact clearances (m,) of column ``columns[i]`` at the sample of time
            ``times[i]`` and placements ``placements[i]`` ((m, K, 4, 4)), for where the
            bounds cannot prove an interval: every value one sharpening needs, in one
            call.
        loose: (C,) which columns of ``gaps`` are such bounds (default: all, if
            ``exact`` is given).
    """

    margin: float
    rates: np.ndarray
    gaps: Callable[[Samples], np.ndarray]
    ball_speed: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    exact: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None
    loose: np.ndarray | None = None

    def loose_columns(self, columns: list[int]) -> np.ndarray:
        """(len(columns),) whether each is a bound that ``exact`` can sharpen."""
        if self.exact is None:
            return np.zeros(len(columns), dtype=bool)
        if self.loose is None:
            return np.ones(len(columns), dtype=bool)
        return self.loose[columns]


class IntervalProof:
    """Proves clearances of motions of one model over whole time spans.

    Args:
        bodies: the collision objects whose placements the samples hold.
        acceleration: (6,) bounds on |qdd| [rad/s^2] of every motion proven.
    """

    def __init__(self, bodies: SelfCollision, acceleration: np.ndarray) -> None:
        self.bodies, self.acceleration = bodies, acceleration

    def prove(
        self,
        timeline: Timeline,
        clearance: Clearance,
        samples: Samples,
        gaps: np.ndarray | None = None,
        columns: list[int] | None = None,
    ) -> float | None:
        """None if ``clearance`` holds over the samples' span, else a time [s] where it fails.

        It fails at a sample below the margin, or at an interval it cannot prove.

        Args:
            timeline: the motion, to sample where an interval is split.
            clearance: what to prove.
            samples: the first samples, in time order.
            gaps: ``clearance.gaps(samples)``, if already computed.
            columns: the clearance's columns to prove (default: all).
        """
        if len(samples.t) == 0:
            return None
        columns = list(range(clearance.rates.shape[0])) if columns is None else columns
        rates = clearance.rates[columns]
        margin = clearance.margin
        g = (clearance.gaps(samples) if gaps is None else gaps)[:, columns]
        loose = clearance.loose_columns(columns)
        exact = np.broadcast_to(~loose, g.shape).copy()
        t, v, p = samples.t, np.abs(samples.qd), samples.placements
        # intervals as pairs of sample indices into the growing arrays
        first, second = np.arange(len(t) - 1), np.arange(1, len(t))
        while True:
            below = ~(g >= margin)  # NaN, a clearance that cannot be measured, fails too
            bad = np.nonzero(below.any(axis=1))[0]
            if len(bad):
                sharpen = below & ~exact
                if not sharpen.any():
                    return float(t[bad[0]])
                self._tighten(clearance, columns, g, exact, t, p, sharpen)
                continue
            if not len(first):
                return None
            h = t[second] - t[first]
            moving = (t[first] < timeline.end)[:, None]
            speed = 0.5 * (v[first] + v[second])
            bound = timeline.acceleration(t[first], t[second], self.acceleration)
            speed = speed + np.where(moving, 0.5 * bound * h[:, None], 0.0)
            rate = speed @ rates.T
            if clearance.ball_speed is not None:
                rate = rate + clearance.ball_speed(t[first], t[second])[:, None]
            g0, g1 = g[first], g[second]
            lower = np.minimum(np.minimum(g0, g1), 0.5 * (g0 + g1 - rate * h[:, None]))
            unbounded = np.isnan(lower).any(axis=1)  # no rate to bound it by: splitting can't help
            if unbounded.any():
                return float(t[first][unbounded].min())
            risky = lower < margin
            rows = np.nonzero(risky.any(axis=1))[0]
            if not len(rows):
                return None
            first, second, risky = first[rows], second[rows], risky[rows]
            # an inexact end of a risky column first becomes exact, then the interval is
            # looked at again
            sharpen = np.zeros_like(exact)
            sharpen[first] |= risky & ~exact[first]
            sharpen[second] |= risky & ~exact[second]
            if sharpen.any():
                self._tighten(clearance, columns, g, exact, t, p, sharpen)
                continue
            if np.any(t[second] - t[first] < MIN_INTERVAL):
                return float(t[first][np.argmin(t[second] - t[first])])
            middle = Samples.of(timeline, 0.5 * (t[first] + t[second]), self.bodies)
            new = np.arange(len(t), len(t) + len(middle.t))
            t = np.concatenate([t, middle.t])
            v = np.concatenate([v, np.abs(middle.qd)])
            p = np.concatenate([p, middle.placements])
            g_mid = clearance.gaps(middle)[:, columns]
            g = np.concatenate([g, g_mid])
            exact = np.concatenate([exact, np.broadcast_to(~loose, g_mid.shape)])
            first, second = np.concatenate([first, new]), np.concatenate([new, second])

    @staticmethod
    def _tighten(
        clearance: Clearance,
        columns: list[int],
        g: np.ndarray,
        exact: np.ndarray,
        times: np.ndarray,
        placements: np.ndarray,
        which: np.ndarray,
    ) -> None:
        """Replace the bounds where ``which`` (samples, columns) by exact values."""
        distance = clearance.exact
        if distance is None:  # only loose columns are sharpened, and they have one
            raise ValueError("a clearance without exact values has no bounds to sharpen")
        rows, cells = np.nonzero(which)
        g[rows, cells] = distance(times[rows], placements[rows], np.asarray(columns)[cells])
        exact[rows, cells] = True
