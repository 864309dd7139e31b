"""The ``flyswatter`` command line: a thin layer over the Python API.

Subcommands (SPEC.md, "Command line"):

* ``swat``  -- one episode, headless; a summary, or ``--json``;
* ``batch`` -- a CSV of scenarios in, a CSV of results out, on every core or a Ray cluster;
* ``sweep`` -- flies over the whole workspace: a CSV, maps and a summary;
* ``table`` -- the report's test cases, the report's outcome beside ours;
* ``urdf``  -- the UR10 with the swatter as one URDF;
* ``plot``  -- a figure of a saved record (needs the ``viewer`` extra);
* ``view``  -- the browser viewer (needs the ``viewer`` extra).

Input that SPEC.md rules out exits with status 2 and one line on stderr. A
Ctrl-C (SIGINT) or a SIGTERM stops ``swat``, ``batch``, ``sweep`` and ``table``
with one line saying what was written, and exit 130 or 143.

Modules:

* :mod:`~flyswatter.cli.parser` -- the argument parser of every subcommand, the exit statuses;
* :mod:`~flyswatter.cli.swat` -- ``swat``: one episode, its summary and the files it writes;
* :mod:`~flyswatter.cli.evaluation` -- ``batch``, ``sweep`` and ``table``: many episodes;
* :mod:`~flyswatter.cli.tools` -- ``urdf``, ``plot`` and ``view``;
* :mod:`~flyswatter.cli.__main__` -- ``python -m flyswatter.cli``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence

from flyswatter.cli import evaluation, swat, tools
from flyswatter.cli.parser import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_TERMINATED,
    Terminated,
    build_parser,
)
from flyswatter.cli.swat import summary
from flyswatter.errors import FlyswatterError, MissingExtraError

__all__ = ["EXIT_BAD_INPUT", "EXIT_OK", "build_parser", "main", "summary"]

COMMANDS: dict[str, Callable[..., int]] = {
    "swat": swat.swat,
    "batch": evaluation.batch,
    "sweep": evaluation.sweep,
    "table": evaluation.table,
    "urdf": tools.urdf,
    "plot": tools.plot,
    "view": tools.view,
}
# the commands that run long and write files: a SIGTERM stops them as a Ctrl-C does
STOPPED_BY_SIGTERM = frozenset({"swat", "batch", "sweep", "table"})


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        with _sigterm_as_interrupt(args.command in STOPPED_BY_SIGTERM):
            status = COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except (FlyswatterError, MissingExtraError) as exc:
        print(f"flyswatter: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader went away (`flyswatter table | head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except OSError as exc:
        print(f"flyswatter: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ImportError as exc:
        print(
            f"flyswatter: error: {exc.name or exc} is missing; run `make install`", file=sys.stderr
        )
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED


@contextlib.contextmanager
def _sigterm_as_interrupt(wanted: bool) -> Iterator[None]:
    """While the command runs, a SIGTERM raises :class:`Terminated`; set back after.

    Only in the main thread, the one Python's signal handlers run in.
    """
    if not wanted or threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminate(signum, frame) -> None:
        raise Terminated

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
