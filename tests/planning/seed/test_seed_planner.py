"""Seed mode's planner (flyswatter.planning.seed.planner, flyswatter.planning.seed.hit): the
report's plan as written."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import SeedConfig
from flyswatter.model import ballistics
from flyswatter.model.robot import adjusted_jacobian
from flyswatter.model.scenario import Scenario
from flyswatter.planning.seed.hit import hit_joint_velocity, newton_raphson_hit_pose
from flyswatter.planning.seed.planner import SeedDiagnostics, SeedPlanner
from flyswatter.trajectories.trajectory import Phase

CONFIG = SeedConfig()


@pytest.fixture(scope="module")
def planner(robot) -> SeedPlanner:
    return SeedPlanner(robot)


def test_newton_raphson_puts_the_tip_on_the_fly_with_the_normal_along_the_launch(robot):
    """On a reachable fly the report's 100 steps converge: tip on the goal, normal on it."""
    normal = np.array([0.6, -0.6, 0.53]) / np.linalg.norm([0.6, -0.6, 0.53])
    goal = np.array([0.5, 0.5, 0.5])
    found = newton_raphson_hit_pose(
        robot, goal, normal, np.array(CONFIG.home_positive_y), CONFIG.newton_iterations
    )
    kin = robot.kinematics(found.q)
    np.testing.assert_allclose(kin.position, goal, atol=1e-9)
    np.testing.assert_allclose(kin.normal, normal, atol=1e-9)
    assert found.position_error < 1e-9 and found.normal_error < 1e-9
    assert np.all(np.abs(found.q) < 2.0 * np.pi)  # unwrapped with fmod


def test_hit_velocity_gives_the_tip_its_velocity_and_no_tilt_or_roll(robot):
    """Away from singularities the 5-task inverse is exact: J5 qd = [v; 0; 0]."""
    q = np.array([1.2, -1.1, 1.4, -1.5, -1.4, 0.3])
    v = np.array([0.8, -0.9, 0.7])
    qd = hit_joint_velocity(robot, q, v, CONFIG.singular_value_threshold)
    kin = robot.kinematics(q)
    np.testing.assert_allclose(
        adjusted_jacobian(kin.rotation, kin.J_tip) @ qd, [*v, 0, 0], atol=1e-9
    )


def test_the_plan_is_setup_hit_return_with_the_reports_times(planner):
    """A fly on the -y side: 2 s of setup to the -y home pose, then the hit and the
    return, each min(5, 3 sqrt(max|dq|) / 2.5) s; contact at the hit's end."""
    scenario = Scenario((0.4, -0.6, 0.5), (2.0, 2.0, 0.0))
    plan = planner.plan(scenario)
    phases = [segment.phase for segment in plan.motion.segments]
    assert phases == [Phase.SETUP, Phase.HIT, Phase.RETURN]
    d = plan.diagnostics
    assert isinstance(d, SeedDiagnostics) and d.setup_time == CONFIG.setup_time
    largest = np.max(np.abs(plan.hit.q - np.array(CONFIG.home_negative_y)))
    assert d.hit_time == pytest.approx(min(5.0, 3.0 * np.sqrt(largest) / 2.5))
    assert plan.contact_time == pytest.approx(d.setup_time + d.hit_time)
    np.testing.assert_allclose(plan.motion.at_time(plan.contact_time - 1e-12)[1], plan.hit.q)


def test_the_ballistics_are_the_reports_minimum_speed_throw(planner):
    """scipy's minimiser of ||v0(T)|| from T = 1 s, aimed at the basket as given."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    plan = planner.plan(scenario)
    t_star = ballistics.min_norm_flight_time(
        scenario.fly_position, scenario.basket_position, scenario.gravity
    )
    assert plan.ballistic.flight_time == pytest.approx(t_star, rel=1e-4)
    assert planner.promise() is None  # seed mode promises nothing


def test_a_basket_right_under_the_fly_is_a_drop_hit_from_above(planner):
    """The report's minimiser finds the drop (v0 = 0): the plan is finite, its normal
    straight down and the hit at rest."""
    plan = planner.plan(Scenario((0.5, 0.5, 0.5), (0.5, 0.5, 0.0)))
    np.testing.assert_array_equal(plan.ballistic.launch_velocity, np.zeros(3))
    np.testing.assert_array_equal(plan.hit.normal, [0.0, 0.0, -1.0])
    assert np.all(np.isfinite(plan.hit.q)) and np.all(np.isfinite(plan.hit.qd))
