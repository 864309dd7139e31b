"""The replanning's hold (flyswatter.planning.precise.replanning): a plan whose prediction's
bound at contact is wide keeps the arm waiting for a better estimate, the earliest plan
is committed once the bound is narrow enough, or at once where no later plan exists; each
step's scan of aims starts near the last earliest contact; refused steps back off; and a
constant fly's estimator keeps what the observations tell of its velocity."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from flyswatter.errors import Refusal, UnreachableError
from flyswatter.flight.sensor import Sensor
from flyswatter.planning.precise.intercept import AIM_STEP, HORIZON
from flyswatter.planning.precise.replanning import (
    COMMIT_BOUND,
    MAX_GAP,
    MIN_OBSERVATIONS,
    PLANNING_BUDGET,
    REPLAN_EVERY,
    Replanning,
    estimator_for,
    prediction_bound,
)
from helpers.flies import constant

SCENARIO = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
SENSOR = Sensor(dropout=0.0)
LEAD = 0.6  # [s]: the stub's contact after the arm may leave


class StubInterception:
    """An interception that plans a contact LEAD after the earliest start and its wait (or
    at its first aim, if later), up to ``latest``, and keeps each call's earliest start,
    the prediction's bound at its contact and its first aim."""

    def __init__(
        self, latest: float = math.inf, refuse=lambda start: False, wait: float = 0.0
    ) -> None:
        self.latest, self.calls = latest, list[tuple[float, float]]()
        self.refuse = refuse  # also refuses the calls starting where this says
        self.wait = wait  # [s]: each plan waits this long past its earliest start
        self.scans = list[float]()  # each call's first aim
        self.refused = list[tuple[float, float]]()  # each refused call's (start, first aim)
        self.continuations = list[float]()  # the effects of the refused continuations

    def intercept(self, aimed, law, earliest_start, uncertainty, first_aim):
        if earliest_start > self.latest or self.refuse(earliest_start):
            self.refused.append((earliest_start, first_aim))
            raise UnreachableError("out of reach", Refusal.NO_INTERCEPTION, aims=1)
        contact = max(earliest_start + self.wait + LEAD, first_aim)
        self.calls.append((earliest_start, uncertainty(contact)))
        self.scans.append(first_aim)
        return SimpleNamespace(contact_time=contact), contact - LEAD

    def continue_plan(self, aimed, law, plan, effect, uncertainty):
        """No continuation of a moving arm: the hold's rule alone is under test."""
        self.continuations.append(effect)
        raise UnreachableError("no continuation", Refusal.NO_INTERCEPTION, aims=1)


def replan(stub: StubInterception):
    replanning = Replanning(planner=None)  # type: ignore[arg-type]  # the stub plans
    replanning.interception = stub  # type: ignore[assignment]
    observations = SENSOR.observe(SCENARIO.motion, HORIZON, seed=5)
    return replanning.plan(SCENARIO, SCENARIO.impact, observations, SENSOR.noise), observations


def first_effect(observations) -> float:
    return float(observations.arrives_at[MIN_OBSERVATIONS - 1]) + PLANNING_BUDGET


def test_a_wide_bound_holds_the_arm_until_the_estimate_is_good_enough():
    stub = StubInterception()
    replanned, observations = replan(stub)
    effect = first_effect(observations)
    # the first estimate is young: its earliest plan's bound is wide, so a held one follows
    (start, bound), (held, _) = stub.calls[:2]
    assert start == pytest.approx(effect) and bound > COMMIT_BOUND
    assert held > effect + REPLAN_EVERY / SENSOR.rate
    # the arm left on the first estimate narrow enough, without a held plan after it
    assert replanned.replans > 1 and replanned.departure > effect + REPLAN_EVERY / SENSOR.rate
    final, final_bound = stub.calls[-1]
    assert final == pytest.approx(replanned.departure) and final_bound <= COMMIT_BOUND
    # every step before the last: its earliest plan's bound was wide, and a held one followed
    steps = [stub.calls[i : i + 2] for i in range(0, len(stub.calls) - 1, 2)]
    for (start, bound), (held_start, _) in steps:
        assert bound > COMMIT_BOUND and held_start > start


def test_where_no_later_plan_exists_the_earliest_is_committed_at_once():
    observations = SENSOR.observe(SCENARIO.motion, HORIZON, seed=5)
    stub = StubInterception(latest=first_effect(observations) + 1e-3)
    replanned, _ = replan(stub)
    assert replanned.replans == 1
    assert replanned.departure == pytest.approx(first_effect(observations))
    assert len(stub.calls) == 1 and stub.calls[0][1] > COMMIT_BOUND


def test_the_constant_flys_estimate_keeps_what_its_observations_tell():
    """Its velocity sigma falls as the observations come in, as a constant velocity's
    should: after a second of them it is a small part of what the first 20 leave, and the
    prediction's bound half a second ahead falls below the commit bound."""
    observations = Sensor(dropout=0.0).observe(SCENARIO.motion, 1.0, seed=2)
    young = estimator_for(SCENARIO, SENSOR.noise).run(observations, until=0.19)
    old = estimator_for(SCENARIO, SENSOR.noise).run(observations)
    sigma = [math.sqrt(np.linalg.eigvalsh(e.covariance[3:, 3:])[-1]) for e in (young, old)]
    assert sigma[1] < sigma[0] / 4
    assert prediction_bound(old, float(old.time) + 0.5) <= COMMIT_BOUND


def test_each_steps_scan_starts_a_step_before_the_last_earliest_contact():
    """The aims before the last estimate's earliest contact were refused on a nearly equal
    estimate: the next step scans from one aim step before it; the held plan from it."""
    stub = StubInterception()
    replan(stub)
    earliest = [stub.calls[0][0] + LEAD]
    assert stub.scans[0] <= stub.calls[0][0]  # the first step scans from its effect
    assert stub.scans[1] == pytest.approx(earliest[0])  # its held plan from its earliest
    # the second step's earliest plan scans from a step before the first's contact
    assert stub.scans[2] == pytest.approx(earliest[0] - AIM_STEP)


def test_refused_steps_back_off_while_no_plan_is_in_force():
    """A fly no step can plan: each refused step doubles the wait for the next, up to
    MAX_GAP observations, and the refusal says how many steps were tried."""
    stub = StubInterception(latest=-1.0)  # refuses every step
    replanned, observations = replan(stub)
    assert replanned.plan is None and replanned.refusal is not None
    arrivals = observations.arrives_at + PLANNING_BUDGET
    seen = [int(np.argmin(np.abs(arrivals - start))) + 1 for start, _ in stub.refused]
    gaps = np.diff(seen)
    assert seen[0] == MIN_OBSERVATIONS
    expected = [min(REPLAN_EVERY * 2**i, MAX_GAP) for i in range(1, len(gaps) + 1)]
    assert gaps.tolist() == expected and len(replanned.times_ms) == len(seen)


def test_a_refused_step_with_a_plan_in_force_keeps_the_pace_and_scans_anew():
    """A step refused while a plan is in force leaves that plan, the next step comes
    REPLAN_EVERY observations later (no backoff), and scans from its own effect."""
    observations = SENSOR.observe(SCENARIO.motion, HORIZON, seed=5)
    arrivals = observations.arrives_at + PLANNING_BUDGET
    second = float(arrivals[MIN_OBSERVATIONS + REPLAN_EVERY - 1])  # the second step's effect
    # plans that wait 0.3 s at the start pose: already past the hold, and past the next steps
    stub = StubInterception(refuse=lambda start: abs(start - second) < 1e-9, wait=0.3)
    replanned, _ = replan(stub)
    assert replanned.plan is not None and replanned.replans >= 2
    [(refused, _)] = stub.refused
    assert refused == pytest.approx(second)
    third = float(arrivals[MIN_OBSERVATIONS + 2 * REPLAN_EVERY - 1])
    after = [i for i, (start, _) in enumerate(stub.calls) if start == pytest.approx(third)]
    assert after and stub.scans[after[0]] <= third  # a full scan: from its effect
    # a plan that waits past the hold already is not planned again: one call a step
    assert len(stub.calls) == len(replanned.times_ms) - 1
