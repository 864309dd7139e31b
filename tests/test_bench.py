"""Smoke runs of the benchmark scripts (they print tables; nothing here times them)."""

from __future__ import annotations

from helpers.scripts import run_script


def run(script: str, *args: str) -> str:
    return run_script(f"bench/{script}", *args)


def test_bench_random_prints_its_table():
    """bench_random.py runs a small set and reports the in-basket share."""
    out = run("bench_random.py", "--n", "3", "--jobs", "1")
    assert "in the basket" in out
    assert "plan time [ms]" in out


def test_bench_planning_prints_both_modes():
    """bench_planning.py times both modes: median, p90, p99 and the refusals' own p99."""
    out = run("bench_planning.py", "--n", "2", "--repeat", "1")
    assert "seed" in out and "precise" in out
    assert "median ms" in out and "p99 ms" in out and "refusal p99 ms" in out


def test_bench_core_prints_the_table_of_targets():
    """bench_core.py (make bench) measures every row of the compiled core's table."""
    out = run(
        "bench_core.py", "--n", "2", "--repeat", "1", "--episodes", "1",
        "--sweep-n", "2", "--campaign-n", "2", "--jobs", "1",
    )  # fmt: skip
    assert "| measure | now | target |" in out
    for row in ("precise planning, random 2", "refusals", "seed planning", "kinematic episode",
                "MuJoCo episode", "sweep, 1 jobs", "campaign, 1 jobs"):  # fmt: skip
        assert row in out


def test_acceleration_sweep_prints_each_limit_set():
    """acceleration_sweep.py plans under each limit set and prints the per-case soonest."""
    out = run("acceleration_sweep.py", "--cases", "2", "--sets", "2", "--jobs", "1")
    assert "15 on every joint (planning)" in out and "20 on every joint" in out
    assert "soonest of the sets, per case" in out


def test_low_fly_runup_prints_a_table_per_refused_case():
    """low_fly_runup.py analyses a low fly precise mode refuses for the ground."""
    out = run("low_fly_runup.py", "--cases", "1")
    assert "hit states" in out and "within torque [mm]" in out


def test_campaign_prints_promises_and_refusals(tmp_path):
    """campaign.py runs a few workspace scenarios, prints its counts and writes its rows."""
    out = tmp_path / "rows.csv"
    text = run("campaign.py", "--n", "4", "--jobs", "1", "--out", str(out))
    assert "kept their promise" in text and "refused (unreachable)" in text
    assert len(out.read_text().splitlines()) == 5  # a header and one row a scenario


def test_moving_campaign_takes_its_motions_in_turn():
    """campaign.py --moving --motions levy plans levy flies from the sensor, and a motion it
    does not know is refused in one line."""
    text = run("campaign.py", "--n", "1", "--jobs", "1", "--moving", "--motions", "levy")
    assert "1 moving-fly scenarios" in text and "levy: in / interceptable" in text
    assert "constant: in" not in text and "safety broken" in text
    import subprocess
    import sys

    from helpers.scripts import ROOT

    refused = subprocess.run(
        [sys.executable, str(ROOT / "bench/campaign.py"), "--moving", "--motions", "hover"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert refused.returncode == 2 and "constant, toss or levy" in refused.stderr


def test_bench_mujoco_prints_both_backends():
    """bench_mujoco.py runs a few scenarios in MuJoCo and the kinematic backend."""
    out = run("bench_mujoco.py", "--n", "2", "--cases", "2", "--jobs", "1", "--modes", "precise")
    assert "precise mode, mujoco physics, 2 random scenarios" in out
    assert "precise mode, kinematic physics, report cases" in out
    assert "tracking at touch [mm/s]" in out and "real time / wall time" in out


def test_episode_time_prints_where_the_time_goes():
    """episode_time.py splits an episode's wall time into its parts, per backend."""
    out = run("episode_time.py", "--n", "2", "--repeat", "1")
    assert "mujoco:" in out and "kinematic:" in out
    assert "physics periods" in out and "safety filter" in out


def test_bench_scale_prints_one_table_for_both_modes():
    """bench_scale.py: seed and precise side by side, sweep rates at one job and two."""
    out = run("bench_scale.py", "--n", "6", "--sweep-n", "3", "--jobs", "2")
    header = next(line for line in out.splitlines() if line.strip().startswith("seed"))
    assert header.split() == ["seed", "precise"]
    labels = ("plan, refused: p99 ms", "controller step: median us", "real-time factor: median")
    for label in (*labels, "sweep rows/s, --jobs 2 (3)", "machine:"):
        assert label in out


def test_torque_timing_prints_both_timings():
    """torque_timing.py runs the report's first cases with both timings."""
    out = run("torque_timing.py", "--physics", "kinematic", "--cases", "2")
    assert "Ruckig" in out and "torque" in out
    assert "median contact" in out


def test_perturbed_worlds_prints_a_row_per_world():
    """perturbed_worlds.py runs each plan in the worlds asked for and prints their rows."""
    out = run("perturbed_worlds.py", "--n", "1", "--worlds", "nominal,damping x1.5,random",
              "--jobs", "1", "--torque-headroom", "0.1")  # fmt: skip
    assert "torque headroom 0.1" in out
    assert "| world | in the basket |" in out
    for row in ("| nominal |", "| damping x1.5 |", "| random |"):
        assert row in out


def test_moving_fly_curves_writes_its_cells_and_curves(tmp_path):
    """moving_fly_curves.py sweeps a tiny grid: a row a cell in its table and its CSV, and a PNG."""
    import csv

    out, png = tmp_path / "cells.csv", tmp_path / "curves.png"
    text = run("moving_fly_curves.py", "--speeds", "0.2,0.4", "--noise-mm", "3", "--n", "1",
               "--out", str(out), "--png", str(png))  # fmt: skip
    assert "| 0.2 | 3 | 1 |" in text and "| 0.4 | 3 | 1 |" in text
    rows = list(csv.DictReader(out.open()))
    assert [(row["speed"], row["noise_mm"], row["flies"]) for row in rows] == [
        ("0.2", "3.0", "1"), ("0.4", "3.0", "1")
    ]  # fmt: skip
    for row in rows:  # in the basket over interceptable, none when nothing is interceptable
        ok, landed = int(row["interceptable"]), int(row["in_basket"])
        assert landed <= int(row["planned"]) <= ok
        assert row["success"] == ("" if ok == 0 else f"{landed / ok:.4f}")
    assert png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_moving_fly_curves_refuses_a_bad_grid_in_one_line(tmp_path):
    """A value that is no speed exits 2 with one line, before any fly is planned."""
    import subprocess
    import sys

    from helpers.scripts import ROOT

    done = subprocess.run(
        [sys.executable, str(ROOT / "bench/moving_fly_curves.py"), "--speeds", "0.3,-1",
         "--out", str(tmp_path / "c.csv"), "--png", str(tmp_path / "c.png")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "--speeds" in done.stderr
    assert not list(tmp_path.iterdir())


def test_moving_flies_prints_each_motion():
    """moving_flies.py plans constant flies and tosses on their true paths and runs them."""
    out = run("moving_flies.py", "--constant", "1", "--tosses", "1", "--physics", "kinematic")
    assert "| kinematic | constant | 1 |" in out and "| kinematic | toss | 1 |" in out


def test_moving_flies_estimated_plans_from_the_sensor():
    """With --estimated, moving_flies.py plans each fly from the sensor's observations."""
    out = run("moving_flies.py", "--constant", "1", "--tosses", "0", "--physics", "kinematic",
              "--estimated")  # fmt: skip
    assert "| planned from the sensor |" in out and "budget 50" in out
    assert "| kinematic | constant | 1 | 1 | 1 of 1 |" in out


def test_moving_flies_once_seen_counts_the_flies_met_after_the_first_plan():
    """With --once-seen, a second table: of the interceptable flies, those met with the arm
    leaving after the sensor's first plan could take effect, and those of them landed."""
    out = run("moving_flies.py", "--constant", "2", "--tosses", "0", "--physics", "kinematic",
              "--estimated", "--once-seen")  # fmt: skip
    assert "| interceptable once seen (leaving at 0.27 s or later) |" in out
    row = next(line for line in out.splitlines()[::-1] if line.startswith("| kinematic |"))
    interceptable, seen = (int(cell) for cell in row.split("|")[3:5])
    landed, of = (int(part) for part in row.split("|")[5].split(" of "))
    assert seen <= interceptable <= 2 and of == seen and landed <= seen


def test_moving_flies_levy_plans_levy_flights():
    """With --levy, moving_flies.py flies levy flights, planned on their true flight."""
    out = run("moving_flies.py", "--constant", "0", "--tosses", "0", "--levy", "2",
              "--levy-speed", "0.3", "--physics", "kinematic")  # fmt: skip
    assert "| kinematic | levy | 2 |" in out


def test_moving_fly_curves_of_levy_flies(tmp_path):
    """moving_fly_curves.py --motion levy: a cell of levy flies, and its curve's title."""
    out, png = tmp_path / "cells.csv", tmp_path / "curves.png"
    text = run("moving_fly_curves.py", "--motion", "levy", "--speeds", "0.3", "--noise-mm", "3",
               "--n", "1", "--out", str(out), "--png", str(png))  # fmt: skip
    assert "| 0.3 | 3 | 1 |" in text
    assert png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_moving_flies_toss_speeds_prints_a_table_per_throw_speed():
    """With --toss-speeds, moving_flies.py throws the same tosses at each speed."""
    out = run("moving_flies.py", "--tosses", "1", "--physics", "kinematic", "--toss-speeds", "1,3")
    assert "throw speed 1 m/s" in out and "throw speed 3 m/s" in out
    assert out.count("| kinematic | toss | 1 |") == 2


def test_levy_straight_prints_a_share_per_speed_and_window():
    """levy_straight.py measures how often a levy fly keeps its line for a window."""
    out = run("levy_straight.py", "--flies", "3", "--instants", "5", "--speeds", "0.3,2",
              "--windows", "0.2,0.5")  # fmt: skip
    assert "| speed [m/s] | straight for 0.2 s | straight for 0.5 s |" in out
    assert out.count(" % |") == 4 and "| 0.3 |" in out and "| 2 |" in out  # 2 speeds x 2


def test_levy_one_shot_bounds_the_flies_one_plan_can_meet():
    """levy_one_shot.py counts, per detection time, the flies one plan could meet."""
    out = run("levy_one_shot.py", "--n", "3", "--speed", "0.1", "--detection", "0,0.1")
    assert "levy flies at 0.1 m/s, seed 0: 3 flies" in out
    assert "| detection [s] | met by one plan | of the interceptable |" in out
    interceptable = int(out.split(" flies, ")[1].split(" interceptable")[0])
    rows = [line.split("|") for line in out.splitlines() if line.startswith(("| 0 |", "| 0.1 |"))]
    assert len(rows) == 2
    assert all(0 <= int(row[2]) <= interceptable for row in rows)
    assert "segments starting within 2 s:" in out


def test_levy_one_shot_bounds_an_arm_kept_ready_too():
    """With --ready each segment's plan starts from its own ready pose near the fly; the
    table says so and counts no more flies than are interceptable."""
    out = run("levy_one_shot.py", "--n", "2", "--speed", "0.3", "--detection", "0",
              "--ready", "0.05")  # fmt: skip
    assert "from a ready pose 0.05 s back" in out
    interceptable = int(out.split(" flies, ")[1].split(" interceptable")[0])
    row = next(line.split("|") for line in out.splitlines() if line.startswith("| 0 |"))
    assert 0 <= int(row[2]) <= interceptable
