"""A batch's moving flies (SPEC.md, "A fly that moves"): the per-line columns
``fly_motion``, ``fly_vx``..``fly_vz``, ``fly_speed`` and ``seed``, read into specs,
run, and refused where the motion does not take them; the sensor columns
``sensor_rate``, ``sensor_noise``, ``latency``, ``dropout``."""

from __future__ import annotations

import csv

import pytest

from flyswatter.cli import main
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.batch import read_batch
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.flight.sensor import Sensor

HEADER = (
    "fly_x,fly_y,fly_z,basket_x,basket_y,basket_z,fly_motion,fly_vx,fly_vy,fly_vz,fly_speed,seed"
)


def _batch(tmp_path, *lines: str):
    path = tmp_path / "in.csv"
    path.write_text("\n".join([HEADER, *lines]) + "\n")
    return read_batch(path)


def _run(tmp_path, header: str, *lines: str) -> list[dict[str, str]]:
    """``flyswatter batch`` on ``lines`` under ``header``: the output's rows."""
    source, out = tmp_path / "in.csv", tmp_path / "out.csv"
    source.write_text("\n".join([header, *lines]) + "\n")
    assert main(["batch", str(source), "-o", str(out), "--jobs", "1", "--quiet"]) == 0
    return list(csv.DictReader(out.open()))


def test_the_motion_columns_become_the_specs_motion(tmp_path):
    batch = _batch(
        tmp_path,
        "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,",
        "0.8,0.2,0.8,2,-2,0,levy,,,,0.3,4",
        "0.5,0.5,0.5,2,-2,0,,,,,,",
    )
    moving, levy, still = (job.spec for job in batch.jobs)
    assert (moving.fly_motion, moving.fly_velocity) == ("constant", (0.0, -0.3, 0.0))
    assert (levy.fly_motion, levy.fly_speed, levy.seed) == ("levy", 0.3, 4)
    assert still.scenario().motion is None and still.fly_motion == "hover"
    assert moving.scenario().fly_motion == "constant"
    assert all(job.problem is None for job in batch.jobs)


def test_a_cell_that_cannot_be_read_is_the_lines_problem(tmp_path):
    batch = _batch(tmp_path, "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,,,", "0.6,0.5,0.6,2,-2,0,,,,,,x")
    assert "needs all three" in batch.jobs[0].problem and "column seed" in batch.jobs[1].problem


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        (ScenarioSpec((0.6, 0.5, 0.6), (2, -2, 0), fly_velocity=(0, 1, 0)), "moving motion"),
        (ScenarioSpec((0.6, 0.5, 0.6), (2, -2, 0), fly_motion="toss"), "needs a fly velocity"),
        (ScenarioSpec((0.6, 0.5, 0.6), (2, -2, 0), fly_motion="walk"), "unknown"),
    ],
)
def test_a_motion_the_rules_refuse_is_an_invalid_scenario(spec, needle):
    with pytest.raises(InvalidScenarioError, match=needle):
        spec.scenario()


def test_a_batch_of_moving_flies_writes_their_motions_and_verdicts(tmp_path):
    moving, refused = _run(tmp_path, HEADER, "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,",
                           "0.6,0.5,0.6,2,-2,0,hover,0,-0.3,0,,")  # fmt: skip
    assert (moving["fly_motion"], moving["interceptable"], moving["status"]) == (
        "constant", "True", "landed",
    )  # fmt: skip
    assert moving["fly_vy"] == "-0.3"  # passed through, after the index
    assert refused["status"] == "invalid" and "moving motion" in refused["reason"]


def test_the_sensor_columns_become_the_specs_sensor(tmp_path):
    """A line with a sensor column has a sensor, its empty cells the defaults; a line with
    none is planned on the true path; a value the sensor refuses is the line's problem."""
    path = tmp_path / "in.csv"
    path.write_text(
        f"{HEADER},sensor_rate,sensor_noise,latency,dropout\n"
        "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,,,0.002,,\n"
        "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,,,,,\n"
        "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,,,,,1.5\n"
        "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,,-50,,,\n"
    )
    given, none, dropout, rate = read_batch(path).jobs
    assert given.spec.sensor == Sensor(noise=0.002) and given.problem is None
    assert none.spec.sensor is None and none.problem is None
    assert "column" in dropout.problem and "dropout 1.5 is outside [0, 1)" in dropout.problem
    assert "sensor_rate" in rate.problem and rate.spec.sensor is None


@pytest.mark.parametrize(
    ("cells", "needle"),
    [
        (",nan,,", "sensor noise must be finite"),
        ("nan,,,0.1", "sensor rate must be finite"),
        (",1e200,,", "sensor noise 1e+200 m is above 1 m"),
        (",,inf,", "latency must be finite"),
    ],
)
def test_a_sensor_value_the_sensor_refuses_is_the_lines_problem(tmp_path, cells, needle):
    """NaN, infinities and a noise no filter can square: the line is invalid, with the
    sensor's own reason, and never planned on the true path instead."""
    path = tmp_path / "in.csv"
    path.write_text(f"{HEADER},sensor_rate,sensor_noise,latency,dropout\n"
                    f"0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,,{cells}\n")  # fmt: skip
    [job] = read_batch(path).jobs
    assert job.spec.sensor is None and needle in job.problem


def test_a_line_with_a_sensor_is_planned_from_its_observations(tmp_path):
    sensed, reference = _run(tmp_path, f"{HEADER},sensor_noise",
                             "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,,0.002",
                             "0.6,0.5,0.6,2,-2,0,constant,0,-0.3,0,,,")  # fmt: skip
    assert sensed["status"] == "landed" and int(sensed["replans"]) >= 1
    assert float(sensed["replan_time_ms"]) <= float(sensed["replan_time_p99_ms"])
    assert sensed["sensor_noise"] == "0.002"  # passed through
    assert reference["status"] == "landed" and reference["replans"] == ""
