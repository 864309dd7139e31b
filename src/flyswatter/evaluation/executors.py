"""Where the episodes of a batch or a sweep run: this machine's cores, or a Ray cluster.

An executor maps a function over work items and yields ``(index, result)`` as
each item finishes, in the order they finish; :func:`flyswatter.evaluation.runner.run_jobs`
puts the rows back in input order. The function and its items must be
picklable (a module-level function and plain data).

* :class:`LocalExecutor` -- the default: worker processes on this machine
  (``jobs`` of them; one runs in this process);
* :class:`RayExecutor` -- the same work as Ray tasks on an existing cluster
  (the ``ray`` extra, ``pip install flyswatter[ray]``), one task per item.

Whichever runs them, the same items give the same results: an episode
depends only on its scenario.
"""

from __future__ import annotations

import abc
import logging
import multiprocessing
import os
import signal
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from flyswatter.errors import InvalidScenarioError

EXECUTORS = ("local", "ray")


def available_cores() -> int:
    """The cores this process may run on (the default ``--jobs``)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class Executor(abc.ABC):
    """Runs ``function(item)`` for every item, yielding results as they finish."""

    name: str
    jobs: int

    @abc.abstractmethod
    def map_unordered(
        self, function: Callable[[Any], Any], items: Sequence[Any]
    ) -> Iterator[tuple[int, Any]]:
        """(index into ``items``, result) for every item, in the order they finish."""


class LocalExecutor(Executor):
    """Worker processes on this machine; ``jobs == 1`` runs in this process.

    Workers ignore SIGINT: a Ctrl-C reaches this process alone, which stops
    the workers at once and lets the caller keep every row finished so far.
    A SIGTERM ends a worker at once, whatever this process does with its own.

    Args:
        jobs: worker processes (default: every available core).
    """

    name = "local"

    def __init__(self, jobs: int | None = None) -> None:
        jobs = available_cores() if jobs is None else jobs
        if jobs < 1:
            raise InvalidScenarioError(f"--jobs {jobs}: must be >= 1")
        self.jobs = jobs

    def map_unordered(
        self, function: Callable[[Any], Any], items: Sequence[Any]
    ) -> Iterator[tuple[int, Any]]:
        """See :meth:`Executor.map_unordered`."""
        if self.jobs == 1 or len(items) < 2:
            for index, item in enumerate(items):
                yield index, function(item)
            return
        work = [(function, index, item) for index, item in enumerate(items)]
        # leaving the block (done, an error, Ctrl-C) terminates the workers at once: an
        # interrupted run keeps what had finished and waits for nothing else
        with multiprocessing.Pool(self.jobs, initializer=_worker_signals) as pool:
            yield from pool.imap_unordered(_indexed, work)


def _indexed(work: tuple[Callable[[Any], Any], int, Any]) -> tuple[int, Any]:
    function, index, item = work
    return index, function(item)


def _worker_signals() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the handler a forked worker inherits


class RayExecutor(Executor):
    """Ray tasks on a cluster: ``address`` an existing one, None a local one Ray starts.

    The cluster's workers import flyswatter themselves: install the same version
    on every node (or give Ray a ``runtime_env``). Ray is initialised once per
    process; a later executor reuses the connection.

    Args:
        address: the cluster's address ("host:port", or "auto" for the one this
            machine's ``ray start`` runs), None to start a private local instance.
        jobs: CPUs for a private local instance (with ``address``, the
            cluster's own CPUs are used: InvalidScenarioError if given).
    """

    name = "ray"

    def __init__(self, address: str | None = None, jobs: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise InvalidScenarioError(
                "--executor ray needs Ray: pip install 'flyswatter[ray]'"
            ) from None
        self._ray = ray
        if address is not None and jobs is not None:
            raise InvalidScenarioError("--jobs is for local runs: a cluster uses all its CPUs")
        if not ray.is_initialized():
            options: dict[str, Any] = {
                "log_to_driver": False,
                "include_dashboard": False,
                "logging_level": logging.WARNING,  # no progress chatter on stderr
            }
            if address is None:
                options["num_cpus"] = available_cores() if jobs is None else jobs
            else:
                options["address"] = address
            try:
                ray.init(**options)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                text = str(exc).strip()
                first = text.splitlines()[0] if text else type(exc).__name__
                where = f"the Ray cluster {address}" if address else "a local Ray instance"
                raise InvalidScenarioError(f"cannot reach {where}: {first}") from None
        self.jobs = int(ray.cluster_resources().get("CPU", 1))

    def map_unordered(
        self, function: Callable[[Any], Any], items: Sequence[Any]
    ) -> Iterator[tuple[int, Any]]:
        """See :meth:`Executor.map_unordered`."""
        ray = self._ray
        task = ray.remote(num_cpus=1)(function)
        queue = iter(enumerate(items))
        window = 2 * self.jobs  # tasks in flight: the cluster kept busy, the waits short
        running: dict[Any, int] = {}
        try:
            while True:
                for index, item in queue:
                    running[task.remote(item)] = index
                    if len(running) >= window:
                        break
                if not running:
                    return
                done, _ = ray.wait(list(running), num_returns=1)
                for ref in done:
                    yield running.pop(ref), ray.get(ref)
        finally:
            for ref in running:  # a stopped run leaves no task behind
                ray.cancel(ref)


def make_executor(name: str = "local", jobs: int | None = None, address: str | None = None):
    """The executor called ``name`` (:data:`EXECUTORS`)."""
    if name == "local":
        if address is not None:
            raise InvalidScenarioError("--address is for --executor ray")
        return LocalExecutor(jobs)
    if name == "ray":
        return RayExecutor(address, jobs)
    raise InvalidScenarioError(f"executor {name!r} is unknown; use one of {', '.join(EXECUTORS)}")
