"""The MuJoCo backend's control periods, run in the compiled core.

Most control periods of a MuJoCo episode are quiet: between MuJoCo's steps the
backend's Python code finds nothing to do (no touch of the ball begins or
ends, the flying ball cannot have reached the ground). :class:`QuietPeriods`
runs such periods in one call into the compiled core
(``cpp/mujoco_periods.cpp``): the servo's torque and the drive
(:class:`~flyswatter.physics.mujoco.servo.JointServo`, compiled), the motors'
command, the steps of :meth:`MujocoPhysics._steps
<flyswatter.physics.mujoco.backend.MujocoPhysics>` (1 ms away from the ball;
near it 100 us, and 10 us within a medium step's reach of a touch) with the
state's kinematics and contacts after each, and each period's record row. It
calls the MuJoCo library the ``mujoco`` module has loaded, on the backend's
own ``MjModel`` and ``MjData``.

The near tests are the backend's, which the core computes in its order (the
norms with the BLAS dot product NumPy's take, the plate-ball distance's sums
in NumPy's order). A step after which a touch by a moving body of the arm
begins or ends, or after which the flying ball could have reached the ground,
hands the period back: the backend's Python code processes that step and runs
the rest of the period. A period whose instants the backend holds back (an
impact's contact in progress) runs in Python. The encoders' noise of the
periods is drawn before the call, and the generator is left as drawing it
period by period would leave it. The records, the torques and the servo's
state are those of the periods run in Python, bit for bit
(``tests/physics/mujoco/test_periods.py``).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from scipy.linalg import cython_blas

from flyswatter.config import WORLD
from flyswatter.model.dynamics import _compiled_core, doubles
from flyswatter.physics.ball import BallState
from flyswatter.physics.base import Instant, Instants
from flyswatter.trajectories.trajectory import Phase

if TYPE_CHECKING:
    from flyswatter.physics.mujoco.backend import MujocoPhysics

# why a run of periods stopped (cpp/mujoco_periods.hpp's PeriodStop)
STOPS = ("count", "pending", "step", "rest", "time", "runaway")
_BALL = {BallState.WAITING: 0, BallState.FLYING: 1, BallState.RESTING: 2}
_NO_NOISE = np.zeros((0, 6))
HOLD_PERIODS = 1000  # the most periods of a held arm one call runs


def library_path() -> str:
    """The MuJoCo library the ``mujoco`` module loaded (its wheel's, beside the module)."""
    return os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}")


@dataclass(frozen=True)
class QuietRun:
    """The periods a call ran (see :meth:`QuietPeriods.run`).

    Attributes:
        periods: the periods started, one row each.
        stop: why it stopped (one of :data:`STOPS`): ``"step"``, the last period is
            unfinished, ``ticks`` of its steps of the fine or the coarse step taken
            (``fine``), the last of which, ``step`` [s] long, needs the backend's code;
            ``before`` is the ball's (position, velocity) at that step's start.
        rows: each period's start: (t (n,), q (n, 6), qd (n, 6), ball position (n, 3),
            ball velocity (n, 3)).
    """

    periods: int
    stop: str
    ticks: int
    fine: bool
    step: float
    before: tuple[np.ndarray, np.ndarray]
    rows: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]

    def instants(self, phase: Phase, first: int = 0) -> list[Instant]:
        """The starts of the periods from ``first`` on, recorded with ``phase``."""
        rows = (row[first:] for row in self.rows)
        return [
            Instant(float(t), q, qd, position, velocity, phase=phase)
            for t, q, qd, position, velocity in zip(*rows, strict=True)
        ]


class QuietPeriods:
    """A reset MuJoCo backend's quiet periods, in the compiled core.

    Args:
        physics: the backend, reset for its episode (its model, data and servo).
        plate_corner: the plate's centre to a corner [m].
        near, near_medium: the slack of the near test of a period and of a medium
            step [m] (the backend's ``NEAR`` and ``NEAR_MEDIUM``).
        medium_ticks: the fine steps in a medium step (``MEDIUM_TICKS``).
        rest_speed: a joint slower than this has come to rest [rad/s].
        runaway: (6,) a run stops after a period that leaves a joint faster than this
            (or NaN) [rad/s]: the backend's :meth:`~MujocoPhysics.runaway`.
    """

    def __init__(
        self,
        physics: MujocoPhysics,
        plate_corner: float,
        near: float,
        near_medium: float,
        medium_ticks: int,
        rest_speed: float,
        runaway: np.ndarray,
    ) -> None:
        self.physics = physics
        self._core = _compiled_core().MujocoPeriods(
            model=physics.model,
            data=physics.data,
            library=library_path(),
            servo=physics.servo._core,
            plate_geom=physics.plate_geom,
            ball_geom=physics.ball_geom,
            ball_qpos=physics.ball_qpos,
            ball_dof=physics.ball_dof,
            coarse_step=float(physics.coarse_step),
            plate_reach=float(physics.plate_reach),
            plate_corner=float(plate_corner),
            half_extents=doubles(WORLD.plate_half_extents),
            ball_radius=float(WORLD.ball_radius),
            near=float(near),
            fine_step=float(physics.fine_step),
            medium_ticks=int(medium_ticks),
            near_medium=float(near_medium),
            gravity=float(physics.scenario.gravity),
            rest_speed=float(rest_speed),
            runaway=doubles(runaway),
            ddot=cython_blas.__pyx_capi__["ddot"],
        )

    def run(
        self,
        dt: float,
        command: np.ndarray,
        acceleration: np.ndarray,
        count: int,
        max_time: float = np.inf,
        until_rest: bool = False,
        held_back: bool = False,
    ) -> QuietRun:
        """Run at most ``count`` periods of one command from the backend's state.

        The backend's clock, period count and peak torque ratio are advanced over the
        periods finished. It stops before a period that starts after ``max_time`` or
        whose instants the backend holds back (unless the caller holds them back too:
        ``held_back``), within one whose step needs the backend's code, and, with
        ``until_rest``, after one that leaves the ball not flying and the arm at rest.
        """
        physics = self.physics
        perturbation = physics.perturbation
        noise, rng = _NO_NOISE, physics._noise
        if perturbation.joint_noise > 0.0:
            drawn = rng.bit_generator.state
            noise = rng.normal(0.0, perturbation.joint_noise, (count, 6))
        n, stop, t, periods, peak, ticks, fine, step, position, velocity, *rows = self._core.run(
            t=physics.t, periods=physics.periods, ball=_BALL[physics.ball.state],
            touching=physics.touching, pending=physics._touch is not None and not held_back,
            peak=physics.peak_torque_ratio or 0.0,
            command=doubles(command), acceleration=doubles(acceleration), dt=float(dt),
            max_time=float(max_time), count=int(count), noise=noise,
            **dict(zip(("kp", "kd", "observer_time", "authority"), physics.servo.gains(),
                       strict=True)),
            until_rest=until_rest,
        )  # fmt: skip
        if noise is not _NO_NOISE and n < count:  # the generator as n periods' draws leave it
            rng.bit_generator.state = drawn
            rng.normal(0.0, perturbation.joint_noise, (n, 6))
        if n:
            physics.t, physics.periods, physics.peak_torque_ratio = t, periods, peak
        start = (position, velocity)
        return QuietRun(n, STOPS[stop], ticks, fine, step, start, tuple(rows))  # type: ignore[arg-type]

    def hold(self, dt: float, until: float) -> tuple[Instants, list[Instant]] | None:
        """The periods of the arm commanded to rest, at once (``Physics.hold``).

        A period handed back within is finished here (its start among the events).
        """
        physics = self.physics
        count = min(max(int((until - physics.t) / dt) + 2, 1), HOLD_PERIODS)
        zero = np.zeros(6)
        run = self.run(dt, zero, zero, count, until, until_rest=True)
        if not run.periods:
            return None
        physics._phase = Phase.DONE
        # an unfinished last period: its start is an event, before the rest of it
        whole = run.periods - (run.stop == "step")
        events = run.instants(Phase.DONE, whole)
        self._finish(dt, run, events)
        return Instants(*(row[:whole] for row in run.rows)), events

    def period(
        self, dt: float, command: np.ndarray, acceleration: np.ndarray, phase: Phase
    ) -> list[Instant] | None:
        """One period of the command: its instants (None: nothing ran).

        Its start is held back as the backend holds instants back in a contact.
        """
        run = self.run(dt, command, acceleration, 1, held_back=True)
        if not run.periods:
            return None
        out: list[Instant] = []
        self.physics._emit(out, run.instants(phase)[0])
        self._finish(dt, run, out)
        return out

    def steps(self, dt: float, run: QuietRun) -> QuietRun | None:
        """The rest of the period ``run`` handed back, after the backend saw its step.

        Returns:
            The run with the step it hands back now (its ``ticks``, ``step`` and
            ``before``), or None: the period's steps are all taken.
        """
        physics = self.physics
        handed, ticks, step, position, velocity = self._core.steps(
            _BALL[physics.ball.state], physics.touching, float(dt), run.fine, run.ticks
        )
        if not handed:
            return None
        return dataclasses.replace(run, ticks=ticks, step=step, before=(position, velocity))

    def _finish(self, dt: float, run: QuietRun, out: list[Instant]) -> None:
        """The backend after a run: the period handed back finished, its instants in ``out``."""
        if run.stop == "step":
            self.physics._resume(dt, run, out)
        else:
            self.physics.q = self.physics.data.qpos[:6].copy()
