"""The command line's moving fly (SPEC.md, "A fly that moves", "A fly seen by a sensor"):
its flags, the JSON's and the CSV's ``fly_motion``, ``interceptable`` and replanning
columns, and the values it refuses."""

from __future__ import annotations

import json

import pytest

from flyswatter.cli import main
from flyswatter.evaluation.rows import EpisodeRow

FLY = ["--fly", "0.6", "0.5", "0.6", "--basket", "2", "-2", "0"]


def _json(capsys, *args: str) -> dict:
    assert main(["swat", *FLY, "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_hovering_fly_is_interceptable_when_the_reference_accepts_it(capsys):
    data = _json(capsys)
    assert data["fly_motion"] == "hover" and data["interceptable"] is True


def test_a_constant_velocity_fly_is_intercepted_from_the_sensor_and_landed(capsys):
    """The command line plans a moving fly from its default sensor's observations: the
    contact and launch depart from the plan by the estimate's error, the safety does not."""
    data = _json(capsys, "--fly-motion", "constant", "--fly-velocity", "0", "-0.3", "0")
    assert data["fly_motion"] == "constant" and data["interceptable"] is True
    assert data["status"] == "landed" and data["in_basket"]
    assert set(data["departures"]) <= {"contact_time", "launch_velocity", "landing"}
    assert data["replans"] >= 1 and data["replan_time_ms"] <= data["replan_time_p99_ms"]


def test_a_seeded_sensor_gives_the_same_episode_twice(capsys):
    """The same flags and seed, the same JSON, but for the wall times of planning."""
    args = ("--fly-motion", "constant", "--fly-velocity", "0", "-0.3", "0", "--seed", "3")
    timed = {"plan_time_ms", "replan_time_ms", "replan_time_p99_ms"}
    first, second = (
        {k: v for k, v in _json(capsys, *args).items() if k not in timed} for _ in range(2)
    )
    assert first == second


def test_a_hovering_fly_has_no_replans(capsys):
    data = _json(capsys)
    assert (data["replans"], data["replan_time_ms"], data["replan_time_p99_ms"]) == (None,) * 3


def test_a_levy_fly_is_planned_from_the_sensor_beside_the_references_verdict(capsys):
    """A levy fly is planned from its observations (the flight IMM's straight line) and
    judged against the reference, which plans on its true flight: interceptable here."""
    data = _json(capsys, "--fly-motion", "levy", "--fly-speed", "0.3", "--seed", "2")
    assert data["fly_motion"] == "levy" and data["interceptable"] is True
    assert data["replan_time_ms"] is not None and data["replan_time_ms"] > 0.0
    if data["status"] == "unreachable":
        assert data["replans"] == 0 and data["refusal"] == "no interception of the moving fly"
    else:
        assert data["replans"] >= 1


def test_seed_mode_gives_no_verdict(capsys):
    data = _json(capsys, "--mode", "seed")
    assert data["interceptable"] is None


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--fly-velocity", "0", "-0.3", "0"], "needs a moving motion"),
        (["--fly-motion", "levy", "--fly-velocity", "0", "1", "0"], "needs a moving motion"),
        (["--fly-motion", "constant"], "needs a fly velocity"),
        (["--fly-motion", "toss", "--fly-speed", "1"], "levy motion's"),
        (["--fly-motion", "levy", "--fly-speed", "0"], "must be positive"),
        (["--fly-motion", "levy", "--fly-speed", "nan"], "finite"),
        (["--fly-motion", "walk"], "invalid choice"),
        (["--fly-motion", "constant", "--fly-velocity", "1e300", "0", "0"], "+-1000 m/s"),
        (["--fly-motion", "toss", "--fly-velocity", "0", "1001", "0"], "too fast"),
        (["--sensor-rate", "-100"], "sensor rate must be positive"),
        (["--sensor-rate", "0"], "sensor rate must be positive"),
        (["--sensor-noise", "-0.001"], "sensor noise must not be negative"),
        (["--latency", "-0.01"], "latency must not be negative"),
        (["--dropout", "1"], "outside [0, 1)"),
        (["--dropout", "-0.5"], "outside [0, 1)"),
        (["--sensor-rate", "inf"], "finite"),
        (["--sensor-rate", "20000"], "above 10000 Hz"),
        (["--sensor-noise", "1e200"], "sensor noise 1e+200 m is above 1 m"),
    ],
)
def test_bad_fly_motions_exit_2_with_one_line(capsys, args, needle):
    try:
        status = main(["swat", *FLY, *args])
    except SystemExit as exit_:  # the parser's own refusals
        status = exit_.code
    assert status == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and not captured.out


def test_the_csv_row_carries_the_motion_and_the_verdict():
    names = list(EpisodeRow.__dataclass_fields__)
    assert names.index("fly_motion") == names.index("perturbation") + 1
    assert names.index("interceptable") == names.index("fly_motion") + 1
    replanning = ["replans", "replan_time_ms", "replan_time_p99_ms"]
    start = names.index("interceptable") + 1
    assert names[start : start + 3] == replanning
