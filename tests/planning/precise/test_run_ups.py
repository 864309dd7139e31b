"""Optimised run-ups (flyswatter.planning.precise.run_ups, path_timing.AccelerationSpline):
exact bounds, a run-up that ends exactly at its hit within its constraints, a plan from one
that keeps its promise, a refusal that names the closest one, and nothing changed for the
flies that need none."""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest

from flyswatter.cli import main
from flyswatter.config import PreciseConfig, RunUpConfig
from flyswatter.errors import UnreachableError
from flyswatter.evaluation.rows import EpisodeRow
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.model.geometry import plate_ball_distance
from flyswatter.model.scenario import ImpactModel, Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise import run_up_optimiser as ruo
from flyswatter.planning.precise import run_ups as ru
from flyswatter.planning.precise.candidates import SearchGrid, pans
from flyswatter.simulation.system import simulate
from flyswatter.trajectories.path_timing import AccelerationSpline
from flyswatter.trajectories.ruckig_motion import time_optimal

# A random workspace scenario (workspace_scenarios(300, 0)[1]) that the fine search
# refuses: its best approach comes 5 mm from the ground.
LOW = Scenario(
    (-0.16457216804611932, -1.2161408260764435, 0.6043729042132202),
    (-0.6852673319036323, 2.654523624336363, 0.0),
    -9.474785731227502,
    ImpactModel("mirror", 0.9132689205958335),
)
SPEC_LOW = ScenarioSpec(LOW.fly, LOW.basket, LOW.gravity, LOW.impact)
# one hit state's run-ups, with all of the torques (the run-up found for LOW needs more than a
# plan may use when it leaves the default headroom for feedback)
ONE_HIT = PreciseConfig(run_up_search=True, run_ups=RunUpConfig(hits=1), torque_headroom=0.0)


def random_spline(seed: int) -> AccelerationSpline:
    rng = np.random.default_rng(seed)
    knots = rng.uniform(-40.0, 40.0, (21, 6))
    knots[0] = 0.0
    return AccelerationSpline(rng.uniform(-2, 2, 6), 0.45, knots, hold=float(rng.uniform(0, 0.002)))


@pytest.mark.parametrize("seed", range(4))
def test_acceleration_spline_bounds_are_exact_over_dense_samples(seed):
    """|qd|, |qdd| and q never leave the bounds, sampled every 2 us and at the knots, and
    reach them."""
    spline = random_spline(seed)
    knots = spline.hold + np.arange(len(spline.knots)) * spline.h
    t = np.concatenate([np.linspace(0.0, spline.duration, 200_001), knots])
    q, qd, qdd = spline.sample(t)
    extrema = np.array(spline.position_extrema())
    for sampled, bound in ((np.abs(qd).max(axis=0), spline.speed_bound()),
                           (np.abs(qdd).max(axis=0), spline.acceleration_bound())):  # fmt: skip
        assert np.all(sampled <= bound * (1 + 1e-12))
        np.testing.assert_allclose(sampled, bound, rtol=1e-6)
    assert np.all(q.min(axis=0) >= extrema[:, 0] - 1e-12)
    assert np.all(q.max(axis=0) <= extrema[:, 1] + 1e-12)
    np.testing.assert_allclose(q.min(axis=0), extrema[:, 0], atol=1e-9)
    np.testing.assert_allclose(q.max(axis=0), extrema[:, 1], atol=1e-9)


def test_acceleration_spline_rests_then_integrates_its_accelerations():
    """At rest at q0 through the hold; then qd and q are qdd's integrals (to sampling)."""
    spline = random_spline(7)
    rest = spline.sample(np.linspace(0.0, spline.hold, 5))
    np.testing.assert_array_equal(rest[0], np.tile(spline.q0, (5, 1)))
    assert not np.any(rest[1]) and not np.any(rest[2])
    t = np.linspace(spline.hold, spline.duration, 90_001)
    q, qd, qdd = spline.sample(t)
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.cumsum((qdd[1:] + qdd[:-1]) / 2, axis=0) * dt, qd[1:], atol=1e-6)
    np.testing.assert_allclose(
        spline.q0 + np.cumsum((qd[1:] + qd[:-1]) / 2, axis=0) * dt, q[1:], atol=1e-6
    )


@pytest.fixture(scope="module")
def planner():
    return PrecisePlanner(config=ONE_HIT)


def test_a_run_up_ends_exactly_at_its_hit_within_its_constraints(planner):
    """The optimiser's run-up to LOW's first hit state: from rest to the exact hit state,
    the hit acceleration inside the box with the plate falling behind the ball, and the
    torques, speeds and the ball's gap within their limits at the constraint instants."""
    grid = SearchGrid(planner.searches[-1].flight_time_factors, pans(72), 0)
    stream = planner.candidate_stream(LOW, planner.start_configuration(LOW), grid)
    search = planner.run_ups
    hit = search.hit_states(stream)[0]
    optimiser = search.optimiser
    normal = hit.ballistic.direction
    apart = optimiser.separation(hit.q, hit.qd, normal, LOW.gravity)
    speed = float(normal @ (planner.robot.tip_jacobian(hit.q) @ hit.qd)[:3])
    guess = time_optimal(stream.q_start, np.zeros(6), hit.q, hit.qd, planner.limits)
    run = optimiser(guess, hit.q, hit.qd, apart, (LOW.fly_position, speed), 0.3)
    motion = run.motion
    assert ruo.DURATION_RANGE[0] <= motion.length <= ruo.DURATION_RANGE[1]
    q_end, qd_end, qdd_end = motion.at_time(motion.duration)
    np.testing.assert_allclose(q_end, hit.q, atol=1e-9)
    np.testing.assert_allclose(qd_end, hit.qd, atol=1e-9)
    np.testing.assert_array_equal(motion.knots[0], np.zeros(6))
    assert np.all(np.abs(qdd_end) <= ruo.END_ACCELERATION_SHARE * planner.limits.acceleration)
    row, bound = apart
    assert row @ qdd_end <= bound + 1e-9
    assert run.within_torques and run.torque_ratio <= ruo.TORQUE_SHARE + 1e-6
    assert run.lowest >= planner.config.margins.ground
    times = np.linspace(0.0, motion.duration, ruo.SEGMENTS * ruo.SAMPLES_PER_SEGMENT + 1)
    q = motion.sample(times)[0]
    speed_limit = np.maximum(ruo.SPEED_SHARE * planner.limits.velocity, np.abs(hit.qd))
    assert np.all(motion.speed_bound() <= speed_limit + 1e-6)
    kinematics = [planner.robot.kinematics(x) for x in q[:-1]]
    gaps = [plate_ball_distance(LOW.fly_position, k.rotation, k.position) for k in kinematics]
    approach = ruo.BALL_APPROACH_SHARE * speed * (times[-1] - times[:-1])
    need = np.minimum(approach, ruo.BALL_CLEARANCE)
    assert np.all(np.array(gaps, float) >= need - 1e-6)


def test_an_optimised_run_up_is_planned_checked_and_kept(planner):
    """LOW is refused without run-ups; with them it is planned, and the episode lands on
    the basket centre keeping every part of its promise."""
    with pytest.raises(UnreachableError) as refusal:
        PrecisePlanner().plan(LOW)
    assert "approach too close to the ground" in str(refusal.value)
    plan = planner.plan(LOW)
    d = plan.diagnostics
    assert (d.approach, d.timing) == ("optimised run-up", "optimised")
    assert any(isinstance(p, AccelerationSpline) for p in plan.motion.segments[0].trajectory.pieces)
    assert d.planned_min_ground >= planner.config.margins.ground
    assert d.peak_torque_ratio <= 0.995
    periods = plan.contact_time / planner.config.control_period
    assert periods % 1.0 == pytest.approx(0.5, abs=1e-6)  # the contact mid-period
    assert d.run_up_lowest >= planner.config.margins.ground and d.run_up_seconds > 0
    assert 0.0 < d.run_up_torque_ratio <= d.peak_torque_ratio + 0.02
    result = simulate(LOW, planner=planner, plan=plan, record=False)
    assert result.in_basket and result.departures == []
    # the JSON and the CSV row carry the search's numbers
    row = EpisodeRow.from_result(SPEC_LOW, "precise", "kinematic", result, 1.0)
    numbers = (d.run_up_lowest, d.run_up_torque_ratio, d.run_up_seconds)
    assert (row.run_up_lowest, row.run_up_torque_ratio, row.run_up_seconds) == numbers
    assert (result.to_dict()["run_up_lowest"], result.to_dict()["run_up_seconds"]) == (
        d.run_up_lowest, d.run_up_seconds,
    )  # fmt: skip
    assert result.contact_time == pytest.approx(plan.contact_time, abs=1e-3)
    assert result.peak_torque_ratio <= 1.0 and result.peak_speed_ratio <= 1.0


def test_a_refusal_names_the_closest_run_up(planner, monkeypatch):
    """A low report fly: the fine search's reason, then the closest run-up and the search
    (one hit state: the wording, not the optimum, is tested)."""
    with pytest.raises(UnreachableError) as refusal:
        planner.plan(Scenario((-0.92, 0.92, 0.2), (3.0, -2.0, 0.0)))
    text, numbers = str(refusal.value), refusal.value.numbers
    result = simulate(Scenario((-0.92, 0.92, 0.2), (3.0, -2.0, 0.0)), planner=planner)
    assert result.status == "unreachable" and result.run_up_seconds > 0
    assert result.run_up_lowest == numbers.get("run_up_lowest")
    assert text.startswith("no hit within the speed limits passes the checks")
    assert "1 run-ups to 1 hit states by direct transcription (IPOPT" in text
    assert numbers["run_up_seconds"] > 0
    if "run_up_lowest" in numbers:  # a run-up within the torques was found
        assert numbers["run_up_lowest"] < planner.config.margins.ground
        assert numbers["run_up_torque_ratio"] <= 1.0
        assert f"z = {numbers['run_up_lowest'] * 1e3:.1f} mm" in text
    else:
        assert "no optimised run-up ended within the torques" in text


def test_a_fly_that_needs_no_run_up_is_planned_as_before(planner):
    """The search runs only after the fine search fails: the same plan without it."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    alone = PrecisePlanner(config=dataclasses.replace(ONE_HIT, run_up_search=False))
    with_search, without = planner.plan(scenario), alone.plan(scenario)
    assert with_search.contact_time == without.contact_time
    np.testing.assert_array_equal(with_search.hit.q, without.hit.q)
    assert with_search.diagnostics == without.diagnostics
    assert with_search.diagnostics.run_up_seconds is None
    result = simulate(scenario, planner=planner, plan=with_search, record=False)
    assert (result.run_up_lowest, result.run_up_torque_ratio, result.run_up_seconds) == (None,) * 3


def test_a_refusal_with_no_approach_too_low_is_not_searched(planner):
    """A fly the fine search refuses as too fast (a report case) keeps its refusal."""
    scenario = Scenario((0.6, 0.6, 0.6), (10.0, -2.0, 0.0))
    refusals = []
    for planning in (planner, PrecisePlanner()):
        with pytest.raises(UnreachableError) as refusal:
            planning.plan(scenario)
        refusals.append(refusal.value)
    assert str(refusals[0]) == str(refusals[1]) and "too fast" in str(refusals[0])
    assert refusals[0].numbers == refusals[1].numbers and "run_up" not in refusals[0].numbers


def test_the_closest_run_up_is_described_with_what_failed():
    """RunUpResult.describe: the lowest link and point, the torque ratio, the checks that
    the run-ups clear of the margin failed, and the search."""
    spline = AccelerationSpline(np.zeros(6), 0.45, np.zeros((21, 6)))
    run = ruo.RunUp(spline, 0.0123, "wrist_2_link_0", 0.987, 40)
    failed = Counter(
        {"plate touches the ball before contact": 2, "beyond the joint speed limits": 1}
    )
    text = ru.RunUpResult((run, None), 6, 3, 95.4, failed).describe(0.01)
    assert text == (
        "the best optimised run-up takes the wrist_2_link_0 to z = 12.3 mm at 0.99 of the "
        "torque limits (the plan keeps 10 mm; of those clear of it, 2 plate touches the ball "
        "before contact, 1 beyond the joint speed limits; 6 run-ups to 3 hit states by direct "
        "transcription (IPOPT, 95.4 s))"
    )
    assert (
        ru.RunUpResult(None, 2, 1, 4.0, Counter())
        .describe(0.01)
        .startswith("no optimised run-up ended within the torques (2 run-ups to 1 hit states")
    )


def test_run_up_search_is_refused_for_seed_mode(capsys):
    code = main(["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0",
                 "--mode", "seed", "--run-up-search"])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and err == ["flyswatter: error: --run-up-search is for --mode precise"]
