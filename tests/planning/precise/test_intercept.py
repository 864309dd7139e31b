"""The perfect-information interception (flyswatter.planning.precise.intercept): moving
flies (constant, toss and levy) planned on their true paths, landed in the kinematic world
with the promise kept, and the moving ball's proof before contact refusing a motion its
path runs through."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from flyswatter import System
from flyswatter.errors import Refusal, UnreachableError
from flyswatter.flight.levy import PathPiece
from flyswatter.flight.motions import make_motion
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.incoming import AimedScenario
from flyswatter.planning.precise.intercept import Interception
from helpers.flies import BASKET, accepted_motion, constant, toss


@pytest.fixture(scope="module")
def system() -> System:
    return System("precise", "kinematic")


def _landed_as_promised(system: System, scenario: Scenario):
    planned = system.plan(scenario)
    assert planned.plan is not None, planned.refusal
    result = system.run(scenario, planned)
    assert result.status == "landed" and result.in_basket
    assert result.departures == [], result.departure_sizes
    # contact on the fly's path, where and when the plan aimed
    assert abs(result.contact_time - planned.plan.contact_time) < 1e-3
    record = result.record
    touched = record.ball_pos[record.contact_index]
    path = scenario.motion.state(float(record.t[record.contact_index]))[0]
    np.testing.assert_allclose(touched, path, rtol=0, atol=1e-12)
    return planned.plan, result


def test_a_constant_velocity_fly_is_intercepted_and_landed(system):
    plan, result = _landed_as_promised(system, constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0)))
    # before contact the ball was on its path, not waiting at the start
    record = result.record
    before = record.t < plan.contact_time
    np.testing.assert_allclose(record.ball_pos[before, 1], 0.5 - 0.3 * record.t[before])


def test_the_scan_of_aims_starts_at_its_first_aim(system):
    """``first_aim``: the scan's first aim is no earlier than it, so the contact found is
    no sooner (a fixed point from a later first aim may settle later than the earliest),
    and the plan is proven and kept as every plan; a first aim before the earliest start
    is the earliest start's scan."""
    scenario = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
    interception = Interception(system.planner)
    plan, leaves = interception.intercept(scenario, scenario.impact, earliest_start=0.1)
    again, _ = interception.intercept(scenario, scenario.impact, earliest_start=0.1,
                                      first_aim=0.05)  # fmt: skip
    assert again.contact_time == plan.contact_time
    np.testing.assert_array_equal(again.hit.q, plan.hit.q)
    later = plan.contact_time + 0.3
    moved, moved_leaves = interception.intercept(scenario, scenario.impact, first_aim=later)
    assert moved.contact_time >= later and moved_leaves > leaves
    result = system.run(scenario, moved, record=False)
    assert result.status == "landed" and result.departures == [], result.departure_sizes


def test_a_toss_is_intercepted_and_landed(system):
    _landed_as_promised(system, toss((0.7, 0.4, 0.7), (0.9, 0.3, -0.2)))


def _levy(seed: int, speed: float = 1.0) -> Scenario:
    start = np.random.default_rng(seed).uniform((0.5, -0.5, 0.4), (1.0, 0.5, 0.9))
    motion = make_motion("levy", start, speed=speed, seed=seed)
    return Scenario(tuple(start), BASKET, motion=motion)


def test_levy_flies_are_intercepted_on_a_segment_and_keep_their_promise(system):
    """Seeded levy flies at 1 m/s planned on their true flight: some are accepted, each
    accepted plan's contact is where the fly has flown straight for the early-touch
    window, and its episode keeps the promise, the ball touched on the fly's path."""
    window = system.planner.config.early_touch_window
    accepted = 0
    for seed in range(12):
        scenario = _levy(seed)
        planned = system.plan(scenario)
        if planned.plan is None:
            assert planned.refusal.kind is Refusal.NO_INTERCEPTION
            continue
        accepted += 1
        contact = planned.plan.contact_time
        assert scenario.motion.on_segment(contact, window) == pytest.approx(contact, abs=1e-9)
        result = system.run(scenario, planned)
        assert result.departures == [], (seed, result.departure_sizes)
        assert result.status == "landed" and result.in_basket
        record = result.record
        touched = record.ball_pos[record.contact_index]
        path = scenario.motion.state(float(record.t[record.contact_index]))[0]
        np.testing.assert_allclose(touched, path, rtol=0, atol=1e-12)
    assert accepted >= 3, accepted


def test_a_levy_flights_pieces_move_with_the_motions_contact(system):
    """The aimed levy scenario's pieces, moved so that the aim falls at the motion's
    contact: they tile [0, contact], the first starts at 0, and where a piece was the
    fly's own segment it still traces the fly's path at the shifted times."""
    scenario = _levy(2)
    aim = 0.9
    aimed = Interception(system.planner).aimed(scenario, aim, 0.0)
    for contact in (0.5, aim, 1.3):
        pieces = aimed.before_contact(contact)
        assert pieces[0][3] == 0.0 and pieces[-1][4] == pytest.approx(contact, abs=1e-12)
        for before, after in itertools.pairwise(pieces):
            assert before[4] == after[3]
        shift = aim - contact
        chords = 0
        for start, velocity, g, t0, t1, bound in pieces:
            assert g == 0.0 and bound >= 0.0
            times = np.linspace(max(t0, -shift), t1, 7)
            if times[0] < times[-1]:  # where the fly exists: within the piece's bound
                traced = start + velocity * (times - t0)[:, None]
                fly = scenario.motion.state(times + shift)[0]
                gap = np.linalg.norm(traced - fly, axis=1)
                assert gap.max() <= bound + 1e-9, (bound, gap.max())
                chords += bound > 0.0
        assert chords > 0  # saccades' chords among them


def test_pieces_that_leave_a_gap_before_the_contact_are_refused(system):
    """The check proves the moving ball piece by piece: pieces that do not follow each other
    up to the contact would leave intervals unproven, and are refused."""
    scenario = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
    planner = system.planner
    plan, motion = accepted_motion(planner, scenario)
    contact = plan.contact_time
    aimed = Interception(planner).aimed(scenario, contact, 0.0)
    fly, v = np.asarray(aimed.fly_position), np.asarray(aimed.incoming)
    gapped = (
        PathPiece(0.0, 0.3 * contact, fly - contact * v, v, 0.0),
        PathPiece(0.5 * contact, contact, fly - 0.5 * contact * v, v, 0.0),
    )
    broken = dataclasses.replace(aimed, aim_time=contact, pieces=gapped)
    with pytest.raises(ValueError, match="follow each other"):
        planner.checker(broken, plan.hit.q, plan.ballistic.launch_velocity, motion)


def test_a_levy_proof_refuses_a_motion_through_a_saccade(system):
    """A motion accepted for a hovering fly, checked against a levy flight that passes
    through the plate's path halfway (a chord of its saccade there): refused."""
    scenario = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
    planner = system.planner
    plan, motion = accepted_motion(planner, scenario)
    contact = plan.contact_time
    aimed = Interception(planner).aimed(scenario, contact, 0.0)
    halfway = 0.5 * contact
    plate = planner.robot.tip_placement(motion.approach.at_time(halfway)[0]).translation
    fly = np.asarray(aimed.fly_position)
    # two pieces: from far away through the plate at half time, then on to the fly
    away = plate + (plate - fly)
    pieces = (
        PathPiece(0.0, halfway, away, (plate - away) / halfway, 1e-3),
        PathPiece(halfway, contact, plate, (fly - plate) / (contact - halfway), 0.0),
    )
    through = dataclasses.replace(aimed, aim_time=contact, pieces=pieces)
    verdict = planner.checker(through, plan.hit.q, plan.ballistic.launch_velocity, motion)
    assert verdict.failure is not None
    assert verdict.failure.name in ("PLATE_EARLY", "PLATE_NEAR", "ARM_EARLY", "ARM_NEAR")
    # the same flight kept away from the plate's path passes
    clear = dataclasses.replace(
        aimed,
        aim_time=contact,
        pieces=(
            PathPiece(
                0.0,
                contact,
                fly - contact * np.asarray(aimed.incoming),
                np.asarray(aimed.incoming),
                1e-6,
            ),
        ),
    )
    assert planner.checker(clear, plan.hit.q, plan.ballistic.launch_velocity,
                           motion).failure is None  # fmt: skip


def test_a_fly_that_flies_away_is_refused_after_its_aims(system):
    """Out of reach and leaving: no aim gives a hit."""
    with pytest.raises(UnreachableError, match="no interception") as refused:
        system.planner.plan(constant((1.6, 0.0, 0.8), (1.0, 0.0, 0.0)))
    assert refused.value.kind is Refusal.NO_INTERCEPTION and refused.value.numbers["aims"] >= 1


def test_the_moving_balls_proof_refuses_a_motion_its_path_runs_through(system):
    """The accepted motion, proven against an incoming ball that arrives at the same
    point at the same time but whose path crosses the plate halfway through the
    approach, is refused; against the true path it passes."""
    scenario = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
    planner = system.planner
    plan, motion = accepted_motion(planner, scenario)
    launch = plan.ballistic.launch_velocity
    contact = plan.contact_time
    aimed = Interception(planner).aimed(scenario, contact, 0.0)
    assert planner.checker(aimed, plan.hit.q, launch, motion).failure is None
    halfway = 0.5 * contact
    plate = planner.robot.tip_placement(motion.approach.at_time(halfway)[0]).translation
    through = (aimed.fly_position - plate) / (contact - halfway)  # at the plate halfway
    crossing = AimedScenario(aimed.fly, BASKET, incoming=tuple(through))
    np.testing.assert_allclose(
        crossing.before_contact(contact)[0][0] + through * halfway, plate, atol=1e-12
    )
    verdict = planner.checker(crossing, plan.hit.q, launch, motion)
    assert verdict.failure is not None
    assert verdict.failure.name in ("PLATE_EARLY", "PLATE_NEAR", "ARM_EARLY", "ARM_NEAR")


def _random_flies(count: int, seed: int) -> list[Scenario]:
    """Constant flies at 0.3 m/s in random directions and tosses thrown through random
    targets, in front of the arm, seeded."""
    rng = np.random.default_rng(seed)
    flies = []
    for k in range(count):
        target = rng.uniform((0.4, -0.6, 0.3), (1.0, 0.6, 1.0))
        if k % 2:
            heading = rng.normal(size=3)
            flies.append(constant(target, 0.3 * heading / np.linalg.norm(heading)))
        else:
            offset = rng.uniform((0.5, -0.4, -0.2), (1.0, 0.4, 0.2))
            flies.append(toss(target, offset))
    return flies


def test_every_accepted_interception_keeps_its_promise(system):
    """50 seeded moving flies: each accepted plan's episode keeps its promise (none broken),
    and the reference accepts some of each kind."""
    accepted = {"constant": 0, "toss": 0}
    for scenario in _random_flies(50, seed=25):
        planned = system.plan(scenario)
        if planned.plan is None:
            assert planned.refusal is not None
            continue
        accepted[scenario.fly_motion] += 1
        result = system.run(scenario, planned, record=False)
        assert result.departures == [], (scenario, result.departure_sizes)
    assert accepted["constant"] > 0 and accepted["toss"] > 0, accepted


@pytest.mark.parametrize("kind", ["constant", "toss"])
def test_the_path_traced_back_from_the_contact_is_the_flys(kind):
    """The moving ball's proof reads the path from the aimed point back to the motion's
    start: at every time before contact it is where the fly's own motion puts it."""
    rng = np.random.default_rng(7)
    scenario = (
        constant((0.7, 0.2, 0.6), (0.1, -0.25, 0.12))
        if kind == "constant"
        else toss((0.7, 0.4, 0.7), (0.9, 0.3, -0.2))
    )
    motion = scenario.motion
    gravity = scenario.gravity if kind == "toss" else 0.0
    for contact in rng.uniform(0.05, 1.2, 20):
        aimed = Interception(None).aimed(scenario, contact, gravity)  # type: ignore[arg-type]
        ((start, velocity, g, begins, ends, bound),) = aimed.before_contact(contact)
        assert (begins, ends, g, bound) == (0.0, contact, gravity, 0.0)
        times = np.linspace(0.0, contact, 11)
        traced = start + velocity * times[:, None] + 0.5 * g * times[:, None] ** 2 * [0, 0, 1]
        np.testing.assert_allclose(traced, motion.position(times), rtol=0, atol=1e-12)


def test_mujoco_meets_the_moving_fly_where_the_reference_planned():
    """In MuJoCo the planned contact on the moving ball happens on time and the ball
    lands in the basket (the engine's contact strays from the plan by millimetres per
    second: its launch is not held to the kinematic contract here)."""
    pytest.importorskip("mujoco")
    engine = System("precise", "mujoco")
    scenario = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
    planned = engine.plan(scenario)
    assert planned.plan is not None, planned.refusal
    result = engine.run(scenario, planned)
    assert result.interceptable and result.in_basket
    assert abs(result.contact_time - planned.plan.contact_time) < 1e-3
    launch = np.subtract(result.launch_velocity, result.planned_launch_velocity)
    assert np.linalg.norm(launch) < 0.01
