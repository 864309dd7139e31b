"""A search grid's candidates (flyswatter.planning.precise.candidates): batches in order
of a lower bound on the time to contact."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.errors import Refusal
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.registry import make_planner


@pytest.fixture(scope="module")
def planner(robot):
    return make_planner("precise", robot)


def test_the_frontier_bounds_every_candidate_still_to_come(planner):
    """After each batch, no candidate of a later batch has a time bound below the
    frontier announced before it (the best-first search's stopping rule)."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    q0 = planner.start_configuration(scenario)
    stream = planner.candidate_stream(scenario, q0, planner.searches[-1])
    frontiers, batches = [], []
    while stream.frontier < np.inf:
        frontiers.append(stream.frontier)
        batches.append(stream.next_batch())
    assert len(batches) > 3 and len(stream) > 0
    for frontier, batch in zip(frontiers, batches, strict=True):
        for k in batch:
            assert stream.bounds[k] >= frontier - 1e-12
    assert frontiers == sorted(frontiers)


def test_candidates_are_within_the_planning_speed_limits_and_on_the_fly(planner, robot):
    """Every candidate hits within 97% of the UR10's speeds with the plate on the ball."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    q0 = planner.start_configuration(scenario)
    candidates, _ = planner.candidates(scenario, q0, planner.searches[0])
    assert len(candidates) > 10
    for k in range(0, len(candidates), max(1, len(candidates) // 10)):
        c = candidates[k]
        assert np.all(np.abs(c.qd) <= 0.97 * UR10.speed + 1e-9)
        np.testing.assert_allclose(robot.kinematics(c.q).position, c.tip_position, atol=1e-9)


def test_a_refusal_is_timed_and_typed(planner):
    """System.plan keeps the planner's refusal, with its kind, and the time it took."""
    from flyswatter.simulation.system import System

    planned = System(planner=planner).plan(Scenario((0.0, 0.0, 2.2), (2.0, -2.0, 0.0)))
    assert planned.plan is None and planned.refusal is not None
    assert planned.refusal.kind is Refusal.OUT_OF_REACH
    assert planned.time_ms > 0.0
