"""One episode as one row: the schema of a batch's and a sweep's CSV, and its writer.

* :class:`EpisodeRow` -- the row (a frozen dataclass); the CSV columns are its
  fields, in their order (:data:`SCENARIO_COLUMNS`, :data:`RESULT_COLUMNS`,
  :data:`DETAIL_COLUMNS`, then ``index``: :data:`ROW_COLUMNS`);
* :class:`RowWriter` -- a CSV that grows a whole row at a time as rows finish,
  put in input order at the end.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from flyswatter.atomic import atomic_write
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.physics.perturbation import perturbation_text
from flyswatter.simulation.result import EpisodeResult, Status

# The CSV column groups (SPEC.md), each field's ``metadata``; the columns keep the fields' order
_SCENARIO = {"group": "scenario"}
_RESULT = {"group": "result"}
_DETAIL = {"group": "detail"}
_INDEX = {"group": "index"}


@dataclass(frozen=True, kw_only=True)
class EpisodeRow:
    """One episode's inputs and outcome, flat: one CSV row (SPEC.md, "batch").

    A row whose input the scenario's rules (or the CSV reader) refuse has
    ``status`` invalid, the refusal as ``reason`` and no outcome (None). Lengths
    [m], times [s] (``plan_time_ms`` [ms]); the ratios are of the UR10's limits.

    Attributes:
        fly_x, fly_y, fly_z, basket_x, basket_y, basket_z: the inputs [m].
        mode, status, hit, contact_time, landing_x, landing_y, landing_z,
            error, in_basket, plan_time_ms, reason: the result columns, as
            :class:`~flyswatter.simulation.result.EpisodeResult` has them.
        physics, gravity, impact, restitution: the backend and the scenario's
            physics [m/s^2]; ``impact`` the impact model's kind.
        refusal ... perturbation: the other result fields;
            ``departures`` the broken parts of the promise (empty: kept; None:
            no promise); ``fly_motion`` to ``replan_time_p99_ms`` the moving
            fly's (the reference's verdict, the plans committed from the
            sensor's observations and their planning calls' times [ms]);
            ``run_up_lowest``, ``run_up_torque_ratio``, ``run_up_seconds`` the
            optimised run-up search's [m, ratio, s] (None where none ran);
            ``simulation_s`` the episode's wall time without planning [s].
        index: the input row (0-based), set by the runner.
        extra: input columns that are not row columns, passed through
            (name, text), written after ``index``.
    """

    fly_x: float = field(metadata=_SCENARIO)
    fly_y: float = field(metadata=_SCENARIO)
    fly_z: float = field(metadata=_SCENARIO)
    basket_x: float = field(metadata=_SCENARIO)
    basket_y: float = field(metadata=_SCENARIO)
    basket_z: float = field(metadata=_SCENARIO)
    mode: str = field(metadata=_RESULT)
    status: Status = field(metadata=_RESULT)
    hit: bool = field(default=False, metadata=_RESULT)
    contact_time: float | None = field(default=None, metadata=_RESULT)
    landing_x: float | None = field(default=None, metadata=_RESULT)
    landing_y: float | None = field(default=None, metadata=_RESULT)
    landing_z: float | None = field(default=None, metadata=_RESULT)
    error: float | None = field(default=None, metadata=_RESULT)
    in_basket: bool = field(default=False, metadata=_RESULT)
    plan_time_ms: float | None = field(default=None, metadata=_RESULT)
    reason: str | None = field(default=None, metadata=_RESULT)
    physics: str = field(metadata=_DETAIL)
    gravity: float = field(metadata=_DETAIL)
    impact: str = field(metadata=_DETAIL)
    restitution: float = field(metadata=_DETAIL)
    refusal: str | None = field(default=None, metadata=_DETAIL)
    peak_speed_ratio: float | None = field(default=None, metadata=_DETAIL)
    peak_torque_ratio: float | None = field(default=None, metadata=_DETAIL)
    min_ground_clearance: float | None = field(default=None, metadata=_DETAIL)
    min_self_clearance: float | None = field(default=None, metadata=_DETAIL)
    min_waiting_ball_clearance: float | None = field(default=None, metadata=_DETAIL)
    duration: float | None = field(default=None, metadata=_DETAIL)
    impacts: int | None = field(default=None, metadata=_DETAIL)
    filtered_periods: int | None = field(default=None, metadata=_DETAIL)
    departures: tuple[str, ...] | None = field(default=None, metadata=_DETAIL)
    tracking_position_error: float | None = field(default=None, metadata=_DETAIL)
    tracking_velocity_error: float | None = field(default=None, metadata=_DETAIL)
    tracking_normal_error: float | None = field(default=None, metadata=_DETAIL)
    perturbation: str | None = field(default=None, metadata=_DETAIL)
    fly_motion: str = field(default="hover", metadata=_DETAIL)
    interceptable: bool | None = field(default=None, metadata=_DETAIL)
    replans: int | None = field(default=None, metadata=_DETAIL)
    replan_time_ms: float | None = field(default=None, metadata=_DETAIL)
    replan_time_p99_ms: float | None = field(default=None, metadata=_DETAIL)
    run_up_lowest: float | None = field(default=None, metadata=_DETAIL)
    run_up_torque_ratio: float | None = field(default=None, metadata=_DETAIL)
    run_up_seconds: float | None = field(default=None, metadata=_DETAIL)
    simulation_s: float | None = field(default=None, metadata=_DETAIL)
    index: int | None = field(default=None, metadata=_INDEX)
    extra: tuple[tuple[str, str], ...] = ()

    @classmethod
    def invalid(cls, spec: ScenarioSpec, mode: str, physics: str, reason: str) -> EpisodeRow:
        """The row of a spec that was refused before any episode: no outcome."""
        return cls(**_inputs(spec, mode, physics), status=Status.INVALID, reason=reason)

    @classmethod
    def from_result(
        cls, spec: ScenarioSpec, mode: str, physics: str, result: EpisodeResult, wall: float
    ) -> EpisodeRow:
        """The row of an episode; ``wall`` its planning and running time [s]."""
        x, y, z = result.landing or (None, None, None)
        return cls(
            **_inputs(spec, mode, physics),
            status=result.status,
            hit=result.hit,
            contact_time=result.contact_time,
            landing_x=x,
            landing_y=y,
            landing_z=z,
            error=result.error,
            in_basket=result.in_basket,
            plan_time_ms=result.plan_time_ms,
            reason=result.reason,
            refusal=None if result.refusal is None else str(result.refusal),
            peak_speed_ratio=result.peak_speed_ratio,
            peak_torque_ratio=result.peak_torque_ratio,
            min_ground_clearance=result.min_ground_clearance,
            min_self_clearance=result.min_self_clearance,
            min_waiting_ball_clearance=result.min_waiting_ball_clearance,
            duration=result.duration,
            impacts=result.impacts,
            filtered_periods=result.filtered_periods,
            departures=None if result.departures is None else tuple(result.departures),
            tracking_position_error=result.tracking_position_error,
            tracking_velocity_error=result.tracking_velocity_error,
            tracking_normal_error=result.tracking_normal_error,
            perturbation=None
            if result.perturbation is None
            else perturbation_text(result.perturbation),
            interceptable=result.interceptable,
            replans=result.replans,
            replan_time_ms=result.replan_time_ms,
            replan_time_p99_ms=result.replan_time_p99_ms,
            run_up_lowest=result.run_up_lowest,
            run_up_torque_ratio=result.run_up_torque_ratio,
            run_up_seconds=result.run_up_seconds,
            simulation_s=wall - 1e-3 * result.plan_time_ms,
        )

    @property
    def fly(self) -> tuple[float, float, float]:
        """The fly's position [m]."""
        return (self.fly_x, self.fly_y, self.fly_z)

    @property
    def basket(self) -> tuple[float, float, float]:
        """The basket's position [m]."""
        return (self.basket_x, self.basket_y, self.basket_z)

    @property
    def landing(self) -> tuple[float, float, float] | None:
        """Where the ball came down [m], or None."""
        if self.landing_x is None or self.landing_y is None or self.landing_z is None:
            return None
        return (self.landing_x, self.landing_y, self.landing_z)

    def columns(self) -> dict[str, Any]:
        """The row as {column: value}, :data:`ROW_COLUMNS` then the passed-through ones."""
        values = {name: getattr(self, name) for name in ROW_COLUMNS}
        return values | dict(self.extra)


def _inputs(spec: ScenarioSpec, mode: str, physics: str) -> dict[str, Any]:
    """The columns a row has whatever its outcome: the spec's, the mode and backend."""
    (fx, fy, fz), (bx, by, bz) = spec.fly, spec.basket
    return {
        "fly_x": fx, "fly_y": fy, "fly_z": fz, "basket_x": bx, "basket_y": by, "basket_z": bz,
        "mode": mode, "physics": physics, "gravity": spec.gravity,
        "impact": spec.impact.kind, "restitution": spec.impact.restitution,
        "fly_motion": spec.fly_motion,
    }  # fmt: skip


def _columns_of(group: dict[str, str]) -> tuple[str, ...]:
    return tuple(f.name for f in fields(EpisodeRow) if f.metadata.get("group") == group["group"])


SCENARIO_COLUMNS = _columns_of(_SCENARIO)
RESULT_COLUMNS = _columns_of(_RESULT)
DETAIL_COLUMNS = _columns_of(_DETAIL)
ROW_COLUMNS = (*SCENARIO_COLUMNS, *RESULT_COLUMNS, *DETAIL_COLUMNS, *_columns_of(_INDEX))
INDEX_POSITION = ROW_COLUMNS.index("index")


def cell(value: Any) -> Any:
    """A value as its CSV cell: None empty, a tuple of names space-separated."""
    if value is None:
        return ""
    if isinstance(value, tuple):
        return " ".join(str(v) for v in value)
    return value


class RowWriter:
    """A result CSV that grows a whole row at a time, in the order rows finish.

    The header goes first; every row is one ``write`` of its whole line,
    flushed, so an interrupted run leaves every finished row and no half row.
    :meth:`close` rewrites the file in input order (by the ``index`` column),
    atomically. Columns: :data:`ROW_COLUMNS`, then ``extra_columns`` (passed
    through from the input).

    Raises:
        InvalidScenarioError: the file cannot be written.
    """

    def __init__(self, path: str | Path, extra_columns: Sequence[str] = ()) -> None:
        self.path = Path(path)
        self.columns = (*ROW_COLUMNS, *extra_columns)
        try:
            self._stream = open(self.path, "w", newline="", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise InvalidScenarioError(f"cannot write {path}: {exc.strerror}") from exc
        self._stream.write(_csv_line(self.columns))
        self._stream.flush()
        self.rows = 0

    def write(self, row: EpisodeRow) -> None:
        """Append one finished row."""
        values = row.columns()
        self._stream.write(_csv_line(cell(values.get(c)) for c in self.columns))
        self._stream.flush()
        self.rows += 1

    def close(self, in_order: bool = True) -> None:
        """Close the file; with ``in_order``, first sort its rows into input order."""
        self._stream.close()
        if not in_order:
            return
        with open(self.path, newline="", encoding="utf-8") as stream:
            reader = csv.reader(stream)
            header = next(reader)
            lines = sorted(reader, key=lambda line: int(line[INDEX_POSITION]))
        with atomic_write(self.path, "w", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream)
            writer.writerow(header)
            writer.writerows(lines)


def _csv_line(values: Iterable[Any]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer).writerow(values)
    return buffer.getvalue()
