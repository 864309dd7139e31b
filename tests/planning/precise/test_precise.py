"""Precise mode: hit search, trajectories, plan checks and the episodes they give."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from flyswatter.config import UR10, WORLD
from flyswatter.errors import UnreachableError
from flyswatter.model.scenario import ImpactModel, Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.motions import PRE_HIT_SHARE
from flyswatter.planning.precise.verdicts import CheckFailure
from flyswatter.simulation.system import simulate
from flyswatter.trajectories.ruckig_motion import KinematicLimits

LIMITS = KinematicLimits(UR10.speed * 0.97, np.full(6, 15.0), np.full(6, 1000.0))
PANS = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """One precise planner (its robot model is reused)."""
    return PrecisePlanner()


def test_low_hit_from_below_goes_through_the_pre_hit_pose(planner, robot):
    """The report's fly 1.3 m out at 0.3 m with the basket behind the robot: every direct
    approach swings the arm too low, so the plan stops first at the pre-hit pose on the
    hit's own line, and the ball lands with the arm kept above the ground. (Planned with
    all of the torques: with the default headroom for feedback this fly is refused.)"""
    scenario = Scenario((-1.3, 0.0, 0.3), (2.0, -2.0, 0.0))
    config = dataclasses.replace(planner.config, torque_headroom=0.0)
    planner = PrecisePlanner(planner.robot, config)
    plan = planner.plan(scenario)
    assert plan.diagnostics.approach == "via the pre-hit pose"
    # the motion to the pre-hit pose, then the run-up (re-timed, and Ruckig's tail)
    pieces = plan.motion.segments[0].trajectory.pieces
    first, second = pieces[0], pieces[-1]
    assert len(pieces) == 3 and plan.diagnostics.timing == "torque-limited"
    q_pre, qd_pre, _ = first.at_time(first.duration)
    assert np.allclose(qd_pre, 0.0)
    q_end, qd_end, _ = second.at_time(second.duration)
    assert np.allclose(q_end, plan.hit.q) and np.allclose(qd_end, plan.hit.qd)
    # the pre-hit tip is behind the contact along the hit's own velocity
    v_hit = robot.kinematics(plan.hit.q).J_tip[:3] @ plan.hit.qd
    back = robot.kinematics(q_pre).position - robot.kinematics(plan.hit.q).position
    cosine = np.dot(back, v_hit) / (np.linalg.norm(back) * np.linalg.norm(v_hit))
    assert cosine == pytest.approx(-1.0, abs=1e-9)
    T = PRE_HIT_SHARE * np.max(np.abs(plan.hit.qd) / planner.limits.acceleration)
    assert np.linalg.norm(back) == pytest.approx(0.5 * T * np.linalg.norm(v_hit), rel=1e-9)
    result = simulate(scenario, planner=planner)
    assert result.status == "landed", result.reason
    assert result.error < 0.01
    assert result.min_ground_clearance >= planner.config.margins.ground
    assert result.filtered_periods == 0
    assert np.all(np.abs(result.record.qd) <= UR10.speed + 1e-9)


def test_plan_hits_the_fly_at_the_planned_state(planner, robot):
    """The plan's approach ends at the hit state: plate face on the ball, tip velocity =
    the launch velocity (transfer), and the ballistic solution lands on the aim point."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    plan = planner.plan(scenario)
    _, q, _, _ = plan.motion.at_time(plan.contact_time - 1e-9)
    kin = robot.kinematics(plan.hit.q)
    n = plan.ballistic.direction
    expected_tip = np.array(scenario.fly) - (WORLD.ball_radius + WORLD.plate_thickness / 2) * n
    assert np.allclose(kin.position, expected_tip, atol=1e-9)
    assert np.allclose(kin.normal, n, atol=1e-9)
    assert np.allclose(kin.J_tip[:3] @ plan.hit.qd, plan.ballistic.launch_velocity, atol=1e-8)
    assert np.allclose(q, plan.hit.q, atol=1e-6)
    T, v0 = plan.ballistic.flight_time, plan.ballistic.launch_velocity
    landing = np.array(scenario.fly) + v0 * T + 0.5 * np.array([0, 0, scenario.gravity]) * T**2
    assert np.allclose(landing, [2.0, -2.0, WORLD.ball_radius], atol=1e-9)


@pytest.mark.parametrize(
    ("fly", "basket"),
    [
        ((0.0, -1.3, 0.3), (2.0, -2.0, 0.0)),  # a report case: 4 sooner candidates fail
        # random scenario 77 (seed 0): a sooner candidate whose braked approach beats its
        # zero-acceleration timing, which an earlier planner ordered by
        (
            (0.7316751122427838, -0.5953427743850974, 0.7000876398831977),
            (1.6756836, 3.6012375, 0.0),
        ),
    ],
)
def test_plan_is_the_soonest_checked_candidate(planner, fly, basket):
    """No candidate of the plan's grid that passes every check reaches contact sooner,
    and there are sooner candidates (each failing a check) for the test to look at."""
    scenario = Scenario(fly, basket)
    plan = planner.plan(scenario)
    q0 = planner.start_configuration(scenario)
    candidates, _ = planner.candidates(scenario, q0, planner.searches[0])
    # the plan comes from this (coarse) grid: its flight time is one of the grid's
    assert any(np.isclose(c.ballistic.flight_time, plan.ballistic.flight_time) for c in candidates)
    sooner, passing = 0, []
    for candidate in candidates:
        approach, qdd = planner.motions.approach(q0, candidate, scenario.gravity)
        if approach.duration >= plan.contact_time:
            continue
        sooner += 1
        motion = planner.motions.motion(q0, candidate, approach, qdd)
        if planner.check(scenario, candidate, motion).failure is None:
            passing.append(approach.duration)
    assert sooner >= 1  # else the test would check nothing
    assert not passing, f"sooner candidates pass: {sorted(passing)} < {plan.contact_time}"


# an Earth-gravity throw whose every hit needs more than the torque a plan may use when it
# leaves the default headroom for feedback
EARTH = ((0.22, 0.86, 1.05), (0.24, 1.83, 0.0), -9.81, ImpactModel())


@pytest.mark.parametrize(
    ("fly", "basket", "gravity", "impact", "headroom"),
    [
        ((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), -1.0, ImpactModel(), None),
        ((-0.63, -0.63, 0.63), (3.0, -2.0, 0.0), -1.0, ImpactModel(), None),
        ((0.7, -0.3, 0.8), (-2.5, 1.0, 0.0), -1.0, ImpactModel("mirror", 0.8), None),
        (*EARTH, 0.0),
    ],
)
def test_precise_lands_in_the_basket_centre(planner, fly, basket, gravity, impact, headroom):
    """Reachable flies land within a centimetre of the basket centre, one impact, within
    the speed and torque limits, with the arm above the ground and the safety filter idle
    (the Earth-gravity throw planned with all of the torques)."""
    if headroom is not None:
        config = dataclasses.replace(planner.config, torque_headroom=headroom)
        planner = PrecisePlanner(planner.robot, config)
    result = simulate(Scenario(fly, basket, gravity, impact), planner=planner)
    assert result.status == "landed", result.reason
    assert result.error < 0.01
    assert result.impacts == 1
    assert result.peak_speed_ratio <= 1.0 + 1e-12
    assert np.all(np.abs(result.record.qd) <= UR10.speed + 1e-9)
    assert result.peak_torque_ratio <= 1.0
    assert result.min_ground_clearance > 0.0
    assert result.filtered_periods == 0


def test_a_hit_that_needs_the_feedbacks_torque_is_refused_for_it(planner):
    """With the default headroom the Earth-gravity throw is refused, every hit tried above
    the torque a plan may use."""
    with pytest.raises(UnreachableError) as refused:
        planner.plan(Scenario(*EARTH))
    failures = refused.value.numbers["failures"]
    assert set(failures) == {CheckFailure.TORQUE}
    assert "above a UR10 joint torque limit" in str(refused.value)


def test_unreachable_fly_is_reported_and_the_arm_stays(planner):
    """A fly beyond the arm's reach is unreachable with a reason; the arm does not move."""
    result = simulate(Scenario((0.0, 0.0, 2.2), (2.0, -2.0, 0.0)), planner=planner)
    assert result.status == "unreachable"
    assert "out of reach" in result.reason
    assert not result.hit
    assert np.allclose(result.record.q, result.record.q[0])


def test_too_far_basket_names_the_joint_and_its_limit(planner):
    """A basket too far for the speed limits says which joint would be too fast."""
    result = simulate(Scenario((0.6, 0.6, 0.6), (10.0, -2.0, 0.0)), planner=planner)
    assert result.status == "unreachable"
    assert "rad/s" in result.reason and "limit" in result.reason


def test_planned_torques_within_limits(planner, robot):
    """Inverse dynamics (Earth gravity) of the planned motion stays within the UR10 torques."""
    plan = planner.plan(Scenario((-0.76, 0.2, 0.76), (3.0, -2.0, 0.0)))
    assert plan.diagnostics.peak_torque_ratio <= 1.0
    model, data = robot.model, robot.data
    worst = 0.0
    for t in np.linspace(0.0, plan.motion.duration, 150):
        _, q, qd, qdd = plan.motion.at_time(t)
        tau = pin.rnea(model, data, q, qd, qdd)
        worst = max(worst, float(np.max(np.abs(tau) / UR10.torque)))
    assert worst <= 1.0 + 0.02  # between the 20 ms check samples


def test_weak_gravity_throw_is_planned_within_the_longest_flight(planner):
    """Under g = -0.001 the minimum-speed flight takes ~76 s; the plan's stays within
    max_flight_time, and the ball lands in the basket centre before the episode ends."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), gravity=-1e-3)
    plan = planner.plan(scenario)
    assert plan.ballistic.flight_time <= planner.config.max_flight_time + 1e-9
    result = simulate(scenario, planner=planner)
    assert result.status == "landed", result.reason
    assert result.error < 0.01


def test_throw_beyond_any_swatter_speed_is_refused_at_once(planner):
    """Under g = -1e4 m/s^2 the slowest throw is ~157 m/s: unreachable, naming that speed."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), gravity=-1e4)
    result = simulate(scenario, planner=planner)
    assert result.status == "unreachable"
    assert "157 m/s" in result.reason and "too fast" in result.reason


def test_mirror_throw_needs_only_its_share_of_the_swatter_speed(planner):
    """With the mirror model (e = 1) the swatter needs half the launch speed, and the
    refusal says so: 157 m/s of launch, 78.7 m/s of swatter."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), -1e4, ImpactModel("mirror", 1.0))
    result = simulate(scenario, planner=planner)
    assert result.status == "unreachable"
    assert "157 m/s" in result.reason and "78.7 m/s" in result.reason
