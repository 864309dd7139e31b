"""The promise of an accepted precise plan, checked on every episode, at scale."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from flyswatter.evaluation.generators import workspace_scenarios
from flyswatter.model.scenario import ImpactModel, Scenario, basket_clear_of_base
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.safety.promise import (
    CONTRACT,
    Breach,
    Departure,
    Promise,
    Tolerances,
    breaches,
    departures,
)
from flyswatter.simulation.system import simulate

# the contract's tolerances (flyswatter.safety.promise.CONTRACT)
CONTACT_TIME_TOLERANCE = CONTRACT.contact_time  # [s]
LAUNCH_VELOCITY_TOLERANCE = CONTRACT.launch_velocity  # [m/s]
LANDING_TOLERANCE = CONTRACT.landing  # [m]
CLEARANCE_TOLERANCE = CONTRACT.clearance  # [m]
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
        Departure.WAITING_BALL: {"min_waiting_ball_clearance": 0.002},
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


def test_accepted_plans_keep_their_promise(planner):
    """Property: whatever the scenario, a plan precise mode accepts keeps its promise (and
    the examples include accepted plans, a third of them at least)."""
    accepted: list[bool] = []

    @settings(max_examples=12, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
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
    def keeps_its_promise(
        radius, azimuth, height, distance, direction, gravity, mirror, restitution
    ):
        fly = (radius * math.cos(azimuth), radius * math.sin(azimuth), height)
        basket = (
            fly[0] + distance * math.cos(direction),
            fly[1] + distance * math.sin(direction),
            0.0,
        )
        assume(basket_clear_of_base(basket))
        impact = ImpactModel("mirror", restitution) if mirror else ImpactModel()
        result = simulate(Scenario(fly, basket, gravity, impact), planner=planner)
        kept = _check_promise(result, planner)
        event("accepted" if kept else "refused")
        accepted.append(kept)

    keeps_its_promise()
    assert sum(accepted) >= len(accepted) / 3


def test_same_input_same_result_bit_for_bit(planner):
    """Two runs of one scenario give identical results and records."""
    scenario = Scenario((0.7, -0.3, 0.6), (-1.5, 2.5, 0.0), -9.81, ImpactModel("mirror", 0.8))
    a, b = (simulate(scenario, planner=planner) for _ in range(2))
    keys = set(a.to_dict()) - {"plan_time_ms"}
    assert {k: a.to_dict()[k] for k in keys} == {k: b.to_dict()[k] for k in keys}
    for field in ("t", "q", "qd", "ball_pos", "ball_vel", "tip_pos"):
        np.testing.assert_array_equal(getattr(a.record, field), getattr(b.record, field))


@pytest.mark.parametrize(
    ("field", "inside", "outside"),
    [
        ("contact_time", CONTACT_TIME_TOLERANCE * 0.99, CONTACT_TIME_TOLERANCE * 1.01),
        ("launch_velocity", LAUNCH_VELOCITY_TOLERANCE * 0.99, LAUNCH_VELOCITY_TOLERANCE * 1.01),
        ("error", LANDING_TOLERANCE, LANDING_TOLERANCE * 1.01),
        ("peak_speed_ratio", 1.0, 1.0 + 1e-9),
        ("peak_torque_ratio", 1.0, 1.0 + 1e-9),
        ("min_ground_clearance", -CLEARANCE_TOLERANCE, -CLEARANCE_TOLERANCE * 1.01),
        ("min_base_clearance", -CLEARANCE_TOLERANCE, -CLEARANCE_TOLERANCE * 1.01),
        ("min_self_clearance", -CLEARANCE_TOLERANCE, -CLEARANCE_TOLERANCE * 1.01),
        ("min_waiting_ball_clearance", -CLEARANCE_TOLERANCE, -CLEARANCE_TOLERANCE * 1.01),
        ("filtered_periods", 0, 1),
    ],
)
def test_each_tolerance_is_pinned_on_both_sides(planner, kept, field, inside, outside):
    """Each part of the promise holds up to its tolerance and breaks just past it (the
    clearances as an offset from the plan's margin, the times and velocities from the plan)."""
    promise = Promise.of(planner.config)
    kinds = {
        "contact_time": Departure.CONTACT_TIME,
        "launch_velocity": Departure.LAUNCH_VELOCITY,
        "error": Departure.LANDING,
        "peak_speed_ratio": Departure.SPEED,
        "peak_torque_ratio": Departure.TORQUE,
        "min_ground_clearance": Departure.GROUND,
        "min_base_clearance": Departure.BASE,
        "min_self_clearance": Departure.SELF,
        "min_waiting_ball_clearance": Departure.WAITING_BALL,
        "filtered_periods": Departure.STOPPED,
    }
    margins = {
        "min_ground_clearance": promise.ground,
        "min_base_clearance": promise.base,
        "min_self_clearance": promise.self_distance,
        "min_waiting_ball_clearance": promise.waiting_ball,
    }

    def value(offset):
        if field == "contact_time":
            return kept.planned_contact_time + offset
        if field == "launch_velocity":  # off the plan along one axis
            return [kept.planned_launch_velocity[0] + offset, *kept.planned_launch_velocity[1:]]
        return margins.get(field, 0.0) + offset

    assert departures(dataclasses.replace(kept, **{field: value(inside)}), promise) == ()
    broken = departures(dataclasses.replace(kept, **{field: value(outside)}), promise)
    assert broken == (kinds[field],)


@pytest.mark.parametrize(
    "change",
    [
        {"impacts": 0},
        {"contact_time": None},
        {"launch_velocity": None},
        {"error": None},
        {"min_ground_clearance": None},
        {"min_base_clearance": None},
        {"min_self_clearance": None},
        {"min_waiting_ball_clearance": None},
        {"protective_stop": True},
    ],
    ids=lambda change: next(iter(change)),
)
def test_a_missing_measurement_breaks_the_promise(planner, kept, change):
    """No impact, no contact, no launch, no landing, no clearance measured, or a protective
    stop: each is a departure (never a kept promise by default)."""
    assert departures(dataclasses.replace(kept, **change), Promise.of(planner.config)) != ()


def test_a_part_exactly_at_its_tolerance_is_kept(planner, kept):
    """The tolerances are inclusive: a contact exactly 1 ms off the plan, a launch exactly
    1 mm/s off and a landing exactly 1 mm off the centre keep the promise."""
    exact = dataclasses.replace(
        kept,
        planned_contact_time=0.0,
        contact_time=CONTACT_TIME_TOLERANCE,
        planned_launch_velocity=[0.0, 0.0, 0.0],
        launch_velocity=[LAUNCH_VELOCITY_TOLERANCE, 0.0, 0.0],
        error=LANDING_TOLERANCE,
    )
    assert departures(exact, Promise.of(planner.config)) == ()


def test_a_launch_velocity_of_another_length_is_an_error(planner, kept):
    """A launch velocity is compared component by component with the plan's, never a
    shorter one with a prefix of it."""
    short = dataclasses.replace(kept, launch_velocity=list(kept.planned_launch_velocity[:2]))
    with pytest.raises(ValueError):
        departures(short, Promise.of(planner.config))


@pytest.mark.parametrize(
    ("change", "size", "tolerance", "text"),
    [
        ({"impacts": 2}, 2.0, 1.0, "impacts 2 (one promised)"),
        ({"impacts": 0}, 0.0, 1.0, "impacts 0 (one promised)"),
        (
            {"min_ground_clearance": 0.0},
            0.01,
            CLEARANCE_TOLERANCE,
            "ground 10 mm inside the plan's margin (tolerance 0.5 mm)",
        ),
        ({"min_base_clearance": None}, None, CLEARANCE_TOLERANCE, "base: not measured"),
        (
            {"min_self_clearance": -0.004},
            0.014,
            CLEARANCE_TOLERANCE,
            "self 14 mm inside the plan's margin (tolerance 0.5 mm)",
        ),
        (
            {"min_waiting_ball_clearance": 0.0035},
            0.0065,
            CLEARANCE_TOLERANCE,
            "waiting_ball 6.5 mm inside the plan's margin (tolerance 0.5 mm)",
        ),
        ({"protective_stop": True}, None, 0.0, "stopped: a protective stop"),
        ({"filtered_periods": 3}, 3.0, 0.0, "stopped 3 periods filtered by the safety filter"),
        ({"contact_time": None}, None, CONTACT_TIME_TOLERANCE, "contact_time: no impact"),
    ],
    ids=lambda value: next(iter(value)) if isinstance(value, dict) else None,
)
def test_every_breach_reads_its_size_and_tolerance(planner, kept, change, size, tolerance, text):
    """Each departure's breach, alone: its size (None where nothing was measured), the
    tolerance it broke and the sentence a reader sees (the plan's margins are 10 mm)."""
    promise = Promise.of(planner.config)
    assert (promise.ground, promise.base, promise.self_distance) == (0.01, 0.01, 0.01)
    assert promise.waiting_ball == 0.01
    (breach,) = breaches(dataclasses.replace(kept, **change), promise)
    assert breach.size == (None if size is None else pytest.approx(size, abs=1e-15))
    assert breach.tolerance == tolerance
    assert str(breach) == text
