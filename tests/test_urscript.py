"""The URScript export: the stream reproduces the record at the controller's rate, in limits."""

from __future__ import annotations

import re

import numpy as np
import pytest

from flyswatter.cli import main
from flyswatter.errors import InvalidScenarioError
from flyswatter.export.urscript import (
    LOOKAHEAD_TIME,
    SERVO_GAIN,
    servo_stream,
    stream_csv,
    urscript,
    within_limits,
)
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.system import simulate
from helpers.scripts import run_script

POSE = re.compile(r"servoj\(\[([^\]]+)\], 0, 0, ([0-9.]+), ([0-9.]+), ([0-9]+)\)")


@pytest.fixture(scope="module")
def record():
    return simulate(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)), mode="precise").record


def on_grid(record, period):
    """The record's samples at t = k period (the last of each instant)."""
    ticks = record.t / period
    keep = np.flatnonzero(np.abs(ticks - np.round(ticks)) < 1e-6)
    tick = np.round(ticks[keep])
    keep = keep[np.append(tick[1:] != tick[:-1], True)]
    return record.t[keep], record.q[keep]


@pytest.mark.parametrize("rate", [500, 125])
def test_the_program_replays_the_record_at_the_controllers_rate(record, rate):
    stream = servo_stream(record, rate)
    program = urscript(stream)
    lines = program.splitlines()
    assert lines[0].startswith("def ") and "movej(" in lines[3]
    poses = POSE.findall(program)
    assert len(poses) == len(stream.t)
    times, q = on_grid(record, 1.0 / rate)
    sent = np.array([[float(v) for v in p[0].split(",")] for p in poses])
    np.testing.assert_allclose(sent, q[: len(sent)], atol=1e-9)  # every pose, in order
    np.testing.assert_allclose(stream.t, times[: len(sent)], atol=1e-12)
    assert {(float(p[1]), float(p[2]), int(p[3])) for p in poses} == {
        (1.0 / rate, LOOKAHEAD_TIME, SERVO_GAIN)
    }
    moving = np.flatnonzero(np.any(record.q != record.q[-1], axis=1))
    assert stream.t[-1] >= record.t[moving[-1]]  # the whole motion, to the final rest
    assert stream.t[-1] - record.t[moving[-1]] <= 1.0 / rate + 1e-9
    np.testing.assert_allclose(sent[-1], record.q[-1], atol=1e-9)
    assert "stopj(" in lines[-2] and lines[-1] == "end"  # one def ... end block
    np.testing.assert_allclose(np.diff(stream.t), 1.0 / rate, atol=1e-12)  # no gaps
    position, speed = within_limits(stream)
    assert position <= 1.0 and speed <= 1.0
    assert speed > 0.5  # a real swing, not a crawl


def test_the_csv_holds_the_same_stream(record):
    stream = servo_stream(record, 500)
    rows = [line.split(",") for line in stream_csv(stream).splitlines()]
    assert rows[0][:2] == ["t", "q1"] and len(rows[0]) == 13
    values = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(values[:, 1:7], stream.q, atol=1e-9)
    np.testing.assert_allclose(values[:, 7:], stream.qd, atol=1e-9)


def test_bad_rates_and_no_motion_are_refused(record):
    with pytest.raises(InvalidScenarioError, match="500 or 125"):
        servo_stream(record, 250)
    still = simulate(Scenario((3.0, 3.0, 1.0), (2.0, -2.0, 0.0)), mode="precise").record
    with pytest.raises(InvalidScenarioError, match="did not move"):
        servo_stream(still, 500)


def test_swat_writes_the_program_and_its_csv(tmp_path, capsys):
    path = tmp_path / "swing.script"
    args = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"]
    assert main([*args, "--urscript", str(path), "--ur-rate", "125"]) == 0
    assert "at 125 Hz" in capsys.readouterr().err
    rows = path.with_suffix(".csv").read_text().split()
    assert path.read_text().count("servoj(") == len(rows) - 1  # a header, then a row a target
    out = run_script("examples/rtde_replay.py", str(path.with_suffix(".csv")), "--dry-run")
    assert "(125 Hz)" in out and "of a joint's limit" in out
    assert main(["swat", "--fly", "3", "3", "1", "--basket", "2", "-2", "0", "--urscript",
                 str(tmp_path / "none.script")]) == 2  # fmt: skip
    assert "did not move" in capsys.readouterr().err


def test_a_program_beyond_the_limits_or_into_its_own_table_is_refused(tmp_path, capsys):
    """Seed mode's report motion is too fast for the UR10: no program. A program named
    .csv would be overwritten by its table, and a missing folder is refused before any
    planning: one line, exit 2."""
    args = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"]
    path = tmp_path / "seed.script"
    assert main([*args, "--mode", "seed", "--urscript", str(path)]) == 2
    err = capsys.readouterr().err
    assert "speed limit" in err and "no program written" in err
    assert len(err.strip().splitlines()) == 1 and not path.exists()
    assert main([*args, "--urscript", str(tmp_path / "swing.csv")]) == 2
    assert "give the program another suffix" in capsys.readouterr().err
    assert main([*args, "--ur-rate", "125"]) == 2
    assert "--ur-rate is for --urscript" in capsys.readouterr().err
    captured = main([*args, "--urscript", str(tmp_path / "missing" / "s.script")])
    out = capsys.readouterr()
    assert captured == 2 and "does not exist" in out.err and out.out == ""
