"""The registry of modes and physics backends (flyswatter.simulation.registry) and the
System that composes them (flyswatter.simulation.system)."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.controllers.precise import PreciseController
from flyswatter.controllers.seed import SeedController
from flyswatter.errors import InvalidScenarioError
from flyswatter.model.scenario import Scenario
from flyswatter.physics.contact import PlateContact, SeedContact
from flyswatter.physics.kinematic import KinematicPhysics
from flyswatter.simulation.registry import (
    MODES,
    PHYSICS,
    make_controller,
    make_physics,
    make_planner,
)
from flyswatter.simulation.system import simulate


@pytest.fixture(scope="module")
def planners(robot):
    return {mode: make_planner(mode, robot) for mode in MODES}


def test_each_mode_builds_its_planner_controller_and_contact_on_one_model(planners):
    """A mode's parts share the planner's robot model; the contact rule is the mode's."""
    expected = {
        "seed": (SeedController, SeedContact),
        "precise": (PreciseController, PlateContact),
    }
    for mode, planner in planners.items():
        controller, physics = make_controller(planner), make_physics("kinematic", planner)
        assert planner.mode == controller.mode == mode
        assert controller.robot is planner.robot is physics.robot
        assert isinstance(controller, expected[mode][0])
        assert isinstance(physics, KinematicPhysics)
        assert isinstance(physics.contact, expected[mode][1])
    assert PHYSICS == ("kinematic", "mujoco")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: make_planner("fast"), "mode 'fast' is unknown; use one of seed, precise"),
        (lambda: simulate(Scenario((0.5, 0.5, 0.5), (2, -2, 0)), mode="fast"), "mode 'fast'"),
    ],
)
def test_an_unknown_mode_is_refused_in_one_line(call, message):
    with pytest.raises(InvalidScenarioError, match=message):
        call()


def test_an_unknown_physics_backend_is_refused_in_one_line(planners):
    with pytest.raises(InvalidScenarioError, match="physics 'bullet' is unknown; use one of"):
        simulate(Scenario((0.5, 0.5, 0.5), (2, -2, 0)), planner=planners["seed"], physics="bullet")


def test_a_plan_handed_over_is_run_as_planned(planners):
    """simulate(plan=...) runs that plan, not a new one: same episode, bit for bit."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    planner = planners["precise"]
    plan = planner.plan(scenario)
    given = simulate(scenario, planner=planner, plan=plan)
    fresh = simulate(scenario, planner=planner)
    assert given.plan_time_ms == 0.0  # a bare Plan is not timed here
    np.testing.assert_array_equal(given.record.q, fresh.record.q)
    assert given.error == fresh.error and given.departures == []


def test_a_mode_that_is_not_the_planners_is_refused(planners):
    with pytest.raises(InvalidScenarioError, match="mode 'seed' differs from the planner's"):
        simulate(Scenario((0.5, 0.5, 0.5), (2, -2, 0)), mode="seed", planner=planners["precise"])
