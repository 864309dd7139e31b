"""Ruckig's motions through its Python wheel, as the product computed them before the core.

The reference of ``flyswatter.trajectories.ruckig_motion``, whose Ruckig runs in the
compiled core, built from Ruckig's C++ sources of the same release: the wheel's
``Ruckig.calculate`` (:func:`time_optimal`, :func:`time_optimal_stop`), the phase table
read from its profiles (:class:`_PhaseTable`) and the exact peak rates computed from it
(:meth:`RuckigTrajectory.peak_rates`).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import accumulate
from typing import Any

import numpy as np
import ruckig

from flyswatter.model.dynamics import _compiled_core
from flyswatter.trajectories import ruckig_motion as product
from flyswatter.trajectories.ruckig_motion import KinematicLimits, TrajectoryError


class RuckigTrajectory(product.RuckigTrajectory):
    """The product's trajectory around Ruckig's wheel object, not the core's motion.

    Its position extrema and samples are the product's, from the compiled ``RuckigPhases``
    built from the table read here.
    """

    def __init__(self, trajectory: ruckig.Trajectory) -> None:
        super().__init__(None)
        self._trajectory = trajectory

    def peak_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """(6,) max |qd| and (6,) max |qdd| over the whole trajectory, from the phase table."""
        table = _PhaseTable.of(self._trajectory)
        speed = np.zeros(len(table.p))
        acceleration = np.zeros(len(table.p))
        _, brake_v, brake_a, brake_j = table.brake_state
        for i in range(len(table.p)):
            ends = np.append(table.brake_starts[i], table.brake[i])
            phases = [(brake_v[i, k], brake_a[i, k], brake_j[i, k], ends[k + 1] - ends[k])
                      for k in range(2) if table.brake[i] > 0.0]  # fmt: skip
            phases += [(table.v[i, k], table.a[i, k], table.j[i, k],
                        table.starts[i, k + 1] - table.starts[i, k]) for k in range(7)]  # fmt: skip
            speeds = [abs(table.v[i, 7])] + [abs(v) for v, _, _, _ in phases]
            accelerations = [abs(table.a[i, 7])] + [abs(a) for _, a, _, _ in phases]
            for v, a, j, length in phases:
                accelerations.append(abs(a + j * length))
                speeds.append(abs(v + a * length + 0.5 * j * length * length))
                if j != 0.0 and 0.0 < -a / j < length:
                    speeds.append(abs(v - 0.5 * a * a / j))
            speed[i], acceleration[i] = max(speeds), max(accelerations)
        return speed, acceleration

    @property
    def duration(self) -> float:
        """Length [s]."""
        return float(self._trajectory.duration)

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at t, held at the end state after the duration."""
        t = min(max(float(t), 0.0), self.duration)
        q, qd, qdd = self._trajectory.at_time(t)
        return np.array(q), np.array(qd), np.array(qdd)

    def compiled(self) -> Any:
        """The compiled core's ``RuckigPhases``, built once from the table read here."""
        if self._core is None:
            rows = _PhaseTable.of(self._trajectory).core_rows()
            self._core = _compiled_core().RuckigPhases(**rows, duration=self.duration)
        return self._core


@dataclass(frozen=True)
class _PhaseTable:
    """A one-section Ruckig trajectory's phases, per joint, as arrays.

    Row i of ``p, v, a`` is the state at the start of phase i (8 rows: the
    seventh phase's end last), ``j`` the phase's jerk (0 after the end), and
    ``starts`` the time each phase starts from the trajectory's start [s]
    (the brake's duration included). The brake rows are the same for its two
    phases.
    """

    starts: np.ndarray  # (dofs, 8)
    p: np.ndarray  # (dofs, 8)
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray
    brake: np.ndarray  # (dofs,) brake durations [s]
    brake_starts: np.ndarray  # (dofs, 2)
    brake_state: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # p, v, a, j (dofs, 2)

    def core_rows(self) -> dict[str, np.ndarray]:
        """The table as ``_flyswatter_core.RuckigPhases`` takes it, by argument name."""
        rows = {
            name: getattr(self, name)
            for name in ("starts", "p", "v", "a", "j", "brake", "brake_starts")
        }
        brake_names = ("brake_p", "brake_v", "brake_a", "brake_j")
        rows.update(zip(brake_names, self.brake_state, strict=True))
        return {name: np.ascontiguousarray(values, float) for name, values in rows.items()}

    @classmethod
    def of_rows(cls, rows: dict[str, np.ndarray]) -> _PhaseTable:
        """The table of ``core_rows``' form (a compiled ``RuckigPhases``' ``table``)."""
        brake = tuple(rows[name] for name in ("brake_p", "brake_v", "brake_a", "brake_j"))
        return cls(
            rows["starts"], rows["p"], rows["v"], rows["a"], rows["j"], rows["brake"],
            rows["brake_starts"], brake,  # type: ignore[arg-type]
        )  # fmt: skip

    @classmethod
    def of(cls, trajectory: ruckig.Trajectory) -> _PhaseTable:
        """The table of a one-section trajectory's profiles (one per joint)."""
        profiles = trajectory.profiles
        if len(profiles) != 1:
            raise ValueError("only one-section trajectories (no waypoints) are tabulated")
        # a row of every number of a joint's profile, read from Ruckig once
        rows = []
        for profile in profiles[0]:
            brake = profile.brake
            rows.append([
                *accumulate(profile.t, initial=0.0),  # the phases' starts, as Ruckig's t_sum
                *profile.p[:8], *profile.v[:8], *profile.a[:8], *profile.j[:7], 0.0,
                brake.duration, 0.0, brake.t[0],
                *brake.p[:2], *brake.v[:2], *brake.a[:2], *brake.j[:2],
            ])  # fmt: skip
        table = np.array(rows, float)
        return cls(
            table[:, 0:8],
            table[:, 8:16],
            table[:, 16:24],
            table[:, 24:32],
            table[:, 32:40],
            table[:, 40],
            table[:, 41:43],
            (table[:, 43:45], table[:, 45:47], table[:, 47:49], table[:, 49:51]),
        )


def _input(limits: KinematicLimits, q, qd, qdd) -> ruckig.InputParameter:
    dofs = len(q)
    inp = ruckig.InputParameter(dofs)
    inp.current_position = list(map(float, q))
    inp.current_velocity = list(map(float, qd))
    inp.current_acceleration = list(map(float, qdd))
    inp.max_velocity = list(map(float, limits.velocity))
    inp.max_acceleration = list(map(float, limits.acceleration))
    inp.max_jerk = list(map(float, limits.jerk))
    return inp


_RUCKIG: dict[int, ruckig.Ruckig] = {}  # one Ruckig calculator per number of joints


def _calculate(inp: ruckig.InputParameter, dofs: int) -> RuckigTrajectory:
    otg = _RUCKIG.setdefault(dofs, ruckig.Ruckig(dofs))
    trajectory = ruckig.Trajectory(dofs)
    try:
        result = otg.calculate(inp, trajectory)
    except ruckig.RuckigError as exc:
        raise TrajectoryError(str(exc).strip().replace("\n", " ")) from None
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise TrajectoryError(f"ruckig: {result}")
    return RuckigTrajectory(trajectory)


def time_optimal(
    q_start: np.ndarray,
    qd_start: np.ndarray,
    q_target: np.ndarray,
    qd_target: np.ndarray,
    limits: KinematicLimits,
    qdd_target: np.ndarray | None = None,
    minimum_duration: float | None = None,
    qdd_start: np.ndarray | None = None,
) -> RuckigTrajectory:
    """``flyswatter.trajectories.ruckig_motion.time_optimal`` through the wheel."""
    dofs = len(q_start)
    inp = _input(limits, q_start, qd_start, np.zeros(dofs) if qdd_start is None else qdd_start)
    inp.target_position = list(map(float, q_target))
    inp.target_velocity = list(map(float, qd_target))
    target_acceleration = np.zeros(dofs) if qdd_target is None else qdd_target
    inp.target_acceleration = list(map(float, target_acceleration))
    if minimum_duration is not None:
        inp.minimum_duration = float(minimum_duration)
    return _calculate(inp, dofs)


def time_optimal_stop(
    q_start: np.ndarray,
    qd_start: np.ndarray,
    limits: KinematicLimits,
    qdd_start: np.ndarray | None = None,
) -> RuckigTrajectory:
    """``flyswatter.trajectories.ruckig_motion.time_optimal_stop`` through the wheel."""
    dofs = len(q_start)
    inp = _input(limits, q_start, qd_start, np.zeros(dofs) if qdd_start is None else qdd_start)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.target_velocity = [0.0] * dofs
    inp.target_acceleration = [0.0] * dofs
    return _calculate(inp, dofs)
