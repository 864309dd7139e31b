"""The motion check in one compiled call (``MotionChecks``) against the check as it was in
Python, one compiled proof at a time (tests/reference/motion_check.py): the same verdict and
the same reported values on every motion the planner checks for random scenarios and moving
flies (constant, toss and levy), each under the planner's margins and under random ones."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
import pytest

from flyswatter.errors import UnreachableError
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.flight.motions import make_motion
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.incoming import AimedScenario
from flyswatter.planning.precise.motion_check import MotionCheck
from flyswatter.safety.interval_proof import Timeline
from helpers.flies import constant, toss
from reference import motion_check as reference

INPUTS = 10_000  # checks compared
CHECKERS = 4  # the planner's margins and three random sets


def _checker(planner: PrecisePlanner, rng: np.random.Generator) -> MotionCheck:
    """The planner's checks with each margin scaled by a random factor in [0, 4]."""
    old = planner.config.margins
    scaled = {
        name: getattr(old, name) * rng.uniform(0.0, 4.0)
        for name in ("ground", "base", "self_distance", "waiting_ball", "final_approach")
    }
    config = dataclasses.replace(planner.config, margins=dataclasses.replace(old, **scaled))
    return MotionCheck(
        planner.robot, planner.monitor, config, planner.limits, planner.lower, planner.upper,
        planner.checker.bodies,
    )  # fmt: skip


@pytest.fixture(scope="module")
def recorded() -> tuple[PrecisePlanner, list[tuple]]:
    """The planner and the arguments of its motion checks, enough for INPUTS comparisons."""
    planner = PrecisePlanner()
    calls: list[tuple] = []
    check = MotionCheck.__call__

    def recording(self, *arguments):
        calls.append(arguments)
        return check(self, *arguments)

    rng = np.random.default_rng(5)
    flies = [constant(rng.uniform((0.4, 0.2, 0.4), (0.8, 0.6, 0.8)),
                      rng.uniform(-0.4, 0.4, 3)) for _ in range(6)]  # fmt: skip
    flies += [toss(rng.uniform((0.4, 0.2, 0.5), (0.8, 0.6, 0.8)),
                   rng.uniform(-0.3, 0.3, 3)) for _ in range(6)]  # fmt: skip
    for seed in range(6):  # levy flights: their saccades proven in chords
        start = rng.uniform((0.5, -0.5, 0.4), (1.0, 0.5, 0.9))
        motion = make_motion("levy", start, speed=1.0, seed=seed)
        flies.append(Scenario(tuple(start), (2.0, -2.0, 0.0), motion=motion))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(MotionCheck, "__call__", recording)
        for scenario in flies:
            with contextlib.suppress(UnreachableError):
                planner.plan(scenario)
        for spec in random_scenarios(2 * INPUTS // CHECKERS, seed=23):
            if len(calls) * CHECKERS >= INPUTS:
                break
            with contextlib.suppress(UnreachableError):  # a refused plan is checked too
                planner.plan(Scenario(spec.fly, spec.basket))
    return planner, calls


def test_the_one_call_check_gives_the_references_verdicts_and_values(recorded):
    """Every field of the CheckResult is the reference's, bit for bit (NaN where none),
    passes and every kind of refusal among them, moving flies' checks too."""
    planner, calls = recorded
    rng = np.random.default_rng(7)
    checkers = [planner.checker] + [_checker(planner, rng) for _ in range(CHECKERS - 1)]
    failures, compared, moving, levy = set(), 0, 0, 0
    for arguments in calls:
        for checker in checkers:
            verdict = checker(*arguments)
            expected = reference.check(checker, *arguments)
            np.testing.assert_equal(dataclasses.astuple(verdict), dataclasses.astuple(expected))
            failures.add(verdict.failure)
            compared += 1
            moving += isinstance(arguments[0], AimedScenario)
            levy += isinstance(arguments[0], AimedScenario) and len(arguments[0].pieces) > 1
    assert compared >= INPUTS
    assert moving > 0 and levy > 0
    assert None in failures and len(failures) >= 8, failures


def test_the_compiled_checks_refuse_arguments_they_cannot_read(recorded):
    """Unsorted sample times, a hit velocity of the wrong length, a contact period outside
    the periods, and an incoming path of no pieces, of a negative bound or of a span out of
    order are refused with a ValueError, never read out of their bounds."""
    planner, calls = recorded
    checker = planner.checker
    scenario, _, launch, motion = calls[0][:4]
    timeline = Timeline(motion)
    proven = timeline.proven(checker.acceleration)
    fly, zero = np.asarray(scenario.fly_position, float), np.zeros(6)
    good = {"times": np.array([0.0, 0.1]), "qd_hit": zero, "periods": 10, "contact_period": 3}
    bad = (
        {"times": np.array([0.1, 0.0])},
        {"qd_hit": np.zeros(5)},
        {"contact_period": 10},
        {"periods": 0},
    )
    piece = (fly, zero[:3], 0.0, 0.0, 0.1, 0.0)
    bad += (
        {"incoming": []},  # None is the waiting ball; a moving one has a piece
        {"incoming": [(*piece[:5], -1e-3)]},  # a negative bound
        {"incoming": [(fly, zero[:3], 0.0, 0.1, 0.0, 0.0)]},  # a span out of order
    )
    for change in bad:
        arguments = {"incoming": None, **good, **change}
        with pytest.raises(ValueError):
            checker._checks.check(
                proven, arguments["times"], 0.1, 0.2, 0.05, 0.08, 0.14, 0.5, None, fly,
                arguments["incoming"],
                0.01, 1e-4, 0.01, 0.01, 0.01, 1e-3, np.asarray(launch, float), -9.81, 0.002,
                arguments["periods"], arguments["contact_period"], arguments["qd_hit"], 1.0,
                [motion.brake.compiled(), motion.back.compiled()], lambda: "",
            )  # fmt: skip
