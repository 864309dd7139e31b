"""Batches at scale: executors, rows written as they finish, progress, interruption."""

from __future__ import annotations

import csv
import dataclasses
import fcntl
import operator
import os
import signal
import struct
import subprocess
import sys
import termios
import time

import pytest

from flyswatter.errors import InvalidScenarioError, MissingExtraError
from flyswatter.evaluation.executors import LocalExecutor, available_cores, make_executor
from flyswatter.evaluation.rows import ROW_COLUMNS, EpisodeRow, RowWriter
from flyswatter.evaluation.runner import run_rows
from flyswatter.evaluation.specs import ScenarioSpec

TIMING_COLUMNS = {"plan_time_ms", "simulation_s"}  # wall times: the only columns that may differ


def specs(flies):
    return [ScenarioSpec(fly, (2.0, -2.0, 0.0), -1.0) for fly in flies]


def write_input(path, n, step=0.01):
    """n scenario rows: flies on a line in front of the arm, ``step`` [m] apart along x
    (twice that up), one below the ground."""
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["fly_x", "fly_y", "fly_z", "basket_x", "basket_y", "basket_z"])
        for i in range(n):
            z = -0.5 if i == 1 else 0.4 + 2 * step * i
            writer.writerow([0.5 + step * i, 0.5, z, 2, -2, 0])


def comparable(rows):
    return [{k: v for k, v in row.columns().items() if k not in TIMING_COLUMNS} for row in rows]


@pytest.mark.parametrize("jobs", [1, 2])
def test_local_executor_yields_every_item_once(jobs):
    items = list(range(-7, 8))
    got = dict(LocalExecutor(jobs).map_unordered(operator.neg, items))
    assert got == {i: -item for i, item in enumerate(items)}


def test_executor_arguments_are_checked():
    assert LocalExecutor().jobs == available_cores()
    with pytest.raises(InvalidScenarioError, match="must be >= 1"):
        LocalExecutor(0)
    with pytest.raises(InvalidScenarioError, match="--address is for --executor ray"):
        make_executor("local", address="127.0.0.1:1")
    with pytest.raises(InvalidScenarioError, match="unknown"):
        make_executor("dask")


def test_rows_in_input_order_whatever_the_executor(tmp_path):
    """Two workers give the rows of one, in input order, each with its index."""
    work = specs([(0.5, 0.5, 0.5), (0.5, 0.5, -1.0), (3.0, 3.0, 1.0), (0.6, -0.4, 0.6)])
    alone = run_rows(work, "precise")
    writer = RowWriter(tmp_path / "rows.csv")
    pair = run_rows(work, "precise", executor=LocalExecutor(2), writer=writer)
    writer.close()
    assert [r.index for r in pair] == [0, 1, 2, 3]
    assert comparable(pair) == comparable(alone)
    assert [r.status for r in pair] == ["landed", "invalid", "unreachable", "landed"]
    assert pair[2].refusal == "out of reach"
    with open(tmp_path / "rows.csv", newline="") as stream:
        written = list(csv.DictReader(stream))
    assert [int(r["index"]) for r in written] == [0, 1, 2, 3]
    assert list(written[0]) == list(ROW_COLUMNS)


@pytest.mark.parametrize(
    "stop", [KeyboardInterrupt(), MissingExtraError("--physics mujoco needs the mujoco extra")]
)
def test_a_ctrl_c_or_a_missing_extra_in_a_row_still_stops_the_rows(monkeypatch, stop):
    """Only an episode's own error becomes its row: a Ctrl-C or a missing extra stops them."""
    from flyswatter.simulation.system import System

    def stopped(self, scenario, *args, **kwargs):
        raise stop

    monkeypatch.setattr(System, "run", stopped)
    with pytest.raises(type(stop)):
        run_rows(specs([(0.5, 0.5, 0.5), (0.6, 0.5, 0.5)]), "seed")


def test_row_writer_keeps_whole_rows_in_finishing_order(tmp_path):
    """Before close: the rows as they finished; close sorts them into input order."""
    path = tmp_path / "rows.csv"
    writer = RowWriter(path)
    spec = ScenarioSpec((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    for index in (2, 0, 1):
        row = EpisodeRow.invalid(spec, "seed", "kinematic", "a, b\nc")
        writer.write(dataclasses.replace(row, index=index))
        with open(path, newline="") as stream:
            lines = list(csv.reader(stream))
        assert all(len(line) == len(ROW_COLUMNS) for line in lines)
    assert [line[-1] for line in lines[1:]] == ["2", "0", "1"]
    writer.close()
    with open(path, newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert [r["index"] for r in rows] == ["0", "1", "2"]
    assert rows[0]["reason"] == "a, b\nc"


def test_row_writer_reports_an_unwritable_path(tmp_path):
    with pytest.raises(InvalidScenarioError, match="cannot write"):
        RowWriter(tmp_path / "missing" / "rows.csv")


def _cli(*args, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "flyswatter.cli", *args],
        stdout=subprocess.PIPE,
        text=True,
        **kwargs,
    )


@pytest.mark.parametrize(
    ("signum", "status", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
    ids=["SIGINT", "SIGTERM"],
)
def test_interrupted_batch_keeps_every_finished_row(tmp_path, signum, status, word):
    """Ctrl-C or SIGTERM: exit 130 or 143, a one-line message, and every finished row
    whole in the output."""
    source, target = tmp_path / "in.csv", tmp_path / "out.csv"
    write_input(source, 400, step=0.001)  # all within reach: far more than can finish first
    # Ctrl-C as at a terminal, even under a runner that ignores it (a background job's
    # children inherit that, and Python then never raises KeyboardInterrupt)
    process = _cli("batch", str(source), "-o", str(target), "--jobs", "2",
                   stderr=subprocess.PIPE,
                   preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        if target.exists() and len(target.read_text().splitlines()) >= 4:
            break
        time.sleep(0.1)
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == status
    (line,) = stderr.strip().splitlines()  # no traceback, from here or a worker
    assert line.startswith(f"flyswatter: {word}: ") and f"rows are in {target}" in line
    with open(target, newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert 3 <= len(rows) < 400
    assert all(None not in row and row["index"] != "" for row in rows)  # no half row
    assert len({row["index"] for row in rows}) == len(rows)
    by_index = {int(row["index"]): row for row in rows}
    if 1 in by_index:
        assert by_index[1]["status"] == "invalid"


def test_progress_bar_on_a_terminal_only(tmp_path):
    """A bar with a rate on a terminal's stderr; nothing with --quiet or into a pipe."""
    source = tmp_path / "in.csv"
    write_input(source, 3)
    controller, terminal = os.openpty()
    fcntl.ioctl(terminal, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    try:
        process = _cli("batch", str(source), "-o", str(tmp_path / "a.csv"), "--jobs", "1",
                       stderr=terminal)  # fmt: skip
        process.communicate(timeout=240)
        os.close(terminal)
        shown = b""
        while True:
            try:
                chunk = os.read(controller, 4096)
            except OSError:
                break
            if not chunk:
                break
            shown += chunk
    finally:
        os.close(controller)
    assert process.returncode == 0
    text = shown.decode(errors="replace")
    assert "rows/s" in text or "s/ rows" in text
    assert "3/3" in text
    piped = subprocess.run(
        [sys.executable, "-m", "flyswatter.cli", "batch", str(source), "-o",
         str(tmp_path / "b.csv"), "--jobs", "1"],
        capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert piped.returncode == 0
    lines = piped.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("3 scenarios, ")
