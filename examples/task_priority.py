"""The report's task-priority step on its own: bring the paddle onto a hit pose.

    python examples/task_priority.py

The arm starts at the +y home pose. Every 2 ms control period computes the
five hit tasks -- the tip position and the plate normal, with the pan about
the normal left free -- and the joint velocity

    qd = J5^# x5 + (I - J5^# J5) qd_repulsion

where J5^# is the SVD inverse with the report's targeted removal of small
singular values, x5 the task errors scaled by lambda, and qd_repulsion the
ground/base repulsion, which acts only in the null space of the five tasks.
The table shows the task errors falling off as exp(-lambda t), the smallest
singular value of J5, and that the projected repulsion moves neither the tip
nor the normal (its task-space image |J5 qd_null| stays at round-off).
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD, SeedConfig
from flyswatter.model.control import (
    RepulsionGains,
    TaskSet,
    TipTarget,
    nullspace_projector,
    repulsion_velocity,
    robust_inverse,
    task_rows,
)
from flyswatter.model.robot import SwatterRobot

GOAL_POSITION = np.array([0.7, 0.2, 0.06])  # [m, world]: near the ground, where repulsion acts
GOAL_NORMAL = np.array([1.0, -1.0, 1.0]) / np.sqrt(3.0)  # the plate normal wanted
TASK_GAIN = 20.0  # lambda [1/s], the report's
GAMMA = 0.23  # the report's singular-value threshold
DURATION = 0.4  # [s]
PRINT_EVERY = 25  # periods (50 ms)


def goal_rotation(normal: np.ndarray) -> np.ndarray:
    """Some rotation whose x axis is ``normal`` (the pan about it does not matter)."""
    y = np.cross([0.0, 0.0, 1.0], normal)
    y /= np.linalg.norm(y)
    return np.column_stack([normal, y, np.cross(normal, y)])


def main() -> None:
    robot = SwatterRobot()
    gains = RepulsionGains(gain=0.1, decay=0.02, base_radius=WORLD.base_radius, base_decay=0.02)
    target = TipTarget(GOAL_POSITION, goal_rotation(GOAL_NORMAL), np.zeros(3), np.zeros(3))
    q = np.array(SeedConfig().home_positive_y)
    dt = WORLD.control_period
    print(f"{'t [s]':>6}{'|e_p| [mm]':>12}{'e_n [deg]':>11}{'min sv(J5)':>12}"
          f"{'|qd_null|':>11}{'|J5 qd_null|':>14}")  # fmt: skip
    for step in range(round(DURATION / dt) + 1):
        kin = robot.kinematics(q)
        J5, x5 = task_rows(TaskSet.HIT, kin, target, TASK_GAIN)
        J_inv = robust_inverse(J5, GAMMA)
        qd_null = nullspace_projector(J5, J_inv) @ repulsion_velocity(kin, gains)
        if step % PRINT_EVERY == 0:
            position_error = np.linalg.norm(GOAL_POSITION - kin.position)
            normal_error = np.degrees(np.arccos(np.clip(kin.normal @ GOAL_NORMAL, -1.0, 1.0)))
            print(
                f"{step * dt:>6.2f}{position_error * 1e3:>12.3f}{normal_error:>11.3f}"
                f"{np.linalg.svd(J5, compute_uv=False).min():>12.3f}"
                f"{np.linalg.norm(qd_null):>11.2e}{np.linalg.norm(J5 @ qd_null):>14.1e}"
            )
        q = q + (J_inv @ x5 + qd_null) * dt


if __name__ == "__main__":
    main()
