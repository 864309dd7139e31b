"""The checks of a planned motion (flyswatter.planning.precise.motion_check), on hand-made and real
motions."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.simulation.system import simulate
from helpers.motions import rest_to_rest

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """Its checker, monitor and limits (one robot model for the module)."""
    return PrecisePlanner()


FAR_FLY = Scenario((0.0, -1.0, 1.0), (2.0, -2.0, 0.0))  # the fly well away from the arm
LAUNCH = np.array([1.0, 0.0, 1.0])  # [m/s], any: these motions fail before the flight check


def test_motion_beyond_a_joint_limit_fails_the_check(planner):
    """A return that turns the base past +2 pi is refused for the joint limits."""
    q_end = Q.copy()
    q_end[0] = 2.0 * np.pi + 0.1
    motion = rest_to_rest(planner.limits, Q, Q, q_end)
    verdict = planner.checker(FAR_FLY, Q, LAUNCH, motion)
    assert verdict.failure == "beyond the joint position limits"


def test_motion_through_the_base_sphere_fails_the_check(planner):
    """A return that folds the swatter into the base sphere is refused (the hit pose and
    the approach being clear)."""
    folded = np.array([-0.62, -2.99, 2.65, 0.77, 2.16, 0.49])  # the plate 9 cm into the base
    assert planner.monitor.clearance(folded).base < 0.0
    assert planner.monitor.clearance(folded).ground > planner.config.margins.ground
    verdict = planner.checker(FAR_FLY, Q, LAUNCH, rest_to_rest(planner.limits, Q, Q, folded))
    assert verdict.failure in (
        "approach or return too close to the base",
        "arm too close to itself",
    )


def test_return_folding_the_arm_into_itself_fails_the_check(planner):
    """A return that ends with wrist_2 folded 9 mm into the forearm (far from the ground
    and the base) is refused for self-collision."""
    folded = np.array([1.08, -2.03, -0.49, 1.09, 0.39, -0.54])
    bodies = planner.checker.bodies
    assert bodies.minimum(folded).distance < 0.0
    assert planner.monitor.clearance(folded).ground > planner.config.margins.ground
    verdict = planner.checker(FAR_FLY, Q, LAUNCH, rest_to_rest(planner.limits, Q, Q, folded))
    assert verdict.failure == "arm too close to itself"


@pytest.mark.parametrize(
    ("fly", "basket"),
    [
        ((-0.433, 0.513, 0.458), (0.191, 2.987, 0.0)),  # once: the plate touched at 0.254 s
        ((0.109, -0.806, 0.678), (-2.125, -0.032, 0.0)),  # once: the return struck again
        ((0.286, -0.353, 0.847), (-0.906, 2.662, 0.0)),  # once: torque 1.005 in execution
        ((-0.463, -0.013, 0.621), (-3.76, 2.914, 0.0)),  # once: plate 20 mm in the upper arm
    ],
)
def test_formerly_broken_promises_are_kept(planner, fly, basket):
    """The scenarios whose accepted plans once broke their promise now keep it."""
    result = simulate(Scenario(fly, basket), planner=planner)
    assert result.status == "landed"
    assert result.departures == []
    assert result.min_self_clearance >= planner.config.margins.self_distance - 5e-4
