"""Scenario specs: typed inputs, validated only when they become a scenario."""

from __future__ import annotations

import math

import pytest

from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.generators import random_scenarios, report_specs, workspace_scenarios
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
