"""Precise mode: hit search, trajectories, plan checks and the episodes they give."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flyswatter.config import UR10, WORLD
from flyswatter.hit_search import minimax_null_velocity, search_hit_states, tip_orientations
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.motions import PRE_HIT_SHARE
from flyswatter.robot import adjusted_jacobian
from flyswatter.scenario import ImpactModel, Scenario
from flyswatter.simulation import simulate
from flyswatter.trajectory import (
    ChainedTrajectory,
    KinematicLimits,
    TrajectoryError,
    minimum_time_bound,
    time_optimal,
)

LIMITS = KinematicLimits(UR10.speed * 0.97, np.full(6, 15.0), np.full(6, 1000.0))
PANS = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """One precise planner (its robot model is reused)."""
    return PrecisePlanner()


def test_minimax_finds_the_best_point_on_the_line(rng):
    """Where the L2 choice is infeasible, the refined α matches a dense scan of f(α),
    also for lines far outside the limit box (a reason's "least demanding hit")."""
    a = rng.normal(scale=2.0, size=(200, 6)) * np.repeat([1.0, 4.0], 100)[:, None]
    b = rng.normal(size=(200, 6))
    qd, ratio = minimax_null_velocity(a, b, UR10.speed)
    alphas = np.linspace(-80.0, 80.0, 160001)
    for i in range(0, 200, 5):
        f = np.abs((a[i] + alphas[:, None] * b[i]) / UR10.speed).max(axis=1)
        assert (ratio[i] <= 1.0) == (f.min() <= 1.0 + 1e-6)
        if ratio[i] > 1.0:
            assert ratio[i] == pytest.approx(f.min(), abs=2e-3)
        assert np.allclose(qd[i], a[i] + b[i] * np.dot(qd[i] - a[i], b[i]) / np.dot(b[i], b[i]))


def test_tip_orientations_have_the_normal_as_x(rng):
    """Every pan rotation is a rotation whose x axis is the normal."""
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    for R in tip_orientations(n, PANS):
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        assert np.allclose(R[:, 0], n)


def test_hit_states_put_the_tip_on_the_contact_with_the_task_velocity(robot):
    """Each hit state places the tip at the contact, normal along n, and moves it with
    v_tip and no tilt/roll rate (the five hit tasks), within the speed limits."""
    n = np.array([0.4, -0.6, 0.69])
    n /= np.linalg.norm(n)
    tip = np.array([0.5, 0.5, 0.5]) - 0.025 * n
    v = 1.7 * n
    found = search_hit_states(
        tip, n, v, np.zeros(6), UR10.speed, np.array(UR10.position_lower),
        np.array(UR10.position_upper), WORLD.tip_offset, PANS,
    )  # fmt: skip
    feasible = found.take(found.speed_ratio <= 1.0)
    assert len(feasible) > 10
    for q, qd in zip(feasible.q, feasible.qd, strict=True):
        kin = robot.kinematics(q)
        assert np.allclose(kin.position, tip, atol=1e-9)
        assert np.allclose(kin.normal, n, atol=1e-9)
        J5 = adjusted_jacobian(kin.rotation, kin.J_tip)
        assert np.allclose(J5 @ qd, np.concatenate([v, [0.0, 0.0]]), atol=1e-7)
        assert np.all(np.abs(qd) <= UR10.speed + 1e-9)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
    st.lists(st.floats(-1.9, 1.9), min_size=6, max_size=6),
    st.lists(st.floats(-13.5, 13.5), min_size=6, max_size=6),
    st.booleans(),
)
def test_minimum_time_bound_is_below_ruckig(target, velocity, acceleration, braking):
    """The double-integrator bound never exceeds Ruckig's time-optimal duration, with a
    zero final acceleration or any other (the planner's approaches end braking)."""
    q0 = np.zeros(6)
    q1, v1 = np.array(target), np.array(velocity)
    a1 = np.array(acceleration) if braking else np.zeros(6)
    try:
        trajectory = time_optimal(q0, q0, q1, v1, LIMITS, a1)
    except TrajectoryError:  # a final acceleration that would push a joint past its speed
        assume(False)
    bound = minimum_time_bound(q0, q1, v1, LIMITS.velocity, LIMITS.acceleration, LIMITS.jerk)
    assert bound <= trajectory.duration + 1e-9


def test_ruckig_reaches_the_target_state_within_limits(rng):
    """time_optimal ends at the target position and velocity and respects the limits."""
    q0, q1 = rng.uniform(-2, 2, 6), rng.uniform(-2, 2, 6)
    v1 = rng.uniform(-1.5, 1.5, 6)
    trajectory = time_optimal(q0, np.zeros(6), q1, v1, LIMITS)
    q, qd, _ = trajectory.at_time(trajectory.duration)
    assert np.allclose(q, q1, atol=1e-9)
    assert np.allclose(qd, v1, atol=1e-9)
    times = np.linspace(0.0, trajectory.duration, 200)
    _, speeds, accelerations = trajectory.sample(times)
    assert np.all(np.abs(speeds) <= LIMITS.velocity + 1e-9)
    assert np.all(np.abs(accelerations) <= LIMITS.acceleration + 1e-9)


def test_chained_trajectory_runs_its_pieces_in_turn(rng):
    """A chain is its first piece, then its second from where the first ends."""
    q0, q1, q2 = rng.uniform(-2, 2, (3, 6))
    v2 = rng.uniform(-1.5, 1.5, 6)
    first = time_optimal(q0, np.zeros(6), q1, np.zeros(6), LIMITS)
    second = time_optimal(q1, np.zeros(6), q2, v2, LIMITS)
    chain = ChainedTrajectory((first, second))
    assert chain.duration == pytest.approx(first.duration + second.duration)
    times = np.array([0.0, 0.3 * first.duration, first.duration + 0.5 * second.duration])
    q, qd, _ = chain.sample(times)
    assert np.allclose(q[1], first.at_time(times[1])[0])
    assert np.allclose(q[2], second.at_time(0.5 * second.duration)[0])
    assert np.allclose(qd[2], chain.at_time(times[2])[1])
    end_q, end_qd, _ = chain.at_time(chain.duration + 1.0)  # held after the end
    assert np.allclose(end_q, q2) and np.allclose(end_qd, v2)
    peaks = chain.peak_acceleration_times()
    assert np.all(np.isin(np.round(second.peak_acceleration_times() + first.duration, 3), peaks))


def test_low_hit_from_below_goes_through_the_pre_hit_pose(planner, robot):
    """The report's fly 1.3 m out at 0.3 m with the basket behind the robot: every direct
    approach swings the arm too low, so the plan stops first at the pre-hit pose on the
    hit's own line, and the ball lands with the arm kept above the ground."""
    scenario = Scenario((-1.3, 0.0, 0.3), (2.0, -2.0, 0.0))
    plan = planner.plan(scenario)
    assert plan.diagnostics.approach == "via the pre-hit pose"
    first, second = plan.motion.segments[0].trajectory.pieces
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
    assert result.min_ground_clearance >= planner.config.ground_margin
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


@pytest.mark.parametrize(
    ("fly", "basket", "gravity", "impact"),
    [
        ((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), -1.0, ImpactModel()),
        ((-0.63, -0.63, 0.63), (3.0, -2.0, 0.0), -1.0, ImpactModel()),
        ((0.7, -0.3, 0.8), (-2.5, 1.0, 0.0), -1.0, ImpactModel("mirror", 0.8)),
        ((0.22, 0.86, 1.05), (0.24, 1.83, 0.0), -9.81, ImpactModel()),
    ],
)
def test_precise_lands_in_the_basket_centre(planner, fly, basket, gravity, impact):
    """Reachable flies land within a centimetre of the basket centre, one impact, within
    the speed and torque limits, with the arm above the ground and the safety filter idle."""
    result = simulate(Scenario(fly, basket, gravity, impact), planner=planner)
    assert result.status == "landed", result.reason
    assert result.error < 0.01
    assert result.impacts == 1
    assert result.peak_speed_ratio <= 1.0 + 1e-12
    assert np.all(np.abs(result.record.qd) <= UR10.speed + 1e-9)
    assert result.peak_torque_ratio <= 1.0
    assert result.min_ground_clearance > 0.0
    assert result.filtered_periods == 0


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
