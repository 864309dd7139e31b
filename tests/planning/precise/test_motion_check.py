"""The checks of a planned motion (flyswatter.planning.precise.motion_check), on hand-made and real
motions."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
import scipy.optimize

from flyswatter.config import UR10, WORLD, PreciseConfig
from flyswatter.errors import UnreachableError
from flyswatter.model import ballistics, ur_kinematics
from flyswatter.model.dynamics import InverseDynamics
from flyswatter.model.geometry import T_TOOL0_TIP, plate_ball_distance
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner, verdicts
from flyswatter.planning.precise import motion_check as mc
from flyswatter.planning.precise.motion_check import MotionCheck
from flyswatter.planning.precise.verdicts import CheckFailure
from flyswatter.safety.interval_proof import Motion, Samples, Timeline
from flyswatter.simulation.system import simulate
from flyswatter.trajectories.ruckig_motion import (
    TrajectoryError,
    time_optimal,
    time_optimal_stop,
)
from flyswatter.trajectories.trajectory import ChainedTrajectory
from helpers.motions import on_segment, rest_to_rest
from reference import interval_proof as reference

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """Its checker, monitor and limits (one robot model for the module)."""
    return PrecisePlanner()


FAR_FLY = Scenario((0.0, -1.0, 1.0), (2.0, -2.0, 0.0))  # the fly well away from the arm
LAUNCH = np.array([1.0, 0.0, 1.0])  # [m/s], any: these motions fail before the flight check
# a high fly (gravity -1 m/s^2) one of 1,000 random sweep flies had struck twice
REGAINED_FLY = (-0.17682773449354336, -0.18420130081280806, 1.6135161849455428)
REGAINED_BASKET = (-1.5724450561423002, -1.6916179937590774, 0.0)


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
    and the base) is refused for self-collision (checked with all of the torques, which its
    swing needs more of than the default headroom leaves)."""
    folded = np.array([1.08, -2.03, -0.49, 1.09, 0.39, -0.54])
    bodies = planner.checker.bodies
    assert bodies.minimum(folded).distance < 0.0
    assert planner.monitor.clearance(folded).ground > planner.config.margins.ground
    checker = _checker(planner, torque_headroom=0.0)
    verdict = checker(FAR_FLY, Q, LAUNCH, rest_to_rest(planner.limits, Q, Q, folded))
    assert verdict.failure == "arm too close to itself"


@pytest.mark.parametrize(
    ("fly", "basket"),
    [
        ((-0.433, 0.513, 0.458), (0.191, 2.987, 0.0)),  # once: the plate touched at 0.254 s
        ((0.109, -0.806, 0.678), (-2.125, -0.032, 0.0)),  # once: the return struck again
        ((0.286, -0.353, 0.847), (-0.906, 2.662, 0.0)),  # once: torque 1.005 in execution
        ((-0.463, -0.013, 0.621), (-3.76, 2.914, 0.0)),  # once: plate 20 mm in the upper arm
        (REGAINED_FLY, REGAINED_BASKET),  # once: struck twice, 9 ms after contact
    ],
)
def test_formerly_broken_promises_are_kept(planner, fly, basket):
    """The scenarios whose accepted plans once broke their promise now keep it."""
    result = simulate(Scenario(fly, basket), planner=planner)
    assert result.status == "landed"
    assert result.departures == []
    assert result.min_self_clearance >= planner.config.margins.self_distance - 5e-4


def test_a_plate_that_regains_the_ball_after_contact_is_refused_by_the_opening_margin():
    """The plan whose plate fell 7 um behind the ball and came back to 0.4 um of it, 9 ms
    after contact, passes without the opening margin, and its episode strikes the ball
    twice; with the margin that hit is refused (the planner's own hit is the test above)."""
    config = dataclasses.replace(PreciseConfig(), separation_opening=0.0)
    plain = PrecisePlanner(config=config)
    result = simulate(Scenario(REGAINED_FLY, REGAINED_BASKET), planner=plain)
    assert result.impacts == 2 and "impacts" in result.departures
    plan = plain.plan(Scenario(REGAINED_FLY, REGAINED_BASKET))
    strict = PrecisePlanner()
    candidate_q, launch = plan.hit.q, plan.ballistic.launch_velocity
    motion = Motion(*(segment.trajectory for segment in plan.motion.segments))
    verdict = strict.checker(Scenario(REGAINED_FLY, REGAINED_BASKET), candidate_q, launch, motion)
    assert verdict.failure == CheckFailure.CATCHES_UP


# --- every check, broken on its own just beyond its margin, and kept just inside -------
#
# Each hand-made motion comes within a known distance of one obstacle (found on a
# joint-space segment, or by moving the ball, to 1e-12 of the segment); the check with its
# margin 0.5 mm beyond that distance (0.3 mm for the ball) refuses it with that check's
# reason, and with 1 mm (2 mm) to spare the whole motion passes.

Q_HIT = Q + np.array([0.5, -0.3, 0.4, 0.2, -0.3, 0.2])  # clear of everything
GROUND_DOWN = Q + np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])  # the plate 8 cm in the ground
BASE_FOLDED = np.array([-0.62, -2.99, 2.65, 0.77, 2.16, 0.49])  # the plate 9 cm in the base
SELF_FOLDED = np.array([1.08, -2.03, -0.49, 1.09, 0.39, -0.54])  # wrist_2 in the forearm
SELF_OPEN = SELF_FOLDED + np.array([0.0, 0.0, 0.0, -1.0, -1.0, 0.0])  # 18 mm apart
BEYOND, INSIDE = 5e-4, -1e-3  # [m]: the margin past the motion's distance, and short of it
BALL_BEYOND, BALL_INSIDE = 3e-4, -2e-3  # [m]: likewise for the ball (its gap past the margin)
ZERO = np.zeros(6)
UP = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])


def _checker(
    planner,
    *,
    control_period=None,
    limits=None,
    lower=None,
    upper=None,
    torque_headroom=None,
    **margins,
) -> MotionCheck:
    """The planner's checks with some margins [m], the control period [s], the limits, the
    joint ranges or the torque headroom changed."""
    grouped = dataclasses.replace(planner.config.margins, **margins)
    config = dataclasses.replace(planner.config, margins=grouped)
    if control_period is not None:
        config = dataclasses.replace(config, control_period=control_period)
    if torque_headroom is not None:
        config = dataclasses.replace(config, torque_headroom=torque_headroom)
    return MotionCheck(
        planner.robot, planner.monitor, config, limits or planner.limits,
        planner.lower if lower is None else lower, planner.upper if upper is None else upper,
        planner.checker.bodies,
    )  # fmt: skip


def _ground(planner, q):
    return planner.monitor.clearance(q).ground


def _base(planner, q):
    return planner.monitor.clearance(q).base


def _self(planner, q):
    return planner.checker.bodies.minimum(q).distance


@pytest.fixture(scope="module")
def low(planner) -> np.ndarray:
    """A pose with the plate 20 mm above the ground (the lowest object)."""
    return on_segment(Q, GROUND_DOWN, lambda q: _ground(planner, q), 0.02)


@pytest.fixture(scope="module")
def near_base(planner) -> np.ndarray:
    """A pose with the plate 20 mm from the base sphere (and 8.8 mm from itself)."""
    return on_segment(Q, BASE_FOLDED, lambda q: _base(planner, q), 0.02)


@pytest.fixture(scope="module")
def near_self(planner) -> tuple[np.ndarray, np.ndarray]:
    """Two poses with wrist_2 15 mm and 12 mm from the forearm."""

    def distance(q):
        return _self(planner, q)

    return (
        on_segment(SELF_OPEN, SELF_FOLDED, distance, 0.015),
        on_segment(SELF_OPEN, SELF_FOLDED, distance, 0.012),
    )


def _breaks_only(planner, failure, margin, distance, motion, q_hit, others=None):
    """The check with ``margin`` just beyond ``distance`` refuses for ``failure``; with it
    just short of it, the motion passes."""
    others = others or {}
    for offset, expected in ((BEYOND, failure), (INSIDE, None)):
        checker = _checker(planner, **{margin: distance + offset}, **others)
        assert checker(FAR_FLY, q_hit, LAUNCH, motion).failure == expected, offset


def test_a_hit_pose_near_the_ground_or_the_base_fails_at_contact(planner, low, near_base):
    """The hit pose 20 mm above the ground, or 20 mm from the base: refused at contact."""
    for pose, margin in ((low, "ground"), (near_base, "base")):
        motion = rest_to_rest(planner.limits, Q, pose, Q)
        _breaks_only(planner, CheckFailure.GROUND_AT_CONTACT, margin, 0.02, motion, pose,
                     {"self_distance": 0.008})  # fmt: skip


def test_a_hit_pose_near_itself_fails_at_contact(planner, near_self):
    """The hit 12 mm from itself, between poses 15 mm from it: refused at contact."""
    start, hit = near_self
    motion = rest_to_rest(planner.limits, start, hit, start)
    _breaks_only(planner, CheckFailure.SELF_AT_CONTACT, "self_distance", 0.012, motion, hit)


def test_an_approach_past_the_ground_fails_before_contact(planner, low):
    """An approach that stops 20 mm above the ground on its way to a clear hit."""
    approach = ChainedTrajectory(
        (time_optimal(Q, ZERO, low, ZERO, planner.limits),
         time_optimal(low, ZERO, Q_HIT, ZERO, planner.limits))
    )  # fmt: skip
    motion = Motion(approach, time_optimal_stop(Q_HIT, ZERO, planner.limits),
                    time_optimal(Q_HIT, ZERO, Q, ZERO, planner.limits))  # fmt: skip
    _breaks_only(planner, CheckFailure.APPROACH_GROUND, "ground", 0.02, motion, Q_HIT)


def test_a_return_to_the_ground_fails_after_contact(planner, low):
    """A return that ends 20 mm above the ground."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, low)
    _breaks_only(planner, CheckFailure.AFTER_CONTACT_GROUND, "ground", 0.02, motion, Q_HIT)


def test_a_return_near_the_base_fails(planner, near_base):
    """A return that ends with the plate 20 mm from the base sphere."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, near_base)
    _breaks_only(planner, CheckFailure.BASE, "base", 0.02, motion, Q_HIT,
                 {"self_distance": 0.008})  # fmt: skip


def test_a_return_near_itself_fails(planner, near_self):
    """A return that ends with wrist_2 12 mm from the forearm (the hit 15 mm from it)."""
    start, end = near_self
    motion = rest_to_rest(planner.limits, start, start + 0.05, end)
    _breaks_only(planner, CheckFailure.SELF, "self_distance", 0.012, motion, start)


@pytest.mark.parametrize(("offset", "expected"), [(1e-6, "JOINT_LIMITS"), (-1e-6, None)])
def test_a_return_to_just_past_a_joint_limit_fails(planner, offset, expected):
    """A return that turns wrist_3 to 1 urad past its limit is refused; 1 urad short, not."""
    q_end = Q_HIT.copy()
    q_end[5] = planner.upper[5] + offset
    motion = rest_to_rest(planner.limits, Q, Q_HIT, q_end)
    verdict = planner.checker(FAR_FLY, Q_HIT, LAUNCH, motion)
    assert verdict.failure == (expected and CheckFailure[expected])


def test_a_retimed_approach_just_past_a_speed_limit_fails(planner):
    """A re-timed approach whose exact speed bound is 1e-6 beyond one joint's planning
    speed is refused for the speeds; with the limit 1e-6 above the bound, it passes."""
    rest = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    approach = planner.retiming(rest.approach)
    motion = Motion(approach, rest.brake, rest.back)
    bound = np.max([p.speed_bound() for p in approach.pieces if hasattr(p, "speed_bound")], 0)
    velocity = np.asarray(planner.limits.velocity, float)
    joint = int(np.argmax(bound / velocity))
    for factor, expected in ((1.0 - 1e-6, CheckFailure.JOINT_SPEEDS), (1.0 + 1e-6, None)):
        speeds = velocity.copy()
        speeds[joint] = bound[joint] * factor
        limits = dataclasses.replace(planner.limits, velocity=speeds)
        checker = _checker(planner, limits=limits)
        assert checker(FAR_FLY, Q_HIT, LAUNCH, motion).failure == expected


def test_a_motion_just_above_the_torque_margin_fails(planner, monkeypatch):
    """The peak torque ratio of a motion compared with the margin: refused 1e-9 below it,
    kept 1e-9 above it (no headroom: the margin is the limit); the verdict reports the peak
    when kept, a ratio above the margin when refused."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    checker = _checker(planner, torque_headroom=0.0)
    ratio = checker(FAR_FLY, Q_HIT, LAUNCH, motion).peak_torque_ratio
    assert 0.1 < ratio < verdicts.TORQUE_MARGIN
    for margin, expected in ((ratio - 1e-9, CheckFailure.TORQUE), (ratio + 1e-9, None)):
        monkeypatch.setattr(verdicts, "TORQUE_MARGIN", margin)
        verdict = checker(FAR_FLY, Q_HIT, LAUNCH, motion)
        assert verdict.failure == expected
        # the peak if kept; if refused, the first ratio found above the margin
        assert margin < verdict.peak_torque_ratio <= ratio or expected is None
        assert verdict.peak_torque_ratio == ratio or expected is not None


def test_a_motion_keeps_the_torque_headroom_it_is_given(planner):
    """A headroom h for feedback lowers the torque check's limit to (1 - h) of its margin:
    a motion whose peak ratio is 1e-6 above that limit is refused for its torques, 1e-6
    below it kept."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    ratio = planner.checker(FAR_FLY, Q_HIT, LAUNCH, motion).peak_torque_ratio
    for limit, expected in ((ratio - 1e-6, CheckFailure.TORQUE), (ratio + 1e-6, None)):
        headroom = 1.0 - limit / verdicts.TORQUE_MARGIN
        assert 0.0 < headroom < 1.0
        checker = _checker(planner, torque_headroom=headroom)
        assert verdicts.torque_limit(checker.config) == pytest.approx(limit, rel=1e-12)
        assert checker(FAR_FLY, Q_HIT, LAUNCH, motion).failure == expected


def test_torques_that_cannot_be_evaluated_fail(planner):
    """A peak torque ratio that is not a number (a state the dynamics cannot evaluate) is
    refused as a torque failure, never compared into a pass."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    robot = copy.copy(planner.robot)  # its own dynamics, whose every torque is NaN
    robot.dynamics = InverseDynamics(robot.model, np.full(6, np.nan), np.asarray(UR10.torque))
    checker = MotionCheck(
        robot, planner.monitor, planner.config, planner.limits, planner.lower, planner.upper,
        planner.checker.bodies,
    )  # fmt: skip
    verdict = checker(FAR_FLY, Q_HIT, LAUNCH, motion)
    assert verdict.failure == CheckFailure.TORQUE
    assert math.isnan(verdict.peak_torque_ratio)


# --- the ball: waiting before contact, flying after it ----------------------------------


def _tolerance(checker, timeline: Timeline) -> float:
    """The execution tolerance the ball margins are built from [m] (see MotionCheck)."""
    acceleration = timeline.peak_acceleration(checker.acceleration)
    return float(checker.reach[checker.plate] @ acceleration) * checker.config.control_period**2 / 8


class _ArmBallGap:
    """The smallest exact gap between a ball and the arm or handle (every object but the
    plate) over many instants, or ``CAP`` if none is smaller [m].

    coal's distances, where neither the objects' bounding spheres nor their capsules
    already exceed the smallest found.

    Args:
        checker: the checks (their bodies, and the capsule gaps of ``_ball_gaps``).
        placements: (N, K, 4, 4) the objects at the instants (``Samples.placements``).
    """

    CAP = 0.05  # [m]

    def __init__(self, checker, placements: np.ndarray) -> None:
        self.checker, self.placements = checker, placements
        vertices = checker.bodies.vertices
        centres = np.array([v.mean(axis=0) for v in vertices])
        self.radii = np.array(
            [np.linalg.norm(v - c, axis=1).max() for v, c in zip(vertices, centres, strict=True)]
        )
        self.centres = np.einsum("nkij,kj->nki", placements[..., :3, :3], centres)
        self.centres += placements[..., :3, 3]

    def __call__(self, balls: np.ndarray) -> float:
        """The gap for the ball's centre (N, 3) at the instants [m]."""
        checker, placements = self.checker, self.placements
        spheres = np.linalg.norm(balls[:, None] - self.centres, axis=2) - self.radii
        spheres[:, checker.plate] = np.inf
        rows = np.nonzero((spheres - WORLD.ball_radius < self.CAP).any(axis=1))[0]
        bound = checker._ball_gaps(balls[rows], placements[rows])
        bound[:, checker.plate] = np.inf
        best = self.CAP
        for flat in np.argsort(bound, axis=None):
            n, k = np.unravel_index(flat, bound.shape)
            if bound[n, k] >= best:
                break
            distance = checker.bodies.ball_distance(placements[rows[n], k], int(k), balls[rows[n]])
            best = min(best, distance - WORLD.ball_radius)
        return best


def _ball_at(gap, target: float, hi: float) -> float:
    """The offset s in [0, hi] at which ``gap(s)`` is ``target`` [m]."""
    return scipy.optimize.brentq(lambda s: gap(s) - target, 0.0, hi, xtol=1e-6)


def _away(fly: np.ndarray) -> np.ndarray:
    """A launch away from the robot and up [m/s]: the ball's flight stays clear."""
    radial = np.array([fly[0], fly[1], 0.0]) / np.hypot(fly[0], fly[1])
    return 4.0 * radial + np.array([0.0, 0.0, 2.0])


@pytest.fixture(scope="module")
def swing(planner) -> tuple[Motion, Timeline]:
    """Out to Q_HIT and back, at rest at the hit."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    return motion, Timeline(motion)


def test_a_waiting_ball_on_the_plates_way_fails_early(planner, swing):
    """A ball beside the plate's path, its gap 0.3 mm short of the margin before the early
    window: the plate touches it early; 2 mm beyond it, the motion passes."""
    checker = planner.checker
    motion, timeline = swing
    margin = _tolerance(checker, timeline)
    early = np.arange(0.0, timeline.contact - checker.config.early_touch_window, 1e-4)
    tips = ur_kinematics.forward_kinematics(timeline.state(early)[0]) @ T_TOOL0_TIP
    middle = tips[len(early) // 2]

    def fly(s):  # beside the plate at the approach's middle, in its plane
        return middle[:3, 3] + s * middle[:3, 1]

    def gap(s):
        return float(plate_ball_distance(fly(s), tips[:, :3, :3], tips[:, :3, 3]).min())

    for offset, expected in ((-BALL_BEYOND, CheckFailure.PLATE_EARLY), (-BALL_INSIDE, None)):
        ball = fly(_ball_at(gap, margin + offset, 0.2))
        verdict = checker(Scenario(tuple(ball), (2.0, -2.0, 0.0)), Q_HIT, _away(ball), motion)
        assert verdict.failure == expected


def test_a_waiting_ball_above_the_forearm_fails_early(planner, swing):
    """A ball above the forearm at the hit, its gap to the arm 0.3 mm short of the margin
    at some instant up to contact: the arm touches it; 2 mm beyond it, the motion passes."""
    checker = planner.checker
    motion, timeline = swing
    margin = _tolerance(checker, timeline)
    bodies = checker.bodies
    forearm = bodies.names.index("forearm_link_0")
    placed = bodies.placements(ur_kinematics.link_placements(Q_HIT[None]))[0, forearm]
    centre = placed[:3, 3] + placed[:3, :3] @ bodies.vertices[forearm].mean(axis=0)
    placements = Samples.of(timeline, np.arange(0.0, timeline.contact, 1e-4), bodies).placements
    arm_gap = _ArmBallGap(checker, placements)

    def gap(s):
        return arm_gap(np.broadcast_to(centre + s * UP, (len(placements), 3)))

    for offset, expected in ((-BALL_BEYOND, CheckFailure.ARM_EARLY), (-BALL_INSIDE, None)):
        ball = centre + _ball_at(gap, margin + offset, 0.3) * UP
        verdict = checker(Scenario(tuple(ball), (2.0, -2.0, 0.0)), Q_HIT, _away(ball), motion)
        assert verdict.failure == expected


def test_a_ball_dropped_past_the_arm_at_rest_fails_the_flight(planner, swing):
    """A ball dropped from 1.5 m above, beside the forearm of the arm at rest after the
    return: its gap 0.3 mm short of the post-contact margin, its flight crosses the arm;
    2 mm beyond it, the motion passes."""
    checker = planner.checker
    motion, timeline = swing
    margin = mc.POST_CONTACT_TOLERANCE_FACTOR * _tolerance(checker, timeline)
    bodies = checker.bodies
    forearm = bodies.names.index("forearm_link_0")
    placed = bodies.placements(ur_kinematics.link_placements(Q[None]))[0, forearm]
    centre = placed[:3, 3] + placed[:3, :3] @ bodies.vertices[forearm].mean(axis=0)
    outward = np.array([centre[0], centre[1], 0.0]) / np.hypot(centre[0], centre[1])
    gravity = FAR_FLY.gravity

    def fly(s):
        return centre + 1.5 * UP + s * outward

    landing = ballistics.time_to_height(fly(0.0), ZERO[:3], gravity, WORLD.ball_radius)
    flight = np.arange(0.0, landing, 1e-4)  # [s] after contact
    arm_gap = _ArmBallGap(
        checker, Samples.of(timeline, timeline.contact + flight, bodies).placements
    )

    def gap(s):
        return arm_gap(ballistics.position_at(fly(s), ZERO[:3], gravity, flight))

    for offset, expected in (
        (-BALL_BEYOND, CheckFailure.FLIGHT_CROSSES_ARM),
        (-BALL_INSIDE, None),
    ):
        ball = fly(_ball_at(gap, margin + offset, 0.5))
        verdict = checker(Scenario(tuple(ball), (2.0, -2.0, 0.0)), Q_HIT, ZERO[:3], motion)
        assert verdict.failure == expected


def test_a_ball_launched_slower_than_the_plate_is_caught_up(planner):
    """An accepted plan with its ball launched 1 mm/s slower along its direction: the
    follow-through catches up with it (the 0.1 ms gap goes negative); 1 mm/s faster, the
    plan passes."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    plan = planner.plan(scenario)
    motion = Motion(*(segment.trajectory for segment in plan.motion.segments))
    timeline = Timeline(motion)
    launch = plan.ballistic.launch_velocity
    direction = launch / np.linalg.norm(launch)
    after = timeline.contact + np.arange(1, 401) * 1e-4
    tips = ur_kinematics.forward_kinematics(timeline.state(after)[0]) @ T_TOOL0_TIP
    for change, expected in ((-1e-3, CheckFailure.CATCHES_UP), (1e-3, None)):
        velocity = launch + change * direction
        ball = ballistics.position_at(
            scenario.fly_position, velocity, scenario.gravity, after - timeline.contact
        )
        gap = float(plate_ball_distance(ball, tips[:, :3, :3], tips[:, :3, 3]).min())
        assert (gap < 0.0) == (expected is not None)
        assert planner.checker(scenario, plan.hit.q, velocity, motion).failure == expected


# --- no trajectory: the motions the checks never see ------------------------------------


def test_a_hit_state_just_past_the_speed_limits_has_no_approach(planner):
    """A hit velocity 0.1% beyond a joint's planning speed has no Ruckig approach (the
    planner counts "no Ruckig trajectory to the hit state"); 0.1% within it, it has one."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    q_start = planner.start_configuration(scenario)
    candidate = planner.candidates(scenario, q_start, planner.searches[0])[0][0]
    ratio = float(np.max(np.abs(candidate.qd) / np.asarray(planner.limits.velocity)))
    within = dataclasses.replace(candidate, qd=candidate.qd / ratio * 0.999)
    beyond = dataclasses.replace(candidate, qd=candidate.qd / ratio * 1.001)
    assert planner.motions.approach(q_start, within, scenario.gravity)[0].duration > 0.0
    with pytest.raises(TrajectoryError):
        planner.motions.approach(q_start, beyond, scenario.gravity)


@pytest.mark.parametrize(
    ("part", "failure"),
    [("approach", CheckFailure.NO_APPROACH), ("motion", CheckFailure.NO_BRAKE_OR_RETURN)],
)
def test_a_hit_without_a_trajectory_is_refused_with_that_reason(part, failure):
    """When Ruckig finds no approach for any hit, the refusal counts every candidate
    under that reason; when it finds no brake and return, every candidate whose hit pose
    passes its own checks (the others fail at the pose, before their brake is computed)."""
    planner = PrecisePlanner()

    def no_trajectory(*args, **kwargs):
        raise TrajectoryError("ruckig: no trajectory")

    setattr(planner.motions, part, no_trajectory)
    with pytest.raises(UnreachableError) as refusal:
        planner.plan(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)))
    failures = refusal.value.numbers["failures"]
    at_contact = {CheckFailure.GROUND_AT_CONTACT, CheckFailure.SELF_AT_CONTACT}
    assert failures[failure] > 0 and set(failures) - {failure} <= at_contact
    assert sum(failures.values()) == refusal.value.numbers["tried"]
    assert str(failure) in str(refusal.value)


# --- the plate after contact: proven to second order through the separation window -----


def _thrown_through_the_plate(timeline, tau: float, speed: float, aside: float = 0.0):
    """A ball thrown along the plate's face normal, its centre crossing the plate's centre
    plane ``tau`` after contact [s] at ``speed`` [m/s], ``aside`` [m] off the plate's
    centre along its width: (fly, launch velocity)."""
    q = timeline.state(np.array([timeline.contact + tau]))[0]
    tip = ur_kinematics.forward_kinematics(q)[0] @ T_TOOL0_TIP
    velocity = -speed * tip[:3, 0]
    gravity = ballistics.gravity_vector(FAR_FLY.gravity)
    crossing = tip[:3, 3] + aside * tip[:3, 1]
    return crossing - velocity * tau - 0.5 * gravity * tau**2, velocity


@pytest.mark.parametrize("q_end", ["hit", "start"], ids=["at-rest-at-the-hit", "returning"])
@pytest.mark.parametrize(
    ("tau", "speed"),
    [
        (0.02, 10.0),
        (mc.SEPARATION_WINDOW - 5e-4, 60.0),
        (mc.SEPARATION_WINDOW + 0.003, 10.0),
    ],
    ids=["in-the-window", "at-the-windows-end", "after-the-window"],
)
def test_a_ball_thrown_through_the_plate_after_contact_is_caught(planner, q_end, tau, speed):
    """A ball thrown through the plate within the separation window (proven to second
    order), in its last millisecond, or just after it, before the next check sample
    (proven to first order), whether the arm stays at the hit (the motion ends at
    contact) or returns: refused; thrown past the plate's edge with 2 mm beyond the
    post-contact margin, it passes."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q_HIT if q_end == "hit" else Q)
    timeline = Timeline(motion)
    checker = planner.checker
    # the first samples: the motion every check period, then every HOLD_PERIOD at rest
    first = (
        np.concatenate(
            [
                np.linspace(0.0, timeline.end, int(np.ceil(timeline.end / 0.01)) + 1),
                timeline.end + np.arange(0.0, 1.0, mc.HOLD_PERIOD),
            ]
        )
        - timeline.contact
    )
    after = timeline.contact + np.arange(0.0, 0.1, 1e-5)
    tips = ur_kinematics.forward_kinematics(timeline.state(after)[0]) @ T_TOOL0_TIP
    margin = mc.POST_CONTACT_TOLERANCE_FACTOR * _tolerance(checker, timeline)
    edge = WORLD.plate_half_extents[1] + WORLD.ball_radius
    for aside, expected in ((0.0, CheckFailure.CATCHES_UP), (edge + margin + 2e-3, None)):
        fly, launch = _thrown_through_the_plate(timeline, tau, speed, aside)
        ball = ballistics.position_at(fly, launch, FAR_FLY.gravity, after - timeline.contact)
        gap = plate_ball_distance(ball, tips[:, :3, :3], tips[:, :3, 3])
        if expected is None:
            assert gap.min() > margin
        else:  # through the plate, and out of it again within 5 ms of tau
            crossing = (after - timeline.contact)[gap < 0.0]
            assert len(crossing) and np.all(np.abs(crossing - tau) < 5e-3)
            if speed > 10.0:  # within the window's last millisecond
                window = (mc.SEPARATION_WINDOW - 1e-3, mc.SEPARATION_WINDOW)
                assert window[0] < crossing.min() and crossing.max() < window[1]
            if tau > mc.SEPARATION_WINDOW:  # after the window, between two first samples
                assert crossing.min() > mc.SEPARATION_WINDOW
                assert not np.any((first >= crossing.min()) & (first <= crossing.max()))
        verdict = checker(Scenario(tuple(fly), (2.0, -2.0, 0.0)), Q_HIT, launch, motion)
        assert verdict.failure == expected


# --- the checks' boundaries, to the last bit ---------------------------------------------


def test_checks_built_without_bodies_build_their_own(planner):
    """Without self-collision bodies the checks build them from the robot: a motion gets
    the same verdict and figures as from the planner's checks."""
    checker = MotionCheck(
        planner.robot, planner.monitor, planner.config, planner.limits, planner.lower,
        planner.upper,
    )  # fmt: skip
    assert checker.bodies is not planner.checker.bodies
    assert checker.bodies.names == planner.checker.bodies.names
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    verdict = checker(FAR_FLY, Q_HIT, LAUNCH, motion)
    assert verdict.failure is None
    assert verdict == planner.checker(FAR_FLY, Q_HIT, LAUNCH, motion)


@pytest.mark.parametrize("margin", ["ground", "base"])
def test_the_hit_pose_is_refused_only_below_its_margin_with_its_clearances(
    planner, low, near_base, margin
):
    """A hit pose exactly at the ground (base) margin passes the check at contact (the
    proof over the motion, whose minimum it is, refuses it instead); with the margin one
    ulp above its clearance it is refused at contact, reporting the pose's clearances and
    its lowest object."""
    pose = low if margin == "ground" else near_base
    clearance = planner.checker.clearance_at(pose)
    at = getattr(clearance, margin)
    motion = rest_to_rest(planner.limits, Q, pose, Q)
    later = {
        "ground": (CheckFailure.APPROACH_GROUND, CheckFailure.AFTER_CONTACT_GROUND),
        "base": (CheckFailure.BASE,),
    }[margin]
    checker = _checker(planner, **{margin: at}, self_distance=0.008)
    assert checker(FAR_FLY, pose, LAUNCH, motion).failure in later
    checker = _checker(planner, **{margin: np.nextafter(at, 1.0)}, self_distance=0.008)
    verdict = checker(FAR_FLY, pose, LAUNCH, motion)
    assert verdict.failure == CheckFailure.GROUND_AT_CONTACT
    assert (verdict.min_ground, verdict.min_base, verdict.lowest) == (
        clearance.ground, clearance.base, clearance.lowest,
    )  # fmt: skip


def test_a_hit_pose_near_itself_is_refused_with_its_ground_and_base_clearances(planner, near_self):
    """The hit 12 mm from itself, the self margin above that: refused at contact, with
    the hit pose's ground and base clearances."""
    start, hit = near_self
    motion = rest_to_rest(planner.limits, start, hit, start)
    verdict = _checker(planner, self_distance=0.0125)(FAR_FLY, hit, LAUNCH, motion)
    assert verdict.failure == CheckFailure.SELF_AT_CONTACT
    clearance = planner.checker.clearance_at(hit)
    assert (verdict.min_ground, verdict.min_base) == (clearance.ground, clearance.base)


def test_the_hit_pose_verdict_kept_from_the_last_pose_is_the_one_measured_afresh(
    planner, low, near_self
):
    """The checker keeps the last hit pose's verdict (MotionCheck.hit_pose): asked again
    for that pose, after other poses and with other margins, it gives what a new checker
    measures, failures and passes alike."""
    _, near = near_self
    kept = _checker(planner, ground=0.025, self_distance=0.0125)
    fresh = [_checker(planner, ground=0.025, self_distance=0.0125) for _ in range(3)]
    poses = [low, near, Q, Q, near, near, low]
    verdicts = [kept.hit_pose(q) for q in poses]
    expected = [fresh[k % 3].hit_pose(q) for k, q in enumerate(poses)]
    assert verdicts == expected
    assert [v.failure if v else None for v in verdicts[:3]] == [
        CheckFailure.GROUND_AT_CONTACT, CheckFailure.SELF_AT_CONTACT, None,
    ]  # fmt: skip
    assert kept.hit_pose(low) is verdicts[-1]  # kept, not measured again
    kept.hit_pose(near)
    kept.config = dataclasses.replace(
        kept.config, margins=dataclasses.replace(kept.config.margins, self_distance=0.0)
    )
    assert kept.hit_pose(near) is None  # another margin: measured again


JOINT_SLACK = 1e-9  # [rad]: how far the exact extrema may pass a joint limit (rounding)


def _limit_for(extremum: float, slack: float) -> float:
    """The limit L whose L + slack is ``extremum`` exactly, in floating point."""
    limit = extremum - slack
    for _ in range(64):
        if limit + slack == extremum:
            return limit
        limit = np.nextafter(limit, np.inf if limit + slack < extremum else -np.inf)
    raise AssertionError("no such limit")


@pytest.mark.parametrize("side", ["lower", "upper"])
@pytest.mark.parametrize(
    ("past", "expected"),
    [(1.5, CheckFailure.JOINT_LIMITS), (1.0, None), (0.5, None), (-0.5, None)],
)
def test_a_joint_may_pass_its_limit_by_the_rounding_slack_only(planner, side, past, expected):
    """The swing's exact wrist_3 extremum beyond the lower (upper) limit by 1.5 times
    the 1e-9 rad slack is refused; by the slack exactly (to the last bit), by half of it,
    or half of it short of the limit, it passes."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    extrema = np.array(
        [segment.position_extrema() for segment in (motion.approach, motion.brake, motion.back)]
    )  # (3, 6, 2): per segment and joint, (lowest, highest)
    joint = 5
    lower, upper = planner.lower.copy(), planner.upper.copy()
    if side == "lower":
        extremum = float(extrema[:, joint, 0].min())
        exact = -_limit_for(-extremum, JOINT_SLACK)  # L - slack == extremum
        lower[joint] = exact if past == 1.0 else extremum + past * JOINT_SLACK
    else:
        extremum = float(extrema[:, joint, 1].max())
        exact = _limit_for(extremum, JOINT_SLACK)  # L + slack == extremum
        upper[joint] = exact if past == 1.0 else extremum - past * JOINT_SLACK
    checker = _checker(planner, lower=lower, upper=upper)
    assert checker(FAR_FLY, Q_HIT, LAUNCH, motion).failure == expected


SPEED_SLACK = 1e-12  # relative: how far a re-timed approach's speed bound may pass a limit


@pytest.fixture(scope="module")
def retimed(planner) -> tuple[Motion, np.ndarray]:
    """The swing with its approach re-timed within the torques, and the largest exact
    speed bound of the re-timed pieces per joint [rad/s]."""
    rest = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    approach = planner.retiming(rest.approach)
    bound = np.max([p.speed_bound() for p in approach.pieces if hasattr(p, "speed_bound")], 0)
    return Motion(approach, rest.brake, rest.back), bound


@pytest.mark.parametrize(
    ("past", "expected"), [(1.5, CheckFailure.JOINT_SPEEDS), (1.0, None), (0.5, None)]
)
def test_a_retimed_approach_may_pass_a_speed_limit_by_the_rounding_slack_only(
    planner, retimed, past, expected
):
    """A re-timed approach whose exact speed bound passes one joint's planning speed by
    1.5 times the relative 1e-12 slack is refused; by the slack exactly (to the last bit)
    or by half of it, it passes."""
    motion, bound = retimed
    velocity = np.asarray(planner.limits.velocity, float)
    joint = int(np.argmax(bound / velocity))
    speeds = velocity.copy()
    speeds[joint] = bound[joint] / (1.0 + past * SPEED_SLACK)
    if past == 1.0:  # the limit L whose L (1 + slack) is the bound exactly
        for _ in range(64):
            product = speeds[joint] * (1.0 + SPEED_SLACK)
            if product == bound[joint]:
                break
            speeds[joint] = np.nextafter(speeds[joint], np.inf if product < bound[joint] else 0)
        assert speeds[joint] * (1.0 + SPEED_SLACK) == bound[joint]
    limits = dataclasses.replace(planner.limits, velocity=speeds)
    checker = _checker(planner, limits=limits)
    assert checker(FAR_FLY, Q_HIT, LAUNCH, motion).failure == expected


def test_a_motion_exactly_at_the_torque_margin_passes(planner, monkeypatch):
    """The torque margin set to a motion's peak torque ratio exactly: the motion passes
    (only a ratio above the margin is refused; no headroom: the margin is the limit)."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q)
    checker = _checker(planner, torque_headroom=0.0)
    ratio = checker(FAR_FLY, Q_HIT, LAUNCH, motion).peak_torque_ratio
    monkeypatch.setattr(verdicts, "TORQUE_MARGIN", ratio)
    assert checker(FAR_FLY, Q_HIT, LAUNCH, motion).failure is None


def _hit_in_motion(limits, qd_hit: np.ndarray) -> Motion:
    """From Q to Q_HIT arriving at ``qd_hit`` [rad/s], braked to rest, back to Q."""
    approach = time_optimal(Q, ZERO, Q_HIT, qd_hit, limits)
    brake = time_optimal_stop(Q_HIT, qd_hit, limits)
    stop = brake.at_time(brake.duration)[0]
    return Motion(approach, brake, time_optimal(stop, ZERO, Q, ZERO, limits))


QD_HIT = np.array([0.8, -0.6, 0.9, 0.5, -0.7, 0.6])  # [rad/s], a hit state in motion


@pytest.mark.parametrize("moving", [False, True], ids=["at-rest-at-the-hit", "moving-hit"])
def test_the_peak_torque_ratio_is_that_of_the_commands_every_control_period(planner, moving):
    """The reported ratio is the robot's measure of the commands the simulator executes:
    the plan's average velocity over each control period, the hit velocity in the period
    holding the contact, then at rest."""
    motion = _hit_in_motion(planner.limits, QD_HIT if moving else ZERO)
    timeline = Timeline(motion)
    dt = planner.config.control_period
    periods = int(np.ceil(timeline.end / dt))
    times = dt * np.arange(periods + 2)  # the last two at rest after the motion
    q = timeline.state(times)[0]
    qd = np.zeros_like(q)
    qd[:-1] = np.diff(q, axis=0) / dt
    qd[int(timeline.contact // dt)] = QD_HIT if moving else ZERO
    expected = planner.robot.peak_torque_ratio(q, qd, times)
    verdict = planner.checker(FAR_FLY, Q_HIT, LAUNCH, motion)
    assert verdict.failure is None
    assert verdict.peak_torque_ratio == pytest.approx(expected, rel=1e-12)


def test_an_arm_holding_its_pose_has_the_torque_ratio_of_gravity(planner):
    """A motion of no length (the arm at rest at the hit, which is the start): the peak
    torque ratio is that of gravity there, by Pinocchio's inverse dynamics at rest."""
    motion = rest_to_rest(planner.limits, Q_HIT, Q_HIT, Q_HIT)
    assert Timeline(motion).end == 0.0
    robot = planner.robot
    gravity = pin.rnea(robot.model, robot.data, Q_HIT, ZERO, ZERO)
    expected = float(np.max(np.abs(gravity) / np.asarray(UR10.joint_torque)))
    verdict = planner.checker(FAR_FLY, Q_HIT, LAUNCH, motion)
    assert verdict.failure is None
    assert verdict.peak_torque_ratio == pytest.approx(expected, rel=1e-12)


def test_the_flying_balls_speed_bound_is_its_largest_speed_at_an_intervals_ends(planner):
    """On intervals after contact, the flying ball's speed bound is its larger speed at
    their two ends (the speed of a ballistic flight is largest at an end), and so never
    below its speed inside them."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), gravity=-9.81)
    launch, contact = np.array([1.0, -0.5, 3.0]), 0.4  # rising until 0.31 s after contact
    landing = contact + ballistics.time_to_height(
        scenario.fly_position, launch, scenario.gravity, WORLD.ball_radius
    )
    flying = reference.flying_ball(planner.checker, scenario, launch, contact, landing, 1e-4)
    t0 = contact + np.array([0.0, 0.05, 0.2, 0.3, 0.45])
    t1 = t0 + np.array([0.1, 0.2, 0.05, 0.1, 0.15])

    def speed(t):
        return np.linalg.norm(
            launch + np.outer(t - contact, ballistics.gravity_vector(scenario.gravity)), axis=-1
        )

    bound = flying.ball_speed(t0, t1)
    assert bound == pytest.approx(np.maximum(speed(t0), speed(t1)), rel=1e-12)
    inside = t0[:, None] + (t1 - t0)[:, None] * np.linspace(0.0, 1.0, 101)
    assert np.all(bound[:, None] >= speed(inside.ravel()).reshape(inside.shape) - 1e-12)


# --- the figures a verdict reports: at the first samples ---------------------------------


def _arm_samples(checker, timeline: Timeline, landing: float) -> Samples:
    """The first samples of the motion the clearances are proven from (the module's text):
    every check period from the start to the end, and the instants that bound the spans
    (the early touch window, the contact, the end of the separation window, the landing)
    that fall within the motion."""
    cfg, contact, end = checker.config, timeline.contact, timeline.end
    grid = np.linspace(0.0, end, max(2, int(np.ceil(end / cfg.check_period)) + 1))
    instants = [contact - cfg.early_touch_window, contact, contact + mc.SEPARATION_WINDOW, landing]
    times = np.unique(np.concatenate([grid, instants]))
    return Samples.of(timeline, times[(times >= 0.0) & (times <= end)], checker.bodies)


def _landing(scenario: Scenario, launch: np.ndarray, timeline: Timeline) -> float:
    flight = ballistics.time_to_height(
        scenario.fly_position, launch, scenario.gravity, WORLD.ball_radius
    )
    return timeline.contact + flight


def _self_bounds(checker, samples: Samples) -> np.ndarray:
    """(N, P) the lower bounds on every pair's distance the self check proves from.

    The capsules' distance; for a pair whose capsules come within the margin, at the
    samples nearest to an anchor (every ``ANCHOR_STRIDE``-th sample) of which one has them
    within it, also the hulls' extents along the exact witness direction at the anchor.
    """
    bodies, margin = checker.bodies, checker.config.margins.self_distance
    capsules = bodies.capsule_distances(samples.placements)
    anchors = np.arange(0, len(samples.t), mc.ANCHOR_STRIDE)
    nearest = anchors[np.abs(samples.t[:, None] - samples.t[anchors][None, :]).argmin(axis=1)]
    out = capsules.copy()
    for pair in np.nonzero((capsules < margin).any(axis=0))[0]:
        for anchor in anchors:
            served = nearest == anchor
            if not np.any(capsules[served, pair] < margin):
                continue
            direction = bodies.witness_direction(samples.placements[anchor], int(pair))[1]
            along = np.broadcast_to(direction, (int(served.sum()), 1, 3))
            bound = bodies.separating_bounds(samples.placements[served], [pair], along)[:, 0]
            out[served, pair] = np.maximum(capsules[served, pair], bound)
    return out


def _assert_smallest_clearances(planner, checker, motion, verdict):
    """The verdict's smallest ground and base clearances are those of the motion's check
    samples; returns (its timeline, those samples)."""
    timeline = Timeline(motion)
    samples = _arm_samples(checker, timeline, _landing(FAR_FLY, LAUNCH, timeline))
    ground, base = planner.monitor.batch_clearance(
        timeline.state(samples.t)[0], exact_below=mc.EXACT_CLEARANCE_BELOW
    )
    assert verdict.min_ground == pytest.approx(ground.min(), rel=1e-12)
    assert verdict.min_base == pytest.approx(base.min(), rel=1e-12)
    return timeline, samples


def test_a_passing_verdict_reports_the_smallest_clearances_at_the_first_samples(planner, near_self):
    """An approach that folds the wrist from far to 15 mm from the forearm (wrist_3 too
    comes near it on the way) and a return to 12 mm, kept with the self margin 1 mm short
    of that: it reports the smallest ground and base clearances and self bound at the
    first samples (the self bound within the exact distances)."""
    hit, end = near_self
    motion = rest_to_rest(planner.limits, SELF_OPEN - [0, 0, 0, 1, 1, 0], hit, end)
    checker = _checker(planner, self_distance=0.011)
    verdict = checker(FAR_FLY, hit, LAUNCH, motion)
    assert verdict.failure is None
    timeline, samples = _assert_smallest_clearances(planner, checker, motion, verdict)
    bounds = _self_bounds(checker, samples)
    assert verdict.min_self == pytest.approx(bounds.min(), rel=1e-12)
    exact = min(checker.bodies.minimum(q).distance for q in timeline.state(samples.t)[0])
    assert exact - 1e-3 < verdict.min_self <= exact


def test_the_waiting_balls_margin_is_the_execution_tolerance_to_the_last_bits(planner, swing):
    """The plate's margin to the waiting ball is the execution tolerance: the plate's reach
    times the planning accelerations (and their rounding slack) times dt^2 / 8. With a
    20 ms control period (a 5 mm tolerance), a ball off the plate's face at the start,
    which the plate then leaves, is refused half the slack short of the margin and kept
    0.5 nm beyond it (with no waiting-ball margin beyond the tolerance)."""
    motion, timeline = swing
    dt = 0.02
    checker = _checker(planner, control_period=dt, waiting_ball=0.0)
    acceleration = np.asarray(planner.limits.acceleration) * (1.0 + mc.ACCELERATION_SLACK)
    margin = float(checker.reach[checker.plate] @ acceleration) * dt**2 / 8
    plate = Samples.of(timeline, np.array([0.0, 0.02]), checker.bodies).placements
    plate = plate[:, checker.plate]
    normal = plate[0, :3, 0]  # the face the plate leaves: the ball stays behind it
    normal = -normal if normal @ (plate[1, :3, 3] - plate[0, :3, 3]) > 0.0 else normal
    early = np.arange(0.0, timeline.contact - checker.config.early_touch_window, 1e-4)
    placements = Samples.of(timeline, early, checker.bodies).placements
    for gap, expected in (
        (margin * (1.0 - mc.ACCELERATION_SLACK / 2), CheckFailure.PLATE_EARLY),
        (margin + 5e-10, None),
    ):
        ball = plate[0, :3, 3] + (WORLD.plate_half_extents[0] + WORLD.ball_radius + gap) * normal
        gaps = checker._ball_gaps(np.broadcast_to(ball, (len(early), 3)), placements)
        assert gaps[0, checker.plate] == pytest.approx(gap, abs=1e-15)
        assert np.all(gaps[1:, checker.plate] > gap)  # nearest at the start
        verdict = checker(Scenario(tuple(ball), (2.0, -2.0, 0.0)), Q_HIT, _away(ball), motion)
        assert verdict.failure == expected


@pytest.mark.parametrize("end", ["start", "end"])
def test_a_motion_starting_or_ending_just_below_the_ground_margin_is_refused_there(
    planner, low, end
):
    """A motion that starts (ends) at rest with the plate 20 mm above the ground, the
    ground margin 0.1 um above that: refused before (after) contact, with the lowest
    clearance and object; 0.1 um below it, it passes."""
    poses = (low, Q_HIT, Q) if end == "start" else (Q, Q_HIT, low)
    motion = rest_to_rest(planner.limits, *poses)
    clearance = planner.monitor.clearance(low)
    failure = CheckFailure.APPROACH_GROUND if end == "start" else CheckFailure.AFTER_CONTACT_GROUND
    verdict = _checker(planner, ground=clearance.ground + 1e-7)(FAR_FLY, Q_HIT, LAUNCH, motion)
    assert verdict.failure == failure
    assert verdict.min_ground == pytest.approx(clearance.ground, abs=1e-9)
    assert verdict.lowest == clearance.lowest == "swatter_plate"
    verdict = _checker(planner, ground=clearance.ground - 1e-7)(FAR_FLY, Q_HIT, LAUNCH, motion)
    assert verdict.failure is None


def test_a_return_near_the_base_or_itself_reports_the_smallest_clearances(
    planner, near_base, near_self
):
    """Refused near the base, a return reports its smallest base clearance (its end, 20 mm
    from the base); refused near itself, its smallest ground and base clearances at the
    first samples."""
    motion = rest_to_rest(planner.limits, Q, Q_HIT, near_base)
    checker = _checker(planner, base=0.02 + BEYOND, self_distance=0.008)
    verdict = checker(FAR_FLY, Q_HIT, LAUNCH, motion)
    assert verdict.failure == CheckFailure.BASE
    assert verdict.min_base == pytest.approx(0.02, abs=1e-9)
    start, end = near_self
    motion = rest_to_rest(planner.limits, start, start + 0.05, end)
    checker = _checker(planner, self_distance=0.012 + BEYOND)
    verdict = checker(FAR_FLY, start, LAUNCH, motion)
    assert verdict.failure == CheckFailure.SELF
    _assert_smallest_clearances(planner, checker, motion, verdict)


# --- the ball at the instants that bound the spans ----------------------------------------


def _link_point(checker, name: str, q: np.ndarray) -> np.ndarray:
    """(N, 3) the centroid of a collision object's hull at configurations q (N, 6)."""
    bodies = checker.bodies
    k = bodies.names.index(name)
    placed = bodies.placements(ur_kinematics.link_placements(np.atleast_2d(q)))[:, k]
    return placed[:, :3, 3] + placed[:, :3, :3] @ bodies.vertices[k].mean(axis=0)


def _arrival(checker, timeline: Timeline, name: str) -> tuple[np.ndarray, np.ndarray]:
    """A collision object's centroid at contact and the unit direction it arrives from
    over the last 50 ms of the approach."""
    before, at = _link_point(
        checker, name, timeline.state(timeline.contact - np.array([0.05, 0.0]))[0]
    )
    return at, (at - before) / np.linalg.norm(at - before)


def test_a_ball_within_the_flight_margin_of_the_arm_at_contact_fails_the_flight(planner, swing):
    """A ball ahead of wrist_1 as it arrives at the hit (at rest), its gap there 4
    execution tolerances (outside the waiting ball's margin, inside the flying ball's
    eight), launched away: the flight crosses the arm at its first instant; 2 mm beyond
    the flight margin, the motion passes."""
    checker = planner.checker
    motion, timeline = swing
    tolerance = _tolerance(checker, timeline)
    centre, direction = _arrival(checker, timeline, "wrist_1_link_0")
    approach = Samples.of(timeline, np.append(np.arange(0.0, timeline.contact, 1e-4),
                                              timeline.contact), checker.bodies)  # fmt: skip
    arm_gap, hit_gap = (
        _ArmBallGap(checker, approach.placements),
        _ArmBallGap(checker, approach.placements[-1:]),
    )
    for gap, expected in (
        (4.0 * tolerance, CheckFailure.FLIGHT_CROSSES_ARM),
        (mc.POST_CONTACT_TOLERANCE_FACTOR * tolerance + 2e-3, None),
    ):
        ball = centre + _ball_at(lambda s: hit_gap((centre + s * direction)[None]), gap, 0.1) * (
            direction
        )
        assert arm_gap(np.broadcast_to(ball, (len(approach.t), 3))) == pytest.approx(
            gap, abs=1e-6
        )  # nearest at contact
        scenario = Scenario(tuple(ball), (2.0, -2.0, 0.0))
        verdict = checker(scenario, Q_HIT, 3.0 * direction, motion)
        assert verdict.failure == expected


@pytest.fixture(scope="module")
def hit_in_motion(planner) -> tuple[Motion, Timeline]:
    """Out to Q_HIT arriving at QD_HIT, braked, and back."""
    motion = _hit_in_motion(planner.limits, QD_HIT)
    return motion, Timeline(motion)


def test_a_ball_the_moving_arm_reaches_at_contact_touches_it_early(planner, hit_in_motion):
    """A ball ahead of the upper arm arriving at a hit in motion, half an execution
    tolerance from it at contact (more than three away at the start of the early touch
    window): the arm touches it before contact; two tolerances from it, the ball's flight
    crosses the arm; 2 mm beyond the flight margin, the motion passes."""
    checker = _checker(planner, waiting_ball=0.0)  # the touch itself, not the margin
    motion, timeline = hit_in_motion
    tolerance = _tolerance(checker, timeline)
    centre, direction = _arrival(checker, timeline, "upper_arm_link_0")
    times = timeline.contact - np.array([checker.config.early_touch_window, 0.0])
    before, at = (
        _ArmBallGap(checker, Samples.of(timeline, np.array([t]), checker.bodies).placements)
        for t in times
    )
    for gap, expected in (
        (0.5 * tolerance, CheckFailure.ARM_EARLY),
        (2.0 * tolerance, CheckFailure.FLIGHT_CROSSES_ARM),
        (mc.POST_CONTACT_TOLERANCE_FACTOR * tolerance + 2e-3, None),
    ):
        ball = centre + _ball_at(lambda s: at((centre + s * direction)[None]), gap, 0.2) * (
            direction
        )
        assert before(ball[None]) > 3.0 * tolerance
        scenario = Scenario(tuple(ball), (2.0, -2.0, 0.0))
        verdict = checker(scenario, Q_HIT, 4.0 * direction, motion)
        assert verdict.failure == expected


def _ahead_of_the_plate(checker, timeline: Timeline, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The plate's centre at time t and the normal of the face it moves toward then."""
    plate = Samples.of(timeline, np.array([t - 0.02, t]), checker.bodies).placements
    before, at = plate[:, checker.plate]
    normal = at[:3, 0]
    return at[:3, 3], normal if normal @ (at[:3, 3] - before[:3, 3]) > 0.0 else -normal


def test_a_ball_the_moving_plate_reaches_within_the_early_window_is_no_early_touch(
    planner, hit_in_motion
):
    """A ball ahead of the plate's face as it arrives at a hit in motion, its gap an
    execution tolerance less 1 um at the start of the early touch window (the nearest until
    then): refused, the plate touches it early. 20 um farther, the plate reaches it only
    within the window: no early touch. It is into the ball at contact, and so still just
    after it, although the ball is launched along the face faster than the plate: the
    separation proof refuses that."""
    checker = planner.checker
    motion, timeline = hit_in_motion
    tolerance = _tolerance(checker, timeline)
    start = timeline.contact - checker.config.early_touch_window
    centre, normal = _ahead_of_the_plate(checker, timeline, start)
    times = np.append(np.arange(0.0, start, 1e-4), [start, timeline.contact])
    tips = ur_kinematics.forward_kinematics(timeline.state(times)[0]) @ T_TOOL0_TIP
    speed = float((tips[-1, :3, 3] - tips[-2, :3, 3]) @ normal) / (timeline.contact - start)
    launch = (2.0 * speed + 1.0) * normal

    def gaps(ball):
        return plate_ball_distance(ball, tips[:, :3, :3], tips[:, :3, 3])

    for gap, expected in (
        (tolerance - 1e-6, CheckFailure.PLATE_EARLY),
        (tolerance + 2e-5, CheckFailure.CATCHES_UP),
    ):
        ball = centre + _ball_at(lambda s: float(gaps(centre + s * normal)[-2]), gap, 0.1) * normal
        assert np.argmin(gaps(ball)[:-1]) == len(times) - 2  # nearest at the window's start
        assert gaps(ball)[-1] < 0.0  # into the ball at contact
        verdict = checker(Scenario(tuple(ball), (2.0, -2.0, 0.0)), Q_HIT, launch, motion)
        assert verdict.failure == expected


def test_the_plates_flight_margin_after_the_window_is_exact_to_the_last_bits(planner):
    """From the end of the separation window the plate's margin to the flying ball is
    POST_CONTACT_TOLERANCE_FACTOR execution tolerances. With a 10 ms control period (a 1 mm
    tolerance) and the arm at rest at the hit, a ball leaving the plate's face along its
    normal is refused 0.5 nm short of that margin at the window's end and kept 0.5 nm
    beyond it."""
    dt = 0.01
    checker = _checker(planner, control_period=dt)
    motion = rest_to_rest(planner.limits, Q, Q_HIT, Q_HIT)
    timeline = Timeline(motion)
    acceleration = np.asarray(planner.limits.acceleration) * (1.0 + mc.ACCELERATION_SLACK)
    tolerance = float(checker.reach[checker.plate] @ acceleration) * dt**2 / 8
    margin = mc.POST_CONTACT_TOLERANCE_FACTOR * tolerance
    centre, normal = _ahead_of_the_plate(checker, timeline, timeline.contact)
    window, gravity = mc.SEPARATION_WINDOW, ballistics.gravity_vector(FAR_FLY.gravity)
    launch = (margin - 2.0 * tolerance) / window * normal - gravity * window  # along the normal
    for gap, expected in ((margin - 5e-10, CheckFailure.CATCHES_UP), (margin + 5e-10, None)):
        at_end = centre + (WORLD.plate_half_extents[0] + WORLD.ball_radius + gap) * normal
        fly = at_end - launch * window - 0.5 * gravity * window**2
        balls = ballistics.position_at(fly, launch, FAR_FLY.gravity, np.array([0.0, window]))
        placements = Samples.of(timeline, timeline.contact + np.array([0.0, window]),
                                checker.bodies).placements  # fmt: skip
        assert checker._ball_gaps(balls, placements)[:, checker.plate] == pytest.approx(
            [2.0 * tolerance, gap], abs=3e-4
        )
        assert checker._ball_gaps(balls, placements)[1, checker.plate] == pytest.approx(
            gap, abs=1e-15
        )
        verdict = checker(Scenario(tuple(fly), (2.0, -2.0, 0.0)), Q_HIT, launch, motion)
        assert verdict.failure == expected


def test_a_ball_landing_within_the_flight_margin_of_the_arm_at_rest_fails_the_flight(planner, low):
    """A ball thrown in level along +x to land beside wrist_2 of the arm at rest after its
    return (to a pose with the wrist 30 mm above the ground), 4 execution tolerances from
    it as it lands (the nearest of its flight): the flight crosses the arm; 2 mm beyond
    the flight margin, the motion passes."""
    checker = planner.checker
    motion = rest_to_rest(planner.limits, Q, Q_HIT, low)
    timeline = Timeline(motion)
    tolerance = _tolerance(checker, timeline)
    below = _link_point(checker, "wrist_2_link_0", low)[0] * [1.0, 1.0, 0.0]
    below[2] = WORLD.ball_radius  # a landing ball's centre, under the wrist
    launch = np.array([3.0, 0.0, 0.0])  # [m/s]
    flight = timeline.end - timeline.contact + 0.5  # [s]: landing with the arm at rest
    gravity = ballistics.gravity_vector(FAR_FLY.gravity)
    at_rest = Samples.of(timeline, np.array([timeline.end]), checker.bodies).placements
    landing_gap = _ArmBallGap(checker, at_rest)
    flights = timeline.contact + np.arange(0.0, flight, 1e-3)
    arm_gap = _ArmBallGap(checker, Samples.of(timeline, flights, checker.bodies).placements)
    for gap, expected in (
        (4.0 * tolerance, CheckFailure.FLIGHT_CROSSES_ARM),
        (mc.POST_CONTACT_TOLERANCE_FACTOR * tolerance + 2e-3, None),
    ):
        aside = _ball_at(lambda s: landing_gap((below - s * X)[None]), gap, 0.3)
        fly = below - aside * X - launch * flight - 0.5 * gravity * flight**2
        scenario = Scenario(tuple(fly), (2.0, -2.0, 0.0))
        assert _landing(scenario, launch, timeline) == pytest.approx(timeline.contact + flight)
        balls = ballistics.position_at(fly, launch, FAR_FLY.gravity, flights - timeline.contact)
        assert arm_gap(balls) > gap  # nearest as it lands
        verdict = checker(scenario, Q_HIT, launch, motion)
        assert verdict.failure == expected


def test_the_self_bounds_are_lower_bounds_at_every_instant(planner, near_self):
    """Between the first samples, where the proof splits an interval, the self
    clearance's bounds never exceed the exact distances, for every pair: among them
    forearm-wrist_3, whose capsules come within the margin only at the start of this
    motion (its later instants have no witness direction)."""
    hit, end = near_self
    motion = rest_to_rest(planner.limits, SELF_OPEN - [0, 0, 0, 1, 1, 0], hit, end)
    checker = _checker(planner, self_distance=0.011)
    timeline = Timeline(motion)
    samples = _arm_samples(checker, timeline, _landing(FAR_FLY, LAUNCH, timeline))
    clearance, _ = reference.self_distance(checker, samples)
    bodies = checker.bodies
    between = Samples.of(timeline, np.linspace(0.0, timeline.end, 301)[1:-1:2], bodies)
    bounds = clearance.gaps(between)
    exact = np.array(
        [[bodies.pair_distance(p, pair) for pair in range(len(bodies.pairs))]
         for p in between.placements]
    )  # fmt: skip
    assert np.all(bounds <= exact + 1e-9)
    capsules = bodies.capsule_distances(samples.placements)
    pair = [tuple(bodies.names[k] for k in p) for p in bodies.pairs].index(
        ("forearm_link_0", "wrist_3_link_0")
    )
    near = capsules[:, pair] < checker.config.margins.self_distance
    assert near[0] and not near.all()


def test_self_bounds_below_the_margin_are_sharpened_by_exact_distances(planner, near_self):
    """The approach from far and the return to wrist_2 12 mm from the forearm, with the
    self margin 10 um short of that: some of its first self bounds fall below the margin,
    the exact distances there do not, and the motion passes."""
    hit, end = near_self
    motion = rest_to_rest(planner.limits, SELF_OPEN - [0, 0, 0, 1, 1, 0], hit, end)
    margin = 0.012 - 1e-5
    verdict = _checker(planner, self_distance=margin)(FAR_FLY, hit, LAUNCH, motion)
    assert verdict.failure is None
    assert verdict.min_self < margin
