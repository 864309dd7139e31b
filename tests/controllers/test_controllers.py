"""Tracking controllers (flyswatter.controllers): one command per control period."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10, WORLD
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.registry import make_controller, make_planner
from flyswatter.trajectories.trajectory import Phase

DT = WORLD.control_period
SCENARIO = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))


@pytest.fixture(scope="module")
def precise(robot):
    planner = make_planner("precise", robot)
    return make_controller(planner), planner.plan(SCENARIO)


def test_precise_reference_is_the_plans_average_velocity_over_the_period(precise):
    """q(t) + qd_ref dt = q(t + dt): the feed-forward integrates exactly to the plan."""
    controller, plan = precise
    for t in np.linspace(0.0, plan.contact_time - 2 * DT, 7):
        _, q_now, qd = controller.reference(plan, t, DT)
        q_next = plan.motion.at_time(t + DT)[1]
        np.testing.assert_allclose(q_now + qd * DT, q_next, atol=1e-12)


def test_the_period_holding_the_contact_runs_at_the_hit_velocity(precise):
    controller, plan = precise
    t = np.floor(plan.contact_time / DT) * DT
    phase, _, qd = controller.reference(plan, t, DT)
    assert phase == Phase.HIT
    np.testing.assert_array_equal(qd, plan.hit.qd)


def test_on_the_plan_the_command_is_the_feed_forward(precise):
    """At the planned joints the task error is zero: the command is the reference (up to
    the repulsion, which is zero far from the ground and the base)."""
    controller, plan = precise
    t = 0.2
    _, q_now, qd_ref = controller.reference(plan, t, DT)
    _, qd = controller.command(plan, t, DT, q_now)
    np.testing.assert_allclose(qd, qd_ref, atol=1e-6)


def test_the_limiter_scales_the_whole_command_back_onto_the_speed_limits(precise):
    """Only precise mode limits; it keeps the command's direction."""
    controller, _ = precise
    qd = 1.5 * UR10.speed * np.array([1.0, -0.5, 0.2, 0.9, -1.0, 0.1])
    limited = controller.limit_velocity(qd)
    assert np.max(np.abs(limited) / UR10.speed) == pytest.approx(1.0)
    np.testing.assert_allclose(limited / np.linalg.norm(limited), qd / np.linalg.norm(qd))
    seed = make_controller(make_planner("seed", controller.robot))
    np.testing.assert_array_equal(seed.limit_velocity(qd), qd)
    assert not seed.use_feedforward and controller.use_feedforward


def test_the_reference_table_is_the_plan_on_the_control_grid(precise, robot):
    """Row k of the table: the reference of t = k dt, its tip target by Pinocchio."""
    controller, plan = precise
    table = controller.table(plan, DT)
    for k in range(0, len(table.phase), 37):
        phase, q_d, qd_d = controller.reference(plan, k * DT, DT)
        assert table.phase[k] == int(phase)
        np.testing.assert_allclose(table.qd[k], qd_d, atol=1e-12)
        kin = robot.kinematics(q_d)
        np.testing.assert_allclose(table.position[k], kin.position, atol=1e-10)
        np.testing.assert_allclose(table.rotation[k], kin.rotation, atol=1e-10)
        np.testing.assert_allclose(table.twist[k], kin.J_tip @ qd_d, atol=1e-9)
        # the period's average planned acceleration: its change of planned speed over dt
        change = plan.motion.at_time((k + 1) * DT)[2] - plan.motion.at_time(k * DT)[2]
        np.testing.assert_allclose(table.acceleration[k], change / DT, atol=1e-9)
    off_grid = controller.command(plan, 0.1234567, DT, plan.q_start)[1]  # computed, not read
    on_grid = controller.command(plan, 0.124, DT, plan.q_start)[1]
    assert np.all(np.isfinite(off_grid)) and not np.allclose(off_grid, on_grid, atol=1e-12)


def test_the_speed_limiter_never_rounds_above_a_limit(rng):
    """Commands above the limits come back with max |qd_i| / limit_i <= 1 exactly (a
    plain qd / ratio can round one unit in the last place over), the direction kept."""
    from flyswatter.config import UR10
    from flyswatter.controllers.precise import PreciseController

    limiter = PreciseController.limit_velocity
    over = 0
    for _ in range(20000):
        qd = rng.normal(size=6) * UR10.speed * rng.uniform(1.0, 3.0)
        ratio = float(np.max(np.abs(qd) / UR10.speed))
        if ratio <= 1.0:
            continue
        plain = qd / ratio
        over += float(np.max(np.abs(plain) / UR10.speed)) > 1.0
        limited = limiter(None, qd)
        assert float(np.max(np.abs(limited) / UR10.speed)) <= 1.0
        np.testing.assert_allclose(limited, plain, rtol=1e-15, atol=0.0)
    assert over > 0  # the case the clip is there for does occur
