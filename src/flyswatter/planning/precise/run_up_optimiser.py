"""An optimised run-up to one hit state: a direct transcription solved by SLSQP.

A low fly hit from below needs the paddle to come up to it fast, and a
time-optimal approach under the acceleration box swings an elbow or a wrist
through the ground on its way. :class:`RunUpOptimiser` looks for a run-up
shaped by the arm's own dynamics instead: from rest at a pose it chooses to
the exact hit state, solved by SLSQP (``scipy``);
:class:`~flyswatter.planning.precise.run_ups.RunUpSearch` runs it on a few hit
states of the fine grid.

* **Motion.** The joint accelerations are piecewise linear in time over
  ``SEGMENTS`` equal pieces of a fixed duration T
  (:class:`~flyswatter.trajectories.path_timing.AccelerationSpline`), so that positions and
  speeds are exact polynomials, linear in the unknowns (the rest pose q0 and
  the knot accelerations). The run-up starts at rest with
  zero acceleration and ends at the hit's pose and velocity: 18 linear
  equalities. Its last acceleration is free, within ``END_ACCELERATION_SHARE``
  of Ruckig's box (the brake after contact starts from it), and makes the plate
  fall behind the ball along the normal by the planner's separation
  acceleration (one linear inequality).
* **Constraints**, at ``SAMPLES_PER_SEGMENT`` instants of every piece: the
  motors' torques (Pinocchio's RNEA with the swatter and the drives' rotor
  inertia and friction, Earth gravity) within ``TORQUE_SHARE`` of the torques a
  plan may use (the UR10's less the feedback's headroom),
  with their analytical derivatives (``computeRNEADerivatives``); the joint
  speeds within ``SPEED_SHARE`` of the planning speeds (linear; the positions
  within the joint ranges at the knots); the lowest point of every collision object
  (:meth:`ClearanceMonitor.critical_points`, with its point Jacobian) above a
  clearance s; and the plate clear of the waiting ball before contact, by
  ``BALL_CLEARANCE`` or, near the contact, by ``BALL_APPROACH_SHARE`` of the
  distance its hit speed along the normal covers in the time left.
* **Objective.** Maximise s, up to ``TARGET_CLEARANCE``; a tiny penalty on the
  accelerations keeps the run-up smooth. The first guess is Ruckig's approach
  from the planner's start to the hit state, stretched to T.

The accelerations are continuous, so the jerk is bounded, but neither they nor
the jerk are held to Ruckig's box, and a run-up can go far beyond it; the
torques, not the box, bound it. The sampled constraints only guide
the search: the planner builds the whole motion
(Ruckig from the start to q0, the run-up, the brake and the return) and checks
it like any other, with :class:`AccelerationSpline`'s exact speed and
acceleration bounds and position extrema.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from flyswatter.config import UR10, WORLD, PreciseConfig
from flyswatter.model import ur_kinematics
from flyswatter.model.robot import SwatterRobot
from flyswatter.planning.precise.verdicts import TORQUE_MARGIN, torque_limit
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.trajectories.path_timing import AccelerationSpline
from flyswatter.trajectories.ruckig_motion import KinematicLimits
from flyswatter.trajectories.trajectory import JointTrajectory

SEGMENTS = 20  # pieces of linear acceleration
SAMPLES_PER_SEGMENT = 3  # constraint instants per piece (its start, and two inside)
# of the torques a plan may use (the UR10's less the feedback's headroom), sampled (the
# checks allow 0.995 of them as executed)
TORQUE_SHARE = 0.99
TARGET_CLEARANCE = 0.015  # [m]: s is not pushed beyond this (the checks want 0.01)
SMOOTHING = 1e-9  # weight of the accelerations' squares [m per (rad/s^2)^2]
MAX_ITERATIONS = 300
END_ACCELERATION_SHARE = 0.9  # of Ruckig's box, for the acceleration at the hit
SPEED_SHARE = 0.995  # of the planning speeds, sampled (the checks bound them exactly)
# Before contact the plate keeps this far from the waiting ball [m], or, nearer the
# contact, this share of the distance its hit speed would cover in the time left.
BALL_CLEARANCE = 0.02
BALL_APPROACH_SHARE = 0.5
BALL_SLACK_TIME = 0.05  # [s]: the ball's gap, like the ground's, must exceed s, up to here


@dataclass(frozen=True)
class RunUp:
    """One optimised run-up: the motion, and how close it came.

    Attributes:
        motion: the spline (at rest at its start).
        lowest: its smallest sampled ground clearance [m].
        lowest_object: the collision object that comes lowest.
        torque_ratio: its largest sampled torque over the limits.
        iterations: SLSQP's.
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
        """Whether SLSQP ended within the checks' torque margin (it may stop short)."""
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
        self.damping = np.asarray(UR10.joint_damping, float)
        self.lower = np.asarray(UR10.position_lower, float)
        self.upper = np.asarray(UR10.position_upper, float)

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
        """The best run-up of ``duration`` [s] found from ``guess`` (a motion from rest).

        Args:
            guess: the first guess, stretched to ``duration``.
            q_hit: the hit pose [rad].
            qd_hit: the hit velocity [rad/s].
            separation: :meth:`separation`'s (row, bound) for the hit's acceleration.
            ball: the waiting ball's centre [m] and the plate's speed towards it at
                the hit [m/s].
            duration: [s].
        """
        pieces = SEGMENTS
        knots_t = np.linspace(0.0, duration, pieces + 1)
        stretch = guess.duration / duration
        end_box = END_ACCELERATION_SHARE * np.asarray(self.limits.acceleration, float)
        a_guess = guess.sample(knots_t * stretch)[2] * stretch**2
        a_guess[-1] = np.clip(a_guess[-1], -end_box, end_box)
        q0_guess = guess.at_time(0.0)[0]
        basis = _Basis(duration, pieces, SAMPLES_PER_SEGMENT)
        n_a = (pieces + 1) * 6
        last = slice(n_a, n_a + 6)

        def states(x):
            a = x[6 : 6 + n_a].reshape(pieces + 1, 6)
            return x[:6] + basis.q @ a, basis.v @ a, basis.a @ a

        def objective(x):
            return -x[-1] + SMOOTHING * float(np.sum(x[6 : 6 + n_a] ** 2))

        def objective_grad(x):
            g = np.zeros_like(x)
            g[6 : 6 + n_a] = 2 * SMOOTHING * x[6 : 6 + n_a]
            g[-1] = -1.0
            return g

        cache: dict[bytes, tuple] = {}

        def nonlinear(x):
            key = x.tobytes()
            if key not in cache:
                cache.clear()
                cache[key] = self._nonlinear(x, basis, states, n_a, ball)
            return cache[key]

        lin_eq, lin_eq_b = basis.equalities(q_hit, qd_hit, n_a)
        speed = np.maximum(SPEED_SHARE * np.asarray(self.limits.velocity), np.abs(qd_hit))
        lin_in, lin_in_b = basis.inequalities(speed, self.lower, self.upper, n_a)
        row, bound = separation
        apart = np.zeros((1, lin_in.shape[1]))
        apart[0, last] = -row
        lin_in, lin_in_b = np.concatenate([lin_in, apart]), np.concatenate([lin_in_b, [-bound]])
        constraints = [
            {"type": "eq", "fun": lambda x: lin_eq @ x - lin_eq_b, "jac": lambda x: lin_eq},
            {"type": "ineq", "fun": lambda x: lin_in @ x - lin_in_b, "jac": lambda x: lin_in},
            {"type": "ineq", "fun": lambda x: nonlinear(x)[0], "jac": lambda x: nonlinear(x)[1]},
        ]
        x0 = np.concatenate([q0_guess, a_guess.ravel(), [-0.5]])
        bounds = [(None, None)] * (6 + n_a) + [(-1.0, TARGET_CLEARANCE)]
        for k, limit in enumerate(end_box):
            bounds[last.start + k] = (-limit, limit)
        result = minimize(
            objective, x0, jac=objective_grad, method="SLSQP", bounds=bounds,
            constraints=constraints, options={"maxiter": MAX_ITERATIONS, "ftol": 1e-9},
        )  # fmt: skip
        a = result.x[6 : 6 + n_a].reshape(pieces + 1, 6).copy()
        # the equalities, exactly: the first knot at rest, the hit velocity by the least
        # change of the inner knots, the hit pose by the start pose
        a[0] = 0.0
        a[-1] = np.clip(a[-1], -end_box, end_box)
        inner = basis.v[-1, 1:-1]
        a[1:-1] += np.outer(inner / (inner @ inner), qd_hit - basis.v[-1] @ a)
        motion = AccelerationSpline(q_hit - basis.q[-1] @ a, duration, a)
        return self.measure(motion, basis.times, int(result.nit))

    def measure(self, motion: AccelerationSpline, times: np.ndarray, iterations: int) -> RunUp:
        """How low and how hard ``motion`` goes at ``times`` [s]."""
        q, qd, qdd = motion.sample(times)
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

    def _nonlinear(
        self, x, basis: _Basis, states, n_a: int, ball: tuple[np.ndarray, float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """The torque, ground and ball constraints (>= 0) and their Jacobian."""
        q, qd, qdd = states(x)
        s = x[-1]
        model, data = self.robot.model, self.robot.data
        values, rows = [], []
        n = len(x)
        for j in range(len(basis.times)):
            pin.computeRNEADerivatives(model, data, q[j], qd[j], qdd[j])
            tau = data.tau.copy() + self.damping * qd[j]
            d_q, d_v = data.dtau_dq.copy(), data.dtau_dv.copy() + np.diag(self.damping)
            d_a = data.M.copy()
            d_a = np.triu(d_a) + np.triu(d_a, 1).T  # Pinocchio fills the upper triangle
            grad = np.zeros((6, n))
            grad[:, :6] = d_q
            a_cols = np.kron(basis.q[j], d_q) + np.kron(basis.v[j], d_v) + np.kron(basis.a[j], d_a)
            grad[:, 6 : 6 + n_a] = a_cols
            values.extend([self.torque - tau, self.torque + tau])
            rows.extend([-grad, grad])
            ground, _ = self.monitor.critical_points(q[j])
            for joint, point, height in ground:
                g = basis.pose_row(j, self.monitor.point_jacobian(joint, point)[2], n)
                g[-1] = -1.0
                values.append(np.array([height - s]))
                rows.append(g[None])
            if j < len(basis.times) - 1:
                gap, dgap = self._ball_gap(ball[0])
                left = basis.times[-1] - basis.times[j]
                need = min(BALL_APPROACH_SHARE * ball[1] * left, BALL_CLEARANCE)
                share = min(1.0, left / BALL_SLACK_TIME)  # of s, fading out at the contact
                g = basis.pose_row(j, dgap, n)
                g[-1] = -share
                values.append(np.array([gap - need - share * s]))
                rows.append(g[None])
        return np.concatenate(values), np.concatenate(rows)

    def _ball_gap(self, centre: np.ndarray) -> tuple[float, np.ndarray]:
        """The plate's distance to the waiting ball [m], and its gradient in q.

        At the q of the last :meth:`ClearanceMonitor.critical_points` call, whose
        placements and Jacobians it reads.
        """
        monitor = self.monitor
        plate = self.robot.collision_data.oMg[monitor.plate_index]
        local = np.clip(
            plate.rotation.T @ (centre - plate.translation),
            -monitor.plate_half_extents, monitor.plate_half_extents,
        )  # fmt: skip
        point = plate.rotation @ local + plate.translation
        offset = centre - point
        distance = float(np.linalg.norm(offset))
        if distance == 0.0:
            return -WORLD.ball_radius, np.zeros(6)
        joint = self.robot.collision_model.geometryObjects[monitor.plate_index].parentJoint
        return distance - WORLD.ball_radius, -(offset / distance) @ monitor.point_jacobian(
            joint, point
        )


class _Basis:
    """q, qd, qdd at the sample instants as linear maps of the knot accelerations.

    For a scalar joint starting at rest at 0: q(t_j) = Q[j] @ a, qd = V[j] @ a,
    qdd = A[j] @ a; the same maps hold for every joint (the unknowns' columns).
    """

    def __init__(self, duration: float, pieces: int, per_piece: int) -> None:
        self.per_piece = per_piece
        self.times = np.linspace(0.0, duration, pieces * per_piece + 1)
        unit = [AccelerationSpline(np.zeros(6), duration, np.repeat(e[:, None], 6, axis=1))
                for e in np.eye(pieces + 1)]  # fmt: skip
        samples = [u.sample(self.times) for u in unit]
        self.q = np.stack([s[0][:, 0] for s in samples], axis=1)  # (M, P + 1)
        self.v = np.stack([s[1][:, 0] for s in samples], axis=1)
        self.a = np.stack([s[2][:, 0] for s in samples], axis=1)

    def pose_row(self, j: int, gradient: np.ndarray, n: int) -> np.ndarray:
        """(n,) the unknowns' row of a function of q at sample j whose q-gradient is given."""
        row = np.zeros(n)
        row[:6] = gradient
        row[6 : 6 + 6 * len(self.q[j])] = np.kron(self.q[j], gradient)
        return row

    def equalities(self, q_hit, qd_hit, n_a: int) -> tuple[np.ndarray, np.ndarray]:
        """A x = b: the end state is the hit's, the first knot's acceleration is zero."""
        n = 6 + n_a + 1
        eye = np.eye(6)
        end_q, end_v, first = np.zeros((6, n)), np.zeros((6, n)), np.zeros((6, n))
        end_q[:, :6] = eye
        end_q[:, 6 : 6 + n_a] = np.kron(self.q[-1], eye)
        end_v[:, 6 : 6 + n_a] = np.kron(self.v[-1], eye)
        first[:, 6:12] = eye
        return np.concatenate([end_q, end_v, first]), np.concatenate([q_hit, qd_hit, np.zeros(6)])

    def inequalities(self, speed, lower, upper, n_a: int) -> tuple[np.ndarray, np.ndarray]:
        """G x >= h: speeds within the limits at every sample, positions at the knots.

        (The joint ranges are wide, +-2 pi and the elbow's +-pi, and the checks
        bound the positions exactly.)
        """
        n = 6 + n_a + 1
        eye = np.eye(6)
        rows, h = [], []
        for j in range(len(self.times)):
            v = np.zeros((6, n))
            v[:, 6 : 6 + n_a] = np.kron(self.v[j], eye)
            rows.extend([-v, v])
            h.extend([-speed, -speed])
            if j % self.per_piece == 0:
                q = np.zeros((6, n))
                q[:, :6] = eye
                q[:, 6 : 6 + n_a] = np.kron(self.q[j], eye)
                rows.extend([q, -q])
                h.extend([lower, -upper])
        return np.concatenate(rows), np.concatenate(h)
