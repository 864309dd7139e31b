"""The tracking-controller interface shared by the seed and precise modes.

Every control period, the plan's joint reference goes through forward
kinematics to a desired tip pose and velocity (the report's joint -> task ->
joint scheme); the task-priority step of :mod:`flyswatter.control` turns the
task velocity plus lambda times the pose error into joint velocities, with
the ground and base repulsion in its null space.
"""

from __future__ import annotations

import abc

import numpy as np

from flyswatter.control import (
    RepulsionGains,
    TaskSet,
    TipTarget,
    repulsion_velocity,
    task_priority_step,
    task_rows,
)
from flyswatter.planning.base import Plan
from flyswatter.robot import SwatterRobot, TipKinematics
from flyswatter.trajectory import Phase


class Controller(abc.ABC):
    """Tracks a plan with the task-priority controller.

    Attributes:
        mode: the mode's name in :data:`flyswatter.modes.MODES`.
        task_gain, singular_value_threshold: lambda [1/s] and gamma of the
            task-priority step.
        repulsion: the null-space repulsion's gains.
        use_feedforward: add the reference joint velocity to the command
            (precise mode) or not (the report).
    """

    mode: str
    task_gain: float
    singular_value_threshold: float
    repulsion: RepulsionGains
    use_feedforward: bool = False

    def __init__(self, robot: SwatterRobot | None = None) -> None:
        self.robot = robot or SwatterRobot()

    def reference(self, plan: Plan, t: float, dt: float) -> tuple[Phase, np.ndarray, np.ndarray]:
        """(phase, q_d [rad], qd_d [rad/s]): the joint reference for [t, t + dt].

        The report's: the trajectory's position and velocity at t.
        """
        phase, q_d, qd_d, _ = plan.motion.at_time(t)
        return phase, q_d, qd_d

    def acceleration(self, plan: Plan, t: float, dt: float) -> np.ndarray | None:
        """The plan's joint acceleration to feed forward in [t, t + dt] (none in seed mode)."""
        return None

    def tasks_for(self, phase: Phase) -> TaskSet:
        """5 tasks in the hit, 6 otherwise (the report)."""
        return TaskSet.HIT if phase == Phase.HIT else TaskSet.FULL

    def command(self, plan: Plan, t: float, dt: float, q: np.ndarray) -> tuple[Phase, np.ndarray]:
        """(phase, qd) for the control period starting at t.

        With feed-forward, the reference velocity is commanded directly and
        the task step adds only the correction of the remaining task error.
        """
        phase, q_d, qd_d = self.reference(plan, t, dt)
        if phase == Phase.DONE:
            return phase, np.zeros_like(q)
        robot = self.robot
        kin_d = robot.kinematics(q_d)
        twist_d = kin_d.J_tip @ qd_d
        target = TipTarget(kin_d.position, kin_d.rotation, twist_d[:3], twist_d[3:])
        kin = robot.kinematics(q)
        J, x = task_rows(self.tasks_for(phase), kin, target, self.task_gain)
        feedforward = qd_d if self.use_feedforward else np.zeros_like(q)
        # the task step only corrects what the feed-forward leaves undone
        x = x - J @ feedforward
        secondary = self.secondary_velocity(kin, phase)
        qd = feedforward + task_priority_step(J, x, secondary, self.singular_value_threshold)
        return phase, self.limit_velocity(qd)

    def secondary_velocity(self, kin: TipKinematics, phase: Phase) -> np.ndarray:
        """The null-space task: the ground/base repulsion [rad/s]."""
        return repulsion_velocity(kin, self.repulsion)

    def limit_velocity(self, qd: np.ndarray) -> np.ndarray:
        """The joint-speed limiter applied to every command (none in seed mode)."""
        return qd
