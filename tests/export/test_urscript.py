"""The URScript export: the stream reproduces the record at the controller's rate, in limits."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

from flyswatter.cli import main
from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.export.urscript import (
    LOOKAHEAD_TIME,
    SERVO_GAIN,
    servo_stream,
    stream_csv,
    urscript,
    within_limits,
)
from flyswatter.model.geometry import T_TOOL0_TIP
from flyswatter.model.robot import TOOL0_FRAME
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.system import simulate
from helpers.scripts import run_script

POSE = re.compile(r"servoj\(\[([^\]]+)\], 0, 0, ([0-9.]+), ([0-9.]+), ([0-9]+)\)")
PAYLOAD = re.compile(r"^  set_payload\(([-0-9.e]+), \[([^\]]+)\]\)$", re.MULTILINE)
TCP = re.compile(r"^  set_tcp\(p\[([^\]]+)\]\)$", re.MULTILINE)
PEAKS = re.compile(r"peak joint accelerations ([-0-9., ]+) rad/s\^2")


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
    assert lines[0].startswith("def ") and "movej(" in lines[5]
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


def _floats(text):
    return np.array([float(v) for v in text.split(",")])


def test_the_payload_is_the_swatters(record):
    """set_payload before the motion: 0.25 kg, its centre of mass the handle's and the
    plate's (uniform solids along tool0's z) in the flange frame."""
    program = urscript(servo_stream(record, 500))
    ((mass, centre),) = PAYLOAD.findall(program)
    assert float(mass) == pytest.approx(0.25, abs=1e-12)
    assert float(mass) == pytest.approx(WORLD.handle_mass + WORLD.plate_mass, abs=1e-12)
    handle_z, plate_z = WORLD.handle_length / 2, WORLD.tip_offset
    expected_z = (WORLD.handle_mass * handle_z + WORLD.plate_mass * plate_z) / float(mass)
    np.testing.assert_allclose(_floats(centre), [0.0, 0.0, expected_z], atol=1e-6)
    assert program.index("set_payload(") < program.index("movej(")


def test_the_tcp_is_the_simulators_tip(robot, record, rng):
    """set_tcp is T_TOOL0_TIP as x, y, z and a rotation vector: tool0 moved by it is
    the simulator's swatter tip at any configuration."""
    program = urscript(servo_stream(record, 500))
    (pose,) = TCP.findall(program)
    pose = _floats(pose)
    tcp = pin.SE3(pin.exp3(pose[3:]), pose[:3])
    np.testing.assert_allclose(tcp.homogeneous, T_TOOL0_TIP, atol=1e-6)
    data, tool0 = robot.model.createData(), robot.model.getFrameId(TOOL0_FRAME)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 6)
        pin.framesForwardKinematics(robot.model, data, q)
        np.testing.assert_allclose((data.oMf[tool0] * tcp).homogeneous,
                                   robot.tip_placement(q).homogeneous, atol=1e-6)  # fmt: skip
    assert program.index("set_tcp(") < program.index("movej(")


@pytest.mark.parametrize("rate", [500, 125])
def test_the_summary_gives_the_targets_peak_accelerations(record, rate):
    """The summary comment's six accelerations are the servoj targets' second differences
    at the program's period (the arm at rest before and after)."""
    program = urscript(servo_stream(record, rate))
    (peaks,) = PEAKS.findall(program.splitlines()[1])
    sent = np.array([_floats(p[0]) for p in POSE.findall(program)])
    sent = np.concatenate([sent[:1], sent, sent[-1:]])
    expected = np.abs(np.diff(sent, n=2, axis=0)).max(axis=0) * rate**2
    np.testing.assert_allclose(_floats(peaks), expected, atol=0.05)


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
    assert "at 125 Hz" in (err := capsys.readouterr().err) and "peak joint accelerations" in err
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
