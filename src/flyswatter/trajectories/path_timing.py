"""Joint trajectories with exact bounds: a path's time scaling, a tail, an acceleration spline.

Precise mode's torque-limited timing (:mod:`flyswatter.planning.precise.retiming`)
runs the path of Ruckig's approach along TOPP-RA's time scaling
(:class:`PathTiming`) and keeps the last part of Ruckig's own approach
(:class:`TrajectoryTail`). Both answer the
:class:`~flyswatter.trajectories.trajectory.JointTrajectory` interface, with the
bounds the motion checks need; so does an optimised run-up's motion
(:class:`AccelerationSpline`, :mod:`flyswatter.planning.precise.run_ups`). All
three are sampled by the compiled core (``cpp/trajectories.cpp``), which also computes
:class:`PathTiming`'s bounds over the whole path.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flyswatter.model.dynamics import _compiled_core
from flyswatter.trajectories.ruckig_motion import RuckigTrajectory


class TrajectoryTail:
    """The end of a trajectory, from ``start`` [s] on, as a trajectory of its own.

    A re-timed approach keeps the last part of Ruckig's, so that it reaches the
    hit state with Ruckig's acceleration there.
    """

    def __init__(self, trajectory: RuckigTrajectory, start: float) -> None:
        self.trajectory, self.start = trajectory, float(start)
        self._core: Any = None

    @property
    def duration(self) -> float:
        """Length [s]."""
        return self.trajectory.duration - self.start

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t from the tail's start, held at the end state after it."""
        return self.trajectory.at_time(min(max(float(t), 0.0), self.duration) + self.start)

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, 6), at many times [s] from the tail's start."""
        return self.compiled().sample(np.asarray(times, dtype=float, order="C"))

    def compiled(self) -> Any:
        """The compiled core's form of the tail, on the trajectory's own."""
        if self._core is None:
            self._core = _compiled_core().TrajectoryTail(self.trajectory.compiled(), self.start)
        return self._core

    def position_extrema(self) -> list[tuple[float, float]]:
        """Per joint, the exact (min, max) position over the tail [rad]."""
        return self.trajectory.position_extrema(self.start)


SUBDIVISION = 8  # pieces per grid or knot interval, for PathTiming's bounds
ROUNDING = 1e-9  # relative: the bounds are raised by this for their float evaluation


class PathTiming:
    """A geometric path q(s), s in [0, 1], run along a time scaling s(t): a joint trajectory.

    The path is a cubic spline (a ``scipy.interpolate.PPoly`` of degree 3). The time
    scaling is TOPP-RA's (:mod:`flyswatter.planning.precise.retiming`): on the
    grid s_0 = 0 < ... < s_G = 1 the path speed ds/dt is ``speeds[i]`` at s_i,
    and between two grid points the path acceleration is constant,
    u_i = (sd_{i+1}^2 - sd_i^2) / (2 (s_{i+1} - s_i)), so that sd^2 is linear in s.
    Before it, the arm rests at q(0) for ``hold`` [s]. Then

        q = P(s),  qd = P'(s) sd,  qdd = P''(s) sd^2 + P'(s) sdd.

    :meth:`speed_bound` and :meth:`acceleration_bound` bound |qd| and |qdd|
    over the whole motion, not at samples (the acceleration exactly): on each
    piece of the path between two grid points or spline knots, P'' is linear,
    P' quadratic and sd^2 linear (see ``_compute_bounds``).
    :meth:`position_extrema` is exact in the same way (P' = 0 solved per piece).

    Args:
        path: the spline P, vector-valued (6 joints) over [0, 1].
        grid: (G + 1,) path positions, from 0 to 1.
        speeds: (G + 1,) path speeds ds/dt there [1/s], none negative and no two
            neighbours both zero.
        hold: rest at the start before moving [s].
    """

    def __init__(self, path, grid: np.ndarray, speeds: np.ndarray, hold: float = 0.0) -> None:
        self.path, self.hold = path, float(hold)
        self.grid = np.asarray(grid, float)
        self.speeds = np.asarray(speeds, float)
        width = np.diff(self.grid)
        pair = self.speeds[:-1] + self.speeds[1:]
        if np.any(width <= 0.0) or np.any(self.speeds < 0.0) or np.any(pair <= 0.0):
            raise ValueError("a time scaling needs an increasing grid and moving path speeds")
        self.accelerations = (self.speeds[1:] ** 2 - self.speeds[:-1] ** 2) / (2.0 * width)
        self._starts = self.hold + np.concatenate([[0.0], np.cumsum(2.0 * width / pair)])
        self._bounds: tuple[np.ndarray, np.ndarray] | None = None
        self._core: Any = None

    @property
    def duration(self) -> float:
        """Length [s], the hold included."""
        return float(self._starts[-1])

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, 6), at many times [s], clamped to [0, duration].

        The scaling (s, sd, sdd) is at rest before the hold ends and (1, the
        last path speed) at the duration; the compiled core evaluates it and the
        cubic path as scipy's ``PPoly`` does.
        """
        return self.compiled().sample(np.asarray(times, dtype=float, order="C"))

    def compiled(self) -> Any:
        """The compiled core's form of this timing: the path's coefficients and the grid."""
        if self._core is None:
            self._core = _compiled_core().PathTiming(
                breakpoints=np.ascontiguousarray(self.path.x, float),
                coefficients=np.ascontiguousarray(self.path.c, float),
                grid=self.grid,
                speeds=self.speeds,
                accelerations=self.accelerations,
                starts=self._starts,
                hold=self.hold,
            )
        return self._core

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t, held at the end state after the duration."""
        q, qd, qdd = self.sample(np.array([float(t)]))
        return q[0], qd[0], qdd[0]

    def _compute_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(6,) bounds on |qd| and on |qdd| over the whole motion (compiled).

        The path is cut at every grid point and knot, and each piece again into
        ``SUBDIVISION``. On a piece P'' is linear, P' quadratic and x = sd^2
        linear (dx/ds = 2 u, u the constant path acceleration). So:

        * |qd| = |P'| sqrt(x) <= max |P'| sqrt(max x), with max |P'| at an end or
          where P'' = 0, and max x at an end (an over-estimate, as tight as the
          pieces are short);
        * qdd = P'' x + P' u is quadratic in s: its largest magnitude is at an
          end or where its derivative, P''' x + 3 u P'' (linear), vanishes: exact.

        Both are raised by ``ROUNDING`` (relative) for the float evaluations.
        """
        return self.compiled().bounds(SUBDIVISION, ROUNDING)

    def speed_bound(self) -> np.ndarray:
        """(6,) an upper bound on |qd_i| over the whole motion [rad/s]."""
        if self._bounds is None:
            self._bounds = self._compute_bounds()
        return self._bounds[0].copy()

    def acceleration_bound(self) -> np.ndarray:
        """(6,) max |qdd_i| over the whole motion [rad/s^2] (exact, to rounding)."""
        if self._bounds is None:
            self._bounds = self._compute_bounds()
        return self._bounds[1].copy()

    def position_extrema(self) -> list[tuple[float, float]]:
        """Per joint, the exact (min, max) position over the whole motion [rad]."""
        x = self.path.x
        values = [self.path(x)]
        # on each spline piece P'(h) = 3 c0 h^2 + 2 c1 h + c2, h = s - x_k: its roots inside
        c = self.path.c  # (4, pieces, 6)
        width = np.diff(x)[:, None]
        qa, qb, qc = 3.0 * c[0], 2.0 * c[1], c[2]
        disc = qb**2 - 4.0 * qa * qc
        root = np.sqrt(np.maximum(disc, 0.0))
        for sign in (1.0, -1.0):
            with np.errstate(divide="ignore", invalid="ignore"):
                h = np.where(np.abs(qa) > 0.0, (-qb + sign * root) / (2.0 * qa), -qc / qb)
            ok = (disc >= 0.0) & np.isfinite(h) & (h > 0.0) & (h < width)
            rows, joints = np.nonzero(ok)
            if len(rows):
                v = self.path(x[rows] + h[rows, joints])[np.arange(len(rows)), joints]
                candidate = np.full((len(rows), c.shape[2]), np.nan)
                candidate[np.arange(len(rows)), joints] = v
                values.append(candidate)
        stacked = np.concatenate(values)
        return list(zip(np.nanmin(stacked, axis=0), np.nanmax(stacked, axis=0), strict=True))


class AccelerationSpline:
    """A motion from rest at q0 whose joint accelerations are piecewise linear in time.

    On piece i, [t_i, t_i+1] (length h): qdd = a_i + (a_i+1 - a_i) tau / h,
    and qd, q its exact integrals. A rest of ``hold`` [s] comes first.

    Args:
        q0: (6,) the start pose [rad].
        duration: the motion's length after the hold [s].
        accelerations: (P + 1, 6) the knots' accelerations [rad/s^2].
        hold: rest before it [s].
    """

    def __init__(
        self, q0: np.ndarray, duration: float, accelerations: np.ndarray, hold: float = 0.0
    ) -> None:
        self.q0 = np.asarray(q0, float)
        self.knots = np.asarray(accelerations, float)
        self.hold, self.length = float(hold), float(duration)
        pieces = len(self.knots) - 1
        self.h = self.length / pieces
        a0, a1 = self.knots[:-1], self.knots[1:]
        dv = self.h * (a0 + a1) / 2
        self.v = np.concatenate([np.zeros((1, 6)), np.cumsum(dv, axis=0)])
        dq = self.v[:-1] * self.h + self.h**2 * (a0 / 3 + a1 / 6)
        self.p = self.q0 + np.concatenate([np.zeros((1, 6)), np.cumsum(dq, axis=0)])
        self._core: Any = None

    def held(self, hold: float) -> AccelerationSpline:
        """The same motion after a rest of ``hold`` [s]."""
        return AccelerationSpline(self.q0, self.length, self.knots, hold)

    @property
    def duration(self) -> float:
        """Length [s], the hold included."""
        return self.hold + self.length

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, 6), at times [s], clamped to [0, duration] (compiled)."""
        return self.compiled().sample(np.asarray(times, dtype=float, order="C"))

    def compiled(self) -> Any:
        """The compiled core's form of this motion: its knots' states."""
        if self._core is None:
            self._core = _compiled_core().AccelerationSpline(
                knots=np.ascontiguousarray(self.knots, float),
                v=np.ascontiguousarray(self.v, float),
                p=np.ascontiguousarray(self.p, float),
                h=self.h,
                hold=self.hold,
                length=self.length,
            )
        return self._core

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t, clamped to [0, duration]."""
        q, qd, qdd = self.sample(np.array([float(t)]))
        return q[0], qd[0], qdd[0]

    def acceleration_bound(self) -> np.ndarray:
        """(6,) max |qdd| over the whole motion: at a knot (exact)."""
        return np.abs(self.knots).max(axis=0)

    def _extreme_times(self, order: int) -> np.ndarray:
        """Times [s, from the motion's start] where q (order 1) or qd (order 2) is extreme.

        Per joint, inside pieces, where the next derivative vanishes (NaN if none).
        """
        a0, a1 = self.knots[:-1], self.knots[1:]
        slope = (a1 - a0) / self.h
        starts = np.arange(len(a0))[:, None] * self.h
        if order == 2:  # qd is extreme where qdd = a0 + slope tau = 0
            with np.errstate(divide="ignore", invalid="ignore"):
                tau = -a0 / slope
            ok = np.isfinite(tau) & (tau > 0) & (tau < self.h)
            return np.where(ok, starts + tau, np.nan)[None]
        # q is extreme where qd = v + a0 tau + slope tau^2 / 2 = 0
        v = self.v[:-1]
        out = []
        disc = a0**2 - 2 * slope * v
        root = np.sqrt(np.maximum(disc, 0.0))
        for sign in (1.0, -1.0):
            with np.errstate(divide="ignore", invalid="ignore"):
                tau = np.where(np.abs(slope) > 0, (-a0 + sign * root) / slope, -v / a0)
            ok = (disc >= 0) & np.isfinite(tau) & (tau > 0) & (tau < self.h)
            out.append(np.where(ok, starts + tau, np.nan))
        return np.stack(out)

    def _extremes(self, order: int, column: int) -> np.ndarray:
        """(k, 6) q (column 0) or qd (column 1) at the knots and at its inner extrema."""
        values = [(self.p, self.v)[column]]
        for times in self._extreme_times(order):
            rows, joints = np.nonzero(np.isfinite(times))
            if len(rows):
                state = self.sample(self.hold + times[rows, joints])[column]
                candidate = np.full((len(rows), 6), np.nan)
                candidate[np.arange(len(rows)), joints] = state[np.arange(len(rows)), joints]
                values.append(candidate)
        return np.concatenate(values)

    def speed_bound(self) -> np.ndarray:
        """(6,) max |qd| over the whole motion (exact)."""
        return np.nanmax(np.abs(self._extremes(2, 1)), axis=0)

    def position_extrema(self) -> list[tuple[float, float]]:
        """Per joint, the exact (min, max) position over the whole motion [rad]."""
        values = self._extremes(1, 0)
        return list(zip(np.nanmin(values, axis=0), np.nanmax(values, axis=0), strict=True))
