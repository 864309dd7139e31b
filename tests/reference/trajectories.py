"""The sampling of planned trajectories as it was in NumPy, before the compiled core.

The reference of ``RuckigTrajectory.sample`` and ``position_extrema`` (the phases of
Ruckig's profiles integrated, vectorised over the times), of the sampling of
``TrajectoryTail``, ``PathTiming``, ``AccelerationSpline`` and ``ChainedTrajectory``,
and of ``Timeline.state``: :func:`sample` takes any of these trajectories and samples
it, its pieces included, by these functions alone. Also ``Timeline.acceleration`` as
it was, asking every piece for its bound at every call, and ``PathTiming``'s bounds on
|qd| and |qdd| over its whole motion (:func:`path_timing_bounds`).
"""

from __future__ import annotations

import weakref

import numpy as np

from flyswatter.safety.interval_proof import Timeline, acceleration_bound
from flyswatter.trajectories import path_timing
from flyswatter.trajectories.path_timing import AccelerationSpline, PathTiming, TrajectoryTail
from flyswatter.trajectories.ruckig_motion import RuckigTrajectory
from flyswatter.trajectories.trajectory import ChainedTrajectory
from reference.ruckig_motion import _PhaseTable

State = tuple[np.ndarray, np.ndarray, np.ndarray]

# each trajectory's phase table, tabulated once (as RuckigTrajectory kept it)
_TABLES: weakref.WeakKeyDictionary[RuckigTrajectory, _PhaseTable] = weakref.WeakKeyDictionary()


def phase_table(trajectory: RuckigTrajectory) -> _PhaseTable:
    """The trajectory's phases as arrays."""
    if trajectory not in _TABLES:
        _TABLES[trajectory] = _PhaseTable.of_rows(trajectory.compiled().table)
    return _TABLES[trajectory]


def integrate(table: _PhaseTable, times: np.ndarray, duration: float) -> State:
    """(q, qd, qdd), each (N, dofs), at ``times`` in [0, duration]."""
    dofs = table.p.shape[0]
    t = np.broadcast_to(times[:, None], (len(times), dofs))
    local = t - table.brake
    # the phase holding each time (upper bound over the phase ends, as Ruckig);
    # at the duration itself Ruckig integrates from the end state
    index = np.empty(local.shape, dtype=int)
    for dof in range(dofs):
        index[:, dof] = np.searchsorted(table.starts[dof, 1:], local[:, dof], side="right")
    ended = times >= duration
    index[ended] = 7
    columns = np.arange(dofs)[None, :]
    dt = local - table.starts[columns, index]
    if ended.any():  # Ruckig: time - (brake + t_sum.back())
        dt[ended] = (t - (table.brake + table.starts[:, 7]))[ended]
    p, v, a, j = (x[columns, index] for x in (table.p, table.v, table.a, table.j))
    in_brake = t < table.brake
    if in_brake.any():
        phase = np.where(t < table.brake_starts[columns, 1], 0, 1)
        bp, bv, ba, bj = (x[columns, phase] for x in table.brake_state)
        b_dt = t - table.brake_starts[columns, phase]
        dt = np.where(in_brake, b_dt, dt)
        brake_state = (bp, bv, ba, bj)
        p, v, a, j = (
            np.where(in_brake, b, x) for b, x in zip(brake_state, (p, v, a, j), strict=True)
        )
    q = p + dt * (v + dt * (a / 2 + dt * j / 6))
    qd = v + dt * (a + dt * j / 2)
    qdd = a + dt * j
    return q, qd, qdd


def ruckig_sample(trajectory: RuckigTrajectory, times: np.ndarray) -> State:
    """``RuckigTrajectory.sample``: clamped to [0, duration], integrated from the phases."""
    times = np.clip(np.asarray(times, float), 0.0, trajectory.duration)
    return integrate(phase_table(trajectory), times, trajectory.duration)


def position_extrema(
    trajectory: RuckigTrajectory, start: float = 0.0, end: float | None = None
) -> list[tuple[float, float]]:
    """``RuckigTrajectory.position_extrema``: per joint, (min, max) over [start, end]."""
    start, end = (
        max(0.0, start),
        trajectory.duration if end is None else min(end, trajectory.duration),
    )
    table = phase_table(trajectory)
    shared = [np.array([start, end])]
    own: list[list[np.ndarray]] = [[] for _ in range(table.p.shape[0])]
    for dof in range(table.p.shape[0]):
        # (start time, duration, v, a, j) of each phase, the brake's first
        b_starts, b_state = table.brake_starts[dof], table.brake_state
        phases = [
            (b_starts[k], (b_starts[1] if k == 0 else table.brake[dof]) - b_starts[k],
             b_state[1][dof, k], b_state[2][dof, k], b_state[3][dof, k])
            for k in range(2)
        ]  # fmt: skip
        for i in range(7):
            begin = table.brake[dof] + table.starts[dof, i]
            phases.append((begin, table.starts[dof, i + 1] - table.starts[dof, i],
                           table.v[dof, i], table.a[dof, i], table.j[dof, i]))  # fmt: skip
        for begin, length, v, a, j in phases:
            if length <= 0.0:
                continue
            shared.append(np.array([begin, begin + length]))
            disc = a * a - 2.0 * j * v  # qd = v + a tau + j tau^2 / 2 = 0 inside the phase
            if j != 0.0:
                roots = (-a + np.array([1.0, -1.0]) * np.sqrt(disc)) / j if disc >= 0 else []
            else:
                roots = [-v / a] if a != 0.0 else []
            own[dof].extend(begin + r for r in roots if 0.0 < r < length)
    times = (every := np.concatenate(shared))[(every >= start) & (every <= end)]
    q = ruckig_sample(trajectory, times)[0]
    low, high = q.min(axis=0), q.max(axis=0)
    for dof, roots in enumerate(own):
        if len(inside := np.array([r for r in roots if start <= r <= end])):
            values = ruckig_sample(trajectory, inside)[0][:, dof]
            low[dof], high[dof] = min(low[dof], values.min()), max(high[dof], values.max())
    return list(zip(low.tolist(), high.tolist(), strict=True))


def tail_sample(tail: TrajectoryTail, times: np.ndarray) -> State:
    """``TrajectoryTail.sample``: the trajectory from the tail's start."""
    times = np.clip(np.asarray(times, float), 0.0, tail.duration)
    return ruckig_sample(tail.trajectory, times + tail.start)


def scaling(timing: PathTiming, times: np.ndarray) -> State:
    """(s, sd, sdd) at times [s], at rest before the hold ends, at the end after it."""
    times = np.clip(np.asarray(times, float), 0.0, timing.duration)
    starts = timing._starts
    i = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(timing.grid) - 2)
    tau = np.maximum(times - starts[i], 0.0)
    u = timing.accelerations[i]
    s = np.minimum(timing.grid[i] + tau * (timing.speeds[i] + 0.5 * u * tau), 1.0)
    sd = np.maximum(timing.speeds[i] + u * tau, 0.0)
    resting = times < timing.hold
    s[resting], sd[resting] = 0.0, 0.0
    sdd = np.where(resting, 0.0, u)
    ended = times >= timing.duration
    s[ended], sd[ended] = 1.0, timing.speeds[-1]
    return s, sd, sdd


def path_timing_sample(timing: PathTiming, times: np.ndarray) -> State:
    """``PathTiming.sample``: the path and its derivatives (scipy) along the scaling."""
    s, sd, sdd = scaling(timing, times)
    tangent, curvature = timing.path.derivative(1)(s), timing.path.derivative(2)(s)
    q = timing.path(s)
    qd = tangent * sd[:, None]
    qdd = curvature * (sd**2)[:, None] + tangent * sdd[:, None]
    return q, qd, qdd


def spline_sample(spline: AccelerationSpline, times: np.ndarray) -> State:
    """``AccelerationSpline.sample``: the piece's linear acceleration and its integrals."""
    t = np.clip(np.asarray(times, float) - spline.hold, 0.0, spline.length)
    i = np.clip((t // spline.h).astype(int), 0, len(spline.knots) - 2)
    tau = (t - i * spline.h)[:, None]
    a0, slope = spline.knots[i], (spline.knots[i + 1] - spline.knots[i]) / spline.h
    qdd = a0 + slope * tau
    qd = spline.v[i] + a0 * tau + slope * tau**2 / 2
    q = spline.p[i] + spline.v[i] * tau + a0 * tau**2 / 2 + slope * tau**3 / 6
    return q, qd, qdd


def chain_sample(chain: ChainedTrajectory, times: np.ndarray) -> State:
    """``ChainedTrajectory.sample``: each time by the piece running then."""
    times = np.clip(np.asarray(times, float), 0.0, chain.duration)
    starts = chain._starts
    pieces = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(chain.pieces) - 1)
    dofs = len(chain.pieces[0].at_time(0.0)[0])
    out = [np.zeros((len(times), dofs)) for _ in range(3)]
    for k, piece in enumerate(chain.pieces):
        rows = np.nonzero(pieces == k)[0]
        if len(rows):
            for column, values in zip(out, sample(piece, times[rows] - starts[k]), strict=True):
                column[rows] = values
    return out[0], out[1], out[2]


def sample(trajectory, times: np.ndarray) -> State:
    """(q, qd, qdd) of any of the planner's trajectories by the functions above."""
    if isinstance(trajectory, RuckigTrajectory):
        return ruckig_sample(trajectory, times)
    if isinstance(trajectory, TrajectoryTail):
        return tail_sample(trajectory, times)
    if isinstance(trajectory, PathTiming):
        return path_timing_sample(trajectory, times)
    if isinstance(trajectory, AccelerationSpline):
        return spline_sample(trajectory, times)
    if isinstance(trajectory, ChainedTrajectory):
        return chain_sample(trajectory, times)
    raise TypeError(f"no reference sampling for {type(trajectory).__name__}")


def timeline_state(timeline: Timeline, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``Timeline.state``: (q, qd) of the approach, brake or return, at rest after the end."""
    times = np.asarray(times, float)
    q = np.repeat(timeline.q_end[None], len(times), axis=0)
    qd = np.zeros_like(q)
    brake_start, back_start = timeline.pieces[1][0], timeline.pieces[2][0]
    spans = (
        times <= brake_start,
        (times > brake_start) & (times < back_start),
        (times >= back_start) & (times <= timeline.end),
    )
    for (start, piece), span in zip(timeline.pieces, spans, strict=True):
        rows = np.nonzero(span)[0]
        if len(rows):
            q[rows], qd[rows] = sample(piece, times[rows] - start)[:2]
    return q, qd


def timeline_acceleration(
    timeline: Timeline, t0: np.ndarray, t1: np.ndarray, limits: np.ndarray
) -> np.ndarray:
    """``Timeline.acceleration``: the pieces' bounds, each asked for again, piece by piece."""
    t0, t1 = np.asarray(t0, float), np.asarray(t1, float)
    out = np.zeros((len(t0), len(limits)))
    ends = (timeline.pieces[1][0], timeline.pieces[2][0], timeline.end)
    for (start, piece), end in zip(timeline.pieces, ends, strict=True):
        overlaps = (t0 <= end) & (t1 >= start)
        out[overlaps] = np.maximum(out[overlaps], acceleration_bound(piece, limits))
    return out


def path_timing_bounds(timing: PathTiming) -> tuple[np.ndarray, np.ndarray]:
    """PathTiming's (6,) bounds on |qd| and on |qdd| over the whole motion.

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
    dpath, ddpath = timing.path.derivative(1), timing.path.derivative(2)
    cuts = np.union1d(timing.grid, timing.path.x)
    share = np.linspace(0.0, 1.0, path_timing.SUBDIVISION + 1)[:-1]
    cuts = np.concatenate([(cuts[:-1, None] + np.diff(cuts)[:, None] * share).ravel(), [1.0]])
    a, b = cuts[:-1], cuts[1:]
    n = len(a)
    last = len(timing.grid) - 2
    interval = np.clip(np.searchsorted(timing.grid, 0.5 * (a + b)) - 1, 0, last)
    u = timing.accelerations[interval]
    start_sq, origin = timing.speeds[interval] ** 2, timing.grid[interval]

    def squared(rows: np.ndarray, at: np.ndarray) -> np.ndarray:
        """x = sd^2 at path positions ``at`` of pieces ``rows``."""
        return np.maximum(start_sq[rows] + 2.0 * u[rows] * (at - origin[rows]), 0.0)

    every = np.arange(n)
    x_ends = np.stack([squared(every, a), squared(every, b)])  # (2, n)
    ends = np.concatenate([a, b])
    slopes = dpath(ends).reshape(2, n, -1)
    bends = ddpath(ends).reshape(2, n, -1)
    # speeds
    slope = np.abs(slopes).max(axis=0)
    p2a, p2b = bends
    with np.errstate(divide="ignore", invalid="ignore"):
        where = p2a / (p2a - p2b)
    rows, joints = np.nonzero(np.isfinite(where) & (where > 0.0) & (where < 1.0))
    if len(rows):
        s_in = a[rows] + where[rows, joints] * (b[rows] - a[rows])
        inner = np.abs(dpath(s_in)[np.arange(len(rows)), joints])
        np.maximum.at(slope, (rows, joints), inner)
    speed = (slope * np.sqrt(x_ends.max(axis=0))[:, None]).max(axis=0)
    # accelerations
    top = np.abs(bends * x_ends[:, :, None] + slopes * u[None, :, None]).max(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):  # a piece of no width: no extremum
        third = (p2b - p2a) / (b - a)[:, None]  # P''' on the piece
    d_a = third * x_ends[0][:, None] + 3.0 * u[:, None] * p2a  # d qdd / ds at a, at b
    d_b = third * x_ends[1][:, None] + 3.0 * u[:, None] * p2b
    with np.errstate(divide="ignore", invalid="ignore"):
        where = d_a / (d_a - d_b)
    rows, joints = np.nonzero(np.isfinite(where) & (where > 0.0) & (where < 1.0))
    if len(rows):
        s_in = a[rows] + where[rows, joints] * (b[rows] - a[rows])
        pick = np.arange(len(rows))
        value = (
            ddpath(s_in)[pick, joints] * squared(rows, s_in) + dpath(s_in)[pick, joints] * u[rows]
        )
        np.maximum.at(top, (rows, joints), np.abs(value))
    rounding = 1.0 + path_timing.ROUNDING
    return speed * rounding, top.max(axis=0) * rounding
