"""The waiting ball's margin until the final approach
(flyswatter.planning.precise.final_approach), proven by the motion check and measured
by the episode (flyswatter.safety.ball_clearance)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.optimize

from flyswatter.config import WORLD
from flyswatter.errors import UnreachableError
from flyswatter.model import ur_kinematics
from flyswatter.model.geometry import T_TOOL0_TIP, plate_ball_distance
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.final_approach import final_approach_time, plate_normal_speed
from flyswatter.planning.precise.motion_check import MotionCheck
from flyswatter.planning.precise.refusals import ARM_IN_BALL_AT_START
from flyswatter.planning.precise.verdicts import CheckFailure
from flyswatter.safety.ball_clearance import capsule_bounds, smallest_ball_clearance
from flyswatter.safety.interval_proof import Motion, Timeline
from flyswatter.trajectories.ruckig_motion import time_optimal, time_optimal_stop

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])
Q_HIT = Q + np.array([0.5, -0.3, 0.4, 0.2, -0.3, 0.2])
QD_HIT = np.array([0.8, -0.6, 0.9, 0.5, -0.7, 0.6])  # [rad/s]
ZERO = np.zeros(6)
BALL_NEAR = {CheckFailure.PLATE_NEAR, CheckFailure.ARM_NEAR}
BALL_TOUCH = {CheckFailure.PLATE_EARLY, CheckFailure.ARM_EARLY}


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    return PrecisePlanner()


def _checker(planner: PrecisePlanner, **margins) -> MotionCheck:
    config = dataclasses.replace(
        planner.config, margins=dataclasses.replace(planner.config.margins, **margins)
    )
    return MotionCheck(
        planner.robot, planner.monitor, config, planner.limits, planner.lower, planner.upper
    )


@pytest.fixture(scope="module")
def hit_in_motion(planner) -> Motion:
    """From Q to Q_HIT arriving at QD_HIT, braked to rest, back to Q."""
    limits = planner.limits
    approach = time_optimal(Q, ZERO, Q_HIT, QD_HIT, limits)
    brake = time_optimal_stop(Q_HIT, QD_HIT, limits)
    stop = brake.at_time(brake.duration)[0]
    return Motion(approach, brake, time_optimal(stop, ZERO, Q, ZERO, limits))


def test_the_final_approach_is_the_plates_normal_travel_at_its_hit_speed(planner):
    """Its length: margins.final_approach over the plate's hit speed along its normal,
    at least the shortest given and at most the whole approach; the whole approach for
    a plate at rest or moving away from the ball."""
    robot, margins = planner.robot, planner.config.margins
    normal = robot.tip_placement(Q_HIT).rotation[:, 0]
    speed = float(normal @ (robot.tip_jacobian(Q_HIT)[:3] @ QD_HIT))
    assert speed > 0.1
    length = final_approach_time(robot, Q_HIT, QD_HIT, margins, 1.0, 0.0)
    assert length == pytest.approx(margins.final_approach / speed, rel=1e-12)
    assert final_approach_time(robot, Q_HIT, QD_HIT, margins, 1.0, 2.0 * length) == 2.0 * length
    assert final_approach_time(robot, Q_HIT, QD_HIT, margins, 0.5 * length, 0.0) == 0.5 * length
    for qd in (ZERO, -QD_HIT):
        assert final_approach_time(robot, Q_HIT, qd, margins, 0.7, 0.0) == 0.7


def test_the_checker_keeps_the_last_hit_states_normal_speed_as_measured_afresh(planner):
    """MotionCheck.plate_normal_speed, which keeps the last hit state's, gives the speed
    plate_normal_speed measures, for hit states asked in turn and again."""
    checker, robot = planner.checker, planner.robot
    states = [(Q_HIT, QD_HIT), (Q_HIT, -QD_HIT), (Q_HIT, -QD_HIT), (Q_HIT, ZERO), (Q_HIT, QD_HIT)]
    speeds = [checker.plate_normal_speed(q, qd) for q, qd in states]
    assert speeds == [plate_normal_speed(robot, q, qd) for q, qd in states]
    assert speeds[0] > 0.1 and speeds[1] == -speeds[0] and speeds[3] == 0.0


def test_a_plate_passing_the_ball_inside_its_margin_before_the_final_approach_is_refused(
    planner, hit_in_motion
):
    """A ball beside the plate's path halfway to the final approach, its smallest gap
    there 5 mm (beyond the touch tolerance, inside the 10 mm margin): refused as a near
    pass, not a touch; with no margin the motion passes, and states its final approach;
    3 mm and 0.1 mm beyond the margin it passes too, 0.1 mm inside it it does not."""
    checker = planner.checker
    timeline = Timeline(hit_in_motion)
    contact = timeline.contact
    final = contact - final_approach_time(
        planner.robot, Q_HIT, QD_HIT, checker.config.margins, contact, 5e-4
    )
    assert 0.2 < final < contact - 0.01
    times = np.arange(0.0, final, 1e-4)
    tips = ur_kinematics.forward_kinematics(timeline.state(times)[0]) @ T_TOOL0_TIP
    middle = tips[len(times) // 2]

    def fly(s):
        return middle[:3, 3] + s * middle[:3, 1]  # beside the plate, in its plane

    def gap(s):
        return float(plate_ball_distance(fly(s), tips[:, :3, :3], tips[:, :3, 3]).min())

    def failure(check, target):
        ball = fly(scipy.optimize.brentq(lambda s: gap(s) - target, 0.0, 0.3, xtol=1e-7))
        launch = 4.0 * np.array([ball[0], ball[1], 0.0]) / np.hypot(*ball[:2]) + [0, 0, 2.0]
        return check(Scenario(tuple(ball), (2.0, -2.0, 0.0)), Q_HIT, launch, hit_in_motion)

    margin = checker.config.margins.waiting_ball
    assert failure(checker, 0.005).failure == CheckFailure.PLATE_NEAR
    unmarked = failure(_checker(planner, waiting_ball=0.0), 0.005)
    assert unmarked.failure is None
    assert unmarked.final_approach == pytest.approx(contact - final, rel=1e-12)
    assert failure(checker, margin + 3e-3).failure is None
    # the margin bounds the plan itself, as the ground's does: 0.1 mm either side of it
    assert failure(checker, margin - 1e-4).failure == CheckFailure.PLATE_NEAR
    assert failure(checker, margin + 1e-4).failure is None


def test_a_fly_inside_the_margin_of_the_arm_at_the_start_pose_stops_the_search(planner):
    """A fly 5 mm from the upper arm at the start pose: every approach starts inside its
    margin, so the search stops at the first and the refusal says so; with no margin it
    does not stop there."""
    q_start = planner.start_configuration(None)
    _, placements = planner.bodies.placements_at(q_start[None])
    k = planner.bodies.names.index("upper_arm_link_0")
    frame = placements[0, k]
    inside = frame[:3, :3] @ planner.bodies.vertices[k].mean(axis=0) + frame[:3, 3]
    up = np.array([0.0, 0.0, 1.0])

    def gap(s):
        return smallest_ball_clearance(planner.bodies, q_start[None], (inside + s * up)[None])

    fly = inside + scipy.optimize.brentq(lambda s: gap(s) - 0.005, 0.0, 0.5, xtol=1e-7) * up
    scenario = Scenario(tuple(fly), (2.0, -2.0, 0.0))
    with pytest.raises(UnreachableError) as stopped:
        planner.plan(scenario)
    numbers = stopped.value.numbers
    assert numbers[ARM_IN_BALL_AT_START] is True
    assert numbers["failures"] == {CheckFailure.ARM_NEAR: 1}
    assert "within the waiting ball's margin before the final approach" in str(stopped.value)
    config = dataclasses.replace(
        planner.config, margins=dataclasses.replace(planner.config.margins, waiting_ball=0.0)
    )
    try:
        PrecisePlanner(planner.robot, config).plan(scenario)
    except UnreachableError as refusal:
        assert ARM_IN_BALL_AT_START not in refusal.numbers


def test_the_capsule_bounds_never_exceed_the_exact_distances(planner):
    """On 10,000 random (configuration, object, point) triples."""
    rng = np.random.default_rng(7)
    bodies = planner.bodies
    qs = rng.uniform(-np.pi, np.pi, (10_000, 6))
    centres = rng.uniform([-1.2, -1.2, 0.0], [1.2, 1.2, 1.5], (10_000, 3))
    _, placements = bodies.placements_at(qs)
    bounds = capsule_bounds(bodies, placements, centres)
    k = rng.integers(0, len(bodies.names), 10_000)
    rows = np.arange(10_000)
    exact = bodies.ball_distances(placements[rows, k], k, centres)
    assert np.all(bounds[rows, k] <= exact + 1e-12)


def test_the_smallest_ball_clearance_is_the_exact_minimum(planner):
    """Against every (configuration, object) exact distance, on 200 random sets."""
    rng = np.random.default_rng(3)
    bodies = planner.bodies
    K = len(bodies.names)
    for _ in range(200):
        n = int(rng.integers(1, 8))
        qs = Q + rng.normal(0.0, 0.6, (n, 6))
        centres = rng.uniform([-1.0, -1.0, 0.0], [1.0, 1.0, 1.4], (n, 3))
        _, placements = bodies.placements_at(qs)
        rows, k = np.repeat(np.arange(n), K), np.tile(np.arange(K), n)
        exact = bodies.ball_distances(placements[rows, k], k, centres[rows]).min()
        found = smallest_ball_clearance(bodies, qs, centres)
        assert found == exact - WORLD.ball_radius
    assert smallest_ball_clearance(bodies, np.zeros((0, 6)), np.zeros((0, 3))) == np.inf
