"""The re-timing as it was: TOPP-RA's own torque constraint, one ``pin.rnea`` call from
Python per evaluation (three per grid point), and scipy's CubicSpline for the path.

The references of the batched constraint in :mod:`flyswatter.planning.precise.retiming`
and of its compiled path spline (``retiming.path_spline``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline


def torque_constraint(ta, model: pin.Model, limits: np.ndarray):
    """TOPP-RA's JointTorqueConstraint on ``pin.rnea``, limits (dof, 2), interpolated."""
    data = model.createData()
    return ta.constraint.JointTorqueConstraint(
        lambda q_, qd_, qdd_: pin.rnea(model, data, q_, qd_, qdd_),
        limits,
        np.zeros(model.nv),
        discretization_scheme=ta.constraint.DiscretizationType.Interpolation,
    )


def path_spline(knots: np.ndarray, waypoints: np.ndarray, end_slope: np.ndarray) -> CubicSpline:
    """The path's spline as the re-timing built it: natural at the start, clamped at the end."""
    return CubicSpline(knots, waypoints, bc_type=("natural", (1, end_slope)))
