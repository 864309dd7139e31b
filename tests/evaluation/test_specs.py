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
