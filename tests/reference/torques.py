"""The torque check as it was in Python: one ``pin.rnea`` call per sample.

The reference of :class:`flyswatter.model.dynamics.InverseDynamics` (and so of
``SwatterRobot.command_torques`` and ``peak_torque_ratio``, which call it), and of
``InverseDynamics.command_peak``: the motion check's torques of a timeline's commands as
they were computed, the timeline sampled and differenced in NumPy and every period's
inverse dynamics evaluated.
"""

from __future__ import annotations

import math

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


def timeline_commands(
    timeline, period: float, qd_hit: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qd, t), (n + 1, 6) and (n + 1,): a timeline's velocity commands, one per control
    period, as the motion check sent them to ``SwatterRobot.peak_torque_ratio``."""
    n = math.ceil(timeline.end / period) + 1
    times = np.arange(n + 1) * period
    q = timeline.state(times)[0]
    qd = np.diff(q, axis=0) / period  # (n, 6): the command of each period
    qd[int(timeline.contact // period)] = qd_hit
    qd = np.concatenate([qd, np.zeros((1, 6))])  # at rest after the motion
    return q, qd, times


def timeline_peak_torque_ratio(robot, timeline, period: float, qd_hit: np.ndarray) -> float:
    """MotionCheck's _peak_torque_ratio as it was: the commands in NumPy, then the compiled
    per-sample peak of ``SwatterRobot.peak_torque_ratio``."""
    return robot.peak_torque_ratio(*timeline_commands(timeline, period, qd_hit))
