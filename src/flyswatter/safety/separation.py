"""The plate clear of the flying ball just after contact, proven to second order.

At contact the plate touches the ball, and with the ``transfer`` impact it
leaves it with no relative speed along the face's normal: the gap opens only
because the plate brakes (the hit's separation acceleration). A first-order
bound (:mod:`flyswatter.safety.interval_proof`) proves nothing there, since the
gap and its rate both start at zero. :class:`SeparationProof` proves it from
the gap's value, rate and curvature at samples of the planned motion and a
bound on its third derivative over each interval.

The plate is a box centred on the tip o, with axes a_k (the tip's x, the face
normal, then y and z) and half extents e_k; it lies between the two planes
a_k . (x - o) = +-e_k of each axis. So the ball (centre c, radius r) is clear
of it wherever one of

    h_k(t) = s_k a_k(t) . (c(t) - o(t)) - e_k - r,   s_k = +-1,

is not negative: the ball beyond the face's plane, or beside the plate. Each
h_k is smooth along the motion. Between samples t0 and t1 = t0 + H,

    h_k(t0 + u) >= h_k(t0) + h_k'(t0) u + h_k''(t0) u^2 / 2 - L u^3 / 6

for u in [0, H] (and the same from t1 backwards), s_k the side the ball is on
at the sample the bound starts from, and L a bound on |h_k'''| over the
interval. An interval is proven when, for some k, the bound from t0 is not
negative over its first half and, for some k, the bound from t1 over its
second half; otherwise it is split at its middle. A sample where every h_k is
negative fails.

L comes from the joints: every partial derivative of the tip's position of
order one to three in the joint angles is at most the tip's distance from the
last joint axis it involves (``reach``), and those of a unit vector turning
with the tip (each a_k) at most 1. With Omega, A and J the sums over the joints
of bounds on |qd|, |qdd| and |qddd| over the interval (the plan's motion after
contact is Ruckig's, whose jerk stays within its limits),

    |a'| <= Omega,  |a''| <= Omega^2 + A,  |a'''| <= Omega^3 + 3 A Omega + J,

and the tip's derivatives the same with each product weighted by the reach of
its last joint. The ball's centre moves ballistically (its third derivative is
zero), so with d = c - o

    |h_k'''| <= |a'''| |d| + 3 |a''| |d'| + 3 |a'| |d''| + |o'''|.

Clear is not only "not overlapping": the plate must keep falling behind the ball. With an
``opening`` a (``PreciseConfig.separation_opening``), each h_k above is replaced by
h_k - a u^2 / 2, u the time since contact (its derivatives by h_k' - a u and h_k'' - a,
its third derivative unchanged), so the gap is proven at least a u^2 / 2. The executed
arm strays from the plan by microns just after contact; a plan whose plate comes back
towards the ball, even without touching it, may have it struck twice.

The compiled core proves it (``cpp/separation.cpp``, on Pinocchio's C++ kinematics of
the model :class:`~flyswatter.model.dynamics.InverseDynamics` holds): the motion after
contact sampled, the tip's placement, velocity and classical acceleration, the gaps'
terms, the bound and the splitting, in one call per proof. ``tests/reference/`` keeps
the NumPy proof it replaced; the tests compare the two.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from flyswatter.model.dynamics import _compiled_core, doubles
from flyswatter.model.robot import SwatterRobot

MIN_INTERVAL = 1e-7  # [s]: an interval this short that is still not proven fails
# [m]: the gap at contact is zero to the hit state's rounding (a few picometres); the
# proof allows this much below zero
ROUNDING = 1e-9
JERK_SLACK = 1e-6  # relative: Ruckig's jerks may exceed the limit by rounding
MAX_ROUNDS = 64  # of splitting; each halves the unproven intervals
# the first samples, as shares of the span after contact: the gap grows as the square
# of the time since contact, so they are spaced geometrically
FIRST_SAMPLES = 0.5 ** np.arange(7, -1, -1)


class GapTerms(NamedTuple):
    """The plan's joints and the gaps' terms at some samples (arrays along the samples).

    ``dot``, ``rate`` and ``curvature`` are (N, 3): a_k . d and its first two time
    derivatives, for each of the plate's axes; ``d0`` and ``d1`` are |d| and |d'| (N,),
    d the ball's centre from the tip.
    """

    qd: np.ndarray
    qdd: np.ndarray
    dot: np.ndarray
    rate: np.ndarray
    curvature: np.ndarray
    d0: np.ndarray
    d1: np.ndarray


class SeparationProof:
    """Proves that the plate stays clear of the flying ball just after contact.

    Args:
        robot: the model (its tip frame is the plate's centre and axes).
        reach: (6,) no point of the plate is farther than this from joint i's axis [m].
        jerk: (6,) the planned motion's jerk limits after contact [rad/s^3].
        half_extents: (3,) the plate's half extents along the tip's axes [m].
        ball_radius: [m].
        opening: [m/s^2] the gap is proven at least opening u^2 / 2 at u [s] after contact
            (``PreciseConfig.separation_opening``; zero: only not below zero).
    """

    def __init__(
        self,
        robot: SwatterRobot,
        reach: np.ndarray,
        jerk: np.ndarray,
        half_extents: np.ndarray,
        ball_radius: float,
        opening: float,
    ) -> None:
        self.robot = robot
        self.opening = float(opening)
        self.reach = np.asarray(reach, float)
        self.jerk = np.asarray(jerk, float) * (1.0 + JERK_SLACK)
        self.offset = np.asarray(half_extents, float) + float(ball_radius)
        tip = robot.model.frames[robot.tip_frame_id]
        self._core: Any = _compiled_core().SeparationProof(
            dynamics=robot.dynamics._core,
            tip_joint=int(tip.parentJoint),
            tip_rotation=doubles(tip.placement.rotation),
            tip_translation=doubles(tip.placement.translation),
            reach=doubles(self.reach),
            jerk=doubles(self.jerk),
            offset=doubles(self.offset),
            first_samples=doubles(FIRST_SAMPLES),
            rounding=ROUNDING,
            min_interval=MIN_INTERVAL,
            max_rounds=MAX_ROUNDS,
            opening=self.opening,
        )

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

        Clear by the opening margin: the gap at least ``opening`` u^2 / 2, u after contact.

        The time is the first sample found where the plate and the ball overlap, or the
        start of an interval that could not be proven.

        Args:
            pieces: the planned motion after contact, in order: trajectories (each with
                its compiled form, ``compiled()``), then at rest.
            contact: the contact instant [s] (the first piece starts there).
            until: the end of the span proven [s].
            fly: the ball's centre at contact [m, world].
            launch: its velocity just after contact [m/s, world].
            gravity: [m/s^2] along world z.
        """
        flight = (doubles(fly), doubles(launch), float(gravity))
        failure = self._core.prove(_compiled(pieces), float(contact), float(until), *flight)
        return None if failure is None else float(failure)

    def gap_terms(
        self,
        pieces: tuple,
        contact: float,
        times: np.ndarray,
        fly: np.ndarray,
        launch: np.ndarray,
        gravity: float,
    ) -> GapTerms:
        """The joints and the gaps' terms at ``times`` [s]: what the proof is made of."""
        flight = (doubles(fly), doubles(launch), float(gravity))
        return GapTerms(
            *self._core.values(_compiled(pieces), float(contact), doubles(times), *flight)
        )

    def third_derivative_bound(
        self,
        pieces: tuple,
        contact: float,
        t0: float,
        t1: float,
        fly: np.ndarray,
        launch: np.ndarray,
        gravity: float,
    ) -> float:
        """The proof's bound on every |h_k'''| over [t0, t1], from its ends [m/s^3]."""
        flight = (doubles(fly), doubles(launch), float(gravity))
        bound = self._core.third_derivative_bound(
            _compiled(pieces), float(contact), float(t0), float(t1), *flight
        )
        return float(bound)


def cubic_minimum(g, rate, curvature, L, span) -> np.ndarray:
    """min over u in [0, span] of g + rate u + curvature u^2 / 2 - L u^3 / 6 (L > 0).

    Elementwise over broadcast arrays, by the proof's own (compiled) evaluation: the
    ends and the stationary points inside.
    """
    arrays = np.broadcast_arrays(*(np.asarray(x, float) for x in (g, rate, curvature, L, span)))
    lowest = _compiled_core().cubic_minimum(*(doubles(x.ravel()) for x in arrays))
    return np.asarray(lowest).reshape(arrays[0].shape)


def _compiled(pieces: tuple) -> list:
    """The compiled forms of the motion's pieces."""
    return [piece.compiled() for piece in pieces]
