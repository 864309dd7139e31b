"""What the sensor-driven planning saw and decided, for a person to look at afterwards.

:class:`~flyswatter.planning.precise.replanning.Replanning` plans a moving fly from the
sensor's observations, at the :data:`~flyswatter.planning.precise.replanning.
MIN_OBSERVATIONS`-th arrival and then every few more. :class:`Sightings` keeps what it
worked from and what each planning call decided: the observations themselves and, per
call, the estimate it planned on (mean position and velocity, position covariance), the
interception it aimed at (the ball centre on the predicted path at the planned contact)
with the prediction's bound there, and whether the plan was committed. The viewer, the
HTML replay and the ROS 2 bag draw it beside the fly's true path (the record's ball
before the touch); the episode's result carries it (:attr:`~flyswatter.simulation.result.
EpisodeResult.sightings`), not its JSON. A hovering fly, or one planned on its true path,
has none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flyswatter.flight.estimators import Estimator, transition
from flyswatter.flight.sensor import Observations

ARRAY_PREFIX = "sightings_"  # the names of :meth:`Sightings.arrays` in the episode record
PATH_POINTS = 40  # points along a call's predicted path, as it is drawn
REFUSED_SPAN = 0.3  # [s]: a refused call aimed nowhere; its path is drawn this far ahead


@dataclass(frozen=True)
class PlanningCall:
    """One planning call of the replanning rule: the estimate it planned on, its aim.

    Attributes:
        time: when the call's last observation arrived, and planning began [s].
        effect: when its plan would take effect: ``time`` plus the planning budget [s].
        estimate_time: the time the estimate is of, its last observation's
            measurement time [s] (before ``time`` by the sensor's latency).
        position, velocity: the estimate's mean at ``estimate_time`` [m, m/s, world], (3,).
        acceleration: the estimator's model's known acceleration [m/s^2], (3,):
            zero for a ``constant`` fly, gravity for a ``toss``.
        covariance: the estimate's state covariance at ``estimate_time``, (6, 6), in the
            estimators' order (x, y, z, vx, vy, vz) [m^2, m^2/s, m^2/s^2].
        aim: the ball centre on the predicted path at the planned contact [m, world],
            (3,); None when the call's plan was refused.
        contact_time: the planned contact [s]; None when refused.
        bound: the prediction's bound at that aim [m] (the waiting ball's margin
            was widened by it); None when refused.
        committed: whether the plan was committed in place of the last one.
    """

    time: float
    effect: float
    estimate_time: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    covariance: np.ndarray
    aim: np.ndarray | None
    contact_time: float | None
    bound: float | None
    committed: bool

    @classmethod
    def of(
        cls,
        estimator: Estimator,
        arrival: float,
        effect: float,
        acceleration: np.ndarray,
        contact_time: float | None,
        bound: float | None,
        committed: bool,
    ) -> PlanningCall:
        """The call made at ``arrival`` on ``estimator``'s state, aiming at ``contact_time``.

        ``contact_time`` and ``bound`` are None for a call whose plan was refused.
        """
        assert estimator.time is not None
        mean = np.array(estimator.mean, float)
        call = cls(
            time=float(arrival),
            effect=float(effect),
            estimate_time=float(estimator.time),
            position=mean[:3],
            velocity=mean[3:],
            acceleration=np.array(acceleration, float),
            covariance=np.array(estimator.covariance, float),
            aim=None,
            contact_time=None,
            bound=None if contact_time is None else bound,
            committed=committed,
        )
        if contact_time is None:
            return call
        contact = float(contact_time)
        aim = call.predicted(np.array([contact]))[0]
        return PlanningCall(**{**call.__dict__, "aim": aim, "contact_time": contact})

    def predicted(self, times: np.ndarray) -> np.ndarray:
        """The estimate's predicted path at ``times`` [s], along its model [m], (N, 3)."""
        dt = np.asarray(times, float)[:, None] - self.estimate_time
        return self.position + self.velocity * dt + 0.5 * self.acceleration * dt * dt

    def path_times(self, points: int = PATH_POINTS) -> np.ndarray:
        """Times [s] along the predicted path as it is drawn: from the estimate to the aim.

        A refused call aimed nowhere: its path runs :data:`REFUSED_SPAN` ahead.
        """
        stop = self.estimate_time + REFUSED_SPAN if self.contact_time is None else self.contact_time
        return np.linspace(self.estimate_time, max(stop, self.estimate_time), points)

    def spread(self, times: np.ndarray) -> np.ndarray:
        """The predicted position's largest standard deviation at ``times`` [s] [m], (N,).

        The estimate's covariance carried along its model, F(dt) P F(dt)^T (a known
        acceleration adds no uncertainty), its position block's largest eigenvalue.
        """
        out = []
        for dt in np.asarray(times, float) - self.estimate_time:
            F = transition(float(dt))
            position = (F @ self.covariance @ F.T)[:3, :3]
            out.append(math.sqrt(max(float(np.linalg.eigvalsh(position)[-1]), 0.0)))
        return np.array(out)


@dataclass(frozen=True)
class Sightings:
    """The observations a sensor-planned fly was planned from, and every planning call.

    Attributes:
        observations: the sensor's observations, in arrival order (all of the planning
            horizon's, also those that arrived after the last call).
        calls: the planning calls, in time order, committed or refused.
        sigmas: the standard deviations the prediction's bound spans (the planner's
            :data:`~flyswatter.planning.precise.replanning.BOUND_SIGMAS`).
    """

    observations: Observations
    calls: tuple[PlanningCall, ...]
    sigmas: float

    def bound_along(self, call: PlanningCall, times: np.ndarray) -> np.ndarray:
        """The bound [m] on the true ball's distance from ``call``'s path at ``times`` [s].

        :attr:`sigmas` times its :meth:`~PlanningCall.spread`, (N,): the tube the viewer
        draws; the planner's bound at the aim (:attr:`PlanningCall.bound`) is its worse end
        over the span from the last observation to the contact.
        """
        return self.sigmas * call.spread(times)

    @property
    def committed(self) -> PlanningCall | None:
        """The last committed call: the plan the episode ran (None: none was)."""
        return next((call for call in reversed(self.calls) if call.committed), None)

    def arrays(self) -> dict[str, np.ndarray]:
        """The sightings as named arrays (no objects), for the episode record's npz.

        Each name has :data:`ARRAY_PREFIX`: ``sigmas`` (); the observations'
        ``measured_at`` and ``arrives_at`` (M,) and ``position`` (M, 3); per call
        ``call_time``, ``call_effect``, ``call_estimate_time`` (C,), ``call_position``,
        ``call_velocity``, ``call_acceleration`` (C, 3), ``call_covariance`` (C, 6, 6),
        ``call_aim`` (C, 3), ``call_contact_time`` and ``call_bound`` (C,), NaN for a
        refused call, and ``call_committed`` (C,) bool. :meth:`from_arrays` reads them back.
        """
        calls = self.calls
        nan3 = np.full(3, np.nan)

        def stack(values: list, shape: tuple[int, ...]) -> np.ndarray:
            return np.array(values, float).reshape(len(calls), *shape)

        named = {
            "sigmas": np.array(self.sigmas, float),
            "measured_at": np.asarray(self.observations.measured_at, float),
            "arrives_at": np.asarray(self.observations.arrives_at, float),
            "position": np.asarray(self.observations.position, float).reshape(-1, 3),
            "call_time": stack([c.time for c in calls], ()),
            "call_effect": stack([c.effect for c in calls], ()),
            "call_estimate_time": stack([c.estimate_time for c in calls], ()),
            "call_position": stack([c.position for c in calls], (3,)),
            "call_velocity": stack([c.velocity for c in calls], (3,)),
            "call_acceleration": stack([c.acceleration for c in calls], (3,)),
            "call_covariance": stack([c.covariance for c in calls], (6, 6)),
            "call_aim": stack([nan3 if c.aim is None else c.aim for c in calls], (3,)),
            "call_contact_time": stack(
                [math.nan if c.contact_time is None else c.contact_time for c in calls], ()
            ),
            "call_bound": stack([math.nan if c.bound is None else c.bound for c in calls], ()),
            "call_committed": np.array([c.committed for c in calls], bool),
        }
        return {ARRAY_PREFIX + name: value for name, value in named.items()}

    @classmethod
    def from_arrays(cls, arrays) -> Sightings | None:
        """The sightings of :meth:`arrays`' names in ``arrays`` (a mapping, an open npz).

        None when they hold none (a hovering fly's record). Raises KeyError where some
        but not all of the names are there, ValueError where their shapes disagree.
        """
        if ARRAY_PREFIX + "sigmas" not in arrays:
            return None

        def get(name: str) -> np.ndarray:
            return np.asarray(arrays[ARRAY_PREFIX + name])

        def optional(value: float) -> float | None:
            return None if math.isnan(value) else value

        observations = Observations(
            get("measured_at").astype(float),
            get("arrives_at").astype(float),
            get("position").astype(float).reshape(-1, 3),
        )
        columns = [
            get(name)
            for name in ("call_time", "call_effect", "call_estimate_time", "call_position",
                         "call_velocity", "call_acceleration", "call_covariance", "call_aim",
                         "call_contact_time", "call_bound", "call_committed")
        ]  # fmt: skip
        if len({len(column) for column in columns}) > 1:
            raise ValueError("the sightings' planning calls have arrays of different lengths")
        calls = []
        for row in zip(*columns, strict=True):
            time, effect, estimate, position, velocity, acceleration, covariance = row[:7]
            aim, contact, bound, committed = row[7:]
            calls.append(
                PlanningCall(
                    time=float(time),
                    effect=float(effect),
                    estimate_time=float(estimate),
                    position=np.array(position, float),
                    velocity=np.array(velocity, float),
                    acceleration=np.array(acceleration, float),
                    covariance=np.array(covariance, float).reshape(6, 6),
                    aim=None if np.isnan(aim).any() else np.array(aim, float),
                    contact_time=optional(float(contact)),
                    bound=optional(float(bound)),
                    committed=bool(committed),
                )
            )
        return cls(observations, tuple(calls), float(get("sigmas")))

    def seen_by(self, t: float) -> Observations:
        """The observations that had arrived by ``t`` [s]."""
        return self.observations.arrived_by(t)

    def calls_by(self, t: float) -> tuple[PlanningCall, ...]:
        """The planning calls begun by ``t`` [s]."""
        return tuple(call for call in self.calls if call.time <= t)


def launch_point(fly, sightings: Sightings | None) -> np.ndarray:
    """Where the planned flight starts [m, world]: the fly, or the committed aim.

    For a fly planned from the sensor's observations the launch is from the ball centre
    on the committed estimate's predicted path at the planned contact, not from its start.
    """
    committed = None if sightings is None else sightings.committed
    if committed is None or committed.aim is None:
        return np.asarray(fly, float)
    return np.asarray(committed.aim, float)
