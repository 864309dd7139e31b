"""Where in the workspace does it work? A sweep's specs run into a folder.

The specs are :func:`flyswatter.evaluation.generators.sweep_scenarios`' (flies
drawn or on a lattice over the arm's reach; re-exported here with
:data:`DEFAULT_BASKET`). :func:`run_sweep` runs them on an executor into a
folder: ``sweep.csv`` (the batch columns,
:data:`flyswatter.evaluation.rows.ROW_COLUMNS`), the maps of
:mod:`flyswatter.evaluation.maps` and ``summary.txt``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from flyswatter.atomic import atomic_write
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.executors import Executor
from flyswatter.evaluation.generators import DEFAULT_BASKET, sweep_scenarios
from flyswatter.evaluation.rows import EpisodeRow, RowWriter
from flyswatter.evaluation.runner import run_rows
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.evaluation.sweep_summary import MAP_FILES, summary
from flyswatter.physics.perturbation import PerturbationSpec
from flyswatter.simulation.registry import DEFAULT_PHYSICS

__all__ = ["DEFAULT_BASKET", "SweepResult", "run_sweep", "sweep_scenarios"]

SUMMARY_FILE = "summary.txt"


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` wrote and measured.

    Attributes:
        rows: every scenario's row, in input order.
        csv: the rows' CSV; maps: the PNG maps; summary: the text summary's file.
        wall_s: the run's wall time [s] (episodes only, not the maps).
        executor, jobs: where it ran.
    """

    rows: list[EpisodeRow]
    csv: Path
    maps: list[Path]
    summary: Path
    wall_s: float
    executor: str
    jobs: int


def run_sweep(
    specs: Sequence[ScenarioSpec],
    out: str | Path,
    mode: str,
    physics: str = DEFAULT_PHYSICS,
    executor: Executor | None = None,
    progress: bool = False,
    title: str = "",
    basket: Sequence[float] | None = None,
    maps: bool = True,
    perturbation: PerturbationSpec | None = None,
) -> SweepResult:
    """Run a sweep into the folder ``out``: sweep.csv, top.png, side.png, summary.txt.

    With ``perturbation``, fly i runs in the MuJoCo world ``perturbation.draw(i)``.

    The CSV grows a row at a time as episodes finish (an interrupted sweep
    keeps them) and is put in input order at the end. An earlier sweep's summary
    and maps are removed before the first row, so the folder never holds the
    files of two sweeps: an interrupted one leaves its own partial CSV alone.
    """
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidScenarioError(f"cannot create {out}: {exc.strerror}") from exc
    _remove_earlier_results(folder)
    writer = RowWriter(folder / "sweep.csv")
    started = time.perf_counter()
    finished = False
    try:
        rows = run_rows(specs, mode, physics, executor, writer, progress, perturbation)
        finished = True
    finally:
        writer.close(in_order=finished)
    wall = time.perf_counter() - started
    written: list[Path] = []
    if maps:
        from flyswatter.evaluation.maps import write_maps  # matplotlib: the viewer extra

        written = write_maps(rows, folder, basket=basket, title=title)
    summary_path = folder / SUMMARY_FILE
    with atomic_write(summary_path, "w", encoding="utf-8") as stream:
        stream.write(summary(rows) + "\n")
    jobs = executor.jobs if executor is not None else 1
    name = executor.name if executor is not None else "local"
    return SweepResult(rows, folder / "sweep.csv", written, summary_path, wall, name, jobs)


def _remove_earlier_results(folder: Path) -> None:
    """Remove an earlier sweep's summary, then its maps (the summary says a sweep finished).

    Raises:
        InvalidScenarioError: one of them cannot be removed.
    """
    for name in (SUMMARY_FILE, *MAP_FILES):
        try:
            (folder / name).unlink(missing_ok=True)
        except OSError as exc:
            raise InvalidScenarioError(
                f"cannot remove the earlier {folder / name}: {exc.strerror}"
            ) from exc
