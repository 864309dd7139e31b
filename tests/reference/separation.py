"""The second-order separation proof as it was in NumPy, before the compiled core.

The reference of :class:`flyswatter.safety.separation.SeparationProof` (its
derivation is that module's docstring): the gaps' terms at samples from
Pinocchio's Python ``forwardKinematics``, ``getFrameVelocity`` and
``getFrameClassicalAcceleration``, the third-derivative bound and the splitting of
unproven intervals, vectorised over the samples and intervals.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin

from flyswatter.model import ballistics
from flyswatter.model.robot import SwatterRobot
from flyswatter.safety.separation import (
    FIRST_SAMPLES,
    JERK_SLACK,
    MAX_ROUNDS,
    MIN_INTERVAL,
    ROUNDING,
)


class SeparationProof:
    """Proves that the plate stays clear of the flying ball just after contact (NumPy).

    Args:
        robot: the model (its tip frame is the plate's centre and axes).
        reach: (6,) no point of the plate is farther than this from joint i's axis [m].
        jerk: (6,) the planned motion's jerk limits after contact [rad/s^3].
        half_extents: (3,) the plate's half extents along the tip's axes [m].
        ball_radius: [m].
        opening: [m/s^2] the gap must be at least opening u^2 / 2 at u [s] after contact.
    """

    def __init__(
        self,
        robot: SwatterRobot,
        reach: np.ndarray,
        jerk: np.ndarray,
        half_extents: np.ndarray,
        ball_radius: float,
        opening: float = 0.0,
    ) -> None:
        self.robot = robot
        self.opening = float(opening)
        self.reach = np.asarray(reach, float)
        self.jerk = np.asarray(jerk, float) * (1.0 + JERK_SLACK)
        self.offset = np.asarray(half_extents, float) + float(ball_radius)
        # each product of joint derivatives weighted by the reach of its last joint
        n = len(self.reach)
        self._reach2 = np.array([[self.reach[max(i, j)] for j in range(n)] for i in range(n)])
        self._reach3 = np.zeros((n, n, n))
        for i, j, k in itertools.product(range(n), repeat=3):
            self._reach3[i, j, k] = self.reach[max(i, j, k)]

    def prove(
        self,
        pieces: tuple,
        contact: float,
        until: float,
        fly: np.ndarray,
        launch: np.ndarray,
        gravity: float,
    ) -> float | None:
        """None if the ball stays clear of the plate over [contact, until], else a time [s].

        Args:
            pieces: the planned motion after contact, in order: trajectories (each with
                ``duration`` and ``sample(times) -> (q, qd, qdd)``), then at rest.
            contact: the contact instant [s] (the first piece starts there).
            until: the end of the span proven [s].
            fly: the ball's centre at contact [m, world].
            launch: its velocity just after contact [m/s, world].
            gravity: [m/s^2] along world z.
        """
        if not until > contact:
            return None
        fly, launch = np.asarray(fly, float), np.asarray(launch, float)
        t = np.concatenate([[contact], contact + (until - contact) * FIRST_SAMPLES])
        values = self._values(pieces, contact, t, fly, launch, gravity)
        first, second = np.arange(len(t) - 1), np.arange(1, len(t))
        for _ in range(MAX_ROUNDS):
            heights = values.heights(self.offset, t - contact, self.opening)
            below = np.nonzero(~(heights[0] >= -ROUNDING).any(axis=1))[0]  # NaN fails too
            if len(below):
                return float(t[below[0]])
            proven = self._proven(t, heights, values, first, second)
            first, second = first[~proven], second[~proven]
            if not len(first):
                return None
            if np.any(t[second] - t[first] < MIN_INTERVAL):
                return float(t[first][np.argmin(t[second] - t[first])])
            middle = 0.5 * (t[first] + t[second])
            new = np.arange(len(t), len(t) + len(middle))
            values = values.concatenate(self._values(pieces, contact, middle, fly, launch, gravity))
            t = np.concatenate([t, middle])
            first, second = np.concatenate([first, new]), np.concatenate([new, second])
        return float(t[first].min())

    def _proven(self, t, heights, values, first, second) -> np.ndarray:
        """(M,) whether each interval [t[first], t[second]] is proven."""
        span = t[second] - t[first]
        L = self._third_derivative_bound(values, first, second, span)[:, None]
        g, rate, curvature = heights
        half = 0.5 * span[:, None]
        ahead = cubic_minimum(g[first], rate[first], curvature[first], L, half)
        behind = cubic_minimum(g[second], -rate[second], curvature[second], L, half)
        # NaN proves nothing
        return np.asarray((ahead >= -ROUNDING).any(axis=1) & (behind >= -ROUNDING).any(axis=1))

    def _third_derivative_bound(self, values, first, second, span) -> np.ndarray:
        """(M,) a bound on every |h_k'''| over each interval [m/s^3]."""
        J = self.jerk
        qd, qdd = np.abs(values.qd), np.abs(values.qdd)
        # from both ends: |qdd| grows at most at J from each, |qd| at the bound on |qdd|
        acceleration = 0.5 * (qdd[first] + qdd[second] + J * span[:, None])
        speed = 0.5 * (qd[first] + qd[second] + acceleration * span[:, None])
        omega, A, jerk = speed.sum(axis=1), acceleration.sum(axis=1), float(J.sum())
        a1, a2 = omega, omega**2 + A
        a3 = omega**3 + 3.0 * A * omega + jerk
        o2 = np.einsum("mi,ij,mj->m", speed, self._reach2, speed) + acceleration @ self.reach
        o3 = (
            np.einsum("mi,mj,mk,ijk->m", speed, speed, speed, self._reach3)
            + 3.0 * np.einsum("mi,ij,mj->m", acceleration, self._reach2, speed)
            + J @ self.reach
        )
        # the ball-to-tip vector d and its first two derivatives over the interval
        d2 = abs(values.gravity) + o2
        d1 = 0.5 * (values.d1[first] + values.d1[second] + d2 * span)
        d0 = 0.5 * (values.d0[first] + values.d0[second] + d1 * span)
        return a3 * d0 + 3.0 * a2 * d1 + 3.0 * a1 * d2 + o3

    def _values(self, pieces, contact, times, fly, launch, gravity) -> _Values:
        """The plan and the ball at ``times``: what the gaps and their bounds are made of."""
        q, qd, qdd = states(pieces, contact, times)
        model, data, tip = self.robot.model, self.robot.data, self.robot.tip_frame_id
        frame = pin.LOCAL_WORLD_ALIGNED
        count = len(times)
        axes, position = np.empty((count, 3, 3)), np.empty((count, 3))
        velocity, omega = np.empty((count, 3)), np.empty((count, 3))
        acceleration, alpha = np.empty((count, 3)), np.empty((count, 3))
        for m in range(count):
            pin.forwardKinematics(model, data, q[m], qd[m], qdd[m])
            placement = pin.updateFramePlacement(model, data, tip)
            twist = pin.getFrameVelocity(model, data, tip, frame)
            accel = pin.getFrameClassicalAcceleration(model, data, tip, frame)
            axes[m], position[m] = placement.rotation.T, placement.translation
            velocity[m], omega[m] = twist.linear, twist.angular
            acceleration[m], alpha[m] = accel.linear, accel.angular
        elapsed = times - contact
        d = ballistics.position_at(fly, launch, gravity, elapsed) - position
        d_rate = ballistics.velocity_at(launch, gravity, elapsed) - velocity
        d_curve = ballistics.gravity_vector(gravity) - acceleration
        # each axis a (a row of ``axes``) turns with the tip: a' = w x a, a'' = alpha x a + w x a'
        a_rate = np.cross(omega[:, None, :], axes)
        a_curve = np.cross(alpha[:, None, :], axes) + np.cross(omega[:, None, :], a_rate)

        def dot(a, b):
            return np.einsum("mki,mi->mk", a, b)

        return _Values(
            qd=qd,
            qdd=qdd,
            dot=dot(axes, d),
            rate=dot(a_rate, d) + dot(axes, d_rate),
            curvature=dot(a_curve, d) + 2.0 * dot(a_rate, d_rate) + dot(axes, d_curve),
            d0=np.linalg.norm(d, axis=1),
            d1=np.linalg.norm(d_rate, axis=1),
            gravity=float(gravity),
        )


class _Values:
    """The plan's joints and the gaps' terms at some samples (arrays along the samples).

    ``dot``, ``rate`` and ``curvature`` are (N, 3): a_k . d and its first two time
    derivatives, for each of the plate's axes.
    """

    def __init__(self, qd, qdd, dot, rate, curvature, d0, d1, gravity):
        self.qd, self.qdd = qd, qdd
        self.dot, self.rate, self.curvature = dot, rate, curvature
        self.d0, self.d1, self.gravity = d0, d1, gravity

    def heights(
        self, offset: np.ndarray, elapsed: np.ndarray, opening: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h_k, h_k', h_k''), each (N, 3), on the side of each plane the ball is on, less
        the opening margin opening u^2 / 2 (u = ``elapsed`` (N,), the time since contact)."""
        side = np.where(self.dot >= 0.0, 1.0, -1.0)
        u = np.asarray(elapsed, float)[:, None]
        return (
            np.abs(self.dot) - offset - 0.5 * opening * (u * u),
            side * self.rate - opening * u,
            side * self.curvature - opening,
        )

    def concatenate(self, other: _Values) -> _Values:
        """These samples followed by ``other``'s."""
        names = ("qd", "qdd", "dot", "rate", "curvature", "d0", "d1")
        joined = {
            name: np.concatenate([getattr(self, name), getattr(other, name)]) for name in names
        }
        return _Values(**joined, gravity=self.gravity)


def states(pieces: tuple, contact: float, times: np.ndarray):
    """(q, qd, qdd), each (N, 6), of the motion after contact at ``times`` [s].

    An instant where two pieces meet belongs to the earlier one; after the last
    piece the arm rests where it ends.
    """
    times = np.asarray(times, float)
    q, qd, qdd = (np.zeros((len(times), 6)) for _ in range(3))
    todo = np.ones(len(times), dtype=bool)
    start = contact
    for piece in pieces:
        inside = todo & (times <= start + piece.duration)
        if inside.any():
            q[inside], qd[inside], qdd[inside] = piece.sample(times[inside] - start)
        todo &= ~inside
        start += piece.duration
    if todo.any() and pieces:
        q[todo] = pieces[-1].sample(np.array([pieces[-1].duration]))[0][0]
    return q, qd, qdd


def cubic_minimum(g, rate, curvature, L, span) -> np.ndarray:
    """min over u in [0, span] of g + rate u + curvature u^2 / 2 - L u^3 / 6 (L > 0).

    Elementwise over broadcast arrays: the ends and the stationary points inside.
    """
    ends = np.minimum(g, g + rate * span + 0.5 * curvature * span**2 - L * span**3 / 6.0)
    # the stationary points: rate + curvature u - L u^2 / 2 = 0
    disc = curvature**2 + 2.0 * L * rate
    root = np.sqrt(np.maximum(disc, 0.0))
    lowest = ends
    for u in ((curvature + root) / L, (curvature - root) / L):
        inside = (disc >= 0.0) & (u > 0.0) & (u < span)
        u = np.where(inside, u, 0.0)
        lowest = np.minimum(lowest, g + rate * u + 0.5 * curvature * u**2 - L * u**3 / 6.0)
    return lowest
