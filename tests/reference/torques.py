"""The torque check as it was in Python: one ``pin.rnea`` call per sample.

The reference of :class:`flyswatter.model.dynamics.InverseDynamics` (and so of
``SwatterRobot.command_torques`` and ``peak_torque_ratio``, which call it).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from flyswatter.config import UR10

DAMPING = np.asarray(UR10.joint_damping)  # [N m s/rad]


def motor_torques(model: pin.Model, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """(N, 6): RNEA of each row plus the drives' viscous friction."""
    data = model.createData()
    tau = np.array([pin.rnea(model, data, *state) for state in zip(q, qd, qdd, strict=True)])
    return tau.reshape(-1, 6) + DAMPING * qd


def command_torques(model: pin.Model, q: np.ndarray, qd: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(N - 1, 6): the torques of a joint-velocity command sequence, row k at
    (q[k+1], qd[k+1]) with the acceleration (qd[k+1] - qd[k]) / (t[k+1] - t[k])."""
    qdd = np.diff(qd, axis=0) / np.diff(t)[:, None]
    return motor_torques(model, q[1:], qd[1:], qdd)


def peak_torque_ratio(model: pin.Model, q: np.ndarray, qd: np.ndarray, t: np.ndarray) -> float:
    """max_k,i |tau_i| / limit_i of a joint-velocity command sequence (0 for fewer than 2)."""
    if len(t) < 2:
        return 0.0
    tau = command_torques(model, q, qd, t)
    return float(np.max(np.abs(tau) / np.asarray(UR10.joint_torque)))
