"""A batch CSV (SPEC.md, ``flyswatter batch``) read into jobs, one per line.

The scenario columns ``fly_x, fly_y, fly_z, basket_x, basket_y, basket_z``
are required. A file may also vary ``mode``, ``gravity``, ``impact``,
``restitution`` and ``fly_motion`` per line (:data:`VARYING_COLUMNS`; an empty
cell takes the command's value, ``hover`` for the motion), and give a moving
fly's ``fly_vx``, ``fly_vy``, ``fly_vz``, ``fly_speed`` and ``seed``
(:data:`MOTION_COLUMNS`, which also pass through), and the sensor it is planned
from: ``sensor_rate``, ``sensor_noise``, ``latency``, ``dropout``
(:data:`SENSOR_COLUMNS`, passed through too; a line with any of them has a sensor,
its empty cells the defaults; a line with none is planned on the fly's true path).
Its other columns that are not result columns pass through to the output. A line
that cannot be read (a cell that is not a number, an unknown mode or impact, a
restitution without the mirror impact, too many values) is a job marked with its
problem: it becomes an ``invalid`` row naming the line and the column, the batch
goes on.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.rows import ROW_COLUMNS, SCENARIO_COLUMNS
from flyswatter.evaluation.runner import Job
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import IMPACT_KINDS, ImpactModel, number_from_text
from flyswatter.simulation.registry import DEFAULT_MODE, DEFAULT_PHYSICS, MODES

VARYING_COLUMNS = ("mode", "gravity", "impact", "restitution", "fly_motion")
# a moving fly's inputs, read per line and passed through to the output after ``index``
MOTION_COLUMNS = ("fly_vx", "fly_vy", "fly_vz", "fly_speed", "seed")
# the sensor a moving fly is planned from, read per line and passed through too
SENSOR_COLUMNS = ("sensor_rate", "sensor_noise", "latency", "dropout")
SENSOR_FIELDS = dict(zip(SENSOR_COLUMNS, ("rate", "noise", "latency", "dropout"), strict=True))


@dataclass(frozen=True)
class Batch:
    """A batch CSV's jobs, in its order.

    Attributes:
        jobs: one per line.
        extra_columns: the input's columns passed through to the output.
    """

    jobs: list[Job]
    extra_columns: tuple[str, ...]


@dataclass(frozen=True)
class _Defaults:
    mode: str
    physics: str
    gravity: float
    impact: ImpactModel


def read_batch(
    path: str | Path,
    mode: str = DEFAULT_MODE,
    physics: str = DEFAULT_PHYSICS,
    gravity: float = WORLD.default_gravity,
    impact: ImpactModel | None = None,
) -> Batch:
    """The jobs of a batch CSV; ``mode`` ... ``impact`` where a line does not say.

    Raises:
        InvalidScenarioError: the file cannot be read, is not CSV text, or
            lacks a scenario column.
    """
    try:
        # utf-8-sig: a spreadsheet's byte-order mark is not part of the first column's name
        with open(path, newline="", encoding="utf-8-sig") as stream:
            reader = csv.DictReader(stream)
            header = list(reader.fieldnames or [])
            lines = []
            start = reader.line_num + 1
            for row in reader:
                lines.append((start, row))
                start = reader.line_num + 1
    except OSError as exc:
        raise InvalidScenarioError(f"cannot read {path}: {exc.strerror}") from exc
    except UnicodeDecodeError:
        raise InvalidScenarioError(f"cannot read {path}: it is not UTF-8 text") from None
    except csv.Error as exc:
        raise InvalidScenarioError(f"cannot read {path}: {exc}") from None
    missing = [c for c in SCENARIO_COLUMNS if c not in header]
    if missing:
        raise InvalidScenarioError(f"{path}: missing column(s) {', '.join(missing)}")
    defaults = _Defaults(mode, physics, gravity, impact or ImpactModel())
    extra = tuple(c for c in header if c not in ROW_COLUMNS and c not in VARYING_COLUMNS)
    jobs = [_job(row, line, len(header), extra, defaults) for line, row in lines]
    return Batch(jobs, extra)


def _job(
    row: dict[str | None, str | list[str] | None],
    line: int,
    width: int,
    extra: tuple[str, ...],
    defaults: _Defaults,
) -> Job:
    """One line as a job; what cannot be read is its problem (and a NaN or the default)."""
    problems: list[str] = []
    if None in row:  # csv.DictReader keeps the values beyond the header there
        surplus = row.pop(None)
        problems.append(f"{width + len(surplus or [])} values, the header has {width}")
    cells = {name: value for name, value in row.items() if isinstance(name, str)}
    values = [_number(cells, name, problems) for name in SCENARIO_COLUMNS]
    mode = _text(cells, "mode") or defaults.mode
    if mode not in MODES:
        problems.append(f"column mode: {mode!r} is not one of {', '.join(MODES)}")
    gravity = defaults.gravity
    if _text(cells, "gravity"):
        gravity = _number(cells, "gravity", problems)
    spec = ScenarioSpec(
        (values[0], values[1], values[2]),
        (values[3], values[4], values[5]),
        gravity,
        _impact(cells, defaults.impact, problems),
        **_motion(cells, problems),
    )
    problem = f"line {line}: {'; '.join(problems)}" if problems else None
    passed = tuple((name, _text(cells, name)) for name in extra)
    return Job(spec, mode, defaults.physics, problem, passed)


def _motion(cells: dict[str, str | list[str] | None], problems: list[str]) -> dict[str, Any]:
    """The line's fly motion: ``fly_motion``, ``fly_vx``..``fly_vz``, ``fly_speed``, ``seed``.

    Empty cells leave a hovering fly; the velocity takes its three cells or none.
    """
    given = [name for name in ("fly_vx", "fly_vy", "fly_vz") if _text(cells, name)]
    velocity = None
    if given and len(given) < 3:
        problems.append("columns fly_vx, fly_vy, fly_vz: a velocity needs all three")
    elif given:
        vx, vy, vz = (_number(cells, name, problems) for name in ("fly_vx", "fly_vy", "fly_vz"))
        velocity = (vx, vy, vz)
    speed = _number(cells, "fly_speed", problems) if _text(cells, "fly_speed") else None
    seed = 0
    if text := _text(cells, "seed"):
        if text.isdigit():
            seed = int(text)
        else:
            problems.append(f"column seed: {text!r} is not a whole number >= 0")
    motion = _text(cells, "fly_motion") or "hover"
    return {"fly_motion": motion, "fly_velocity": velocity, "fly_speed": speed, "seed": seed,
            "sensor": _sensor(cells, problems)}  # fmt: skip


def _sensor(cells: dict[str, str | list[str] | None], problems: list[str]) -> Sensor | None:
    """The line's sensor (:data:`SENSOR_COLUMNS`; empty cells the defaults), None if none."""
    unread = len(problems)
    given = {name: _number(cells, name, problems) for name in SENSOR_COLUMNS if _text(cells, name)}
    if not given or len(problems) > unread:  # none given, or a cell that is not a number
        return None
    try:  # the columns not given keep the sensor's defaults
        return Sensor(**{SENSOR_FIELDS[name]: value for name, value in given.items()})
    except InvalidScenarioError as exc:  # a value the sensor refuses (NaN too): it says which
        problems.append(f"the sensor of columns {', '.join(given)}: {exc}")
        return None


def _text(cells: dict[str, str | list[str] | None], name: str) -> str:
    """A cell's text, stripped; '' when the column or the cell is missing."""
    value = cells.get(name)
    return value.strip() if isinstance(value, str) else ""


def _number(cells: dict[str, str | list[str] | None], name: str, problems: list[str]) -> float:
    """A cell as a float; NaN, and a problem naming the column, if it is not a number."""
    text = _text(cells, name)
    if not text:
        problems.append(f"column {name}: no value")
        return math.nan
    try:
        return number_from_text(text)
    except ValueError:
        problems.append(f"column {name}: {text!r} is not a number")
        return math.nan


def _impact(
    cells: dict[str, str | list[str] | None], default: ImpactModel, problems: list[str]
) -> ImpactModel:
    """The line's impact model: its ``impact`` and ``restitution`` cells over the default.

    A restitution is for the mirror model only, as ``--restitution`` is: a line of
    another model that gives one is a problem, and one that gives none does not
    take the command's.
    """
    kind = _text(cells, "impact") or default.kind
    if kind not in IMPACT_KINDS:
        problems.append(f"column impact: {kind!r} is not one of {', '.join(IMPACT_KINDS)}")
        return default
    text = _text(cells, "restitution")
    if kind != "mirror":
        if text:
            problems.append(
                f"column restitution: {text!r} is for impact mirror; the {kind} model has none"
            )
            return default
        return ImpactModel(kind)  # type: ignore[arg-type]
    restitution = default.restitution
    if text:
        try:
            restitution = number_from_text(text)
        except ValueError:
            problems.append(f"column restitution: {text!r} is not a number")
            return default
    try:
        return ImpactModel(kind, restitution)  # type: ignore[arg-type]
    except InvalidScenarioError as exc:
        problems.append(f"column restitution: {exc}")
        return default


def check_output(source: str | Path, output: str | Path) -> None:
    """Refuse an output that is the input file: writing it would destroy the input.

    Raises:
        InvalidScenarioError: both name the same file.
    """
    same = Path(source).resolve() == Path(output).resolve()
    if not same and os.path.exists(source) and os.path.exists(output):
        same = os.path.samefile(source, output)
    if same:
        raise InvalidScenarioError(
            f"-o {output} is the input {source}: write the results to another file"
        )
