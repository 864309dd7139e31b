"""Precise mode's time scaling as it was: toppra's TOPP-RA from Python, the reference of the
compiled :class:`~flyswatter.planning.precise.time_scaling.TorqueTimeScaling`.

The same problem as :class:`~flyswatter.planning.precise.retiming.TorqueRetiming` set it:
toppra's ``JointVelocityConstraint`` and a ``JointTorqueConstraint`` whose coefficients come
from :class:`~flyswatter.model.dynamics.InverseDynamics` in three batched calls, in the
interpolation discretisation, timed by ``TOPPRA(...).compute_parameterization(0, end)``
with toppra's default solver (its Seidel LP, the only one installed).
"""

from __future__ import annotations

import functools
import logging
import warnings

import numpy as np
from scipy.interpolate import CubicSpline

from flyswatter.model.dynamics import InverseDynamics


@functools.cache
def toppra():
    """toppra, imported quietly: it imports matplotlib's pyplot, and logs its failures."""
    plotting = logging.getLogger("matplotlib")
    level = plotting.level
    plotting.setLevel(logging.CRITICAL)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import toppra as ta
            import toppra.algorithm
            import toppra.constraint
    finally:
        plotting.setLevel(level)
    logging.getLogger("toppra").setLevel(logging.CRITICAL)
    # TOPPRA looks the optional solvers' packages up on the file system for every problem
    # (most of its set-up time on a small grid); the answer does not change within a run
    solvers = ta.solverwrapper.available_solvers(output_msg=False)
    ta.solverwrapper.available_solvers = lambda output_msg=True: solvers
    return ta


@functools.cache
def batched_torque_constraint():
    """toppra's joint torque constraint with its inverse dynamics in three batched calls.

    toppra's own :class:`JointTorqueConstraint` calls its ``inv_dyn`` three times per grid
    point, from Python; this one takes an :class:`InverseDynamics` and evaluates the same
    coefficients over the whole grid in three calls: ``c = tau(p, 0, 0)``,
    ``a = tau(p, 0, p') - c`` and ``b = tau(p, p', p'') - c``, the torque along the path
    being ``a s'' + b s'^2 + c``. Dry friction is not supported (toppra adds it to ``c``).
    """
    ta = toppra()
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    class BatchedJointTorqueConstraint(ta.constraint.JointTorqueConstraint):
        def compute_constraint_params(self, path, gridpoints):
            if path.dof != self.get_dof():
                raise ValueError(f"constraint dof {self.get_dof()} != path dof {path.dof}")
            if np.any(self.fs_coef != 0.0):
                raise ValueError("the batched torque constraint has no dry friction")
            p, ps, pss = path.eval(gridpoints), path.evald(gridpoints), path.evaldd(gridpoints)
            zero = np.zeros_like(p)
            dof = path.dof
            F = np.concatenate([np.eye(dof), -np.eye(dof)])
            g = np.concatenate([self.tau_lim[:, 1], -self.tau_lim[:, 0]])
            dynamics = self.inv_dyn
            c = dynamics.torques(p, zero, zero)
            a = dynamics.torques(p, zero, ps) - c
            b = dynamics.torques(p, ps, pss) - c
            if self.discretization_type == ta.constraint.DiscretizationType.Collocation:
                return a, b, c, F, g, None, None
            return canlinear_colloc_to_interpolate(
                a, b, c, F, g, None, None, gridpoints, identical=True
            )

    return BatchedJointTorqueConstraint


class ToppraScaling:
    """toppra's time scaling for one set of limits: velocity and torque (nv, 2) each."""

    def __init__(self, dynamics: InverseDynamics, velocity: np.ndarray, torque: np.ndarray):
        ta = toppra()
        self.constraints = [
            ta.constraint.JointVelocityConstraint(np.asarray(velocity, float)),
            batched_torque_constraint()(
                dynamics,
                np.asarray(torque, float),
                np.zeros(dynamics.nv),
                discretization_scheme=ta.constraint.DiscretizationType.Interpolation,
            ),
        ]

    def speeds(
        self, knots: np.ndarray, waypoints: np.ndarray, bc_type, gridpoints: np.ndarray, end: float
    ) -> tuple[CubicSpline, np.ndarray | None]:
        """toppra's spline through the waypoints and its path speeds from rest to ``end``.

        The speeds are ``compute_parameterization``'s, as they come (None, or NaN where its
        forward pass fails).
        """
        ta = toppra()
        geometric = ta.SplineInterpolator(knots, waypoints, bc_type=bc_type)
        problem = ta.algorithm.TOPPRA(self.constraints, geometric, gridpoints=gridpoints)
        return geometric.cspl, problem.compute_parameterization(0.0, end)[1]
