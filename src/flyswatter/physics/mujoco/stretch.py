"""Stretches of a MuJoCo episode's plan periods, run in the compiled core.

While the plan runs, most periods of a MuJoCo episode need no Python code:
the controller's command from the plan's reference table (the compiled
tracking step), the safety filter's certificate covering it, and a quiet
period of the engine (:mod:`~flyswatter.physics.mujoco.periods`).
:class:`MujocoStretch` runs such periods one after another in one call into
the compiled core (``cpp/mujoco_stretch.cpp``): the command and the filter as
the kinematic stretch computes them
(:class:`~flyswatter.simulation.stretch.KinematicStretch`, whose table, rates
and exact-check callback it shares), the plan's acceleration from the table,
and the MuJoCo period. It stops at the first period that needs the episode's
own code: one the kinematic stretch would stop at (a command the filter
changes, the end of the plan or of the episode's time), one whose instants
the backend holds back, or one a step of which the backend's code must see (a
touch beginning or ending, a possible landing; that period is finished here,
and its instants are :meth:`MujocoStretch.events`). The records, the filter's
counts, the servo's state and the encoders' noise draws are those of the
periods run one by one (``tests/physics/mujoco/test_periods.py`` compares
whole episodes).
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.controllers.base import Controller
from flyswatter.controllers.tracking import CompiledTracking
from flyswatter.model.dynamics import _compiled_core, doubles
from flyswatter.physics.base import Instant, Physics
from flyswatter.physics.mujoco.backend import MujocoPhysics
from flyswatter.physics.mujoco.periods import _BALL, _NO_NOISE, QuietRun
from flyswatter.planning.base import Plan
from flyswatter.safety.safety_filter import SafetyFilter
from flyswatter.simulation.record import Recorder
from flyswatter.simulation.stretch import STOPS as KINEMATIC_STOPS
from flyswatter.simulation.stretch import KinematicStretch
from flyswatter.trajectories.trajectory import Phase

# why a stretch stopped (cpp/mujoco_stretch.hpp): the kinematic stretch's reasons, or these
STOPS = (*KINEMATIC_STOPS, "pending", "step", "runaway")
_NO_ACCELERATION = np.zeros((0, 6))
STRETCH_PERIODS = 500  # the most periods one call runs (the noise it draws ahead)


class MujocoStretch(KinematicStretch):
    """One MuJoCo episode's stretches (see the module's text).

    The arguments are :class:`~flyswatter.simulation.stretch.KinematicStretch`'s, the
    world MuJoCo's with its quiet periods compiled.
    """

    def __init__(
        self,
        controller: Controller,
        plan: Plan,
        safety: SafetyFilter,
        world: Physics,
        dt: float,
        max_time: float,
        filtered: bool,
    ) -> None:
        assert isinstance(world, MujocoPhysics) and world.quiet_periods is not None
        super().__init__(controller, plan, safety, world, dt, max_time, filtered)
        acceleration = controller.table(plan, dt).acceleration
        self._mujoco = _compiled_core().MujocoStretch(
            self._core,
            world.quiet_periods._core,
            _NO_ACCELERATION if acceleration is None else doubles(acceleration),
        )
        self._events: list[Instant] = []

    @classmethod
    def of(
        cls,
        controller: Controller,
        plan: Plan,
        safety: SafetyFilter,
        world: Physics,
        dt: float,
        max_time: float,
        filtered: bool,
    ) -> MujocoStretch | None:
        """The episode's stretches; None if the quiet periods or the step are in Python."""
        if not isinstance(world, MujocoPhysics) or world.quiet_periods is None:
            return None
        if not isinstance(controller.tracking, CompiledTracking):
            return None
        return cls(controller, plan, safety, world, dt, max_time, filtered)

    @staticmethod
    def _plate(world: Physics) -> tuple[np.ndarray, float, float]:
        """The plate's numbers for the kinematic core (whose contact search is not used)."""
        assert isinstance(world, MujocoPhysics)
        return np.asarray(WORLD.plate_half_extents), WORLD.ball_radius, world.plate_reach

    def run(self, recorder: Recorder) -> tuple[int, float, str]:
        """Run the quiet periods from the world's clock that need no Python code; record them.

        The instants of a period finished here follow in :meth:`events`.

        Returns:
            (the periods run, the largest |qd_i| / limit_i of their commands, why the
            stretch stopped: one of :data:`STOPS`).
        """
        world, safety = self.world, self.safety
        assert isinstance(world, MujocoPhysics) and world.quiet_periods is not None
        self._events = []
        if world._touch is not None:  # as the core would stop, before the command (no draws)
            return 0, 0.0, "pending"
        start = world.periods
        capacity = min(max(self.rows - start, 0), STRETCH_PERIODS)
        certificate = safety.certificate
        empty = np.zeros(0)
        certified_q, slack, revolved = (empty,) * 3 if certificate is None else certificate
        perturbation, rng = world.perturbation, world._noise
        noise = _NO_NOISE
        if perturbation.joint_noise > 0.0:
            drawn = rng.bit_generator.state
            noise = rng.normal(0.0, perturbation.joint_noise, (capacity, 6))
        kp, kd, observer_time, authority = world.servo.gains()
        n, stop, covered, peak, t, periods, torque_peak, *rest = self._mujoco.run(
            q=doubles(world.q), period=start, certified_q=certified_q, slack=slack,
            revolved=revolved, covered=0, t=world.t, periods=world.periods,
            ball=_BALL[world.ball.state], touching=world.touching, pending=False,
            torque_peak=world.peak_torque_ratio or 0.0, capacity=capacity, noise=noise, kp=kp,
            kd=kd, observer_time=observer_time, authority=authority,
            exact=self._exact if self.filtered_commands else None,
        )  # fmt: skip
        if noise is not _NO_NOISE and n < capacity:  # as n periods' draws leave it
            rng.bit_generator.state = drawn
            rng.normal(0.0, perturbation.joint_noise, (n, 6))
        ticks, fine, step, position, velocity, times, q, qd, where, speed, phase = rest
        if n:
            recorder.extend(t=times, q=q, qd=qd, ball_pos=where, ball_vel=speed, phase=phase)
            safety.count_covered(covered)
            world.t, world.periods, world.peak_torque_ratio = t, periods, torque_peak
            if STOPS[stop] == "step":  # finish the period handed back
                world._phase = Phase(int(phase[-1]))
                rows = (times, q, qd, where, speed)
                run = QuietRun(n, "step", ticks, fine, step, (position, velocity), rows)
                world._resume(self.dt, run, self._events)
            else:
                world.q = world.data.qpos[:6].copy()
        return n, peak, STOPS[stop]

    def events(self) -> list[Instant]:
        """The instants of the last run's period finished here, after its rows."""
        return self._events
