"""The re-timing's torque constraint as it was: TOPP-RA's own, one ``pin.rnea`` call from
Python per evaluation (three per grid point).

The reference of the batched constraint in :mod:`flyswatter.planning.precise.retiming`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def torque_constraint(ta, model: pin.Model, limits: np.ndarray):
    """TOPP-RA's JointTorqueConstraint on ``pin.rnea``, limits (dof, 2), interpolated."""
    data = model.createData()
    return ta.constraint.JointTorqueConstraint(
        lambda q_, qd_, qdd_: pin.rnea(model, data, q_, qd_, qdd_),
        limits,
        np.zeros(model.nv),
        discretization_scheme=ta.constraint.DiscretizationType.Interpolation,
    )
