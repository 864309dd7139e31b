"""Episodes in bulk: specs run through the System on an executor, one row each.

Each spec is run by a :class:`~flyswatter.simulation.system.System` and its
outcome becomes one :class:`~flyswatter.evaluation.rows.EpisodeRow`.

* :func:`run_one` -- one spec, one row (a spec the rules refuse, or whose episode fails
  unexpectedly, is an ``invalid`` row);
* :func:`run_jobs` -- many :class:`Job` s on an executor, each row handed to a
  :class:`~flyswatter.evaluation.rows.RowWriter` as it finishes, with a progress bar;
* :func:`run_rows` / :func:`run_scenarios` -- the same for specs in one mode.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from flyswatter.errors import FlyswatterError, MissingExtraError
from flyswatter.evaluation.executors import Executor, LocalExecutor
from flyswatter.evaluation.rows import EpisodeRow, RowWriter
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.physics.perturbation import Perturbation, PerturbationSpec
from flyswatter.simulation.registry import DEFAULT_PHYSICS


@dataclass(frozen=True)
class Job:
    """One row's work: a spec, the mode and backend to run it in.

    Attributes:
        spec: the scenario's inputs.
        mode: the planner and controller (:data:`flyswatter.simulation.registry.MODES`).
        physics: the backend (:data:`flyswatter.simulation.registry.PHYSICS`).
        problem: why the input could not be read (the row is ``invalid``, nothing
            runs), or None.
        extra: input columns passed through to the row, (name, text).
        perturbation: how the executed world differs from the model (MuJoCo
            only; ``PerturbationSpec.draw`` of the row's index), or None.
    """

    spec: ScenarioSpec
    mode: str
    physics: str = DEFAULT_PHYSICS
    problem: str | None = None
    extra: tuple[tuple[str, str], ...] = ()
    perturbation: Perturbation | None = None


def run_one(
    spec: ScenarioSpec,
    mode: str,
    physics: str = DEFAULT_PHYSICS,
    perturbation: Perturbation | None = None,
) -> EpisodeRow:
    """One episode as a row; input the scenario's rules or the mode refuse becomes a row too.

    So does an episode that raises anything else (a bug): an ``invalid`` row whose
    ``reason`` names the error, so that a batch goes on. A missing extra, a Ctrl-C
    (not an :class:`Exception`) and the like still stop the batch.
    """
    from flyswatter.simulation.system import System

    planner = _planner(mode)  # the process's, for every row: a failure here is no row's
    try:
        scenario = spec.scenario()
        started = time.perf_counter()
        system = System(
            mode, physics, planner=planner, perturbation=perturbation,
            sensor=spec.sensor, sensor_seed=spec.seed,
        )  # fmt: skip
        result = system.run(scenario, record=False)
        wall = time.perf_counter() - started
    except MissingExtraError:
        raise  # the installation, not the row: every row would fail alike
    except FlyswatterError as exc:
        return EpisodeRow.invalid(spec, mode, physics, str(exc))
    except Exception as exc:  # a bug met by this row alone: its row says so, the others run
        return EpisodeRow.invalid(spec, mode, physics, failure_reason(exc))
    return EpisodeRow.from_result(spec, mode, physics, result, wall)


def failure_reason(exc: Exception) -> str:
    """The one-line ``reason`` of a row whose episode raised ``exc`` unexpectedly."""
    message = " ".join(str(exc).split())
    what = f"{type(exc).__name__}: {message}" if message else type(exc).__name__
    return f"the episode failed: {what}"


@functools.lru_cache(maxsize=4)
def _planner(mode: str) -> Any:
    """One planner per mode and process: it owns its model and checks (slow to build)."""
    from flyswatter.simulation.system import System

    return System(mode).planner


def _run_job(job: Job) -> EpisodeRow:
    if job.problem is not None:
        row = EpisodeRow.invalid(job.spec, job.mode, job.physics, job.problem)
    else:
        row = run_one(job.spec, job.mode, job.physics, job.perturbation)
    return dataclasses.replace(row, extra=job.extra)


def run_jobs(
    jobs: Sequence[Job],
    executor: Executor | None = None,
    writer: RowWriter | None = None,
    progress: bool = False,
    description: str = "",
) -> list[EpisodeRow]:
    """Run every job on ``executor``; the rows in input order.

    Each row gets its input ``index`` and goes to ``writer`` the moment it
    finishes, so a run that is stopped has written every finished row.

    Args:
        jobs: the work, one row each.
        executor: where to run (default: one process, this one).
        writer: receives each finished row.
        progress: show a progress bar (rate, ETA) on stderr.
        description: the bar's label, before "on N cores".
    """
    executor = executor or LocalExecutor(1)
    rows: list[EpisodeRow | None] = [None] * len(jobs)
    where = f"on {executor.jobs} {executor.name} cores"
    bar = _progress_bar(len(jobs), progress, f"{description} {where}".strip())
    try:
        for index, finished in executor.map_unordered(_run_job, jobs):
            row = dataclasses.replace(finished, index=index)
            rows[index] = row
            if writer is not None:
                writer.write(row)
            bar.update(1)
    finally:
        bar.close()
    return [row for row in rows if row is not None]


def run_rows(
    specs: Sequence[ScenarioSpec],
    mode: str,
    physics: str = DEFAULT_PHYSICS,
    executor: Executor | None = None,
    writer: RowWriter | None = None,
    progress: bool = False,
    perturbation: PerturbationSpec | None = None,
) -> list[EpisodeRow]:
    """Every spec in ``mode`` and ``physics`` (:func:`run_jobs`); the rows in input order.

    With ``perturbation``, spec i runs in the MuJoCo world ``perturbation.draw(i)``.
    """
    jobs = [
        Job(
            spec, mode, physics, perturbation=None if perturbation is None else perturbation.draw(i)
        )
        for i, spec in enumerate(specs)
    ]
    return run_jobs(jobs, executor, writer, progress, mode)


def run_scenarios(
    specs: Sequence[ScenarioSpec], mode: str, jobs: int = 1, physics: str = DEFAULT_PHYSICS
) -> list[EpisodeRow]:
    """Run every spec in ``physics``; ``jobs`` > 1 uses worker processes (order kept)."""
    return run_rows(specs, mode, physics, LocalExecutor(jobs))


def _progress_bar(total: int, enabled: bool, description: str) -> Any:
    """tqdm's bar on stderr, or a silent stand-in (no terminal, or not asked for)."""
    from tqdm import tqdm

    tqdm.monitor_interval = 0  # no monitor thread: worker processes fork after the bar starts
    return tqdm(total=total, desc=description, unit=" rows", disable=not enabled, leave=True,
                dynamic_ncols=True, smoothing=0.1)  # fmt: skip
