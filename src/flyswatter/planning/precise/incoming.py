"""A moving fly seen from one point of its path: the ball that arrives there at contact.

The perfect-information interception (:mod:`flyswatter.planning.precise.intercept`)
aims at a point p(T) of the fly's path, which the ball reaches at time T with velocity
v(T). The precise planner then plans as for a ball waiting at p(T), with two changes,
both here:

* :class:`AimedScenario` -- the scenario of that point: its fly is p(T), and it keeps
  the ball's incoming velocity and its path's vertical acceleration (zero for a
  ``constant`` fly, the scenario's gravity for a ``toss``), so that the motion check
  proves the arm clear of the *moving* ball before contact instead of a ball waiting
  at p(T) (:meth:`AimedScenario.before_contact`): the path traced back from the
  contact, whatever the motion's own contact time; a ``levy`` fly's flight as
  straight pieces, each with a bound on the fly's distance from it
  (:meth:`~flyswatter.flight.levy.LevyFlight.pieces`);
* :class:`IncomingLaw` -- the impact law for a ball that arrives with velocity v_b:
  the law applied in the frame moving with the ball, as the backends apply it
  (:func:`~flyswatter.physics.ball.incoming_launch_velocity`). For a law that
  launches along the plate's normal (``mirror``, the engine's measured law) the
  normal is along L - v_b, the velocity the impact adds, which
  :func:`launch_normals` gives the hit states; for
  ``transfer`` the ball takes the tip's velocity whatever it came in with, and the
  normal stays along the launch.

A hovering fly never meets either: the planner plans it as it always has.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flyswatter.flight.levy import PathPiece
from flyswatter.model.scenario import ImpactLaw, Scenario


@dataclass(frozen=True)
class AimedScenario(Scenario):
    """The scenario of one point of a moving fly's path: the ball arrives there at contact.

    Attributes:
        incoming: the ball's velocity when it arrives at ``fly`` [m/s, world].
        path_gravity: its path's vertical acceleration there [m/s^2] (0: a straight
            line; the scenario's gravity: a toss).
        uncertainty: a bound on the true ball's distance from this path before contact
            [m], added to ``margins.waiting_ball`` where the motion check proves the arm
            clear of it until the final approach: 0 for the true path (the reference),
            the prediction's bound for a path predicted from a sensor
            (:func:`~flyswatter.planning.precise.replanning.prediction_bound`).
        aim_time: the fly's own time [s] at which it reaches ``fly`` (used with ``pieces``).
        pieces: a path that is neither straight nor ballistic (a ``levy`` flight), as
            straight pieces in the fly's time over [0, ``aim_time``]
            (:class:`~flyswatter.flight.levy.PathPiece`); empty: the path of ``incoming``
            and ``path_gravity``.
        proven_from: the motion is proven against the path from this time on [s] (a
            plan that continues a motion under way: the arm runs the committed motion
            until then, proven when it was committed, and the path predicted now is not
            claimed to cover where the ball was before).
    """

    incoming: tuple[float, float, float] = (0.0, 0.0, 0.0)
    path_gravity: float = 0.0
    uncertainty: float = 0.0
    aim_time: float = 0.0
    pieces: tuple[PathPiece, ...] = ()
    proven_from: float = 0.0

    def before_contact(self, contact: float) -> list[tuple]:
        """The flying-ball proofs' pieces of the incoming ball over [0, contact] [s].

        Each (position at the span's start [m], velocity then [m/s], vertical
        acceleration [m/s^2], the span's start and end [s], the bound [m] on the fly's
        distance from it there). Without ``pieces`` one: the ballistic path that reaches
        ``fly`` with ``incoming`` at ``contact``, traced back to the motion's start, the
        fly's own (bound 0). With them (a ``levy`` fly's flight, in the fly's time up to
        ``aim_time``), the pieces moved so that ``aim_time`` falls at ``contact``: those
        that end before the motion's start are left out, and the first kept one is
        traced back or cut to start at 0. Either starts at ``proven_from`` instead of 0
        where that is later.
        """
        first = max(0.0, self.proven_from)
        if not self.pieces:
            g = np.array([0.0, 0.0, self.path_gravity])
            v = np.asarray(self.incoming, dtype=float)
            back = contact - first  # [s]: from the span's start to the contact
            start = self.fly_position - v * back + 0.5 * g * back * back
            return [
                (
                    np.ascontiguousarray(start),
                    np.ascontiguousarray(v - g * back),
                    float(self.path_gravity),
                    first,
                    float(contact),
                    0.0,
                )
            ]
        shift = float(contact) - self.aim_time
        kept: list[tuple] = []
        for piece in self.pieces:
            t0, t1 = piece.start + shift, piece.end + shift
            if t1 <= first:
                continue
            position = np.asarray(piece.position, dtype=float)
            velocity = np.ascontiguousarray(piece.velocity, dtype=float)
            if not kept:  # the first: from the motion's start
                position, t0 = position - velocity * (t0 - first), first
            kept.append((np.ascontiguousarray(position), velocity, 0.0, t0, t1, float(piece.bound)))
        if kept:  # the last ends at the contact itself (the shift can round it off by an ulp)
            kept[-1] = (*kept[-1][:4], float(contact), kept[-1][5])
        return kept


def launches_along_normal(law: ImpactLaw) -> bool:
    """Whether ``law`` launches the ball along the plate's normal (all but ``transfer``)."""
    return getattr(law, "kind", None) != "transfer"


@dataclass(frozen=True)
class IncomingLaw:
    """An impact law met by a ball arriving at ``incoming`` [m/s]: the law in its frame.

    Attributes:
        law: the law for a ball at rest (the scenario's or the backend's).
        incoming: the ball's velocity as it arrives [m/s, world].
    """

    law: ImpactLaw
    incoming: np.ndarray

    def launch_velocity(
        self, tip_velocity_world: np.ndarray, normal_world: np.ndarray
    ) -> np.ndarray:
        """v_b + law(v_tip - v_b) [m/s, world]; ``transfer``: the tip's velocity."""
        if not launches_along_normal(self.law):
            return np.array(tip_velocity_world, dtype=float)
        relative = np.asarray(tip_velocity_world, dtype=float) - self.incoming
        return self.incoming + self.law.launch_velocity(relative, normal_world)

    def tip_velocity_for(self, launch_velocity_world: np.ndarray) -> np.ndarray:
        """v_b + law⁻¹(L - v_b): the tip velocity that launches the incoming ball at L.

        The tip moves with the ball along the plate and adds what the law needs along
        the normal: with no tangential slip the ball keeps its tangential velocity
        whether the contact has friction or not (MuJoCo's has), as the law says.
        """
        if not launches_along_normal(self.law):
            return np.array(launch_velocity_world, dtype=float)
        added = np.asarray(launch_velocity_world, dtype=float) - self.incoming
        return self.incoming + self.law.tip_velocity_for(added)

    def normal_for(self, launch_velocity_world: np.ndarray) -> np.ndarray:
        """The plate normal that gives the launch L: along L - v_b, or L for ``transfer``."""
        launch = np.asarray(launch_velocity_world, dtype=float)
        along = launch - self.incoming if launches_along_normal(self.law) else launch
        return along / np.linalg.norm(along)


def launch_normals(law: ImpactLaw, directions: Sequence[np.ndarray], launches) -> np.ndarray:
    """(C, 3) the plate normal of each launch: its direction, or the incoming law's normal.

    Args:
        law: the law the hits are planned for.
        directions: each launch's unit direction (what a ball at rest needs).
        launches: each launch velocity [m/s, world].
    """
    if not isinstance(law, IncomingLaw):
        return np.array(directions)
    return np.array([law.normal_for(v) for v in launches])
