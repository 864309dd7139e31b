"""The ball's physics: contact with the swatter, impact, flight, rest.

The ball waits at the fly position until the swatter touches it, leaves with
the velocity the impact model gives from the swatter's real velocity at that
instant, flies in closed form under gravity, and rests where its centre comes
down to z = radius. A fly that moves (the scenario's motion) follows its
motion's true path until that first touch, and the impact law then meets an
incoming ball (:func:`incoming_launch_velocity`).

When the swatter touches it is the contact models' question
(:mod:`flyswatter.physics.contact`).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from flyswatter.model import ballistics
from flyswatter.model.scenario import FlyPath


class BallState(Enum):
    """Where the ball is in its life."""

    WAITING = "waiting"  # at the fly position, untouched
    FLYING = "flying"
    RESTING = "resting"  # on the ground


@dataclass
class Ball:
    """The fly. Between impacts it follows the closed-form projectile.

    Attributes:
        fly: start position [m, world].
        radius: [m].
        gravity: z component [m/s^2].
        motion: the fly's path until the first touch (None: it waits at ``fly``).
    """

    fly: np.ndarray
    radius: float
    gravity: float
    motion: FlyPath | None = None
    state: BallState = BallState.WAITING
    launch_time: float | None = None  # [s], of the latest impact
    launch_position: np.ndarray | None = None  # [m, world], at the latest impact
    launch_velocity: np.ndarray | None = None  # [m/s, world], after the latest impact
    landing_time: float | None = None  # [s]
    landing_position: np.ndarray | None = None  # [m, world]
    impacts: int = 0

    def launch(self, t: float, velocity: np.ndarray) -> None:
        """An impact at time t [s]: the ball leaves its current position with ``velocity``."""
        self.launch_position = self.position(t)
        self.state = BallState.FLYING
        self.launch_time = float(t)
        self.launch_velocity = np.array(velocity, dtype=float)
        flight, position = ballistics.landing_point(
            self.launch_position, self.launch_velocity, self.gravity, self.radius
        )
        self.landing_time = self.launch_time + flight
        self.landing_position = position
        self.impacts += 1

    def _flight(self) -> tuple[float, np.ndarray, np.ndarray, float, np.ndarray]:
        """(launch time, position, velocity, landing time, position) of a launched ball."""
        launch_time, launch_position, launch_velocity = (
            self.launch_time, self.launch_position, self.launch_velocity
        )  # fmt: skip
        landing_time, landing_position = self.landing_time, self.landing_position
        if (
            launch_time is None or launch_position is None or launch_velocity is None
            or landing_time is None or landing_position is None
        ):  # fmt: skip
            raise RuntimeError("the ball has not been launched")
        return launch_time, launch_position, launch_velocity, landing_time, landing_position

    def update(self, t: float) -> None:
        """Advance the state machine to time t (flying -> resting)."""
        if self.state is BallState.FLYING and t >= self._flight()[3]:
            self.state = BallState.RESTING

    def _on_path(self, t: float) -> bool:
        """Whether the ball is on its fly's moving path at time t (not yet touched)."""
        return self.motion is not None and (self.launch_time is None or t < self.launch_time)

    def position(self, t: float) -> np.ndarray:
        """Ball centre at time t [m, world]."""
        if self.motion is not None and self._on_path(t):
            return self.motion.state(t)[0]
        if self.launch_time is None:
            return np.array(self.fly, dtype=float)
        launch_time, launch_position, launch_velocity, landing_time, landing = self._flight()
        if t >= landing_time:
            return landing.copy()
        elapsed = max(0.0, t - launch_time)
        return _position_at(launch_position, launch_velocity, self.gravity, elapsed)

    def velocity(self, t: float) -> np.ndarray:
        """Ball velocity at time t [m/s, world].

        The launch velocity at the impact, zero while waiting and once at rest; a moving
        fly's own velocity until its first touch.
        """
        if self.motion is not None and self._on_path(t):
            return self.motion.state(t)[1]
        if self.launch_time is None or t < self.launch_time:
            return np.zeros(3)
        launch_time, _, launch_velocity, landing_time, _ = self._flight()
        if t == launch_time:
            return launch_velocity.copy()
        if t >= landing_time:
            return np.zeros(3)
        return _velocity_at(launch_velocity, self.gravity, t - launch_time)

    def positions(self, times: np.ndarray) -> np.ndarray:
        """(n, 3) :meth:`position` at each of ``times`` [s], the same numbers, at once."""
        times = np.asarray(times, dtype=float)
        if self.motion is not None and self.launch_time is None:
            return self.motion.state(times)[0]
        if self.launch_time is None:
            return np.tile(np.asarray(self.fly, dtype=float), (len(times), 1))
        launch_time, start, velocity, landing_time, landing = self._flight()
        elapsed = times - launch_time
        tau = np.where(elapsed > 0.0, elapsed, 0.0)  # Python's max(0.0, elapsed)
        drop, squared = 0.5 * self.gravity, tau * tau
        flat = 0.5 * 0.0 * squared
        out = np.stack(
            [start[0] + velocity[0] * tau + flat, start[1] + velocity[1] * tau + flat,
             start[2] + velocity[2] * tau + drop * squared],
            axis=1,
        )  # fmt: skip
        out[times >= landing_time] = landing
        if self.motion is not None and np.any(before := times < launch_time):
            out[before] = self.motion.state(times[before])[0]
        return out

    def velocities(self, times: np.ndarray) -> np.ndarray:
        """(n, 3) :meth:`velocity` at each of ``times`` [s], the same numbers, at once."""
        times = np.asarray(times, dtype=float)
        if self.motion is not None and self.launch_time is None:
            return self.motion.state(times)[1]
        if self.launch_time is None:
            return np.zeros((len(times), 3))
        launch_time, _, velocity, landing_time, _ = self._flight()
        tau = times - launch_time
        flat = 0.0 * tau
        out = np.stack(
            [velocity[0] + flat, velocity[1] + flat, velocity[2] + self.gravity * tau], axis=1
        )
        out[times >= landing_time] = 0.0
        out[times == launch_time] = velocity
        out[times < launch_time] = 0.0
        if self.motion is not None and np.any(before := times < launch_time):
            out[before] = self.motion.state(times[before])[1]
        return out


# The ball is asked for its state at one time, a few times a control period: the
# closed forms of ballistics.position_at and velocity_at for one time, in scalars
# (NumPy's operations in its order, the zero gravity terms included, so the same bits).


def _position_at(start: np.ndarray, velocity: np.ndarray, gravity: float, tau: float) -> np.ndarray:
    """:func:`ballistics.position_at <flyswatter.model.ballistics.position_at>` at one time."""
    (s0, s1, s2), (v0, v1, v2) = start.tolist(), velocity.tolist()
    drop, squared = 0.5 * gravity, tau * tau
    flat = 0.5 * 0.0 * squared
    return np.array([s0 + v0 * tau + flat, s1 + v1 * tau + flat, s2 + v2 * tau + drop * squared])


def _velocity_at(velocity: np.ndarray, gravity: float, tau: float) -> np.ndarray:
    """:func:`ballistics.velocity_at <flyswatter.model.ballistics.velocity_at>` at one time."""
    v0, v1, v2 = velocity.tolist()
    flat = 0.0 * tau
    return np.array([v0 + flat, v1 + flat, v2 + gravity * tau])


def incoming_launch_velocity(
    impact, tip_velocity_world: np.ndarray, normal_world: np.ndarray, ball_velocity: np.ndarray
) -> np.ndarray:
    """The velocity a ball arriving at ``ball_velocity`` [m/s] leaves the plate with.

    The impact law in the frame that moves with the incoming ball: the ball's velocity
    plus the law's launch for the tip's velocity relative to it. For ``transfer`` the
    ball takes the tip's velocity, whatever it came in with (v_ball + (v_tip - v_ball));
    for ``mirror`` the relative velocity's normal part is returned with restitution e,
    v_ball + (1 + e)((v_tip - v_ball) . n) n, and the ball keeps its tangential
    velocity. At rest (v_ball = 0) both are :meth:`ImpactModel.launch_velocity`.
    """
    v_ball = np.asarray(ball_velocity, dtype=float)
    if impact.kind == "transfer":
        return np.array(tip_velocity_world, dtype=float)
    relative = np.asarray(tip_velocity_world, dtype=float) - v_ball
    return v_ball + impact.launch_velocity(relative, normal_world)


APPROACH_SPEED = 1e-6  # [m/s]: slower closing speeds are resting contact, not an impact


def resolve_impact(
    impact, ball: Ball, t: float, tip_velocity_world: np.ndarray, normal_world: np.ndarray
) -> np.ndarray | None:
    """The ball's velocity after a touch at time t, or None if it is no impact.

    A waiting ball takes the impact model's launch velocity
    (:meth:`ImpactModel.launch_velocity`); a moving fly's ball, touched the first
    time, takes the law for its incoming velocity (:func:`incoming_launch_velocity`),
    if the plate closes on it. A flying ball touched again gets
    the same law in the swatter's frame, and only if it closes on the plate:
    its normal relative velocity v_n < 0 becomes -e v_n (e = 0 for
    ``transfer``: it then moves with the plate along n; e = restitution for
    ``mirror``).

    Args:
        impact: the scenario's :class:`~flyswatter.model.scenario.ImpactModel`.
        ball: the ball, before the impact.
        t: time of the touch [s].
        tip_velocity_world: the swatter's velocity then [m/s].
        normal_world: plate normal, pointing from the plate towards the ball.
    """
    if ball.state is BallState.WAITING and ball.motion is None:
        return impact.launch_velocity(tip_velocity_world, normal_world)
    v_ball = ball.velocity(t)
    v_normal = float(np.dot(v_ball - tip_velocity_world, normal_world))
    if v_normal >= -APPROACH_SPEED:
        return None
    if ball.state is BallState.WAITING:  # a moving fly, touched for the first time
        return incoming_launch_velocity(impact, tip_velocity_world, normal_world, v_ball)
    e = impact.restitution if impact.kind == "mirror" else 0.0
    return v_ball - (1.0 + e) * v_normal * normal_world
