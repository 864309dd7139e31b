"""The precise search's proven early stop: a waiting ball that already overlaps the arm
at the start pose, where every motion of the search starts at rest, fails every motion's
check, so the search stops at the first motion that touches it. The stopped search refuses
every fly the full one refuses, with the same kind, and accepts the same plans."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
import pytest

from flyswatter.config import PreciseConfig, SearchConfig
from flyswatter.errors import InvalidScenarioError, Refusal, UnreachableError
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.motion_check import MotionCheck
from flyswatter.planning.precise.refusals import ARM_IN_BALL_AT_START
from flyswatter.planning.precise.verdicts import CheckFailure
from flyswatter.trajectories.ruckig_motion import TrajectoryError

# a fly of sweep_scenarios(200, 0) inside the upper arm at the start pose, and its basket
FLY = (-0.16554286311857772, 0.0750591907127502, 0.6952340520900075)
BASKET = (2.0, -2.0, 0.0)


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    return PrecisePlanner()


def _outcome(planner: PrecisePlanner, scenario: Scenario):
    """The plan's (contact time, candidates checked, hit joints), or the refusal."""
    try:
        plan = planner.plan(scenario)
    except UnreachableError as refusal:
        return refusal
    return plan.contact_time, plan.diagnostics.candidates_checked, tuple(plan.hit.q)


def test_every_motion_from_the_start_fails_its_check_when_the_ball_overlaps_the_arm(planner):
    """The fine grid's candidates (direct approaches, and through the pre-hit pose where
    there is one): every motion's check fails, each at the waiting ball before contact or at
    an earlier check, and each says the ball overlaps the arm at its start."""
    scenario = Scenario(FLY, BASKET)
    q_start = planner.start_configuration(scenario)
    stream = planner.candidate_stream(scenario, q_start, planner.searches[-1])
    stream.exhaust()
    motions = planner.motions
    earlier = {
        CheckFailure.GROUND_AT_CONTACT,
        CheckFailure.SELF_AT_CONTACT,
        CheckFailure.PLATE_EARLY,
        CheckFailure.ARM_EARLY,
    }
    checked = 0
    for k in np.argsort(stream.bounds)[:160]:
        candidate = stream[int(k)]
        try:
            approach, qdd_hit = motions.approach(q_start, candidate, scenario.gravity)
        except TrajectoryError:
            continue
        detour = motions.pre_hit_approach(q_start, candidate, qdd_hit)
        for way in (approach,) if detour is None else (approach, detour):
            try:
                motion = motions.motion(q_start, candidate, way, qdd_hit)
            except TrajectoryError:
                continue
            verdict = planner.check(scenario, candidate, motion)
            assert verdict.failure in earlier, verdict
            assert planner.checker.arm_in_waiting_ball_at_start(scenario, motion)
            checked += 1
    assert checked >= 150


def test_the_stopped_search_refuses_as_the_full_one(planner, monkeypatch):
    """The stop says why and counts what it tried; the full search (the stop switched off)
    tries its whole budget and refuses with the same kind."""
    scenario = Scenario(FLY, BASKET)
    with pytest.raises(UnreachableError) as stopped:
        planner.plan(scenario)
    assert stopped.value.kind is Refusal.CHECKS_FAILED
    assert stopped.value.numbers[ARM_IN_BALL_AT_START] is True
    assert stopped.value.numbers["failures"][CheckFailure.ARM_EARLY] == 1
    assert "the ball is within the waiting ball's margin of the arm at the start pose" in str(
        stopped.value
    )
    monkeypatch.setattr(MotionCheck, "arm_in_waiting_ball_at_start", lambda *_: False)
    with pytest.raises(UnreachableError) as full:
        planner.plan(scenario)
    assert full.value.kind is Refusal.CHECKS_FAILED
    assert ARM_IN_BALL_AT_START not in full.value.numbers
    assert full.value.numbers["tried"] == planner.config.fine.max_candidates_checked
    assert full.value.numbers["tried"] > stopped.value.numbers["tried"]


def test_the_stop_never_refuses_a_fly_the_full_search_accepts(monkeypatch):
    """Flies on and around the arm and handle at the start pose (both searches on a
    smaller budget): the same plans, and the same refusal kinds; the stop fires on many."""
    cfg = PreciseConfig()
    fine = SearchConfig(cfg.fine.flight_time_factors, cfg.fine.pan_samples, 60)
    planner = PrecisePlanner(config=dataclasses.replace(cfg, fine=fine))
    checker = planner.checker
    rng = np.random.default_rng(7)
    q_start = np.asarray(cfg.start_pose)
    _, placements = checker.bodies.placements_at(q_start[None])
    flies = []
    for k in checker.others:  # points of every capsule's axis, and near it
        ends = checker.bodies.capsules[k]
        frame = placements[0, k]
        for share in (0.2, 0.5, 0.8):
            point = frame[:3, :3] @ (ends[0] + share * (ends[1] - ends[0])) + frame[:3, 3]
            with contextlib.suppress(InvalidScenarioError):  # in the ground or the base
                flies.append(Scenario(tuple(point + rng.normal(0.0, 0.03, 3)), BASKET))
    outcomes = [_outcome(planner, fly) for fly in flies]
    stops = sum(
        isinstance(o, UnreachableError) and ARM_IN_BALL_AT_START in o.numbers for o in outcomes
    )
    monkeypatch.setattr(MotionCheck, "arm_in_waiting_ball_at_start", lambda *_: False)
    for fly, outcome in zip(flies, outcomes, strict=True):
        full = _outcome(planner, fly)
        if isinstance(full, UnreachableError):
            assert isinstance(outcome, UnreachableError), fly.fly_position
            assert outcome.kind is full.kind, (str(outcome), str(full))
        else:
            assert outcome == full, fly.fly_position
    assert stops >= 5, stops
