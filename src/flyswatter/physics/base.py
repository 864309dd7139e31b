"""The interface of a physics backend: the arm and the ball, one period at a time.

:func:`flyswatter.simulation.simulate` gives a backend the joint-velocity
command of each control period and records the instants it reports back
(:class:`Instant`): the period's start, and, inside the period, a touch of
the swatter and the ball's landing. The backend owns the measured joints and
the ball; it knows nothing of planning or control.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

from flyswatter.physics.ball import Ball
from flyswatter.scenario import Scenario
from flyswatter.trajectory import Phase


@dataclass(frozen=True)
class Instant:
    """A moment of the episode to record.

    Attributes:
        t: [s]; q: the joints then [rad]; qd: the period's command [rad/s].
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


class Physics(abc.ABC):
    """A world the arm and the ball move in.

    The backend keeps the episode's clock: period k runs from k dt to (k + 1) dt.

    Attributes:
        name: the backend's name in :data:`flyswatter.modes.PHYSICS`.
        t: the time now [s] (after :meth:`reset`, 0).
        q: the measured joints [rad].
        ball: the ball (its state, impacts and landing).
    """

    name: str
    t: float
    q: np.ndarray
    ball: Ball

    @abc.abstractmethod
    def reset(self, scenario: Scenario, q: np.ndarray) -> None:
        """Start an episode: the arm at rest at ``q``, the ball waiting at the fly."""

    @abc.abstractmethod
    def step(self, dt: float, qd: np.ndarray, phase: Phase) -> list[Instant]:
        """Run the next period, [t, t + dt], with the joint-velocity command ``qd``.

        The period is in ``phase`` of the plan (the report's contact test looks
        only in the hit).

        Returns:
            The instants to record, in time order: the period's start first.
        """
