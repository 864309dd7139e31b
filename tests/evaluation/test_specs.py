"""Scenario specs: typed inputs, validated only when they become a scenario."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.generators import (
    moving_scenarios,
    random_scenarios,
    report_specs,
    workspace_scenarios,
)
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.flight.base import DEFAULT_VOLUME


def test_a_spec_is_validated_when_it_becomes_a_scenario():
    """A spec holds what it was given; .scenario() applies SPEC.md's rules."""
    spec = ScenarioSpec((0.5, 0.5, math.nan), (2.0, -2.0, 0.0))
    with pytest.raises(InvalidScenarioError, match="non-finite"):
        spec.scenario()
    assert ScenarioSpec((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)).scenario().fly == (0.5, 0.5, 0.5)


def test_generators_are_seeded_and_typed():
    """The same seed gives the same specs; every generator gives ScenarioSpecs."""
    assert random_scenarios(5, seed=3) == random_scenarios(5, seed=3)
    assert workspace_scenarios(5, seed=3) == workspace_scenarios(5, seed=3)
    assert workspace_scenarios(3, seed=3) == workspace_scenarios(5, seed=3)[:3]
    specs = [*random_scenarios(2), *workspace_scenarios(2), *report_specs(-2.0)]
    assert all(isinstance(s, ScenarioSpec) for s in specs)
    assert len(report_specs()) == 29 and {s.gravity for s in report_specs(-2.0)} == {-2.0}


def test_the_moving_flies_are_the_workspaces_set_moving():
    """Alternately a constant fly from the workspace's fly and a toss through it, the
    workspace's basket, gravity and impact kept, each with the sensor seeded by its index."""
    still, moving = workspace_scenarios(6, seed=4), moving_scenarios(6, seed=4)
    assert moving == moving_scenarios(6, seed=4)
    for index, (a, b) in enumerate(zip(still, moving, strict=True)):
        assert (b.basket, b.gravity, b.impact) == (a.basket, a.gravity, a.impact)
        assert b.sensor is not None and b.seed == index
        motion = b.scenario().motion
        if index % 2 == 0:
            assert b.fly_motion == "constant" and b.fly == a.fly
            assert 0.1 <= float(np.linalg.norm(b.fly_velocity)) <= 1.0
        else:  # the throw passes the workspace's fly 0.5-1 s after it leaves
            assert b.fly_motion == "toss"
            times = np.linspace(0.5, 1.0, 50001)
            gap = np.linalg.norm(motion.position(times) - np.array(a.fly), axis=1)
            assert gap.min() < 1e-4


def test_the_moving_flies_take_their_motions_in_turn():
    """``motions`` sets the i-th fly moving by ``motions[i % len]``; the default pair keeps
    the constant flies and tosses as they were, and a levy fly flies from the point of its
    volume nearest the workspace's fly at a speed of the range, seeded by its index."""
    still = workspace_scenarios(6, seed=4)
    default = moving_scenarios(6, seed=4)
    three = moving_scenarios(6, seed=4, motions=("constant", "toss", "levy"))
    assert [s.fly_motion for s in three] == ["constant", "toss", "levy"] * 2
    assert three[0] == default[0] and three[1] == default[1]  # the same draws
    for index in (2, 5):
        levy, origin = three[index], still[index]
        assert (levy.basket, levy.gravity) == (origin.basket, origin.gravity)
        nearest = np.clip(origin.fly, DEFAULT_VOLUME.low, DEFAULT_VOLUME.high)
        assert np.array_equal(levy.fly, nearest)
        assert levy.seed == index and 0.1 <= levy.fly_speed <= 1.0 and levy.fly_velocity is None
        motion = levy.scenario().motion
        assert np.allclose(motion.position(np.array([0.0]))[0], nearest)
        speeds = np.linalg.norm(motion.state(np.linspace(0.0, 2.0, 41))[1], axis=1)
        assert np.allclose(speeds, levy.fly_speed)


def test_the_moving_flies_refuse_an_unknown_motion():
    with pytest.raises(ValueError, match="constant, toss or levy"):
        moving_scenarios(2, motions=("hover",))
    with pytest.raises(ValueError, match="constant, toss or levy"):
        moving_scenarios(2, motions=())
