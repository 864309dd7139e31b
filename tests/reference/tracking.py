"""The tracking controller's step as it was in Python, one NumPy and Pinocchio call at a time.

The reference of :class:`flyswatter.controllers.tracking.CompiledTracking` (and so of
``Controller.command``, which calls it): Pinocchio's kinematics, the task rows, the
repulsion in the null space, the SVD-based task-priority step, the feed-forward and
the limiter, as ``flyswatter.model.control`` writes them.
"""

from __future__ import annotations

import numpy as np

from flyswatter.controllers.base import Controller
from flyswatter.model.control import (
    TaskSet,
    TipTarget,
    repulsion_velocity,
    task_priority_step,
    task_rows,
)


def command(
    controller: Controller,
    q: np.ndarray,
    tasks: TaskSet,
    qd_d: np.ndarray,
    position: np.ndarray,
    rotation: np.ndarray,
    twist: np.ndarray,
) -> np.ndarray:
    """qd [rad/s] of one period from q toward the reference row, as the controller made it."""
    kin = controller.robot.kinematics(q)
    target = TipTarget(position, rotation, twist[:3], twist[3:])
    J, x = task_rows(tasks, kin, target, controller.task_gain)
    secondary = repulsion_velocity(kin, controller.repulsion)
    gamma = controller.singular_value_threshold
    if not controller.use_feedforward:
        return controller.limit_velocity(task_priority_step(J, x, secondary, gamma))
    x -= J @ qd_d
    qd = qd_d + task_priority_step(J, x, secondary, gamma)
    return controller.limit_velocity(qd)
