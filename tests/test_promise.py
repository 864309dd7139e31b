"""The promise of an accepted precise plan, checked on every episode, at scale."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flyswatter.evaluation.generators import workspace_scenarios
from flyswatter.model.scenario import ImpactModel, Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.safety.promise import Breach, Departure, Promise, Tolerances, breaches, departures
from flyswatter.simulation.system import simulate

CAMPAIGN_SAMPLE = 300  # seeded workspace scenarios run by the tests (bench/campaign.py: more)


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    return PrecisePlanner()


@pytest.fixture(scope="module")
def kept(planner):
    """One accepted episode that kept its promise."""
    result = simulate(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)), planner=planner)
    assert result.departures == []
    assert result.departure_sizes == []
    return result


def test_each_broken_part_is_named(planner, kept):
    """Every part of the promise, broken on its own, is named, and only it."""
    promise = Promise.of(planner.config)
    cases = {
        Departure.IMPACTS: {"impacts": 2},
        Departure.CONTACT_TIME: {"contact_time": kept.planned_contact_time + 2e-3},
        Departure.LAUNCH_VELOCITY: {
            "launch_velocity": [v + 2e-3 for v in kept.planned_launch_velocity]
        },
        Departure.LANDING: {"error": 2e-3},
        Departure.SPEED: {"peak_speed_ratio": 1.01},
        Departure.TORQUE: {"peak_torque_ratio": 1.01},
        Departure.GROUND: {"min_ground_clearance": 0.0},
        Departure.BASE: {"min_base_clearance": 0.0},
        Departure.SELF: {"min_self_clearance": -0.004},
        Departure.STOPPED: {"filtered_periods": 3},
    }
    assert departures(kept, promise) == ()
    for kind, change in cases.items():
        assert departures(dataclasses.replace(kept, **change), promise) == (kind,)


def test_each_departure_gives_its_size_and_the_tolerance_it_broke(planner, kept):
    """A breach carries how far the episode went and how far it could, and says both."""
    promise = Promise.of(planner.config)
    far = dataclasses.replace(kept, error=2e-3, peak_speed_ratio=1.02)
    assert breaches(far, promise) == (
        Breach(Departure.LANDING, 2e-3, 1e-3),
        Breach(Departure.SPEED, 1.02, 1.0),
    )
    assert str(breaches(far, promise)[0]) == "landing 2 mm from the basket centre (tolerance 1 mm)"
    late = dataclasses.replace(kept, contact_time=kept.planned_contact_time + 3e-3)
    (breach,) = breaches(late, promise)
    assert breach.size == pytest.approx(3e-3) and "tolerance 1 ms" in str(breach)
    unlanded = dataclasses.replace(kept, error=None)
    assert str(breaches(unlanded, promise)[0]) == "landing: no landing"


def test_a_departure_is_judged_by_the_tolerances_given(planner, kept):
    """Looser tolerances keep a promise the contract's would break."""
    promise = Promise.of(planner.config)
    off = dataclasses.replace(kept, error=2e-3)
    assert departures(off, promise) == (Departure.LANDING,)
    assert departures(off, promise, Tolerances(landing=5e-3)) == ()


def test_an_episode_is_judged_by_its_backends_tolerances(planner):
    """The simulator reads the tolerances of the backend that ran the episode, and stores
    each departure's size beside its name."""
    from flyswatter.simulation.system import System

    system = System(planner=planner)
    system.physics.tolerances = Tolerances(landing=-1.0)  # nothing lands within it
    result = system.run(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)))
    assert result.departures == [Departure.LANDING]
    (breach,) = result.departure_sizes
    assert breach == Breach(Departure.LANDING, result.error, -1.0)
    assert result.to_dict()["departure_sizes"] == [
        {"departure": "landing", "size": result.error, "tolerance": -1.0}
    ]


def _check_promise(result, planner):
    if result.status == "unreachable":
        assert result.departures is None
        return False
    assert result.departures == [], result
    assert result.min_self_clearance >= planner.config.margins.self_distance - 5e-4
    return True


@pytest.mark.slow
def test_campaign_sample_keeps_every_promise(planner):
    """Seeded scenarios across the whole workspace (bench/campaign.py's distribution):
    every accepted plan executes as planned."""
    accepted = 0
    for spec in workspace_scenarios(CAMPAIGN_SAMPLE, seed=20261215):
        scenario = spec.scenario()
        accepted += _check_promise(simulate(scenario, planner=planner), planner)
    assert accepted >= CAMPAIGN_SAMPLE // 5  # the sample exercises accepted plans


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    radius=st.floats(0.45, 1.05),
    azimuth=st.floats(-math.pi, math.pi),
    height=st.floats(0.3, 1.1),
    distance=st.floats(1.0, 4.0),
    direction=st.floats(-math.pi, math.pi),
    gravity=st.floats(-12.0, -0.5),
    mirror=st.booleans(),
    restitution=st.floats(0.5, 1.0),
)
def test_accepted_plans_keep_their_promise(
    radius, azimuth, height, distance, direction, gravity, mirror, restitution
):
    """Property: whatever the scenario, a plan precise mode accepts keeps its promise."""
    fly = (radius * math.cos(azimuth), radius * math.sin(azimuth), height)
    basket = (fly[0] + distance * math.cos(direction), fly[1] + distance * math.sin(direction), 0)
    if math.hypot(basket[0], basket[1]) < 0.5:
        return
    impact = ImpactModel("mirror", restitution) if mirror else ImpactModel()
    planner = _PLANNER.setdefault("c", PrecisePlanner())
    _check_promise(simulate(Scenario(fly, basket, gravity, impact), planner=planner), planner)


_PLANNER: dict[str, PrecisePlanner] = {}


def test_same_input_same_result_bit_for_bit(planner):
    """Two runs of one scenario give identical results and records."""
    scenario = Scenario((0.7, -0.3, 0.6), (-1.5, 2.5, 0.0), -9.81, ImpactModel("mirror", 0.8))
    a, b = (simulate(scenario, planner=planner) for _ in range(2))
    keys = set(a.to_dict()) - {"plan_time_ms"}
    assert {k: a.to_dict()[k] for k in keys} == {k: b.to_dict()[k] for k in keys}
    for field in ("t", "q", "qd", "ball_pos", "ball_vel", "tip_pos"):
        np.testing.assert_array_equal(getattr(a.record, field), getattr(b.record, field))
