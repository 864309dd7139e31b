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


@pytest.mark.parametrize(
    "fly",
    [
        (0.5, 0.5, 0.5),  # plenty of hits within the speed limits
        (-0.5679, -0.1284, 0.2759),  # every hit too fast: the batches grow to the end
    ],
)
def test_growing_batches_change_no_candidate_and_no_reason(planner, monkeypatch, fly):
    """The batches double while no pose is within the speed limits; the candidates, their
    order, their bounds and the least demanding hit (a refusal's reason) are the same as
    with fixed batches."""
    from flyswatter.planning.precise import candidates as module

    scenario = Scenario(fly, (2.0, -2.0, 0.0))
    q0 = planner.start_configuration(scenario)

    def exhausted(max_batch):
        monkeypatch.setattr(module, "MAX_BATCH", max_batch)
        stream = planner.candidate_stream(scenario, q0, planner.searches[-1])
        sizes = []
        while stream.frontier < np.inf:
            done = stream.done
            stream.next_batch()
            sizes.append(stream.done - done)
        return stream, sizes

    grown, grown_sizes = exhausted(module.MAX_BATCH)
    fixed, fixed_sizes = exhausted(module.BATCH)
    assert set(fixed_sizes[:-1]) == {module.BATCH}
    np.testing.assert_array_equal(grown.bounds, fixed.bounds)
    assert grown.within_speed == fixed.within_speed
    assert grown.best[0] == fixed.best[0]
    if fixed.best[1] is not None:
        np.testing.assert_array_equal(grown.best[1], fixed.best[1])
    for k in range(len(fixed)):
        np.testing.assert_array_equal(grown[k].qd, fixed[k].qd)
        np.testing.assert_array_equal(grown[k].q, fixed[k].q)
    if fixed.within_speed:
        assert len(fixed) > 0
    else:  # the batches grew: fewer of them
        assert max(grown_sizes) > module.BATCH and len(grown_sizes) < len(fixed_sizes)
        assert str(grown.refusal()) == str(fixed.refusal())
