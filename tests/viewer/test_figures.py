"""A figure of a saved record (`flyswatter plot`): its panels, its limits, its file."""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from flyswatter.cli import main
from flyswatter.config import UR10
from flyswatter.errors import RecordError
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.record import EpisodeRecord, load_record
from flyswatter.simulation.system import simulate

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

needs_matplotlib = pytest.mark.skipif(
    importlib.util.find_spec("matplotlib") is None,
    reason="the viewer extra (matplotlib) is not installed",
)


@pytest.fixture
def figures():
    """:mod:`flyswatter.viewer.figures`, imported by the tests that draw (it needs matplotlib)."""
    return importlib.import_module("flyswatter.viewer.figures")


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    """The record of a real seed-mode episode that hits and lands, saved as npz."""
    result = simulate(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)), mode="seed")
    assert result.record is not None and result.hit
    path = tmp_path_factory.mktemp("record") / "run.npz"
    result.record.save(path)
    return path


@pytest.fixture(scope="module")
def record(saved) -> EpisodeRecord:
    return load_record(saved)


def _horizontal_levels(axes) -> set[float]:
    """The heights of the axes' horizontal lines (the limits), rounded."""
    levels = set()
    for line in axes.get_lines():
        y = np.asarray(line.get_ydata(), float)
        if y.size == 2 and y[0] == y[1] and list(line.get_xdata()) == [0, 1]:
            levels.add(round(float(y[0]), 6))
    return levels


def _vertical_at(axes, t: float) -> bool:
    for line in axes.get_lines():
        x = np.asarray(line.get_xdata(), float)
        if x.size == 2 and x[0] == x[1] == pytest.approx(t):
            return True
    return False


@needs_matplotlib
def test_the_figure_draws_joints_against_their_limits_the_tip_and_the_ball(figures, record):
    """Five panels; positions, speeds and torques with the UR10's limits dashed; the tip's
    speed and the ball's height; the contact marked in every panel."""
    figure = figures.record_figure(record)
    positions, speeds, torques, tip, ball = figure.axes
    assert _horizontal_levels(positions) == {
        round(s * v, 6) for v in UR10.position_upper for s in (1, -1)
    }
    assert _horizontal_levels(speeds) == {round(v, 6) for v in UR10.joint_speed}
    assert _horizontal_levels(torques) == {round(v, 6) for v in UR10.joint_torque}
    assert len(positions.get_lines()) >= 6 and len(speeds.get_lines()) >= 6
    contact = float(record.t[record.contact_index])
    assert all(_vertical_at(axes, contact) for axes in figure.axes)
    tip_speed = np.linalg.norm(record.tip_vel, axis=1)
    assert any(np.allclose(line.get_ydata(), tip_speed) for line in tip.get_lines())
    assert any(np.allclose(line.get_ydata(), record.ball_pos[:, 2]) for line in ball.get_lines())
    assert record.ball_radius in _horizontal_levels(ball)


@needs_matplotlib
def test_the_torques_are_the_inverse_dynamics_of_the_periods(figures, record):
    """The torque panel's largest value over the limits is the episode's peak torque ratio."""
    from flyswatter.model.robot import SwatterRobot

    robot = SwatterRobot()
    figure = figures.record_figure(record, robot)
    torques = figure.axes[2]
    joints = [line for line in torques.get_lines() if len(line.get_ydata()) > 2]
    peak = max(
        float(np.max(line.get_ydata())) / limit
        for line, limit in zip(joints, UR10.joint_torque, strict=True)
    )
    starts = record.period_starts()
    expected = robot.peak_torque_ratio(record.q[starts], record.qd[starts], record.t[starts])
    assert math.isclose(peak, expected, rel_tol=1e-9)


@needs_matplotlib
def test_plot_writes_a_png_whole_and_confirms_it(saved, tmp_path, capsys):
    """`flyswatter plot run.npz -o run.png`: a PNG at exactly that path, no temporary left,
    one line on stderr."""
    target = tmp_path / "run.png"
    assert main(["plot", str(saved), "-o", str(target)]) == 0
    assert target.read_bytes().startswith(PNG_SIGNATURE)
    assert [p.name for p in tmp_path.iterdir()] == ["run.png"]
    assert capsys.readouterr().err.strip().splitlines() == [f"figure of {saved} -> {target}"]


@needs_matplotlib
def test_a_failed_figure_leaves_the_previous_file(figures, record, tmp_path, monkeypatch):
    """A figure that fails to render leaves the file as it was, and no temporary."""
    target = tmp_path / "run.png"
    target.write_bytes(b"old")

    def broken(*args, **kwargs):
        raise RuntimeError("the renderer failed")

    monkeypatch.setattr(figures.Figure, "savefig", broken)
    with pytest.raises(RuntimeError):
        figures.write_figure(record, target)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["run.png"]


@pytest.mark.parametrize(
    ("output", "needle"),
    [
        pytest.param("run.xyz", "its suffix is none of", marks=needs_matplotlib),
        pytest.param("run", "its suffix is none of", marks=needs_matplotlib),
        ("missing/run.png", "the folder"),
    ],
)
def test_plot_refuses_an_output_it_cannot_write(saved, tmp_path, capsys, output, needle):
    """A format matplotlib has not, or a missing folder: one line, exit 2, nothing written."""
    assert main(["plot", str(saved), "-o", str(tmp_path / output)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and str(tmp_path / output) in err[0]
    assert list(tmp_path.iterdir()) == []


@needs_matplotlib
def test_plot_refuses_a_path_it_cannot_replace(figures, record, saved, tmp_path, capsys):
    """An output path that is a folder: one line naming it, exit 2, no temporary left; the
    command refuses it before drawing, write_figure when it writes."""
    target = tmp_path / "run.png"
    target.mkdir()
    assert main(["plot", str(saved), "-o", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"flyswatter: error: -o {target} is a folder; give a file name"]
    with pytest.raises(RecordError, match=f"cannot write the figure to {target}: Is a directory"):
        figures.write_figure(record, target)
    assert [p.name for p in tmp_path.iterdir()] == ["run.png"] and target.is_dir()


@needs_matplotlib
def test_a_record_without_contact_is_drawn_without_the_mark(figures, record):
    """A swing that never touched the ball: no contact line, no launch point."""
    untouched = dataclasses.replace(record, contact_index=-1)
    figure = figures.record_figure(untouched)
    contact = float(record.t[record.contact_index])
    assert not any(_vertical_at(axes, contact) for axes in figure.axes)
    labels = {text.get_text() for legend in figure.legends for text in legend.get_texts()}
    assert "contact" not in labels and "shoulder pan" in labels
    assert "ball launch speed" not in figure.axes[3].get_legend_handles_labels()[1]


def test_plot_refuses_a_file_that_is_not_a_record(tmp_path, capsys):
    """Not an npz record: one line, exit 2."""
    source = tmp_path / "run.json"
    source.write_text("{}")
    assert main(["plot", str(source), "-o", str(tmp_path / "run.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"flyswatter: error: {source} is not a flyswatter record: not an npz file"]
    missing = tmp_path / "missing.npz"
    assert main(["plot", str(missing), "-o", str(tmp_path / "run.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"flyswatter: error: {missing} is not a flyswatter record: No such file or directory"
    ]
    assert not (tmp_path / "run.png").exists()


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda a: {"q": a["q"][:-5]}, "q has the shape"),
        (lambda a: {"contact_index": np.int64(10**9)}, "contact_index 1000000000 is neither"),
        (lambda a: {"dt": np.float64(0.0)}, "dt 0.0 is not a positive control period"),
    ],
)
def test_plot_refuses_a_record_whose_arrays_disagree(saved, tmp_path, change, needle):
    """A record whose shapes or indices are not SPEC's: one line, exit 2, no figure."""
    with np.load(saved) as npz:
        arrays = dict(npz)
    source = tmp_path / "edited.npz"
    np.savez(source, **{**arrays, **change(arrays)})
    target = tmp_path / "run.png"
    done = subprocess.run(
        [sys.executable, "-m", "flyswatter.cli", "plot", str(source), "-o", str(target)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"flyswatter: error: {source} is not a flyswatter record: ")
    assert needle in lines[0]
    assert not target.exists()


def test_plot_without_matplotlib_is_one_line_and_exit_2(saved, tmp_path):
    """Without the viewer extra, `plot` says what is missing in one line (exit 2)."""
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "from flyswatter.cli import main\n"
        f"sys.exit(main(['plot', {str(saved)!r}, '-o', {str(tmp_path / 'run.png')!r}]))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "matplotlib" in lines[0] and "is missing" in lines[0], done.stderr
    assert not (tmp_path / "run.png").exists()


@needs_matplotlib
def test_a_sensor_planned_record_draws_its_sightings_on_the_ball(figures, tmp_path, capsys):
    """The ball's panel adds the observations up to the touch, every proven call's aim and
    the committed aim with its bound; plot reads them from the record."""
    from flyswatter.simulation.record import load_sightings

    path = tmp_path / "moving.npz"
    assert main(["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0",
                 "--fly-motion", "constant", "--fly-velocity", "0.1", "0", "0",
                 "--record", str(path)]) == 0  # fmt: skip
    record, sightings = load_record(path), load_sightings(path)
    ball = figures.record_figure(record, sightings=sightings).axes[4]
    labels = {line.get_label(): line for line in ball.get_lines()}
    observed = labels["observed (when measured)"]
    touch = record.t[record.contact_index]
    seen = sightings.observations
    assert np.array_equal(observed.get_ydata(), seen.position[seen.measured_at <= touch, 2])
    assert len(observed.get_xdata()) < len(seen.measured_at)  # the later ones are not drawn
    proven = [call for call in sightings.calls if call.aim is not None]
    assert len(labels["aims"].get_xdata()) == len(proven) > 0
    committed = sightings.committed
    assert any(c.get_label() == "committed aim ± bound" for c in ball.containers)
    plain = figures.record_figure(record).axes[4]
    assert "aims" not in {line.get_label() for line in plain.get_lines()}
    assert committed is not None
    out = tmp_path / "moving.png"
    assert main(["plot", str(path), "-o", str(out)]) == 0
    assert out.read_bytes().startswith(PNG_SIGNATURE)
    capsys.readouterr()
