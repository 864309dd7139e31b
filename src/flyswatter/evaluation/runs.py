"""Scenarios in bulk: the report's cases, CSV batches, random scenario sets.

* :func:`report_cases` -- the two tables of the report (shipped as package
  data, ``flyswatter/data/seed_cases.csv``), with the report's outcome;
* :func:`run_rows` -- many episodes on an executor (:mod:`flyswatter.evaluation.executors`),
  each row handed to a :class:`RowWriter` as it finishes, with a progress bar;
* :func:`run_scenarios` -- the same, in input order, for the API;
* :func:`report_table` / :func:`format_table` -- the report beside our modes
  (``flyswatter table``);
* :func:`random_scenarios` -- the random set the precise mode is measured on.
"""

from __future__ import annotations

import csv
import functools
import io
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from flyswatter.atomic import atomic_write
from flyswatter.config import WORLD
from flyswatter.errors import FlyswatterError, InvalidScenarioError
from flyswatter.evaluation.executors import Executor, LocalExecutor
from flyswatter.model.scenario import (
    ImpactModel,
    Scenario,
    basket_clear_of_base,
    in_basket,
    landing_error,
)
from flyswatter.simulation.registry import DEFAULT_PHYSICS
from flyswatter.simulation.result import Status

SCENARIO_COLUMNS = ("fly_x", "fly_y", "fly_z", "basket_x", "basket_y", "basket_z")
RESULT_COLUMNS = (
    "mode",
    "status",
    "hit",
    "contact_time",
    "landing_x",
    "landing_y",
    "landing_z",
    "error",
    "in_basket",
    "plan_time_ms",
    "reason",
)
# the other columns of a row (run_one), in this order, then the row's input index
DETAIL_COLUMNS = (
    "physics",
    "gravity",
    "impact",
    "restitution",
    "refusal",
    "peak_speed_ratio",
    "peak_torque_ratio",
    "min_ground_clearance",
    "min_self_clearance",
    "duration",
    "impacts",
    "filtered_periods",
    "departures",
    "tracking_position_error",
    "tracking_velocity_error",
    "tracking_normal_error",
    "simulation_s",
)
ROW_COLUMNS = (*SCENARIO_COLUMNS, *RESULT_COLUMNS, *DETAIL_COLUMNS, "index")


@dataclass(frozen=True)
class ReportCase:
    """One row of the report's tables.

    Attributes:
        table: "main" (the video cases) or "edge" (appendix A).
        fly, basket: the inputs [m].
        report_final: the ball's final position the report got [m], or None.
        note: the report's comment.
    """

    table: str
    fly: tuple[float, float, float]
    basket: tuple[float, float, float]
    report_final: tuple[float, float, float] | None
    note: str

    @property
    def report_error(self) -> float | None:
        """The report's horizontal landing error [m] (None if it gave no position)."""
        if self.report_final is None:
            return None
        return landing_error(self.report_final, self.basket)

    @property
    def report_landed(self) -> bool:
        """Whether the report's ball came down to the ground.

        Down means a final position at z = ball radius; one left at the fly's
        height was never hit.
        """
        return self.report_final is not None and self.report_final[2] <= WORLD.ball_radius + 1e-9

    @property
    def report_in_basket(self) -> bool:
        """Whether the report's ball ended in the basket (SPEC.md's rule)."""
        return self.report_landed and in_basket(self.report_error)


def _triple(row: dict[str, str], prefix: str) -> tuple[float, float, float]:
    """The x, y, z columns of ``prefix`` as floats."""
    return float(row[prefix + "x"]), float(row[prefix + "y"]), float(row[prefix + "z"])


def report_cases() -> list[ReportCase]:
    """The report's test cases, in its order."""
    text = resources.files("flyswatter").joinpath("data/seed_cases.csv").read_text()
    cases = []
    for row in csv.DictReader(text.splitlines()):
        final = None
        if row["seed_final_x"]:
            final = _triple(row, "seed_final_")
        cases.append(
            ReportCase(
                table=row["table"],
                fly=_triple(row, "fly_"),
                basket=_triple(row, "basket_"),
                report_final=final,
                note=row["seed_note"],
            )
        )
    return cases


def read_scenarios_csv(
    path: str | Path, gravity: float = WORLD.default_gravity, impact: ImpactModel | None = None
) -> list[dict]:
    """Rows of a batch CSV (SPEC.md columns) as scenario specs, unvalidated.

    Raises:
        InvalidScenarioError: a column is missing or a value is not a number.
    """
    try:
        # utf-8-sig: a spreadsheet's byte-order mark is not part of the first column's name
        with open(path, newline="", encoding="utf-8-sig") as stream:
            reader = csv.DictReader(stream)
            rows = list(reader)
            header = reader.fieldnames or []
    except OSError as exc:
        raise InvalidScenarioError(f"cannot read {path}: {exc.strerror}") from exc
    except UnicodeDecodeError:
        raise InvalidScenarioError(f"cannot read {path}: it is not UTF-8 text") from None
    except csv.Error as exc:
        raise InvalidScenarioError(f"cannot read {path}: {exc}") from None
    missing = [c for c in SCENARIO_COLUMNS if c not in header]
    if missing:
        raise InvalidScenarioError(f"{path}: missing column(s) {', '.join(missing)}")
    specs = []
    for line, row in enumerate(rows, start=2):
        if None in row:  # csv.DictReader keeps the values beyond the header there
            raise InvalidScenarioError(
                f"{path}, line {line}: {len(header) + len(row[None])} values, the header has "
                f"{len(header)}"
            )
        try:
            values = [float(row[c]) for c in SCENARIO_COLUMNS]
        except (TypeError, ValueError):
            raise InvalidScenarioError(f"{path}, line {line}: a value is not a number") from None
        specs.append(
            {
                "fly": tuple(values[:3]),
                "basket": tuple(values[3:]),
                "gravity": gravity,
                "impact": impact or ImpactModel(),
            }
        )
    return specs


def run_one(spec: dict, mode: str, physics: str = DEFAULT_PHYSICS) -> dict:
    """One episode as a flat dict of the result columns; bad input becomes a row too."""
    from flyswatter.simulation.system import System

    base = {
        "fly_x": spec["fly"][0],
        "fly_y": spec["fly"][1],
        "fly_z": spec["fly"][2],
        "basket_x": spec["basket"][0],
        "basket_y": spec["basket"][1],
        "basket_z": spec["basket"][2],
        "mode": mode,
        "physics": physics,
        "gravity": spec["gravity"],
        "impact": spec["impact"].kind,
        "restitution": spec["impact"].restitution,
    }
    try:  # refused by the scenario's rules or the mode: still one row
        scenario = Scenario(spec["fly"], spec["basket"], spec["gravity"], spec["impact"])
        started = time.perf_counter()
        result = System(mode, physics, planner=_planner(mode)).run(scenario, record=False)
        wall = time.perf_counter() - started
    except FlyswatterError as exc:
        return base | {
            "status": Status.INVALID, "hit": False, "in_basket": False, "reason": str(exc)
        }  # fmt: skip
    landing: list[float | None] = list(result.landing or (None, None, None))
    return base | {
        "status": result.status,
        "hit": result.hit,
        "contact_time": result.contact_time,
        "landing_x": landing[0],
        "landing_y": landing[1],
        "landing_z": landing[2],
        "error": result.error,
        "in_basket": result.in_basket,
        "plan_time_ms": result.plan_time_ms,
        "reason": result.reason,
        "refusal": None if result.refusal is None else str(result.refusal),
        "peak_speed_ratio": result.peak_speed_ratio,
        "peak_torque_ratio": result.peak_torque_ratio,
        "min_ground_clearance": result.min_ground_clearance,
        "duration": result.duration,
        "impacts": result.impacts,
        "filtered_periods": result.filtered_periods,
        "min_self_clearance": result.min_self_clearance,
        "departures": "" if result.departures is None else " ".join(result.departures),
        "tracking_position_error": result.tracking_position_error,
        "tracking_velocity_error": result.tracking_velocity_error,
        "tracking_normal_error": result.tracking_normal_error,
        "simulation_s": wall - 1e-3 * result.plan_time_ms,  # the episode's wall time, unplanned
    }


@functools.lru_cache(maxsize=4)
def _planner(mode: str):
    """One planner per mode and process: it owns its model and checks (slow to build)."""
    from flyswatter.simulation.system import System

    return System(mode).planner


def _run_item(item: tuple[dict, str, str]) -> dict:
    return run_one(*item)


def run_rows(
    specs: Sequence[dict],
    mode: str,
    physics: str = DEFAULT_PHYSICS,
    executor: Executor | None = None,
    writer: RowWriter | None = None,
    progress: bool = False,
) -> list[dict]:
    """Run every scenario on ``executor``; the rows in input order.

    Each row gets its input ``index`` and goes to ``writer`` the moment it
    finishes, so a run that is stopped has written every finished row.

    Args:
        specs: scenario specs (:func:`read_scenarios_csv`'s).
        mode: the planner and controller (:data:`flyswatter.simulation.registry.MODES`).
        physics: the backend (:data:`flyswatter.simulation.registry.PHYSICS`).
        executor: where to run (default: one process, this one).
        writer: receives each finished row.
        progress: show a progress bar (rate, ETA) on stderr.
    """
    executor = executor or LocalExecutor(1)
    work = [(spec, mode, physics) for spec in specs]
    rows: list[dict | None] = [None] * len(work)
    bar = _progress_bar(len(work), progress, f"{mode} on {executor.jobs} {executor.name} cores")
    try:
        for index, row in executor.map_unordered(_run_item, work):
            row["index"] = index
            rows[index] = row
            if writer is not None:
                writer.write(row)
            bar.update(1)
    finally:
        bar.close()
    return [row for row in rows if row is not None]


def _progress_bar(total: int, enabled: bool, description: str):
    """tqdm's bar on stderr, or a silent stand-in (no terminal, or not asked for)."""
    from tqdm import tqdm

    tqdm.monitor_interval = 0  # no monitor thread: worker processes fork after the bar starts
    return tqdm(total=total, desc=description, unit=" rows", disable=not enabled, leave=True,
                dynamic_ncols=True, smoothing=0.1)  # fmt: skip


def run_scenarios(
    specs: Sequence[dict], mode: str, jobs: int = 1, physics: str = DEFAULT_PHYSICS
) -> list[dict]:
    """Run every scenario in ``physics``; ``jobs`` > 1 uses worker processes (order kept)."""
    return run_rows(specs, mode, physics, LocalExecutor(jobs))


class RowWriter:
    """A result CSV that grows a whole row at a time, in the order rows finish.

    The header goes first; every row is one ``write`` of its whole line,
    flushed, so an interrupted run leaves every finished row and no half row.
    :meth:`close` rewrites the file in input order (by the ``index`` column),
    atomically. Columns: :data:`ROW_COLUMNS`.

    Raises:
        InvalidScenarioError: the file cannot be written.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self._stream = open(self.path, "w", newline="", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise InvalidScenarioError(f"cannot write {path}: {exc.strerror}") from exc
        self._stream.write(_csv_line(ROW_COLUMNS))
        self._stream.flush()
        self.rows = 0

    def write(self, row: dict) -> None:
        """Append one finished row."""
        self._stream.write(_csv_line(row.get(c) for c in ROW_COLUMNS))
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
            lines = sorted(reader, key=lambda line: int(line[-1]))
        with atomic_write(self.path, "w", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream)
            writer.writerow(header)
            writer.writerows(lines)


def _csv_line(values: Iterable) -> str:
    buffer = io.StringIO()
    csv.writer(buffer).writerow(["" if v is None else v for v in values])
    return buffer.getvalue()


def report_table(
    modes: Sequence[str],
    gravity: float = WORLD.default_gravity,
    jobs: int = 1,
    physics: str = DEFAULT_PHYSICS,
) -> list[dict]:
    """Every report case with the report's outcome and each mode's (in ``physics``)."""
    cases = report_cases()
    specs = [
        {"fly": c.fly, "basket": c.basket, "gravity": gravity, "impact": ImpactModel()}
        for c in cases
    ]
    by_mode = {mode: run_scenarios(specs, mode, jobs, physics) for mode in modes}
    rows = []
    for i, case in enumerate(cases):
        row = {"case": case, "gravity": gravity}
        for mode in modes:
            row[mode] = by_mode[mode][i]
        rows.append(row)
    return rows


CELL = 36  # characters per outcome column


def _cell(result: dict) -> str:
    status = result["status"]
    if status == Status.INVALID:
        return "refused (bad input)"
    if status == Status.UNREACHABLE:
        return str(Status.UNREACHABLE)
    if result.get("landing_x") is None:
        return "no hit" if not result["hit"] else "in the air"
    mark = "IN" if result["in_basket"] else "  "
    return (
        f"({result['landing_x']:5.2f}, {result['landing_y']:5.2f}) "
        f"{1e3 * result['error']:8.2f} {mark} {result['contact_time']:4.2f} s"
    )


def format_table(rows: Sequence[dict], modes: Sequence[str]) -> str:
    """The report's outcome beside ours, one line per case, and a summary.

    Each outcome: landing point (x, y) [m], error to the basket centre [mm],
    IN when in the basket, and (ours) the time of the first contact [s].
    """
    head = f"{'fly':<22}{'basket':<10}{'report: final, error [mm]':<{CELL}}"
    head += "".join(f"{mode + ': landing, error [mm], contact':<{CELL}}" for mode in modes)
    lines = [head.rstrip(), "-" * len(head)]
    for row in rows:
        case: ReportCase = row["case"]
        fly = "(" + ", ".join(f"{v:g}" for v in case.fly) + ")"
        basket = "(" + ", ".join(f"{v:g}" for v in case.basket[:2]) + ")"
        if case.report_final is None:
            report = "no position given"
        elif not case.report_landed or case.fly[2] < WORLD.ball_radius:
            report = "no hit"
        else:
            mark = "IN" if case.report_in_basket else ""
            report = (
                f"({case.report_final[0]:5.2f}, {case.report_final[1]:5.2f}) "
                f"{1e3 * (case.report_error or 0.0):8.2f} {mark}"
            )
        line = f"{fly:<22}{basket:<10}{report:<{CELL}}"
        line += "".join(f"{_cell(row[mode]):<{CELL}}" for mode in modes)
        lines.append(line.rstrip())
    lines.append("-" * len(head))
    lines.append(summary_line(rows, modes))
    return "\n".join(lines)


def summary_line(rows: Sequence[dict], modes: Sequence[str]) -> str:
    """In-basket counts, median errors and contact times over the valid cases."""
    valid = [r for r in rows if r[modes[0]]["status"] != Status.INVALID]
    report_in = sum(r["case"].report_in_basket for r in valid)
    report_errors = [r["case"].report_error for r in valid if r["case"].report_landed]
    lines = [
        f"{len(valid)} valid cases. report: {report_in} in the basket, median error "
        f"{1e3 * np.median(report_errors):.1f} mm over its {len(report_errors)} landings"
    ]
    for mode in modes:
        results = [r[mode] for r in valid]
        n_in = sum(bool(r["in_basket"]) for r in results)
        errors = [r["error"] for r in results if r.get("error") is not None]
        unreachable = sum(r["status"] == Status.UNREACHABLE for r in results)
        no_hit = sum(not r["hit"] and r["status"] != Status.UNREACHABLE for r in results)
        contact = [r["contact_time"] for r in results if r.get("contact_time") is not None]
        median = f"{1e3 * np.median(errors):.2f} mm" if errors else "-"
        contact_text = f"{np.median(contact):.2f} s" if contact else "-"
        lines.append(
            f"{mode}: {n_in} in the basket, median error {median} over {len(errors)} landings, "
            f"{unreachable} unreachable, {no_hit} not hit, median contact {contact_text}"
        )
    return "\n".join(lines)


def write_table_csv(path: str | Path, rows: Sequence[dict], modes: Sequence[str]) -> None:
    """The table as CSV: the case, the report's outcome, then each mode's columns."""
    flat = []
    for row in rows:
        case: ReportCase = row["case"]
        out = {
            "table": case.table,
            **dict(zip(SCENARIO_COLUMNS, case.fly + case.basket, strict=True)),
            "report_final_x": case.report_final[0] if case.report_final else None,
            "report_final_y": case.report_final[1] if case.report_final else None,
            "report_error": case.report_error,
            "report_in_basket": case.report_in_basket,
        }
        for mode in modes:
            for key in ("status", "error", "in_basket", "contact_time", "reason"):
                out[f"{mode}_{key}"] = row[mode].get(key)
        flat.append(out)
    with atomic_write(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(flat[0]))
        writer.writeheader()
        for out in flat:
            writer.writerow({k: ("" if v is None else v) for k, v in out.items()})


def random_scenarios(
    n: int,
    seed: int = 0,
    fly_radius: tuple[float, float] = (0.45, 1.05),
    fly_height: tuple[float, float] = (0.35, 1.1),
    basket_distance: tuple[float, float] = (1.5, 4.5),
    gravity: float = WORLD.default_gravity,
) -> list[dict]:
    """Random scenario specs: fly at a horizontal radius and height, basket on the ground.

    The fly's radius is from the base axis; the basket's distance is from the
    origin, both uniform; azimuths uniform.
    """
    rng = np.random.default_rng(seed)
    specs = []
    for _ in range(n):
        r = rng.uniform(*fly_radius)
        a = rng.uniform(-np.pi, np.pi)
        z = rng.uniform(*fly_height)
        d = rng.uniform(*basket_distance)
        b = rng.uniform(-np.pi, np.pi)
        specs.append(
            {
                "fly": (float(r * np.cos(a)), float(r * np.sin(a)), float(z)),
                "basket": (float(d * np.cos(b)), float(d * np.sin(b)), 0.0),
                "gravity": gravity,
                "impact": ImpactModel(),
            }
        )
    return specs


def workspace_scenarios(
    n: int,
    seed: int = 0,
    fly_radius: tuple[float, float] = (0.3, 1.35),
    fly_height: tuple[float, float] = (0.05, 1.4),
    basket_distance: tuple[float, float] = (0.6, 8.0),
    gravity: tuple[float, float] = (-12.0, -0.5),
    restitution: tuple[float, float] = (0.5, 1.0),
) -> list[dict]:
    """Random scenario specs across the whole workspace (the promise campaign's).

    The fly at a uniform horizontal radius from the base axis, azimuth and
    height; the basket on the ground at a uniform distance from the fly,
    in any direction; gravity uniform; half the scenarios (at random) with
    the ``transfer`` impact, the others ``mirror`` with a uniform restitution.
    A basket that would overlap the robot's base (closer than base radius +
    basket radius to the base axis, which :class:`Scenario` refuses) is drawn
    again in a new direction. Each spec is drawn from its own generator (``seed``, index), so that a
    scenario does not depend on how many were drawn before it.
    """
    specs = []
    for index in range(n):
        rng = np.random.default_rng([seed, index])
        r = rng.uniform(*fly_radius)
        a = rng.uniform(-np.pi, np.pi)
        fly = (float(r * np.cos(a)), float(r * np.sin(a)), float(rng.uniform(*fly_height)))
        d = rng.uniform(*basket_distance)
        while True:
            b = rng.uniform(-np.pi, np.pi)
            basket = (fly[0] + float(d * np.cos(b)), fly[1] + float(d * np.sin(b)), 0.0)
            if basket_clear_of_base(basket):
                break
        g = float(rng.uniform(*gravity))
        if rng.uniform() < 0.5:
            impact = ImpactModel()
        else:
            impact = ImpactModel("mirror", float(rng.uniform(*restitution)))
        specs.append({"fly": fly, "basket": basket, "gravity": g, "impact": impact})
    return specs
