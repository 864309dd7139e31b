"""Workspace sweeps: the flies drawn, the command, and the same rows on every executor."""

from __future__ import annotations

import csv
import math
import os
import shutil
import socket
import subprocess
import sys

import pytest

from flyswatter.cli import main
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.generators import REACH, SHOULDER_HEIGHT, Workspace, sweep_scenarios
from flyswatter.evaluation.rows import ROW_COLUMNS

pytest.importorskip("matplotlib")
TIMING_COLUMNS = {"plan_time_ms", "simulation_s"}


def read_rows(path):
    with open(path, newline="") as stream:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS}
                for row in csv.DictReader(stream)]  # fmt: skip


def test_drawn_flies_are_valid_seeded_and_fill_the_workspace():
    specs = sweep_scenarios(400, seed=7)
    space = Workspace()
    for spec in specs:
        spec.scenario()  # valid
        assert space.contains(spec.fly)
        assert spec.basket == (2.0, -2.0, 0.0)
    assert specs == sweep_scenarios(400, seed=7)
    assert sweep_scenarios(50, seed=7) == specs[:50]  # one generator per scenario
    assert sweep_scenarios(50, seed=8) != specs[:50]
    radii = [math.hypot(s.fly[0], s.fly[1]) for s in specs]
    heights = [s.fly[2] for s in specs]
    assert max(radii) > 0.9 * space.radius and min(radii) < 0.3 * space.radius
    assert max(heights) > 0.9 * space.top and min(heights) < 0.2
    assert space.radius > REACH and space.top > SHOULDER_HEIGHT + REACH  # beyond the reach


def test_grid_and_basket_ring():
    grid = sweep_scenarios(500, grid=True)
    assert 0.7 * 500 <= len(grid) <= 1.3 * 500
    assert len({s.fly for s in grid}) == len(grid)
    near = sweep_scenarios(50, seed=1, basket_ring=(0.0, 0.6))  # clipped to clear the base
    assert all(0.5 <= math.hypot(*s.basket[:2]) <= 0.6 for s in near)
    ring = sweep_scenarios(200, seed=1, basket_ring=(1.5, 5.0))
    distances = [math.hypot(*s.basket[:2]) for s in ring]
    assert min(distances) >= 1.5 and max(distances) <= 5.0
    assert len({s.basket for s in ring}) == len(ring)
    with pytest.raises(InvalidScenarioError, match="basket ring"):
        sweep_scenarios(10, basket_ring=(4.0, 2.0))
    with pytest.raises(InvalidScenarioError, match="overlaps the robot's base"):
        sweep_scenarios(10, basket=(0.1, 0.0, 0.0))
    with pytest.raises(InvalidScenarioError, match="must be >= 1"):
        sweep_scenarios(0)


def test_sweep_command_writes_csv_maps_and_summary(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "--n", "10", "--seed", "3", "--out", str(out), "--jobs", "2"]) == 0
    printed = capsys.readouterr().out
    assert "10 scenarios:" in printed and "episodes in" in printed
    rows = read_rows(out / "sweep.csv")
    assert [int(r["index"]) for r in rows] == list(range(10))
    assert list(rows[0]) == [c for c in ROW_COLUMNS if c not in TIMING_COLUMNS]
    specs = sweep_scenarios(10, seed=3)
    assert [float(r["fly_x"]) for r in rows] == [s.fly[0] for s in specs]
    assert {r["status"] for r in rows} <= {"landed", "missed", "unreachable"}
    assert all(r["refusal"] for r in rows if r["status"] == "unreachable")
    for name in ("top.png", "side.png"):
        assert (out / name).stat().st_size > 10_000
    assert (out / "summary.txt").read_text().startswith("10 scenarios:")
    again = tmp_path / "again"
    assert main(["sweep", "--n", "10", "--seed", "3", "--out", str(again), "--jobs", "1",
                 "--no-maps", "--quiet"]) == 0  # fmt: skip
    assert read_rows(again / "sweep.csv") == rows
    assert not (again / "top.png").exists()


def test_an_interrupted_sweep_leaves_only_its_own_rows(tmp_path, capsys, monkeypatch):
    """A sweep stopped after its first row, into the folder of a finished one: exit 130,
    one line, and only its own partial CSV in the folder (no earlier summary or maps)."""
    import flyswatter.evaluation.sweep as sweep
    from flyswatter.evaluation.rows import EpisodeRow

    out = tmp_path / "sweep"
    assert main(["sweep", "--n", "2", "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "side.png", "summary.txt", "sweep.csv", "top.png"
    ]  # fmt: skip
    capsys.readouterr()

    def one_row_then_interrupted(specs, mode, physics, executor, writer, *args):
        writer.write(EpisodeRow.invalid(specs[0], mode, physics, "the first row"))
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "run_rows", one_row_then_interrupted)
    assert main(["sweep", "--n", "300", "--out", str(out), "--jobs", "1", "--quiet"]) == 130
    assert capsys.readouterr().err.splitlines() == [
        f"flyswatter: interrupted: the finished rows are in {out}"
    ]
    assert [p.name for p in out.iterdir()] == ["sweep.csv"]
    assert [r["reason"] for r in read_rows(out / "sweep.csv")] == ["the first row"]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--n", "0"], "must be >= 1"),
        (["--jobs", "0"], "must be >= 1"),
        (["--basket", "0.1", "0", "0"], "overlaps the robot's base"),
        (["--basket-ring", "5", "2"], "basket ring"),
        (["--address", "127.0.0.1:1"], "--address is for --executor ray"),
        (["--seed", "-1"], "must be >= 0"),
        (["--basket-ring", "0", "0.5"], "basket ring"),  # no basket clears the base there
        (["--basket-ring", "1", "5", "--gravity", "5"], "gravity 5"),
        (["--executor", "ray", "--address", "127.0.0.1:1", "--jobs", "2"], "--jobs is for"),
    ],
)
def test_sweep_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, needle):
    try:
        status = main(["sweep", "--out", str(tmp_path / "s"), *args])
    except SystemExit as exc:  # argparse's own checks exit from the parser
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.slow
def test_ray_executor_gives_the_local_rows(tmp_path):
    """A local Ray cluster, started and stopped here, runs the same seeded sweep."""
    pytest.importorskip("ray")
    ray_cli = shutil.which("ray", path=os.path.dirname(sys.executable))
    assert ray_cli is not None
    port = _free_port()
    env = os.environ | {"RAY_AUTH_MODE": "disabled", "RAY_USAGE_STATS_ENABLED": "0"}
    start = [ray_cli, "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port),
             "--num-cpus", "2", "--include-dashboard=false", "--disable-usage-stats"]  # fmt: skip
    subprocess.run(start, env=env, check=True, capture_output=True, timeout=180)
    try:
        local, remote = tmp_path / "local", tmp_path / "ray"
        common = ["sweep", "--n", "8", "--seed", "11", "--no-maps", "--quiet"]
        done = subprocess.run(
            [sys.executable, "-m", "flyswatter.cli", *common, "--out", str(remote),
             "--executor", "ray", "--address", f"127.0.0.1:{port}"],
            env=env, capture_output=True, text=True, timeout=600,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        assert "on 2 ray workers" in done.stdout
        assert "Traceback" not in done.stderr and "INFO" not in done.stderr
        assert main([*common, "--out", str(local), "--jobs", "2"]) == 0
        assert read_rows(remote / "sweep.csv") == read_rows(local / "sweep.csv")
    finally:
        subprocess.run([ray_cli, "stop", "--force"], env=env, capture_output=True, timeout=180)
