"""An optimised run-up to one hit state: a direct transcription solved by IPOPT.

A low fly hit from below needs the paddle to come up to it fast, and a
time-optimal approach under the acceleration box swings an elbow or a wrist
through the ground on its way. :class:`RunUpOptimiser` looks for a run-up
shaped by the arm's own dynamics instead: from rest at a pose it chooses to
the exact hit state, solved by IPOPT through CasADi with exact first and
second derivatives (:mod:`flyswatter.planning.precise.run_up_model`);
:class:`~flyswatter.planning.precise.run_ups.RunUpSearch` runs it on a few hit
states of the fine grid.

* **Motion.** The joint accelerations are piecewise linear in time over
  ``SEGMENTS`` equal pieces of a duration T the solver chooses in
  ``DURATION_RANGE``
  (:class:`~flyswatter.trajectories.path_timing.AccelerationSpline`). The
  unknowns are every knot's (q, qd, qdd), T and the clearance s; each piece's
  end state is an exact polynomial of its start knot, the next acceleration and
  T (the continuity equalities), and every other constraint involves one
  piece's two knots and T, so that the problem is sparse. The run-up starts at
  rest with zero acceleration and ends at the hit's pose and velocity. Its last
  acceleration is free, within ``END_ACCELERATION_SHARE`` of Ruckig's box (the
  brake after contact starts from it, and first takes it to zero at the jerk
  limit: the speed it gains meanwhile stays within the limits), and makes the
  plate fall behind the ball along the normal by the planner's separation
  acceleration.
* **Constraints**, at ``SAMPLES_PER_SEGMENT`` instants of every piece: the
  motors' torques (RNEA with the swatter and the drives' rotor inertia and
  friction, Earth gravity) within ``TORQUE_SHARE`` of the torques a plan may use
  (the UR10's less the feedback's headroom); the joint speeds, at
  ``SPEED_SAMPLES_PER_SEGMENT`` instants and the knots, within ``SPEED_SHARE``
  of the planning speeds (the positions within the joint ranges at the knots);
  the plate's corners, the handle's rims and the ``SLOTS`` lowest hull vertices
  of every mesh (at the first guess) above s; the plate clear of the waiting
  ball before contact, by ``BALL_CLEARANCE`` or, near the contact, by
  ``BALL_APPROACH_SHARE`` of the distance its hit speed along the normal covers
  in the time left; the handle and the wrists' bounding spheres by
  ``ARM_CLEARANCE``, less near the contact alike. Which vertices are lowest
  changes with the motion: with ``ROUNDS`` above one they are chosen again at
  each solution, and the problem solved again from it.
* **Objective.** Maximise s, up to ``TARGET_CLEARANCE``; a tiny penalty on the
  accelerations keeps the run-up smooth.

The problem's structure is the same for every hit state, so IPOPT's problem
is built once per optimiser (the separation, the ball and the vertices are its
parameters, the hit state and the speeds its bounds).
The accelerations are continuous, so the jerk is bounded, but neither they nor
the jerk are held to Ruckig's box; the torques, not the box, bound them. The
sampled constraints only guide the search: the planner builds the whole motion
(Ruckig from the start to q0, the run-up, the brake and the return) and checks
it like any other, with :class:`AccelerationSpline`'s exact speed and
acceleration bounds and position extrema.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from flyswatter.config import UR10, PreciseConfig
from flyswatter.model import ur_kinematics
from flyswatter.model.robot import SwatterRobot
from flyswatter.planning.precise.run_up_model import WRISTS, RunUpModel, mesh_heights
from flyswatter.planning.precise.verdicts import TORQUE_MARGIN, torque_limit
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.trajectories.path_timing import AccelerationSpline
from flyswatter.trajectories.ruckig_motion import KinematicLimits
from flyswatter.trajectories.trajectory import JointTrajectory

SEGMENTS = 12  # pieces of linear acceleration
SAMPLES_PER_SEGMENT = 3  # torque, ground and ball instants per piece (its start, two inside)
SPEED_SAMPLES_PER_SEGMENT = 8  # speed instants per piece (they are cheap: linear for a T)
DURATION_RANGE = (0.1, 0.9)  # [s], the run-up's length
SLOTS = 3  # the lowest hull vertices of each mesh held above s, per instant
ROUNDS = 1  # solves per run-up: more choose the lowest vertices again at each solution
# of the torques a plan may use (the UR10's less the feedback's headroom), sampled (the
# checks allow 0.995 of them as executed)
TORQUE_SHARE = 0.97
TARGET_CLEARANCE = 0.015  # [m]: s is not pushed beyond this (the checks want 0.01)
SMOOTHING = 1e-9  # weight of the accelerations' squares [m per (rad/s^2)^2]
MAX_ITERATIONS = 100  # IPOPT's, per solve
END_ACCELERATION_SHARE = 0.9  # of Ruckig's box, for the acceleration at the hit
SPEED_SHARE = 0.995  # of the planning speeds, sampled (the checks bound them exactly)
# Before contact the plate keeps this far from the waiting ball [m], or, nearer the
# contact, this share of the distance its hit speed would cover in the time left.
BALL_CLEARANCE = 0.02
ARM_CLEARANCE = 0.015  # [m], the handle's and the wrists' (the checks want 0.01)
BALL_APPROACH_SHARE = 0.5
BALL_SLACK_TIME = 0.05  # [s]: the ball's gap, like the ground's, must exceed s, up to here
MEASURE_PERIOD = 0.002  # [s]: a run-up's lowest point and torques are measured this often


@dataclass(frozen=True)
class RunUp:
    """One optimised run-up: the motion, and how close it came.

    Attributes:
        motion: the spline (at rest at its start).
        lowest: its smallest ground clearance, every ``MEASURE_PERIOD`` [m].
        lowest_object: the collision object that comes lowest.
        torque_ratio: its largest torque over the limits, every ``MEASURE_PERIOD``.
        iterations: IPOPT's, over all rounds.
        torque_limit: the largest torque ratio the checks allow a plan
            (:func:`~flyswatter.planning.precise.verdicts.torque_limit`).
    """

    motion: AccelerationSpline
    lowest: float
    lowest_object: str
    torque_ratio: float
    iterations: int
    torque_limit: float = TORQUE_MARGIN

    @property
    def within_torques(self) -> bool:
        """Whether the run-up is within the checks' torque margin (IPOPT may stop short)."""
        return self.torque_ratio <= self.torque_limit


class RunUpOptimiser:
    """Direct transcription of a run-up to one hit state (see the module's text)."""

    def __init__(
        self,
        robot: SwatterRobot,
        monitor: ClearanceMonitor,
        config: PreciseConfig,
        limits: KinematicLimits,
    ) -> None:
        self.robot, self.monitor, self.config, self.limits = robot, monitor, config, limits
        share = TORQUE_SHARE * (1.0 - config.torque_headroom)
        self.torque = share * np.asarray(UR10.torque, float)
        self.lower = np.asarray(UR10.position_lower, float)
        self.upper = np.asarray(UR10.position_upper, float)
        self.basis = _Basis(SEGMENTS, 1)

    @cached_property
    def model(self) -> RunUpModel:
        """The CasADi functions of the robot's model."""
        return RunUpModel(self.robot, self.monitor).with_slots(SLOTS)

    def separation(
        self, q_hit: np.ndarray, qd_hit: np.ndarray, normal: np.ndarray, gravity: float
    ) -> tuple[np.ndarray, float]:
        """(row, bound): ``row @ qdd_hit <= bound`` makes the plate fall behind the ball.

        The tip's acceleration along the normal, J qdd + bias, is the ball's
        (gravity's share) less the separation acceleration of
        :meth:`~flyswatter.planning.precise.motions.HitMotions.hit_acceleration`.
        """
        _, J, bias, _ = self.robot.tip_acceleration_terms(q_hit, qd_hit)
        separation = self.config.separation_acceleration + max(0.0, gravity * normal[2])
        return normal @ J[:3], float(gravity * normal[2] - separation - normal @ bias)

    def __call__(
        self,
        guess: JointTrajectory,
        q_hit: np.ndarray,
        qd_hit: np.ndarray,
        separation: tuple[np.ndarray, float],
        ball: tuple[np.ndarray, float],
        duration: float,
    ) -> RunUp:
        """The best run-up found from ``guess`` (a motion from rest), first ``duration`` long.

        Args:
            guess: the first guess, stretched to ``duration``.
            q_hit: the hit pose [rad].
            qd_hit: the hit velocity [rad/s].
            separation: :meth:`separation`'s (row, bound) for the hit's acceleration.
            ball: the waiting ball's centre [m] and the plate's speed towards it at
                the hit [m/s].
            duration: the first guess of the run-up's length [s].
        """
        stretch = guess.duration / duration
        end_box = END_ACCELERATION_SHARE * np.asarray(self.limits.acceleration, float)
        a = guess.sample(np.linspace(0.0, guess.duration, SEGMENTS + 1))[2] * stretch**2
        # the guess's accelerations, stretched, made a spline that ends at the hit state
        first = self._spline(a, duration, q_hit, qd_hit, end_box)
        start = self.measure(first, 0)
        x = np.concatenate([np.hstack([first.p, first.v, first.knots]).ravel(),
                            [duration, start.lowest - 1e-3]])  # fmt: skip
        speed = np.maximum(SPEED_SHARE * np.asarray(self.limits.velocity), np.abs(qd_hit))
        lbx, ubx = self._variable_bounds(q_hit, qd_hit, speed, end_box)
        x = np.clip(x, lbx, ubx)
        row, bound = separation
        fixed = np.concatenate([row, [bound], ball[0], [ball[1]]])
        lbg, ubg = self.constraint_bounds(speed)
        iterations = 0
        for _ in range(ROUNDS):
            points = self._lowest_vertices(x)
            solved = self.solver(
                x0=x, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                p=np.concatenate([fixed, points.ravel(order="F")]),
            )  # fmt: skip
            iterations += int(self.solver.stats()["iter_count"])
            x = np.asarray(solved["x"]).ravel()
            if np.array_equal(self._lowest_vertices(x), points):
                break
        a = x[:-2].reshape(SEGMENTS + 1, 18)[:, 12:]
        return self.measure(self._spline(a, float(x[-2]), q_hit, qd_hit, end_box), iterations)

    def measure(self, motion: AccelerationSpline, iterations: int) -> RunUp:
        """How low and how hard ``motion`` goes, every ``MEASURE_PERIOD``."""
        count = int(np.ceil(motion.duration / MEASURE_PERIOD)) + 1
        q, qd, qdd = motion.sample(np.linspace(0.0, motion.duration, count))
        peak = self.robot.dynamics.peak(q, qd, qdd)
        heights = self.monitor.ground_heights(ur_kinematics.link_placements(q))
        lowest = np.unravel_index(int(np.argmin(heights)), heights.shape)
        return RunUp(
            motion,
            float(heights[lowest]),
            self.monitor.ground_names[lowest[1]],
            peak.ratio,
            iterations,
            torque_limit(self.config),
        )

    def _variable_bounds(self, q_hit, qd_hit, speed, end_box) -> tuple[np.ndarray, np.ndarray]:
        """The unknowns' bounds: at rest at the start, the hit state at the end, the ranges."""
        lower = np.tile(np.concatenate([self.lower, -speed, np.full(6, -np.inf)]), SEGMENTS + 1)
        upper = np.tile(np.concatenate([self.upper, speed, np.full(6, np.inf)]), SEGMENTS + 1)
        lower[6:18] = upper[6:18] = 0.0  # at rest
        last = 18 * SEGMENTS
        lower[last : last + 12] = upper[last : last + 12] = np.concatenate([q_hit, qd_hit])
        lower[last + 12 :], upper[last + 12 :] = -end_box, end_box
        return (
            np.concatenate([lower, [DURATION_RANGE[0], -1.0]]),
            np.concatenate([upper, [DURATION_RANGE[1], TARGET_CLEARANCE]]),
        )

    def _instants(self, x: np.ndarray) -> np.ndarray:
        """(M, 6) q at the constraint instants of the unknowns x."""
        knots = x[:-2].reshape(SEGMENTS + 1, 18)
        h = x[-2] / SEGMENTS
        q = []
        for k in range(SEGMENTS):
            for sigma in np.arange(SAMPLES_PER_SEGMENT) / SAMPLES_PER_SEGMENT:
                q.append(_piece(knots[k], knots[k + 1, 12:], h, sigma, np)[0])
        return np.array([*q, knots[-1, :6]])

    def _lowest_vertices(self, x: np.ndarray) -> np.ndarray:
        """(3, points) the height points at every instant: each mesh's lowest at x."""
        model = self.model
        columns = []
        for qj in self._instants(x):
            heights = mesh_heights(model, self.robot, qj)
            for (_, local), z in zip(model.meshes, heights, strict=True):
                columns.append(local[np.sort(np.argsort(z, kind="stable")[:SLOTS])])
            columns.append(model.fixed.T)
        return np.concatenate(columns).T

    def constraint_bounds(self, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of the constraints, in :attr:`solver`'s order.

        Args:
            speed: (6,) the joint speeds' bounds [rad/s].
        """
        n, points = SEGMENTS * SAMPLES_PER_SEGMENT + 1, len(self.model.point_joints)
        speeds = SEGMENTS * (SPEED_SAMPLES_PER_SEGMENT - 1)
        clear = n * points + (n - 1) * (2 + WRISTS)  # the ground, the plate's and arm's gaps
        lower = [np.zeros(12 * SEGMENTS), np.array([-np.inf]), -speed, np.tile(-self.torque, n),
                 np.tile(-speed, speeds), np.zeros(clear)]  # fmt: skip
        upper = [np.zeros(12 * SEGMENTS), np.zeros(1), speed, np.tile(self.torque, n),
                 np.tile(speed, speeds), np.full(clear, np.inf)]  # fmt: skip
        return np.concatenate(lower), np.concatenate(upper)

    @cached_property
    def solver(self) -> ca.Function:
        """IPOPT's problem, built once.

        The unknowns: each knot's (q, qd, qdd), then T and s; the parameters: the
        separation's (row, bound), the ball's centre and approach speed, the height
        points of every instant. The constraints: the pieces' continuity, the
        separation, the torques, the speeds inside the pieces, the heights, the
        ball's gap. Each but the separation involves one piece's two knots and T.
        """
        model = self.model
        x = ca.SX.sym("x", 18 * (SEGMENTS + 1) + 2)
        T, s = x[-2], x[-1]
        h = T / SEGMENTS
        knots = [x[18 * k : 18 * (k + 1)] for k in range(SEGMENTS + 1)]
        n, points = SEGMENTS * SAMPLES_PER_SEGMENT + 1, len(model.point_joints)
        p = ca.SX.sym("p", 11 + 3 * n * points)
        row, bound, centre, approach = p[:6], p[6], p[7:10], p[10]
        continuity, torques, speeds, ground, ball, arm = [], [], [], [], [], []
        for k in range(SEGMENTS):
            a_next = knots[k + 1][12:]
            q_end, v_end, _ = _piece(knots[k], a_next, h, 1.0, ca)
            continuity += [knots[k + 1][:6] - q_end, knots[k + 1][6:12] - v_end]
            for i in range(1, SPEED_SAMPLES_PER_SEGMENT):
                speeds.append(_piece(knots[k], a_next, h, i / SPEED_SAMPLES_PER_SEGMENT, ca)[1])
            for i in range(SAMPLES_PER_SEGMENT):
                j = k * SAMPLES_PER_SEGMENT + i
                q, v, a = _piece(knots[k], a_next, h, i / SAMPLES_PER_SEGMENT, ca)
                torques.append(model.torques(q, v, a))
                ground.append(
                    model.heights(
                        q, ca.reshape(p[11 + 3 * points * j : 11 + 3 * points * (j + 1)], 3, points)
                    )
                    - s
                )
                left = T * (1.0 - j / (n - 1))
                need = ca.fmin(BALL_APPROACH_SHARE * approach * left, BALL_CLEARANCE)
                share = ca.fmin(1.0, left / BALL_SLACK_TIME)
                ball.append(model.ball_gap(q, centre) - need - share * s)
                arm_need = ca.fmin(BALL_APPROACH_SHARE * approach * left, ARM_CLEARANCE)
                arm.append(model.arm_gaps(q, centre) - arm_need)
        last = knots[-1]
        torques.append(model.torques(last[:6], last[6:12], last[12:]))
        ground.append(
            model.heights(last[:6], ca.reshape(p[11 + 3 * points * (n - 1) :], 3, points)) - s
        )
        # the brake from the hit first takes the acceleration to zero at the jerk limit
        jerk = ca.DM(np.asarray(self.limits.jerk, float))
        braked = last[6:12] + last[12:] * ca.fabs(last[12:]) / (2 * jerk)
        g = ca.vertcat(
            *continuity,
            ca.dot(row, last[12:]) - bound,
            braked,
            *torques,
            *speeds,
            *ground,
            *ball,
            *arm,
        )
        accelerations = ca.vertcat(*(knot[12:] for knot in knots))
        f = (-s + SMOOTHING * ca.sumsqr(accelerations)) / TARGET_CLEARANCE
        options: dict[str, Any] = {
            "print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.max_iter": MAX_ITERATIONS, "ipopt.tol": 1e-4, "ipopt.mu_strategy": "adaptive",
            "ipopt.acceptable_tol": 1e-2, "ipopt.acceptable_iter": 3,
            "ipopt.constr_viol_tol": 1e-7, "ipopt.acceptable_constr_viol_tol": 1e-6,
        }  # fmt: skip
        return ca.nlpsol("run_up", "ipopt", {"x": x, "p": p, "f": f, "g": g}, options)

    def _spline(self, a, T: float, q_hit, qd_hit, end_box) -> AccelerationSpline:
        """The spline of knot accelerations ``a`` over T [s], its end state and rest exact.

        The first knot at rest, the last within the box, the hit velocity by the
        least change of the inner knots, the hit pose by the start pose.
        """
        basis = self.basis
        a = np.array(a, float)
        a[0] = 0.0
        a[-1] = np.clip(a[-1], -end_box, end_box)
        inner = basis.v[-1, 1:-1]
        a[1:-1] += np.outer(inner / (inner @ inner), qd_hit / T - basis.v[-1] @ a)
        return AccelerationSpline(q_hit - T**2 * basis.q[-1] @ a, T, a)


def _piece(knot, a_next, h, sigma: float, lib):
    """(q, qd, qdd) at the share ``sigma`` of a piece of length h from a knot's state.

    ``knot`` is (q, qd, qdd) at the piece's start, ``a_next`` the next knot's
    acceleration; ``lib`` is NumPy or CasADi.
    """
    q, v, a = knot[:6], knot[6:12], knot[12:18]
    tau = sigma * h
    jerk = (a_next - a) / h
    return (
        q + v * tau + a * tau**2 / 2 + jerk * tau**3 / 6,
        v + a * tau + jerk * tau**2 / 2,
        a + jerk * tau,
    )


class _Basis:
    """q, qd, qdd at instants of a run-up of unit length, as linear maps of its knots.

    For a scalar joint starting at rest at 0: q(t_j) = Q[j] @ a, qd = V[j] @ a,
    qdd = A[j] @ a; the same maps hold for every joint. A run-up of length T has
    q = T^2 Q a and qd = T V a at the instants T t_j.
    """

    def __init__(self, pieces: int, per_piece: int) -> None:
        self.times = np.linspace(0.0, 1.0, pieces * per_piece + 1)
        unit = [AccelerationSpline(np.zeros(6), 1.0, np.repeat(e[:, None], 6, axis=1))
                for e in np.eye(pieces + 1)]  # fmt: skip
        samples = [u.sample(self.times) for u in unit]
        self.q = np.stack([s[0][:, 0] for s in samples], axis=1)  # (M, P + 1)
        self.v = np.stack([s[1][:, 0] for s in samples], axis=1)
        self.a = np.stack([s[2][:, 0] for s in samples], axis=1)
