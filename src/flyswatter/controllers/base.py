"""The tracking-controller interface shared by the seed and precise modes.

Every control period, the plan's joint reference goes through forward
kinematics to a desired tip pose and velocity (the report's joint -> task ->
joint scheme); the task-priority step of :mod:`flyswatter.model.control` turns the
task velocity plus lambda times the pose error into joint velocities, with
the ground and base repulsion in its null space.
"""

from __future__ import annotations

import abc
import functools
from dataclasses import dataclass

import numpy as np

from flyswatter.controllers.tracking import CompiledTracking
from flyswatter.model import ur_kinematics
from flyswatter.model.control import RepulsionGains, TaskSet
from flyswatter.model.geometry import T_TOOL0_TIP
from flyswatter.model.robot import SwatterRobot
from flyswatter.planning.base import Plan
from flyswatter.trajectories.trajectory import Phase


@dataclass(frozen=True)
class ReferenceTable:
    """A plan's reference at every period start t_k = k dt, and the tip target it gives.

    Row k: ``phase`` (int), the joint velocity reference ``qd`` [rad/s], the
    reference configuration's tip ``position`` [m] and ``rotation``, its tip
    ``twist`` J_tip qd (linear; angular) [m/s, rad/s], and the acceleration to
    feed forward (None: the mode feeds none). The tip's come from the
    closed-form kinematics (:mod:`flyswatter.model.ur_kinematics`), all rows at once.
    """

    plan: Plan
    dt: float
    phase: np.ndarray
    qd: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray | None


class Controller(abc.ABC):
    """Tracks a plan with the task-priority controller.

    Attributes:
        mode: the mode's name in :data:`flyswatter.simulation.registry.MODES`.
        task_gain, singular_value_threshold: lambda [1/s] and gamma of the
            task-priority step.
        repulsion: the null-space repulsion's gains.
        use_feedforward: add the reference joint velocity to the command
            (precise mode) or not (the report).
        speed_limit: the joint speeds :meth:`limit_velocity` scales every
            command back onto (None: no limiter).
    """

    mode: str
    task_gain: float
    singular_value_threshold: float
    repulsion: RepulsionGains
    use_feedforward: bool = False
    speed_limit: np.ndarray | None = None  # [rad/s]: the limiter's (None: no limiter)

    def __init__(self, robot: SwatterRobot | None = None) -> None:
        self.robot = robot or SwatterRobot()
        self._table: ReferenceTable | None = None

    def reference(self, plan: Plan, t: float, dt: float) -> tuple[Phase, np.ndarray, np.ndarray]:
        """(phase, q_d [rad], qd_d [rad/s]): the joint reference for [t, t + dt].

        The report's: the trajectory's position and velocity at t.
        """
        phase, q_d, qd_d, _ = plan.motion.at_time(t)
        return phase, q_d, qd_d

    def references(
        self, plan: Plan, times: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`reference` for many period starts at once: (phases, q_d, qd_d)."""
        phase, q_d, qd_d, _ = plan.motion.sample(times)
        return phase, q_d, qd_d

    def accelerations(self, plan: Plan, times: np.ndarray, dt: float) -> np.ndarray | None:
        """:meth:`acceleration` for many period starts at once."""
        return None

    def reference_rows(
        self, plan: Plan, times: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """(phases, q_d, qd_d, accelerations): :meth:`references` and :meth:`accelerations`.

        A controller whose two read the same samples of the plan overrides this to take
        them once.
        """
        return (*self.references(plan, times, dt), self.accelerations(plan, times, dt))

    def table(self, plan: Plan, dt: float) -> ReferenceTable:
        """The plan's reference on the control grid t_k = k dt, until it ends (cached)."""
        cached = self._table
        if cached is not None and cached.plan is plan and cached.dt == dt:
            return cached
        times = np.arange(int(np.ceil(plan.motion.duration / dt)) + 1) * dt
        phase, q_d, qd_d, accelerations = self.reference_rows(plan, times, dt)
        tip = ur_kinematics.link_placements(q_d)["tool0"] @ T_TOOL0_TIP
        twist = ur_kinematics.point_velocities(q_d, qd_d, T_TOOL0_TIP[:3, 3])
        # contiguous rows: each period hands its row to the compiled step as it is
        position, rotation = (
            np.ascontiguousarray(tip[:, :3, 3]),
            np.ascontiguousarray(tip[:, :3, :3]),
        )
        self._table = ReferenceTable(
            plan, dt, phase, qd_d, position, rotation, twist, accelerations
        )
        return self._table

    def acceleration(self, plan: Plan, t: float, dt: float) -> np.ndarray | None:
        """The plan's joint acceleration to feed forward in [t, t + dt] (none in seed mode)."""
        row = self._row(plan, t, dt)
        if row is None or row[0].acceleration is None:
            return None
        return row[0].acceleration[row[1]]

    def _row(self, plan: Plan, t: float, dt: float) -> tuple[ReferenceTable, int] | None:
        """(the plan's table, the row of t) when t is on its grid, else None."""
        k = round(t / dt)
        table = self.table(plan, dt)
        if abs(t - k * dt) > 1e-12 * max(1.0, t) or not 0 <= k < len(table.phase):
            return None
        return table, k

    def tasks_for(self, phase: Phase) -> TaskSet:
        """5 tasks in the hit, 6 otherwise (the report)."""
        return TaskSet.HIT if phase == Phase.HIT else TaskSet.FULL

    def command(self, plan: Plan, t: float, dt: float, q: np.ndarray) -> tuple[Phase, np.ndarray]:
        """(phase, qd) for the control period starting at t.

        With feed-forward, the reference velocity is commanded directly and
        the task step adds only the correction of the remaining task error.
        On the control grid (t = k dt) the reference and its tip target come
        from the plan's :meth:`table`; elsewhere they are computed for t. The
        step itself (kinematics, task rows, repulsion, task-priority step,
        limiter) is one call into the compiled core (:attr:`tracking`).
        """
        row = self._row(plan, t, dt)
        if row is None:
            phase, q_d, qd_d = self.reference(plan, t, dt)
            if phase == Phase.DONE:
                return phase, np.zeros_like(q)
            kin_d = self.robot.kinematics(q_d)
            position, rotation, twist = kin_d.position, kin_d.rotation, kin_d.J_tip @ qd_d
        else:
            table, k = row
            phase, qd_d = Phase(int(table.phase[k])), table.qd[k]
            if phase == Phase.DONE:
                return phase, np.zeros_like(q)
            position, rotation, twist = table.position[k], table.rotation[k], table.twist[k]
        qd = self.tracking.command(q, self.tasks_for(phase), qd_d, position, rotation, twist)
        return phase, qd

    @functools.cached_property
    def tracking(self) -> CompiledTracking:
        """The compiled step of this controller's mode: its gains, feed-forward and limiter."""
        return CompiledTracking(
            self.robot, self.task_gain, self.singular_value_threshold, self.repulsion,
            self.use_feedforward, self.speed_limit,
        )  # fmt: skip

    def limit_velocity(self, qd: np.ndarray) -> np.ndarray:
        """The joint-speed limiter applied to every command (none in seed mode).

        The compiled step applies it (:attr:`speed_limit`); this is its rule.
        """
        return qd
