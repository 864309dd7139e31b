"""Joint trajectories: the report's cubic splines and time rule, and the phase sequence.

The phase sequence (setup, hit, return) is the one both modes' plans follow.

Every trajectory here answers ``at_time(t) -> (q, qd, qdd)`` over
``[0, duration]`` and holds its end state after that, as Ruckig's offline
``Trajectory.at_time`` does.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Protocol

import numpy as np
import ruckig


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


class RuckigTrajectory:
    """A Ruckig offline trajectory behind the :class:`JointTrajectory` interface.

    Built by :func:`time_optimal` (position interface: reach a state) or
    :func:`time_optimal_stop` (velocity interface: come to rest).
    """

    def __init__(self, trajectory: ruckig.Trajectory) -> None:
        self._trajectory = trajectory
        self._phases: _PhaseTable | None = None
        self._extrema: list[tuple[float, float]] | None = None

    @property
    def duration(self) -> float:
        """Length [s]."""
        return float(self._trajectory.duration)

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t, held at the end state after the duration."""
        t = min(max(float(t), 0.0), self.duration)
        q, qd, qdd = self._trajectory.at_time(t)
        return np.array(q), np.array(qd), np.array(qdd)

    def position_extrema(
        self, start: float = 0.0, end: float | None = None
    ) -> list[tuple[float, float]]:
        """Per joint, the exact (min, max) position over [start, end] [rad] (default: all).

        Computed here from the phases, not taken from Ruckig's
        ``Trajectory.position_extrema``, which is sometimes off (by 0.135 rad on
        one joint of one precise approach; a known issue of the open-source
        Ruckig). Each phase has constant jerk, so qd is quadratic in it: the
        extrema are at the span's ends, the phases' ends, or where qd = 0.
        """
        whole = start <= 0.0 and end is None
        if whole and self._extrema is not None:
            return list(self._extrema)
        start, end = max(0.0, start), self.duration if end is None else min(end, self.duration)
        if self._phases is None:
            self._phases = _PhaseTable.of(self._trajectory)
        table = self._phases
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
        q = self.sample(times)[0]
        low, high = q.min(axis=0), q.max(axis=0)
        for dof, roots in enumerate(own):
            if len(inside := np.array([r for r in roots if start <= r <= end])):
                values = self.sample(inside)[0][:, dof]
                low[dof], high[dof] = min(low[dof], values.min()), max(high[dof], values.max())
        extrema = list(zip(low.tolist(), high.tolist(), strict=True))
        if whole:  # a motion is checked again when its approach is re-timed
            self._extrema = extrema
        return extrema

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, dofs), at many times [s], clamped to [0, duration].

        Vectorised over the times: each joint's profile is seven phases of
        constant jerk (after an optional brake pre-trajectory of two), and the
        state is integrated from the start of the phase that holds t, as
        Ruckig's ``Trajectory.at_time`` does (``state_to_integrate_from``, one
        section); a test compares the two.
        """
        times = np.clip(np.asarray(times, float), 0.0, self.duration)
        if self._phases is None:
            self._phases = _PhaseTable.of(self._trajectory)
        return self._phases.integrate(times, self.duration)


@dataclass(frozen=True)
class _PhaseTable:
    """A one-section Ruckig trajectory's phases, per joint, as arrays.

    Row i of ``p, v, a`` is the state at the start of phase i (8 rows: the
    seventh phase's end last), ``j`` the phase's jerk (0 after the end), and
    ``starts`` the time each phase starts from the trajectory's start [s]
    (the brake's duration included). The brake rows are the same for its two
    phases.
    """

    starts: np.ndarray  # (dofs, 8)
    p: np.ndarray  # (dofs, 8)
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray
    brake: np.ndarray  # (dofs,) brake durations [s]
    brake_starts: np.ndarray  # (dofs, 2)
    brake_state: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # p, v, a, j (dofs, 2)

    @classmethod
    def of(cls, trajectory: ruckig.Trajectory) -> _PhaseTable:
        profiles = trajectory.profiles
        if len(profiles) != 1:
            raise ValueError("only one-section trajectories (no waypoints) are tabulated")
        section = profiles[0]
        brake = np.array([profile.brake.duration for profile in section])
        t_sum = np.array([np.cumsum(profile.t) for profile in section])  # as Ruckig's t_sum
        starts = np.concatenate([np.zeros((len(section), 1)), t_sum], axis=1)
        brake_t = np.array([list(profile.brake.t) for profile in section])

        def rows(name: str, count: int, source: str = "") -> np.ndarray:
            return np.array(
                [list(getattr(p.brake if source else p, name))[:count] for p in section], float
            )

        jerk = np.concatenate([rows("j", 7), np.zeros((len(section), 1))], axis=1)
        return cls(
            starts,
            rows("p", 8),
            rows("v", 8),
            rows("a", 8),
            jerk,
            brake,
            np.concatenate([np.zeros((len(section), 1)), brake_t[:, :1]], axis=1),
            (
                rows("p", 2, "brake"),
                rows("v", 2, "brake"),
                rows("a", 2, "brake"),
                rows("j", 2, "brake"),
            ),
        )

    def integrate(
        self, times: np.ndarray, duration: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd), each (N, dofs), at ``times`` in [0, duration]."""
        dofs = self.p.shape[0]
        t = np.broadcast_to(times[:, None], (len(times), dofs))
        local = t - self.brake
        # the phase holding each time (upper bound over the phase ends, as Ruckig);
        # at the duration itself Ruckig integrates from the end state
        index = np.empty(local.shape, dtype=int)
        for dof in range(dofs):
            index[:, dof] = np.searchsorted(self.starts[dof, 1:], local[:, dof], side="right")
        ended = times >= duration
        index[ended] = 7
        columns = np.arange(dofs)[None, :]
        dt = local - self.starts[columns, index]
        if ended.any():  # Ruckig: time - (brake + t_sum.back())
            dt[ended] = (t - (self.brake + self.starts[:, 7]))[ended]
        p, v, a, j = (x[columns, index] for x in (self.p, self.v, self.a, self.j))
        in_brake = t < self.brake
        if in_brake.any():
            phase = np.where(t < self.brake_starts[columns, 1], 0, 1)
            bp, bv, ba, bj = (x[columns, phase] for x in self.brake_state)
            b_dt = t - self.brake_starts[columns, phase]
            dt = np.where(in_brake, b_dt, dt)
            brake_state = (bp, bv, ba, bj)
            p, v, a, j = (
                np.where(in_brake, b, x) for b, x in zip(brake_state, (p, v, a, j), strict=True)
            )
        q = p + dt * (v + dt * (a / 2 + dt * j / 6))
        qd = v + dt * (a + dt * j / 2)
        qdd = a + dt * j
        return q, qd, qdd


class ChainedTrajectory:
    """Trajectories run one after the other, as one trajectory.

    Each piece starts where (and in the state that) the previous one ends;
    precise mode's approach through a pre-hit pose is two pieces, and a
    torque-limited approach is a chain too
    (:mod:`flyswatter.trajectories.path_timing`).
    """

    def __init__(self, pieces: tuple[BoundedTrajectory, ...]) -> None:
        self.pieces = pieces
        self._starts = np.concatenate([[0.0], np.cumsum([p.duration for p in pieces])])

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
        """(q, qd, qdd), each (N, 6), at many times [s]."""
        times = np.clip(np.asarray(times, float), 0.0, self.duration)
        pieces = self._piece(times)
        dofs = len(self.pieces[0].at_time(0.0)[0])
        out = [np.zeros((len(times), dofs)) for _ in range(3)]
        for k, piece in enumerate(self.pieces):
            rows = np.nonzero(pieces == k)[0]
            if len(rows):
                for column, values in zip(
                    out, piece.sample(times[rows] - self._starts[k]), strict=True
                ):
                    column[rows] = values
        return out[0], out[1], out[2]


@dataclass(frozen=True)
class KinematicLimits:
    """Per-joint bounds for Ruckig [rad/s, rad/s^2, rad/s^3]."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray


class TrajectoryError(RuntimeError):
    """Ruckig found no trajectory for the input.

    For example, a target state that must leave the velocity limits.
    """


def _input(limits: KinematicLimits, q, qd, qdd) -> ruckig.InputParameter:
    dofs = len(q)
    inp = ruckig.InputParameter(dofs)
    inp.current_position = list(map(float, q))
    inp.current_velocity = list(map(float, qd))
    inp.current_acceleration = list(map(float, qdd))
    inp.max_velocity = list(map(float, limits.velocity))
    inp.max_acceleration = list(map(float, limits.acceleration))
    inp.max_jerk = list(map(float, limits.jerk))
    return inp


_RUCKIG: dict[int, ruckig.Ruckig] = {}  # one Ruckig calculator per number of joints


def _calculate(inp: ruckig.InputParameter, dofs: int) -> RuckigTrajectory:
    otg = _RUCKIG.setdefault(dofs, ruckig.Ruckig(dofs))
    trajectory = ruckig.Trajectory(dofs)
    try:
        result = otg.calculate(inp, trajectory)
    except ruckig.RuckigError as exc:
        raise TrajectoryError(str(exc).strip().replace("\n", " ")) from None
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise TrajectoryError(f"ruckig: {result}")
    return RuckigTrajectory(trajectory)


def time_optimal(
    q_start: np.ndarray,
    qd_start: np.ndarray,
    q_target: np.ndarray,
    qd_target: np.ndarray,
    limits: KinematicLimits,
    qdd_target: np.ndarray | None = None,
    minimum_duration: float | None = None,
) -> RuckigTrajectory:
    """The time-optimal, jerk-limited motion from a state (zero acceleration) to a target.

    The target is a position, velocity and acceleration (zero unless given). The
    motion lasts at least ``minimum_duration`` [s] if given (Ruckig's own input).
    """
    dofs = len(q_start)
    inp = _input(limits, q_start, qd_start, np.zeros(dofs))
    inp.target_position = list(map(float, q_target))
    inp.target_velocity = list(map(float, qd_target))
    target_acceleration = np.zeros(dofs) if qdd_target is None else qdd_target
    inp.target_acceleration = list(map(float, target_acceleration))
    if minimum_duration is not None:
        inp.minimum_duration = float(minimum_duration)
    return _calculate(inp, dofs)


def time_optimal_stop(
    q_start: np.ndarray,
    qd_start: np.ndarray,
    limits: KinematicLimits,
    qdd_start: np.ndarray | None = None,
) -> RuckigTrajectory:
    """The time-optimal brake to rest from a moving state (Ruckig's velocity interface)."""
    dofs = len(q_start)
    inp = _input(limits, q_start, qd_start, np.zeros(dofs) if qdd_start is None else qdd_start)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.target_velocity = [0.0] * dofs
    inp.target_acceleration = [0.0] * dofs
    return _calculate(inp, dofs)


def minimum_time_bound(
    q_start: np.ndarray,
    q_target: np.ndarray,
    qd_target: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    jerk: np.ndarray | None = None,
) -> np.ndarray:
    """A lower bound [s] on the time of any motion from rest to (q_target, qd_target).

    The motion starts at rest (zero acceleration) at q_start and may end with
    any acceleration; the bound holds under the speed, acceleration and
    (optionally) jerk limits.

    Per joint, the exact minimum time of a double integrator (jerk limits
    only make it longer), which is bang-bang: with the travel d >= 0 (signs
    flipped otherwise), final speed v and w = v / A,

    * v >= 0, v^2 <= 2 A d (accelerate, brake to v): T = 2 t1 - w,
      t1 = sqrt(d / A + w^2 / 2), or with a cruise at V if A t1 > V;
    * v < 0 (overshoot, come back): T = 2 t1 + |w|, same t1, or with a cruise;
    * v >= 0, v^2 > 2 A d (back up for a run-up): T = 2 t1 + w,
      t1 = sqrt(w^2 / 2 - d / A) (no cruise: a lower bound);

    (the double integrator's acceleration may jump, so its final value does
    not matter) and, with a jerk limit J, at least the time to gain |v| with
    the acceleration ramping up from zero: |v| / A + A / 2J, or sqrt(2 |v| / J)
    if A is never reached (the final acceleration is free, so no ramp down is
    counted). The bound is the largest over joints. Vectorised over leading axes.
    """
    d = np.asarray(q_target, float) - np.asarray(q_start, float)
    v = np.asarray(qd_target, float) * np.where(d < 0.0, -1.0, 1.0)
    d = np.abs(d)
    V = np.broadcast_to(velocity, d.shape)
    A = np.broadcast_to(acceleration, d.shape)
    w = v / A
    cruise_distance = d - (2.0 * V * V - v * v) / (2.0 * A)
    t1 = np.sqrt(d / A + 0.5 * w * w)
    forward = np.where(
        A * t1 <= V, 2.0 * t1 - w, (2.0 * V - v) / A + cruise_distance / V
    )  # v >= 0, direct
    overshoot = np.where(
        A * t1 <= V, 2.0 * t1 + np.abs(w), (2.0 * V + np.abs(v)) / A + cruise_distance / V
    )  # v < 0
    run_up = 2.0 * np.sqrt(np.maximum(0.5 * w * w - d / A, 0.0)) + w  # v >= 0, v^2 > 2 A d
    bound = np.where(v < 0.0, overshoot, np.where(v * v <= 2.0 * A * d, forward, run_up))
    if jerk is not None:
        J = np.broadcast_to(jerk, d.shape)
        speed = np.abs(v)
        gain = np.where(
            speed >= A * A / (2.0 * J), speed / A + A / (2.0 * J), np.sqrt(2.0 * speed / J)
        )
        bound = np.maximum(bound, gain)
    return bound.max(axis=-1)


def travel_time_bound(
    q_start: np.ndarray, q_target: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
) -> np.ndarray:
    """A lower bound on the time from rest at q_start to q_target, whatever the final velocity [s].

    Each joint accelerates flat out (sqrt(2 d / A), or d / V + V / 2A once at its
    speed limit), and the bound is the largest over joints; hence also a lower
    bound on :func:`minimum_time_bound` for any final velocity. Vectorised over
    leading axes.
    """
    d = np.abs(np.asarray(q_target, float) - np.asarray(q_start, float))
    V = np.broadcast_to(velocity, d.shape)
    A = np.broadcast_to(acceleration, d.shape)
    t = np.where(d <= V * V / (2.0 * A), np.sqrt(2.0 * d / A), d / V + V / (2.0 * A))
    return t.max(axis=-1)
