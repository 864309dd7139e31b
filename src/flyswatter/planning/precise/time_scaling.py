"""Time-optimal path speeds under joint speed and torque limits, in the compiled core.

:class:`TorqueTimeScaling` times a path as TOPP-RA does (reachability analysis:
the sets of controllable squared path speeds x = s'^2 backwards from the end,
then the greedy forward pass that keeps x the largest controllable), with the
joint speeds bounding x at each grid point and the motors' torques
a s'' + b s'^2 + c bounded in the interpolation discretisation (at each grid
point and at the next one, reached with the stage's s''). It is the algorithm
of the ``toppra`` package for those two constraints, with toppra's Seidel LP at
each stage, its tolerances, clipping and retries, computed in C++ with the same
floating-point operations in the same order, so that the speeds are toppra's:
the tests compare the two (``tests/reference/toppra_scaling.py``).

The torque coefficients come from the core's inverse dynamics (Pinocchio's
RNEA) at the grid points, from the path's configurations and derivatives
there, which Python evaluates from the path's spline in three vectorised
calls: one call into the core per path.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import PPoly

from flyswatter.model.dynamics import InverseDynamics, _compiled_core


class TorqueTimeScaling:
    """TOPP-RA's time scaling for one inverse dynamics and its limits.

    Args:
        dynamics: the torques that ``torque`` bounds.
        velocity: (nv, 2) joint speed limits [rad/s], lower then upper.
        torque: (nv, 2) torque limits [N m], lower then upper.
    """

    def __init__(self, dynamics: InverseDynamics, velocity: np.ndarray, torque: np.ndarray):
        self._core = _compiled_core().TimeScaling(
            dynamics._core,
            np.ascontiguousarray(velocity, float),
            np.ascontiguousarray(torque, float),
        )

    def speeds(self, path: PPoly, gridpoints: np.ndarray, end_speed: float) -> np.ndarray | None:
        """The path speeds s' at ``gridpoints`` from rest to ``end_speed``; None if none.

        The path's derivatives are its spline's ``derivative()`` splines, as TOPP-RA
        evaluates them; the end speed is squared as it squares it (Python's float power,
        which rounds some squares otherwise than ``end_speed * end_speed``).
        """
        grid = np.ascontiguousarray(gridpoints, float)
        first = path.derivative()
        second = first.derivative()
        p, dp, ddp = (np.ascontiguousarray(f(grid), float) for f in (path, first, second))
        return self._core.speeds(p, dp, ddp, grid, float(end_speed) ** 2)
