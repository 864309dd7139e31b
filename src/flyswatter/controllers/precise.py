"""Precise mode's tracking: the plan fed forward, the task step correcting.

The planned joint velocity is fed forward (its average over each control
period, so that the commanded motion integrates exactly to the plan), and
the report's task-priority step only corrects the remaining task error, with
the repulsion in its null space; a velocity limiter scales any command above
the UR10's speed limits back onto them.
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import UR10, WORLD, PreciseConfig
from flyswatter.controllers.base import Controller
from flyswatter.model.control import RepulsionGains
from flyswatter.model.robot import SwatterRobot
from flyswatter.planning.base import Plan
from flyswatter.trajectories.trajectory import Phase

SPEED_LIMIT = UR10.speed  # [rad/s]
_SPEED_LIMITS = np.asarray(SPEED_LIMIT, dtype=float).tolist()


class PreciseController(Controller):
    """Feed-forward tracking of a precise plan within the UR10's speed limits."""

    mode = "precise"
    use_feedforward = True
    speed_limit = SPEED_LIMIT

    def __init__(self, robot: SwatterRobot | None = None, config: PreciseConfig | None = None):
        super().__init__(robot)
        self.config = config or PreciseConfig()
        cfg = self.config
        self.task_gain = cfg.tracking.task_gain
        self.singular_value_threshold = cfg.tracking.singular_value_threshold
        # The report's gains, with the tip-base force fading like the ground forces
        # (the report's 0.1/d never fades and would push on the arm everywhere).
        self.repulsion = RepulsionGains(
            gain=cfg.tracking.repulsion_gain,
            decay=cfg.tracking.repulsion_decay,
            base_radius=WORLD.base_radius,
            base_decay=cfg.tracking.repulsion_decay,
        )

    def reference(self, plan: Plan, t: float, dt: float) -> tuple[Phase, np.ndarray, np.ndarray]:
        """The planned position at t and the average planned velocity over [t, t + dt].

        The average integrates exactly to the plan at the period's end. The
        period that contains the contact instead runs at the hit velocity
        itself, so that the swatter meets the ball with exactly the planned
        velocity (the plan's acceleration there would bias an average).
        """
        phase, q_now, _, _ = plan.motion.at_time(t)
        if t <= plan.contact_time < t + dt:
            return phase, q_now, plan.hit.qd.copy()
        _, q_next, _, _ = plan.motion.at_time(t + dt)
        return phase, q_now, (q_next - q_now) / dt

    def references(
        self, plan: Plan, times: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`reference` for many period starts at once."""
        return self.reference_rows(plan, times, dt)[:3]

    def acceleration(self, plan: Plan, t: float, dt: float) -> np.ndarray | None:
        """The planned acceleration over the period (a torque-driven arm's feed-forward).

        Its average, (qd(t + dt) - qd(t)) / dt: a torque held over the period
        changes the speed by as much as the plan does, even where the planned
        acceleration jumps within the period (a torque-limited timing's path
        acceleration is piecewise constant).
        """
        fed = super().acceleration(plan, t, dt)
        if fed is not None:
            return fed
        return self.accelerations(plan, np.array([t]), dt)[0]

    def accelerations(self, plan: Plan, times: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`acceleration` for many period starts at once."""
        start = plan.motion.sample(times)[2]
        end = plan.motion.sample(times + dt)[2]
        return (end - start) / dt

    def reference_rows(
        self, plan: Plan, times: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`references` and :meth:`accelerations` from one sampling of the plan.

        Both read the plan at the period starts and ends: sampled once here, the same
        numbers as each of them sampling for itself (the reference table's rows).
        """
        phase, q_now, qd_now, _ = plan.motion.sample(times)
        _, q_next, qd_next, _ = plan.motion.sample(times + dt)
        qd = (q_next - q_now) / dt
        contact = (times <= plan.contact_time) & (plan.contact_time < times + dt)
        qd[contact] = plan.hit.qd
        return phase, q_now, qd, (qd_next - qd_now) / dt

    def limit_velocity(self, qd: np.ndarray) -> np.ndarray:
        """Scale the command down uniformly if any joint is above its UR10 limit.

        The result is never above a limit, not even by rounding: |qd_i| /
        limit_i <= 1 exactly, as the promise's speed check reads it. The
        common case, every joint within its limit, is decided in scalars (a
        NaN fails it, and then NumPy's ratio, NaN, decides as before).
        """
        if all(abs(v) <= limit for v, limit in zip(qd.tolist(), _SPEED_LIMITS, strict=True)):
            return qd
        ratio = float(np.max(np.abs(qd) / SPEED_LIMIT))
        if ratio <= 1.0:
            return qd
        # qd / ratio can round one unit in the last place above the limit: clip it back
        return np.clip(qd / ratio, -SPEED_LIMIT, SPEED_LIMIT)
