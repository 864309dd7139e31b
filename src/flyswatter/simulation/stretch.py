"""Stretches of a kinematic episode's control periods, run in the compiled core.

Most periods of a kinematic episode take the same path: the controller's
command from its reference table, the safety filter's certificate covering it,
no touch of the ball (the plate-ball gap certificate proves the period clear,
or the contact search finds none), the ball in closed form, one record row.
:class:`KinematicStretch` runs such periods one after another in one call into
the compiled core (``cpp/stretch.cpp``), and stops at the first period that
needs the episode's own code: a command the safety filter changes or stops, a
touch, a landing in the period, the end of the plan or of the episode's time,
a command that is not finite. The episode runs that period as before and asks
for the next stretch. Where the filter's certificate lapses, the stretch takes
the filter's exact checks itself, on its compiled check (the one
:meth:`SafetyFilter._after <flyswatter.safety.safety_filter.SafetyFilter._after>`
measures with), as :meth:`SafetyFilter.__call__
<flyswatter.safety.safety_filter.SafetyFilter.__call__>` takes them, and goes on
if one passes the command unchanged; where none does, the episode's loop asks
the filter. A subclass of the filter whose calls are its own code is called back
instead at every lapse.

A stretch runs only periods whose every step is the Python code's, bit for
bit: the command is the compiled tracking step's
(:class:`~flyswatter.controllers.tracking.CompiledTracking`), the
certificates' bounds and the plate-ball gaps are computed with NumPy's
operations in NumPy's order (the products and norms by the BLAS routines NumPy
calls, the tip's placement by Pinocchio's forward kinematics), and the ball's
state by :mod:`flyswatter.physics.ball`'s closed forms. The records, the filter's
counts and the gap certificate's path are the ones the periods run one by one
leave (``tests/simulation/test_stretch.py`` compares whole episodes).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cython_blas

from flyswatter.config import UR10
from flyswatter.controllers.base import Controller
from flyswatter.controllers.tracking import CompiledTracking
from flyswatter.model.dynamics import _compiled_core
from flyswatter.physics.base import Instant, Physics
from flyswatter.physics.contact import GAP_MARGIN, PlateContact
from flyswatter.physics.kinematic import KinematicPhysics
from flyswatter.planning.base import Plan
from flyswatter.safety import safety_filter
from flyswatter.safety.safety_filter import REVOLVED_MARGIN, FilteredCommand, SafetyFilter
from flyswatter.simulation.record import Recorder

# why a stretch stopped (cpp/stretch.hpp's StretchStop)
STOPS = ("capacity", "time limit", "plan end", "done", "command", "filter", "contact", "landing")
_NO_CERTIFICATE = np.zeros(0)


class KinematicStretch:
    """One episode's stretches: the plan's reference, the filter's rates, the world's numbers.

    Args:
        controller: the mode's controller (its compiled step and reference table).
        plan: the plan the episode runs.
        safety: the episode's safety filter.
        world: the kinematic backend, reset for the episode.
        dt: the control period [s]; max_time: the episode's end [s].
        filtered: whether the safety filter checks the commands.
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
        table = controller.table(plan, dt)
        half_extents, ball_radius, reach = self._plate(world)
        self.safety, self.world, self.dt, self.filtered_commands = safety, world, dt, filtered
        self._filtered: tuple[int, FilteredCommand] | None = None
        # the filter's own exact check, where its calls are SafetyFilter's (a subclass that
        # makes its own is called back)
        own = filtered and type(safety).__call__ is SafetyFilter.__call__
        self._check = safety.compiled_check if own else None
        self.rows = len(table.phase)
        self._core = _compiled_core().KinematicStretch(
            tracking=controller.tracking._core,
            phase=np.ascontiguousarray(table.phase, dtype=np.int64),
            qd=np.ascontiguousarray(table.qd, dtype=float),
            position=table.position,
            rotation=np.ascontiguousarray(table.rotation.reshape(-1, 9)),
            twist=np.ascontiguousarray(table.twist, dtype=float),
            stacked_rates=np.ascontiguousarray(safety.stacked_rates, dtype=float),
            slack_floors=np.ascontiguousarray(safety.slack_floors, dtype=float),
            revolved_rows=np.ascontiguousarray(safety.revolved_rows, dtype=np.int64),
            revolved_rates=np.ascontiguousarray(safety.revolved_rates, dtype=float).reshape(-1, 6),
            revolved_margin=REVOLVED_MARGIN,
            filter=filtered,
            speed_limit=np.asarray(UR10.speed, dtype=float),
            dt=float(dt),
            max_time=float(max_time),
            plan_end=float(plan.motion.duration),
            half_extents=np.asarray(half_extents, dtype=float),
            ball_radius=float(ball_radius),
            reach=float(reach),
            gap_margin=GAP_MARGIN,
            dgemv=cython_blas.__pyx_capi__["dgemv"],
            ddot=cython_blas.__pyx_capi__["ddot"],
        )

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
    ) -> KinematicStretch | None:
        """The episode's stretches, or None where its periods run only one by one.

        Only the kinematic backend with the plate contact and a fly that hovers has them
        (the seed contact
        tests every hit period; MuJoCo's are
        :class:`~flyswatter.physics.mujoco.stretch.MujocoStretch`), and only a controller
        whose step is the compiled one.
        """
        if not isinstance(world, KinematicPhysics) or not isinstance(world.contact, PlateContact):
            return None
        if world.ball.motion is not None:  # its compiled ball waits still at the fly
            return None
        if not isinstance(controller.tracking, CompiledTracking):
            return None
        return cls(controller, plan, safety, world, dt, max_time, filtered)

    @staticmethod
    def _plate(world: Physics) -> tuple[np.ndarray, float, float]:
        """(half extents [m], ball radius [m], reach [m]): the plate contact's numbers."""
        contact = world.contact  # type: ignore[attr-defined]
        assert isinstance(contact, PlateContact)
        return contact.half_extents, contact.ball_radius, contact.reach

    def events(self) -> list[Instant]:
        """The instants after the last run's rows (none here: its periods are whole)."""
        return []

    def run(self, recorder: Recorder) -> tuple[int, float, str]:
        """Run the periods from the world's clock that need no Python code, and record them.

        Returns:
            (the periods run, the largest |qd_i| / limit_i of their commands, why the
            stretch stopped: one of :data:`STOPS`).
        """
        world, safety = self.world, self.safety
        assert isinstance(world, KinematicPhysics)
        start = world.periods
        certificate = safety.certificate
        if certificate is None:
            certified_q = slack = revolved = _NO_CERTIFICATE
        else:
            certified_q, slack, revolved = certificate
        check = self._check
        called_back = self.filtered_commands and check is None
        periods, stop, q, covered, gap, peak, t, qs, qd, where, speed, phase, kept, checks = (
            self._core.run(
                q=np.ascontiguousarray(world.q, dtype=float), period=start,
                certified_q=certified_q, slack=slack, revolved=revolved,
                covered=0 if check is None else safety.covered, gap=world.gap_state(),
                ball=world.ball_numbers(), capacity=max(self.rows - start, 0),
                exact=self._exact if called_back else None, check=check,
                ahead=safety_filter.AHEAD_PERIODS,
            )
        )  # fmt: skip
        if periods:
            recorder.extend(t=t, q=qs, qd=qd, ball_pos=where, ball_vel=speed, phase=phase)
            world.advance(q, start + periods, gap, self.dt)
        if check is not None:
            safety.resume(kept, covered, checks)
        elif periods:
            safety.count_covered(covered)
        return periods, peak, STOPS[stop]

    def _exact(
        self, q: np.ndarray, qd: np.ndarray, covered: int, period: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The filter's own check of period ``period``'s command, where its certificate lapsed.

        The commands its certificate covered in the stretch so far are counted first, as
        the filter would have counted them. The filter's answer is kept for
        :meth:`filtered`: a stretch that stops in this period leaves it to the episode's
        loop, which takes it instead of filtering the command again.

        Returns:
            The filter's new certificate if it passed the command unchanged, else None.
        """
        safety = self.safety
        safety.count_covered(covered)
        filtered = safety(q, qd, self.dt)
        self._filtered = (period, filtered)
        if filtered.modified or filtered.stopped:
            return None
        return safety.certificate

    def filtered(self) -> FilteredCommand | None:
        """The filter's answer for the world's present period, if a stretch asked for it."""
        kept = self._filtered
        self._filtered = None
        if kept is None or kept[0] != self.world.periods:  # type: ignore[attr-defined]
            return None
        return kept[1]
