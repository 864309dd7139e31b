"""The controller interface shared by the seed and precise modes.

A controller *plans* once (scenario in, :class:`Plan` out: ballistic
solution, hit state, joint motion) and then, every control period, turns
the measured joint positions into a joint-velocity command with the
task-priority step of :mod:`flyswatter.control`. The simulator, the CLI, the
viewer and the tests see only this interface.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import numpy as np

from flyswatter.ballistics import BallisticSolution
from flyswatter.contact import ContactModel
from flyswatter.control import (
    RepulsionGains,
    TaskSet,
    TipTarget,
    repulsion_velocity,
    task_priority_step,
    task_rows,
)
from flyswatter.hit import HitState
from flyswatter.promise import Promise
from flyswatter.robot import SwatterRobot, TipKinematics
from flyswatter.scenario import Scenario
from flyswatter.trajectory import MotionSequence, Phase

MODES: tuple[str, ...] = ("seed", "precise")


@dataclass(frozen=True)
class Plan:
    """Everything planned before the arm moves.

    Attributes:
        ballistic: the launch the ball needs.
        hit: the arm's state at contact.
        motion: setup, hit and return as joint trajectories.
        contact_time: planned time of the impact [s from start].
        q_start: the arm's configuration at t = 0 [rad].
        diagnostics: planner-specific numbers (residuals, branch, ...).
    """

    ballistic: BallisticSolution
    hit: HitState
    motion: MotionSequence
    contact_time: float
    q_start: np.ndarray
    diagnostics: dict = field(default_factory=dict)


class Controller(abc.ABC):
    """Plans a swat and tracks it with the task-priority controller."""

    mode: str
    #: lambda [1/s] and gamma of the task-priority step
    task_gain: float
    singular_value_threshold: float
    repulsion: RepulsionGains

    def __init__(self, robot: SwatterRobot | None = None) -> None:
        self.robot = robot or SwatterRobot()

    @abc.abstractmethod
    def plan(self, scenario: Scenario) -> Plan:
        """Plan the swat.

        Raises:
            UnreachableError: when no feasible hit exists (precise mode).
        """

    @abc.abstractmethod
    def start_configuration(self, scenario: Scenario) -> np.ndarray:
        """The arm's configuration at t = 0 [rad]."""

    #: add the reference joint velocity to the command (precise mode) or not (the report)
    use_feedforward: bool = False

    def reference(self, plan: Plan, t: float, dt: float) -> tuple[Phase, np.ndarray, np.ndarray]:
        """(phase, q_d [rad], qd_d [rad/s]): the joint reference for [t, t + dt].

        The report's: the trajectory's position and velocity at t.
        """
        phase, q_d, qd_d, _ = plan.motion.at_time(t)
        return phase, q_d, qd_d

    def tasks_for(self, phase: Phase) -> TaskSet:
        """5 tasks in the hit, 6 otherwise (the report)."""
        return TaskSet.HIT if phase == Phase.HIT else TaskSet.FULL

    def command(self, plan: Plan, t: float, dt: float, q: np.ndarray) -> tuple[Phase, np.ndarray]:
        """(phase, qd) for the control period starting at t.

        The joint reference goes through forward kinematics to a desired tip
        pose and velocity (the report's joint -> task -> joint scheme); the
        task-priority step turns the task velocity plus lambda times the pose
        error into joint velocities, with the repulsion in the null space.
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

    @abc.abstractmethod
    def contact_model(self) -> ContactModel:
        """How this mode decides that the swatter touches the ball."""

    def limit_velocity(self, qd: np.ndarray) -> np.ndarray:
        """The joint-speed limiter applied to every command (none in seed mode)."""
        return qd

    def promise(self) -> Promise | None:
        """What an accepted plan of this controller promises (None: nothing, the seed)."""
        return None


def make_controller(mode: str, robot: SwatterRobot | None = None) -> Controller:
    """The controller of ``mode`` ("seed" or "precise")."""
    from flyswatter.errors import InvalidScenarioError

    if mode == "seed":
        from flyswatter.controllers.seed import SeedController

        return SeedController(robot)
    if mode == "precise":
        from flyswatter.controllers.precise import PreciseController

        return PreciseController(robot)
    raise InvalidScenarioError(f"mode {mode!r} is unknown; use one of {', '.join(MODES)}")
