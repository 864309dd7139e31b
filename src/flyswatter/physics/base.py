"""The interface of a physics backend: the arm and the ball, one period at a time.

:func:`flyswatter.simulation.episode.simulate` gives a backend the joint-velocity
command of each control period and records the instants it reports back
(:class:`Instant`): the period's start, and, inside the period, a touch of
the swatter and the ball's landing. The backend owns the measured joints and
the ball; it knows nothing of planning or control.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from flyswatter.model.scenario import ImpactLaw, ImpactModel, Scenario
from flyswatter.physics.ball import BallState
from flyswatter.safety.promise import CONTRACT, Tolerances
from flyswatter.trajectories.trajectory import Phase


@dataclass(frozen=True)
class ArmAtTouch:
    """The arm's joint state during a touch, for a backend whose contact law depends on it.

    Attributes:
        q: [rad]; qd: [rad/s]; qdd: [rad/s^2].
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


@dataclass(frozen=True)
class Instant:
    """A moment of the episode to record.

    Attributes:
        t: [s]; q: the joints then [rad]; qd: their velocity then [rad/s] (in
            the kinematic backend, the period's command).
        ball_position, ball_velocity: [m, m/s, world] (at an impact, the
            velocity it leaves with).
        impact: the swatter struck the ball here.
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    ball_position: np.ndarray
    ball_velocity: np.ndarray
    impact: bool = False
    phase: Phase | None = None  # a backend that holds instants back says their period's phase


@dataclass(frozen=True)
class Instants:
    """Many moments of the episode at once, none an impact (a coast's periods), as arrays.

    Attributes:
        t: (n,) [s]; q, qd: (n, 6) [rad, rad/s]; ball_position, ball_velocity:
            (n, 3) [m, m/s, world]; as :class:`Instant`'s, row by row.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    ball_position: np.ndarray
    ball_velocity: np.ndarray


class BallOutcome(Protocol):
    """What the simulator reads of a backend's ball.

    Attributes:
        state: waiting at the fly, flying, or resting on the ground.
        impacts: swatter-ball impacts so far.
        landing_position: where its centre came down to z = radius [m], once resting.
    """

    state: BallState
    impacts: int
    landing_position: np.ndarray | None


class Physics(abc.ABC):
    """A world the arm and the ball move in.

    The backend keeps the episode's clock: period k runs from k dt to (k + 1) dt.

    Attributes:
        name: the backend's name in :data:`flyswatter.simulation.registry.PHYSICS`.
        t: the time now [s] (after :meth:`reset`, 0).
        q: the measured joints [rad].
        ball: the ball (its state, impacts and landing).
        peak_torque_ratio: a backend with motors: the largest |torque| / limit
            its joint controller asked for; None: the simulator estimates the
            torques from the record (the kinematic backend has no motors).
        touch_duration: how long a touch lasts [s]; a backend whose law depends
            on the arm (:attr:`law_depends_on_arm`) reads the arm half a touch
            after its start.
        law_depends_on_arm: whether :meth:`impact_law` changes with the arm's
            state at the touch (the arm's give, the plate's acceleration).
        tolerances: how far an episode in this backend may stray from an
            accepted plan and still keep its promise
            (:class:`~flyswatter.safety.promise.Tolerances`; by default the
            contract's, :data:`~flyswatter.safety.promise.CONTRACT`).
    """

    name: str
    t: float
    q: np.ndarray
    ball: BallOutcome
    peak_torque_ratio: float | None = None
    touch_duration: float = 0.0
    law_depends_on_arm: bool = False
    tolerances: Tolerances = CONTRACT

    @abc.abstractmethod
    def impact_law(
        self, impact: ImpactModel, gravity: float, arm: ArmAtTouch | None = None
    ) -> ImpactLaw:
        """The law this backend's contact follows for the scenario's ``impact``.

        A planner plans with it. Every backend says which law its contact
        follows: the kinematic backend applies the scenario's law exactly; an
        engine's contact only approximates it, and says how.

        Args:
            impact: the scenario's impact model.
            gravity: the scenario's gravity [m/s^2] (the ball's acceleration).
            arm: the arm's state during the touch, where known (a first plan's);
                None: the law of a plate that neither gives nor accelerates.
        """

    @abc.abstractmethod
    def reset(self, scenario: Scenario, q: np.ndarray) -> None:
        """Start an episode: the arm at rest at ``q``, the ball waiting at the fly."""

    @abc.abstractmethod
    def step(
        self, dt: float, qd: np.ndarray, phase: Phase, acceleration: np.ndarray | None = None
    ) -> list[Instant]:
        """Run the next period, [t, t + dt], with the joint-velocity command ``qd``.

        The period is in ``phase`` of the plan (the report's contact test looks
        only in the hit). ``acceleration`` is the plan's joint acceleration in
        the period [rad/s^2], for a backend whose joint controller feeds it
        forward (None: the mode has none to give).

        Returns:
            The instants to record, in time order: the period's start first.
        """

    @property
    def at_rest(self) -> bool:
        """Whether the arm has come to rest (the simulator ends no episode before).

        The kinematic arm stops the moment its command does (the default); an
        arm with inertia says when its joints have stopped.
        """
        return True

    def hold(self, dt: float, until: float) -> tuple[Instants, list[Instant]] | None:
        """Run periods of the arm commanded to rest, as many as can be run at once.

        The episode calls it where its plan is over (or the arm stopped): each
        period's command is zero, its phase done. A backend that can run such
        periods in one go (MuJoCo's quiet periods) runs them from its clock up to
        the first that it cannot, the first that starts after ``until``, or the
        first after which the ball is not flying and the arm is at rest, and
        returns their starts, and the instants of the last if it ended otherwise
        (a touch, a landing). None: it ran none, and the next runs by :meth:`step`
        (the default).
        """
        return None

    def coast(self, dt: float, until: float, samples: bool) -> Instants | None:
        """Hold the resting arm still while the ball flies, as far as it can be done at once.

        A backend that can tell in one go that the held arm will not touch the
        ball again (the kinematic one: its arm does not move) runs every
        remaining period of the flight, up to and including the landing or the
        period that reaches ``until``, and returns their instants, in time
        order: each period's start when ``samples``, and the landing. None: it
        cannot, and the periods run one at a time (the default).
        """
        return None

    def runaway(self) -> str | None:
        """Why the arm is out of its controller's hands now, or None (the default: never).

        An arm with inertia and torque-limited motors may not follow its commands (a
        command it cannot follow, a world far from the model): the episode then stops it
        with :meth:`brake`.
        """
        return None

    def brake_if_run_away(self, stop_reason: str | None) -> str | None:
        """An episode's stop reason once the arm is checked for running away.

        An arm that has run away (:meth:`runaway`) is braked, and its protective stop is the
        reason unless the episode had stopped already (``stop_reason``).
        """
        runaway = self.runaway()
        if runaway is None:
            return stop_reason
        self.brake()
        return stop_reason or f"protective stop at t={self.t:.3f} s: {runaway}"

    def brake(self) -> None:  # noqa: B027 -- a hook: most backends have nothing to do
        """Hold the arm where it is from now on, its joints' brakes on.

        The default does nothing: the arm stops the moment its command does.
        """

    def finish(self) -> list[Instant]:
        """The instants still to record when the episode ends (default: none)."""
        return []
