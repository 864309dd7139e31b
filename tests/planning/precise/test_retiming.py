"""Torque-limited time scaling (flyswatter.planning.precise.retiming, trajectory.PathTiming):
bounds that sampling cannot beat, the hit state kept exactly, the torques within the
limits as the episode measures them, and the plans it gives."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from flyswatter.config import UR10, PreciseConfig
from flyswatter.errors import UnreachableError
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.final_approach import within_speed_limits
from flyswatter.planning.precise.motion_check import MotionCheck
from flyswatter.planning.precise.retiming import TAIL, TorqueRetiming, rejoins
from flyswatter.safety.interval_proof import Motion, Timeline
from flyswatter.simulation.registry import make_planner
from flyswatter.simulation.system import simulate
from flyswatter.trajectories.path_timing import PathTiming, TrajectoryTail
from flyswatter.trajectories.trajectory import ChainedTrajectory
from helpers.motions import assert_proof_brackets_the_plate_distance, rest_to_rest

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])
FLY, BASKET = (0.76, 0.2, 0.76), (2.0, -2.0, 0.0)


def random_timing(seed: int) -> PathTiming:
    """A random spline path and a random path-speed profile on a random grid."""
    rng = np.random.default_rng(seed)
    knots = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.0, 12)), [1.0]])
    path = CubicSpline(knots, rng.uniform(-2.0, 2.0, (len(knots), 6)), bc_type="natural")
    grid = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.0, 30)), [1.0]])
    speeds = rng.uniform(0.2, 3.0, len(grid))
    speeds[0] = 0.0
    return PathTiming(path, grid, speeds, hold=float(rng.uniform(0.0, 0.002)))


@pytest.mark.parametrize("seed", range(6))
def test_path_timing_bounds_hold_over_dense_samples(seed):
    """|qd|, |qdd| and q never leave the bounds and extrema, sampled every 10 us (to
    rounding); the extrema and the acceleration bound are reached (exact), and the speed
    bound is not vacuous."""
    timing = random_timing(seed)
    t = np.linspace(0.0, timing.duration, 200_001)
    q, qd, qdd = timing.sample(t)
    speed, acceleration = timing.speed_bound(), timing.acceleration_bound()
    assert np.all(np.abs(qd).max(axis=0) <= speed * (1 + 1e-12))
    assert np.all(np.abs(qdd).max(axis=0) <= acceleration * (1 + 1e-12))
    assert np.all(np.abs(qd).max(axis=0) >= 0.7 * speed)
    assert np.all(np.abs(qdd).max(axis=0) >= 0.99 * acceleration)  # exact: reached, to sampling
    extrema = np.array(timing.position_extrema())
    assert np.all(q.min(axis=0) >= extrema[:, 0] - 1e-12)
    assert np.all(q.max(axis=0) <= extrema[:, 1] + 1e-12)
    np.testing.assert_allclose(q.min(axis=0), extrema[:, 0], atol=1e-6)
    np.testing.assert_allclose(q.max(axis=0), extrema[:, 1], atol=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_path_timing_is_a_consistent_trajectory(seed):
    """qd and qdd are q's time derivatives (central differences), q and qd are continuous,
    it rests during the hold, and at_time agrees with sample."""
    timing = random_timing(seed)
    h = 1e-6
    t = np.linspace(timing.hold + 1e-4, timing.duration - 1e-4, 997)
    q, qd, qdd = timing.sample(t)
    q_plus, qd_plus, _ = timing.sample(t + h)
    q_minus, qd_minus, _ = timing.sample(t - h)
    np.testing.assert_allclose((q_plus - q_minus) / (2 * h), qd, rtol=1e-6, atol=1e-5)
    # qdd jumps at grid points: compare where no grid point is within h
    steps = np.abs(timing._starts[None, :] - t[:, None]).min(axis=1) > 2 * h
    np.testing.assert_allclose(
        ((qd_plus - qd_minus) / (2 * h))[steps], qdd[steps], rtol=1e-5, atol=1e-3
    )
    rest = timing.sample(np.array([0.0, timing.hold * 0.5]))
    np.testing.assert_allclose(rest[0], np.repeat(timing.path(0.0)[None], 2, axis=0))
    assert not np.any(rest[1]) and not np.any(rest[2])
    for k in (0, 300, 996):
        for a, b in zip(timing.at_time(t[k]), (q[k], qd[k], qdd[k]), strict=True):
            np.testing.assert_allclose(a, b)
    end = timing.at_time(timing.duration + 1.0)
    np.testing.assert_allclose(end[0], timing.path(1.0), atol=1e-12)
    np.testing.assert_allclose(end[1], timing.path(1.0, 1) * timing.speeds[-1], atol=1e-12)


def test_path_timing_refuses_a_scaling_that_never_moves():
    path = CubicSpline([0.0, 0.5, 1.0], np.zeros((3, 6)))
    with pytest.raises(ValueError, match="moving path speeds"):
        PathTiming(path, np.array([0.0, 0.5, 1.0]), np.array([0.0, 0.0, 1.0]))


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    return make_planner("precise")


@pytest.fixture(scope="module")
def planned(planner):
    """One report case, torque-timed (its Ruckig plan too, for comparison)."""
    scenario = Scenario(FLY, BASKET)
    ruckig = PrecisePlanner(config=dataclasses.replace(PreciseConfig(), torque_timing=False))
    return scenario, planner.plan(scenario), ruckig.plan(scenario)


def test_torque_timing_reaches_the_same_hit_state_sooner(planner, planned):
    """The same hit (pose, velocity, braking acceleration from Ruckig's tail), the contact in
    the middle of a control period, sooner than Ruckig's; within the speeds and, as the
    episode measures them (friction included), the torques."""
    _, plan, ruckig = planned
    assert plan.diagnostics.timing == "torque-limited"
    assert ruckig.diagnostics.timing == "Ruckig"
    assert plan.contact_time < ruckig.contact_time - 0.02
    assert plan.diagnostics.ruckig_contact_time == pytest.approx(ruckig.contact_time)
    approach = plan.motion.segments[0].trajectory
    assert isinstance(approach, ChainedTrajectory)
    timed, tail = approach.pieces[-2:]
    assert isinstance(timed, PathTiming) and isinstance(tail, TrajectoryTail)
    assert tail.duration == pytest.approx(TAIL)
    q, qd, qdd = approach.at_time(approach.duration)
    np.testing.assert_allclose(q, plan.hit.q, atol=1e-9)
    np.testing.assert_allclose(qd, plan.hit.qd, atol=1e-9)
    # the tail is Ruckig's own end: its acceleration at the hit is the brake's start
    brake = plan.motion.segments[1].trajectory
    np.testing.assert_allclose(qdd, brake.at_time(0.0)[2], atol=1e-6)
    # the re-timed part meets the tail in the same state
    for a, b in zip(timed.at_time(timed.duration)[:2], tail.at_time(0.0)[:2], strict=True):
        np.testing.assert_allclose(a, b, atol=1e-9)
    dt = planner.config.control_period
    assert (plan.contact_time / dt - 0.5) == pytest.approx(round(plan.contact_time / dt - 0.5))
    t = np.linspace(0.0, plan.contact_time, 20_001)
    _, _, qd_s, _ = plan.motion.sample(t)
    assert np.all(np.abs(qd_s) <= np.asarray(planner.limits.velocity) * (1 + 1e-12))
    # the torques of the commands every period, as the episode measures them
    times = np.arange(int(np.ceil(plan.motion.duration / dt)) + 2) * dt
    q_c = plan.motion.sample(times)[1]
    commands = np.diff(q_c, axis=0) / dt
    k = int(plan.contact_time // dt)
    commands[k] = plan.hit.qd
    ratio = planner.robot.peak_torque_ratio(q_c[:-1], commands, times[:-1])
    assert ratio <= 0.995
    assert ratio == pytest.approx(plan.diagnostics.peak_torque_ratio, abs=1e-6)


def test_torque_timed_episode_lands_and_keeps_its_promise(planned):
    """Kinematic episode of the torque-timed plan: in the basket, the promise kept, and its
    measured torques within the limits."""
    scenario, plan, _ = planned
    result = simulate(scenario, "precise")
    assert result.in_basket
    assert result.peak_torque_ratio <= 1.0
    assert result.contact_time == pytest.approx(plan.contact_time, abs=1e-3)
    assert not result.departures


def test_interval_proof_agrees_with_dense_sampling_on_a_retimed_motion(planner):
    """The proof with a re-timed approach's own acceleration bound cannot miss: it fails
    whenever 0.1 ms sampling finds the plate nearer than the margin, and passes with 1 mm
    to spare."""
    checker = planner.checker
    rest = rest_to_rest(planner.limits, Q, Q + np.array([0.9, -0.5, 0.7, 0.6, -0.8, 0.4]), Q)
    approach = planner.retiming(rest.approach)
    assert approach is not None
    motion = Motion(approach, rest.brake, rest.back)
    timeline = Timeline(motion)
    assert np.all(timeline.peak_acceleration(checker.acceleration) > 15.0 * 1.1)
    fine = np.arange(0.0, timeline.end, 1e-4)
    k = int(np.argmin(np.abs(fine - 0.5 * approach.duration)))
    assert_proof_brackets_the_plate_distance(checker, timeline, k)


def test_retiming_gives_none_when_the_torques_cannot_carry_the_path(planner):
    """With motors too weak to hold the arm up, TOPP-RA finds no timing: None, and no log
    output reaches the user."""
    weak = TorqueRetiming(planner.robot, planner.config, planner.limits)
    weak.torque = 0.01 * np.asarray(UR10.torque)
    rest = rest_to_rest(planner.limits, Q, Q + 0.5, Q)
    assert weak(rest.approach) is None


def test_retiming_output_is_silent(planner, capfd):
    weak = TorqueRetiming(planner.robot, planner.config, planner.limits)
    weak.torque = 0.01 * np.asarray(UR10.torque)
    weak(rest_to_rest(planner.limits, Q, Q + 0.5, Q).approach)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_speed_check_refuses_a_retimed_approach_beyond_the_limits(planner):
    """The checks read a re-timed approach's exact speed bound: one scaled 10% beyond the
    planning limits fails with its own reason."""
    from flyswatter.planning.precise.verdicts import CheckFailure

    rest = rest_to_rest(planner.limits, Q, Q + np.array([0.9, -0.5, 0.7, 0.6, -0.8, 0.4]), Q)
    approach = planner.retiming(rest.approach)
    timed = approach.pieces[0]
    fast = PathTiming(timed.path, timed.grid, timed.speeds * 1.1 / (timed.speed_bound()
                      / np.asarray(planner.limits.velocity)).max())  # fmt: skip
    motion = Motion(ChainedTrajectory((fast,)), rest.brake, rest.back)
    assert not within_speed_limits(motion, planner.checker.speed)
    assert within_speed_limits(Motion(approach, rest.brake, rest.back), planner.checker.speed)
    assert CheckFailure.JOINT_SPEEDS.value == "beyond the joint speed limits"


def test_a_successful_retiming_is_silent_and_deterministic(planner, capfd):
    rest = rest_to_rest(planner.limits, Q, Q + np.array([0.9, -0.5, 0.7, 0.6, -0.8, 0.4]), Q)
    first, second = planner.retiming(rest.approach), planner.retiming(rest.approach)
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    t = np.linspace(0.0, first.duration, 501)
    for a, b in zip(first.sample(t), second.sample(t), strict=True):
        np.testing.assert_array_equal(a, b)


def test_constraints_built_once_serve_every_path_alike(planner):
    """A retiming that has timed another path first gives the same timing as a new one
    (its time scaling holds limits only, and is built once)."""
    from flyswatter.planning.precise.retiming import TorqueRetiming

    rest = rest_to_rest(planner.limits, Q, Q + np.array([0.9, -0.5, 0.7, 0.6, -0.8, 0.4]), Q)
    other = rest_to_rest(planner.limits, Q, Q + np.array([-0.4, 0.3, -0.6, 0.2, 0.5, -0.7]), Q)
    used = TorqueRetiming(planner.robot, planner.config, planner.limits)
    assert used(other.approach) is not None
    first = used(rest.approach)
    fresh = TorqueRetiming(planner.robot, planner.config, planner.limits)(rest.approach)
    assert used._scaling() is used._scaling()
    t = np.linspace(0.0, first.duration, 501)
    for a, b in zip(first.sample(t), fresh.sample(t), strict=True):
        np.testing.assert_array_equal(a, b)


def test_retiming_refuses_a_timing_that_misses_the_end_velocity(planner, monkeypatch):
    """The end-velocity guard reads the timing's own end state."""
    import flyswatter.planning.precise.retiming as retiming

    class Off(PathTiming):
        def at_time(self, t):
            q, qd, qdd = super().at_time(t)
            return q, qd + 1e-6, qdd

    rest = rest_to_rest(planner.limits, Q, Q + np.array([0.9, -0.5, 0.7, 0.6, -0.8, 0.4]), Q)
    assert planner.retiming(rest.approach) is not None
    monkeypatch.setattr(retiming, "PathTiming", Off)
    assert planner.retiming(rest.approach) is None


def test_a_retimed_motion_that_fails_a_check_leaves_ruckigs(monkeypatch):
    """torque_timed keeps Ruckig's motion and verdict when the re-timed one fails."""
    from flyswatter.planning.precise.verdicts import CheckFailure, CheckResult

    planner = PrecisePlanner()
    original = MotionCheck.__call__

    def check(self, scenario, q_hit, launch_velocity, motion, repeats_from=None):
        pieces = getattr(motion.approach, "pieces", ())
        if any(isinstance(piece, PathTiming) for piece in pieces):
            return CheckResult(CheckFailure.TORQUE, peak_torque_ratio=1.5)
        return original(self, scenario, q_hit, launch_velocity, motion, repeats_from)

    monkeypatch.setattr(MotionCheck, "__call__", check)
    plan = planner.plan(Scenario(FLY, BASKET))
    assert plan.diagnostics.timing == "Ruckig"
    assert plan.contact_time == pytest.approx(plan.diagnostics.ruckig_contact_time)
    assert plan.diagnostics.peak_torque_ratio < 1.0


def test_timeline_acceleration_bounds_each_interval_by_the_pieces_it_overlaps(planner):
    rest = rest_to_rest(planner.limits, Q, Q + np.array([0.9, -0.5, 0.7, 0.6, -0.8, 0.4]), Q)
    approach = planner.retiming(rest.approach)
    timeline = Timeline(Motion(approach, rest.brake, rest.back))
    limits = planner.checker.acceleration
    own = approach.pieces[0].acceleration_bound()
    contact, end = timeline.contact, timeline.end
    bounds = timeline.acceleration(
        np.array([0.0, contact - 1e-3, contact + 1e-3, end - 1e-3, end + 0.1]),
        np.array([1e-3, contact + 1e-3, contact + 2e-3, end + 1e-3, end + 0.2]),
        limits,
    )
    np.testing.assert_allclose(bounds[0], np.maximum(own, limits))  # the re-timed part
    np.testing.assert_allclose(bounds[1], np.maximum(own, limits))  # across the contact
    np.testing.assert_allclose(bounds[2], limits)  # the brake alone
    np.testing.assert_allclose(bounds[3], limits)  # the return's end
    assert not np.any(bounds[4])  # at rest after the end


def test_planning_never_imports_toppra():
    """The time scaling is compiled: neither toppra nor the matplotlib pyplot it imports is
    loaded by a precise plan that re-times its approach."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from flyswatter.model.scenario import Scenario\n"
        "from flyswatter.planning.precise import PrecisePlanner\n"
        "planner = PrecisePlanner()\n"
        "planner.warm_up()\n"
        f"plan = planner.plan(Scenario({FLY}, {BASKET}))\n"
        "print(plan.diagnostics.timing, 'toppra' in sys.modules,\n"
        "      'matplotlib.pyplot' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["torque-limited", "False", "False"]


def test_a_torque_headroom_slows_the_hit_and_keeps_its_share_free(planner, planned):
    """With the default 15% of the torques left for feedback, a fly is re-timed within the
    rest: its peak torque ratio at most 0.85 of the check's margin (without the headroom it
    uses more than that), its contact later, and its episode still in the basket."""
    scenario, kept, _ = planned
    assert planner.config.torque_headroom == 0.15
    free = PrecisePlanner(config=dataclasses.replace(PreciseConfig(), torque_headroom=0.0))
    plan = free.plan(scenario)
    assert plan.diagnostics.peak_torque_ratio > 0.85
    assert kept.diagnostics.timing == "torque-limited"
    assert kept.diagnostics.peak_torque_ratio <= 0.85 * 0.995
    assert kept.contact_time > plan.contact_time
    result = simulate(scenario, planner=planner, plan=kept, record=False)
    assert result.in_basket and not result.departures
    assert result.peak_torque_ratio <= 0.85


@pytest.fixture(scope="module")
def ruckig_and_timed(planner) -> list[tuple]:
    """The passing Ruckig motions of a dozen random flies and their re-timed motions:
    (scenario, candidate, Ruckig's motion, its verdict, the re-timed motion)."""
    seen = []
    torque_timed = planner.torque_timed

    def record(scenario, candidate, motion, verdict):
        seen.append((scenario, candidate, motion, verdict))
        return torque_timed(scenario, candidate, motion, verdict)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(planner, "torque_timed", record)
        for spec in random_scenarios(12):
            with contextlib.suppress(UnreachableError):
                planner.plan(spec.scenario())
    found = []
    for scenario, candidate, motion, verdict in seen:
        timed = planner.retiming(motion.approach)
        if timed is not None:
            found.append(
                (scenario, candidate, motion, verdict, Motion(timed, motion.brake, motion.back))
            )
    assert len(found) >= 8
    return found


def test_a_retimed_motion_rejoins_the_configurations_of_ruckigs(ruckig_and_timed):
    """From ``rejoins`` on, the re-timed motion is Ruckig's, shifted in time: its tail, the
    same brake and return, the same rest (which is why its self clearance, proven on
    Ruckig's motion, needs no second proof there)."""
    for _, _, motion, _, timed in ruckig_and_timed:
        ruckig, retimed = Timeline(motion), Timeline(timed)
        shift = ruckig.contact - retimed.contact
        start = rejoins(timed.approach)
        assert retimed.contact - TAIL < start == pytest.approx(retimed.contact - TAIL)
        t = np.linspace(start, retimed.end + 0.5, 4001)
        q_timed, _ = retimed.state(t)
        q_ruckig, _ = ruckig.state(t + shift)
        np.testing.assert_allclose(q_timed, q_ruckig, rtol=0.0, atol=1e-12)


def test_the_retimed_check_proves_the_self_clearance_until_it_rejoins(planner, ruckig_and_timed):
    """The re-timed motion's check with ``repeats_from`` gives the whole check's verdict:
    the same pass or failure, torques and ground and base clearances (the self clearance's
    minimum at its own samples only)."""
    for scenario, candidate, _, _, timed in ruckig_and_timed:
        launch = candidate.ballistic.launch_velocity
        whole = planner.checker(scenario, candidate.q, launch, timed)
        shared = planner.checker(scenario, candidate.q, launch, timed, rejoins(timed.approach))
        assert shared.failure == whole.failure
        assert dataclasses.replace(shared, min_self=whole.min_self) == whole
        assert shared.min_self >= planner.config.margins.self_distance


def test_repeats_from_leaves_the_self_clearance_after_it_unproven(planner):
    """The check trusts ``repeats_from``: a return folding the arm into itself, refused by
    the whole check, passes the self clearance when the caller says the return repeats a
    motion that passed (the planner says it only of a re-timed approach's rejoined part)."""
    folded = np.array([1.08, -2.03, -0.49, 1.09, 0.39, -0.54])
    checker = MotionCheck(
        planner.robot, planner.monitor,
        dataclasses.replace(planner.config, torque_headroom=0.0),
        planner.limits, planner.lower, planner.upper, planner.bodies,
    )  # fmt: skip
    motion = rest_to_rest(planner.limits, Q, Q, folded)
    fly, launch = Scenario((0.0, -1.0, 1.0), (2.0, -2.0, 0.0)), np.array([1.0, 0.0, 1.0])
    assert checker(fly, Q, launch, motion).failure == "arm too close to itself"
    partial = checker(fly, Q, launch, motion, motion.approach.duration)
    assert partial.failure != "arm too close to itself"
