"""The report beside our modes (``flyswatter table``): every report case run, one line each.

* :func:`report_table` -- each case's report outcome and each mode's row;
* :func:`format_table` / :func:`summary_line` -- the table as text;
* :func:`write_table_csv` -- the table as CSV.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from flyswatter.atomic import atomic_write
from flyswatter.config import WORLD
from flyswatter.evaluation.executors import Executor
from flyswatter.evaluation.generators import report_specs
from flyswatter.evaluation.report import ReportCase, report_cases
from flyswatter.evaluation.rows import SCENARIO_COLUMNS, EpisodeRow
from flyswatter.evaluation.runner import run_rows
from flyswatter.evaluation.statistics import spread
from flyswatter.model.scenario import check_gravity
from flyswatter.simulation.registry import DEFAULT_PHYSICS
from flyswatter.simulation.result import Status

CELL = 36  # characters per outcome column
TABLE_CSV_FIELDS = ("status", "error", "in_basket", "contact_time", "reason")  # per mode


@dataclass(frozen=True)
class TableRow:
    """One report case: the report's outcome and our modes' rows.

    Attributes:
        case: the report's case and outcome.
        gravity: the gravity it ran under [m/s^2].
        by_mode: each mode's row.
    """

    case: ReportCase
    gravity: float
    by_mode: dict[str, EpisodeRow]


def report_table(
    modes: Sequence[str],
    gravity: float = WORLD.default_gravity,
    physics: str = DEFAULT_PHYSICS,
    executor: Executor | None = None,
    progress: bool = False,
) -> list[TableRow]:
    """Every report case with the report's outcome and each mode's (in ``physics``).

    Raises:
        InvalidScenarioError: ``gravity`` is one the scenario's rules refuse
            (before anything runs: every case would be refused).
    """
    gravity = check_gravity(gravity)
    specs = report_specs(gravity)
    by_mode = {mode: run_rows(specs, mode, physics, executor, progress=progress) for mode in modes}
    return [
        TableRow(case, gravity, {mode: by_mode[mode][i] for mode in modes})
        for i, case in enumerate(report_cases())
    ]


def _cell(row: EpisodeRow) -> str:
    if row.status == Status.INVALID:
        return "refused (bad input)"
    if row.status == Status.UNREACHABLE:
        return str(Status.UNREACHABLE)
    if row.landing_x is None or row.landing_y is None or row.error is None:
        return "no hit" if not row.hit else "in the air"
    mark = "IN" if row.in_basket else "  "
    return (
        f"({row.landing_x:5.2f}, {row.landing_y:5.2f}) "
        f"{1e3 * row.error:8.2f} {mark} {row.contact_time:4.2f} s"
    )


def _report_cell(case: ReportCase) -> str:
    if case.report_final is None:
        return "no position given"
    if not case.report_landed or case.fly[2] < WORLD.ball_radius:
        return "no hit"
    mark = "IN" if case.report_in_basket else ""
    return (
        f"({case.report_final[0]:5.2f}, {case.report_final[1]:5.2f}) "
        f"{1e3 * (case.report_error or 0.0):8.2f} {mark}"
    )


def format_table(rows: Sequence[TableRow], modes: Sequence[str]) -> str:
    """The report's outcome beside ours, one line per case, and a summary.

    Each outcome: landing point (x, y) [m], error to the basket centre [mm],
    IN when in the basket, and (ours) the time of the first contact [s].
    """
    head = f"{'fly':<22}{'basket':<10}{'report: final, error [mm]':<{CELL}}"
    head += "".join(f"{mode + ': landing, error [mm], contact':<{CELL}}" for mode in modes)
    lines = [head.rstrip(), "-" * len(head)]
    for row in rows:
        fly = "(" + ", ".join(f"{v:g}" for v in row.case.fly) + ")"
        basket = "(" + ", ".join(f"{v:g}" for v in row.case.basket[:2]) + ")"
        line = f"{fly:<22}{basket:<10}{_report_cell(row.case):<{CELL}}"
        line += "".join(f"{_cell(row.by_mode[mode]):<{CELL}}" for mode in modes)
        lines.append(line.rstrip())
    lines.append("-" * len(head))
    lines.append(summary_line(rows, modes))
    return "\n".join(lines)


def summary_line(rows: Sequence[TableRow], modes: Sequence[str]) -> str:
    """In-basket counts, median errors and contact times over the valid cases."""
    valid = [r for r in rows if r.by_mode[modes[0]].status != Status.INVALID]
    report_in = sum(r.case.report_in_basket for r in valid)
    report_errors = spread(r.case.report_error for r in valid if r.case.report_landed)
    report_median = f"{1e3 * report_errors.median:.1f} mm" if report_errors else "-"
    lines = [
        f"{len(valid)} valid cases. report: {report_in} in the basket, median error "
        f"{report_median} over its {report_errors.count if report_errors else 0} landings"
    ]
    for mode in modes:
        results = [r.by_mode[mode] for r in valid]
        n_in = sum(r.in_basket for r in results)
        errors = spread(r.error for r in results)
        unreachable = sum(r.status == Status.UNREACHABLE for r in results)
        no_hit = sum(not r.hit and r.status != Status.UNREACHABLE for r in results)
        contact = spread(r.contact_time for r in results)
        median = f"{1e3 * errors.median:.2f} mm" if errors else "-"
        contact_text = f"{contact.median:.2f} s" if contact else "-"
        lines.append(
            f"{mode}: {n_in} in the basket, median error {median} over "
            f"{errors.count if errors else 0} landings, {unreachable} unreachable, "
            f"{no_hit} not hit, median contact {contact_text}"
        )
    return "\n".join(lines)


def write_table_csv(path: str | Path, rows: Sequence[TableRow], modes: Sequence[str]) -> None:
    """The table as CSV: the case, the report's outcome, then each mode's columns."""
    flat = []
    for row in rows:
        case = row.case
        out = {
            "table": case.table,
            **dict(zip(SCENARIO_COLUMNS, case.fly + case.basket, strict=True)),
            "report_final_x": case.report_final[0] if case.report_final else None,
            "report_final_y": case.report_final[1] if case.report_final else None,
            "report_error": case.report_error,
            "report_in_basket": case.report_in_basket,
        }
        for mode in modes:
            for key in TABLE_CSV_FIELDS:
                out[f"{mode}_{key}"] = getattr(row.by_mode[mode], key)
        flat.append(out)
    with atomic_write(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(flat[0]))
        writer.writeheader()
        for out in flat:
            writer.writerow({k: ("" if v is None else v) for k, v in out.items()})
