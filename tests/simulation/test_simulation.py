"""The simulator's physics, checked on the episode record (SPEC.md, "Episode record")."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.model import ballistics
from flyswatter.model.geometry import plate_ball_distance
from flyswatter.model.scenario import Scenario
from flyswatter.physics.contact import seed_contact
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.simulation.registry import make_planner
from flyswatter.simulation.system import simulate
from flyswatter.trajectories.trajectory import Phase
from helpers.episodes import assert_same_records

MODES = ["seed", "precise"]
DEMO = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
POSITION_TOLERANCE = 1e-9  # [m]
VELOCITY_TOLERANCE = 1e-9  # [m/s]


@pytest.fixture(scope="module", params=MODES)
def episode(request):
    """The demo episode of each mode."""
    return simulate(DEMO, mode=request.param)


def test_ball_still_until_contact(episode):
    """Before the first impact the ball sits at the fly position with zero velocity."""
    record = episode.record
    k = record.contact_index
    assert k > 0
    assert np.allclose(record.ball_pos[: k + 1], record.fly, atol=POSITION_TOLERANCE)
    assert np.allclose(record.ball_vel[:k], 0.0)


def test_launch_velocity_is_tip_velocity(episode):
    """At the impact sample the ball's velocity is the swatter's at that instant."""
    record = episode.record
    k = record.contact_index
    assert np.allclose(record.ball_vel[k], record.tip_vel[k], atol=VELOCITY_TOLERANCE)
    assert np.linalg.norm(record.ball_vel[k]) > 0.1
    release = record.release_index
    assert np.allclose(record.ball_vel[release], record.tip_vel[release], atol=VELOCITY_TOLERANCE)


def test_ball_is_a_projectile_between_samples(episode):
    """From contact on, each sample follows from the previous by the closed-form projectile."""
    record = episode.record
    k = record.contact_index
    for i in range(k, len(record) - 1):
        if record.ball_pos[i, 2] <= record.ball_radius + 1e-12 and i > k:
            break
        dt = record.t[i + 1] - record.t[i]
        expected = ballistics.position_at(
            record.ball_pos[i], record.ball_vel[i], record.gravity, dt
        )
        assert np.allclose(record.ball_pos[i + 1], expected, atol=1e-9), i


def test_after_release_one_projectile_to_the_ground(episode):
    """After the last impact the whole flight is one parabola that lands at z = radius."""
    record = episode.record
    r = record.release_index
    t0, p0, v0 = record.t[r], record.ball_pos[r], record.ball_vel[r]
    landing = int(np.argmax(record.ball_pos[r:, 2] <= record.ball_radius + 1e-12)) + r
    assert landing > r
    for i in range(r, landing + 1):
        expected = ballistics.position_at(p0, v0, record.gravity, record.t[i] - t0)
        assert np.allclose(record.ball_pos[i], expected, atol=1e-9)
    assert record.ball_pos[landing, 2] == pytest.approx(record.ball_radius, abs=1e-12)
    assert np.allclose(record.ball_pos[landing:], record.ball_pos[landing])
    assert np.allclose(record.ball_vel[landing:], 0.0)
    assert np.allclose(episode.landing, record.ball_pos[landing])


def test_every_impact_is_a_touch(episode):
    """The ball's velocity changes only at samples where the swatter touches it."""
    record = episode.record
    k = record.contact_index
    tolerance = WORLD.ball_radius + make_planner("seed").config.collision_tolerance
    changes = 0
    for i in range(k, len(record) - 1):
        if record.ball_pos[i + 1, 2] <= record.ball_radius + 1e-12:
            break  # the landing sample: at rest
        dt = record.t[i + 1] - record.t[i]
        free = ballistics.velocity_at(record.ball_vel[i], record.gravity, dt)
        if not np.allclose(record.ball_vel[i + 1], free, atol=1e-9):
            changes += 1
            if episode.mode == "seed":
                assert seed_contact(record.ball_pos[i + 1], record.tip_pos[i + 1], tolerance)
    assert changes == episode.impacts - 1


@pytest.fixture(scope="module")
def precise_episode():
    """The demo episode in precise mode."""
    return simulate(DEMO, mode="precise")


def test_precise_impact_is_a_plate_touch(precise_episode):
    """In precise mode the impact sample has the plate's face exactly on the ball."""
    record = precise_episode.record
    k = record.contact_index
    gap = plate_ball_distance(
        record.ball_pos[k], record.tip_rot[k], record.tip_pos[k], record.ball_radius
    )
    assert abs(gap) < 1e-6
    assert precise_episode.impacts == 1
    assert np.all(record.ball_pos[:k, :] == record.fly)


def test_arm_never_below_ground_or_in_base(episode):
    """Every recorded configuration keeps the arm and swatter above z = 0 and out of the base."""
    monitor = ClearanceMonitor(make_planner(episode.mode).robot)
    ground, base = monitor.batch_clearance(episode.record.q)
    assert ground.min() >= -1e-9
    assert base.min() >= -1e-9


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize(
    ("fly", "basket"),
    [
        ((0.8, 0.0, 0.02), (2.0, -2.0, 0.0)),  # on the ground: seed's arm heads into it
        ((0.0, 0.27, 0.02), (2.0, -2.0, 0.0)),  # on the ground, beside the base sphere
        ((1.3, 0.2, 0.2), (3.0, -2.0, 0.0)),  # a low report fly at full reach
        ((0.0, 1.3, 0.2), (3.0, -2.0, 0.0)),  # one precise mode refuses
    ],
)
def test_arm_stays_clear_on_flies_near_the_ground_and_base(mode, fly, basket):
    """On low flies and flies beside the base, every recorded sample of either mode keeps
    the arm and swatter above the ground and the swatter out of the base sphere."""
    result = simulate(Scenario(fly, basket), mode=mode)
    monitor = ClearanceMonitor(make_planner(mode).robot)
    ground, base = monitor.batch_clearance(result.record.q)
    assert ground.min() >= -1e-9, result.reason
    assert base.min() >= -1e-9, result.reason


@pytest.mark.parametrize(
    ("scenario", "reason"),
    [
        (Scenario((0.3, 1.6, 0.4), (-1.1, -0.4, 0.0)),
         "the arm ran its whole plan without touching the ball"),
        (Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), -1e-6),
         "the ball was still in the air when the episode ended at t=60.000 s"),
    ],
)  # fmt: skip
def test_a_miss_without_a_protective_stop_says_why(scenario, reason):
    """A seed-mode swing past the ball, and a hit ball still in the air at the episode's
    end: missed, and ``reason`` says which."""
    result = simulate(scenario, mode="seed")
    assert result.status == "missed" and not result.protective_stop
    assert result.hit == ("air" in reason)
    assert result.reason == reason


def test_joint_positions_integrate_the_commands(episode):
    """q advances by qd * dt between samples (the kinematic UR10)."""
    record = episode.record
    dt = np.diff(record.t)
    assert np.allclose(record.q[1:], record.q[:-1] + record.qd[:-1] * dt[:, None], atol=1e-9)


def test_phases_run_in_order(episode):
    """Phases never go backwards: setup, hit, return, done."""
    assert np.all(np.diff(episode.record.phase) >= 0)


def test_tip_states_are_pinocchios(robot, rng):
    """The record's tip position, velocity and rotation, all samples at once, equal
    Pinocchio's for each."""
    from flyswatter.simulation.episode import tip_states

    q, qd = rng.uniform(-np.pi, np.pi, (30, 6)), rng.normal(size=(30, 6))
    position, velocity, rotation = tip_states(q, qd)
    for k in range(len(q)):
        kin = robot.kinematics(q[k])
        np.testing.assert_allclose(position[k], kin.position, atol=1e-10)
        np.testing.assert_allclose(rotation[k], kin.rotation, atol=1e-10)
        np.testing.assert_allclose(velocity[k], kin.J_tip[:3] @ qd[k], atol=1e-9)


def test_a_refused_second_plan_leaves_the_first(robot):
    """System.plan: when the arm-dependent law's plan is refused, the first plan stands,
    timed as both; the plan records the law it was planned for."""
    from flyswatter.physics.kinematic import KinematicPhysics
    from flyswatter.physics.mujoco.impact import EngineImpact
    from flyswatter.simulation.system import System

    asked = []

    class Refining(KinematicPhysics):
        law_depends_on_arm = True

        def impact_law(self, impact, gravity, arm=None):
            asked.append(arm)
            if arm is None:
                return impact
            return EngineImpact(restitution=0.0, mass_ratio=0.01)  # a 100x faster swatter

    planner = make_planner("precise", robot)
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    system = System(planner=planner, physics=Refining(robot, None))
    planned = system.plan(scenario)
    assert planned.plan is not None and planned.refusal is None
    assert len(asked) == 2 and asked[0] is None and asked[1] is not None  # planned twice
    first = planner.plan(scenario)
    np.testing.assert_array_equal(planned.plan.hit.qd, first.hit.qd)
    assert planned.plan.impact_law is scenario.impact  # the first plan's law, recorded
    asked.clear()
    seed = System(planner=make_planner("seed", robot), physics=Refining(robot, None))
    assert seed.plan(scenario).plan is not None and asked == []  # seed plans once, as given


def test_a_landing_just_before_a_period_does_not_count_as_one(robot):
    """peak_torque_ratio reads the periods' own samples: an event sample recorded just
    before a period's start (as a landing is) leaves the measured torques unchanged."""
    import dataclasses

    from flyswatter.simulation.episode import peak_torque_ratio
    from flyswatter.simulation.record import SAMPLE_KEYS

    planner = make_planner("precise", robot)
    record = simulate(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)), planner=planner).record
    reference = peak_torque_ratio(robot, record)
    moving = np.flatnonzero(np.abs(record.qd).sum(axis=1) > 0.5)
    differs = 0
    for k in moving[1 :: max(1, len(moving) // 25)]:  # period starts in the motion
        t_event = record.t[k] - 0.03 * record.dt
        q_event = record.q[k - 1] + record.qd[k - 1] * (t_event - record.t[k - 1])
        fields = {}
        for name in SAMPLE_KEYS:
            values = getattr(record, name)
            extra = {"t": t_event, "q": q_event, "qd": record.qd[k - 1]}.get(name, values[k - 1])
            fields[name] = np.insert(values, k, extra, axis=0)
        with_event = dataclasses.replace(record, **fields)
        assert peak_torque_ratio(robot, with_event) == reference
        # the old reading (every sample more than half a period after the last) took the
        # event for the period, its velocity step over one period's time
        t = with_event.t
        regular = np.concatenate([[True], np.diff(t) > 0.5 * with_event.dt])
        old = robot.peak_torque_ratio(with_event.q[regular], with_event.qd[regular], t[regular])
        differs += old > reference
    assert differs > 0


def _fields(result):
    data = result.to_dict()
    data.pop("plan_time_ms")
    return data


def _stepping(monkeypatch):
    """Every period stepped and searched: no coast, no skipped contact search."""
    from flyswatter.physics.contact import PlateContact
    from flyswatter.physics.kinematic import KinematicPhysics

    monkeypatch.setattr(KinematicPhysics, "coast", lambda self, dt, until, samples: None)
    monkeypatch.setattr(PlateContact, "closing_bound", lambda self, qd, ball, t, dt: np.inf)


def test_skips_and_coasts_give_what_stepping_every_period_gives(robot, monkeypatch):
    """The contact search's skips and the held arm's coast, with and without a record,
    against every period stepped and searched: the same records, sample for sample, and
    the same result, field by field (accepted, refused and seed flies; and an episode that
    runs out of time with the ball in the air)."""
    from flyswatter.evaluation.generators import workspace_scenarios
    from flyswatter.physics.kinematic import KinematicPhysics

    coasted = []
    original = KinematicPhysics.coast

    def counting(self, dt, until, samples):
        instants = original(self, dt, until, samples)
        coasted.append(instants is not None)
        return instants

    planners = {mode: make_planner(mode, robot) for mode in MODES}
    cases = [(s.scenario(), 60.0) for s in workspace_scenarios(8, seed=3)]
    cases.append((DEMO, 2.0))  # time runs out while the ball flies
    fast = []
    with monkeypatch.context() as patch:
        patch.setattr(KinematicPhysics, "coast", counting)
        for scenario, max_time in cases:
            for planner in planners.values():
                sampled = simulate(scenario, planner=planner, max_time=max_time)
                bare = simulate(scenario, planner=planner, max_time=max_time, record=False)
                fast.append((sampled, bare))
    _stepping(monkeypatch)
    hits = 0
    for (scenario, max_time), pair in zip([c for c in cases for _ in planners], fast, strict=True):
        planner = planners[pair[0].mode]
        stepped = simulate(scenario, planner=planner, max_time=max_time)
        assert_same_records(pair[0].record, stepped.record)
        assert pair[1].record is None
        assert _fields(pair[0]) == _fields(stepped) == _fields(pair[1])
        hits += stepped.hit
    assert hits >= 6 and sum(coasted) >= 3  # hits compared, and coasts taken
    assert fast[-1][1].status == "missed" and fast[-1][1].duration == 2.0


@pytest.mark.parametrize("offset", [0.0, 1e-15, -1e-15, 1e-9, -1e-9, 3e-4])
def test_a_coast_puts_the_landing_in_steps_period(robot, offset):
    """A landing on, just after or just before a period boundary: the coast's instants and
    the ball are those of stepping the held arm period by period."""
    from flyswatter.physics.contact import PlateContact
    from flyswatter.physics.kinematic import KinematicPhysics

    dt = 0.002
    contact = PlateContact(WORLD.plate_half_extents, WORLD.ball_radius)
    q = np.array(make_planner("precise", robot).config.start_pose)
    plate = robot.tip_placement(q)
    start = plate.translation + plate.rotation[:, 0] * 0.3
    v0 = 2.0 * plate.rotation[:, 0] + np.array([0.0, 0.0, 1.0])
    worlds = []
    for _ in range(2):
        world = KinematicPhysics(robot, contact)
        world.reset(Scenario(tuple(start), (2.0, -2.0, 0.0)), q)
        world.ball.launch(0.0, v0)
        worlds.append(world)
    t_land = worlds[0].ball.landing_time
    # move the boundary onto the landing: start the clock where t_land - offset is k dt
    k = int(np.floor((t_land - offset) / dt))
    shift = t_land - offset - k * dt
    for world in worlds:
        world.ball.launch_time -= shift  # the same flight, shifted in time
        world.ball.landing_time -= shift
    t_land = worlds[0].ball.landing_time
    coasted = worlds[0].coast(dt, 60.0, samples=True)
    stepped = []
    while worlds[1].ball.state.name == "FLYING":
        stepped += worlds[1].step(dt, np.zeros(6), Phase.DONE)
    assert coasted is not None
    assert coasted.t.tolist() == [i.t for i in stepped]
    for key in ("q", "qd", "ball_position", "ball_velocity"):
        np.testing.assert_array_equal(getattr(coasted, key), [getattr(i, key) for i in stepped])
    assert worlds[0].periods == worlds[1].periods and worlds[0].t == worlds[1].t
    assert worlds[0].ball.state == worlds[1].ball.state
    assert coasted.t[-1] == t_land


def test_a_coast_stops_where_the_held_plate_is_near_the_ball(robot):
    """A ball thrown at the held plate is left to the periods: coast returns None."""
    from flyswatter.physics.contact import PlateContact
    from flyswatter.physics.kinematic import KinematicPhysics

    contact = PlateContact(WORLD.plate_half_extents, WORLD.ball_radius)
    world = KinematicPhysics(robot, contact)
    q = np.array(make_planner("precise", robot).config.start_pose)
    plate = robot.tip_placement(q)
    start = plate.translation + plate.rotation[:, 0] * 0.3  # 30 cm in front of the plate
    world.reset(Scenario(tuple(start), (2.0, -2.0, 0.0)), q)
    world.ball.launch(0.0, -2.0 * plate.rotation[:, 0])  # straight at the plate
    assert world.coast(0.002, 60.0, samples=False) is None
    assert world.periods == 0


def test_closing_bound_bounds_the_gap_over_a_period(robot, rng):
    """Over random joints, commands and ball flights, the plate-ball gap sampled finely
    over a period never falls below its start less closing_bound."""
    from flyswatter.config import UR10
    from flyswatter.physics.ball import Ball
    from flyswatter.physics.contact import PlateContact

    contact = PlateContact(WORLD.plate_half_extents, WORLD.ball_radius)
    dt, worst = 0.002, 0.0
    for _ in range(300):
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.uniform(-1.0, 1.0, 6) * UR10.speed
        plate = robot.tip_placement(q)
        ball = Ball(plate.translation + rng.normal(size=3) * 0.05 + 0.1, WORLD.ball_radius,
                    gravity=-float(rng.uniform(0.5, 12.0)))  # fmt: skip
        if rng.uniform() < 0.7:
            ball.launch(0.0, rng.normal(size=3) * 3.0)
        t = 0.0
        bound = contact.closing_bound(qd, ball, t, dt)
        start = contact.distance(robot, q, ball.position(t))
        for s in np.linspace(0.0, dt, 21):
            gap = contact.distance(robot, q + qd * s, ball.position(t + s))
            assert gap >= start - bound - 1e-12
            worst = max(worst, (start - gap) / bound if bound > 0 else 0.0)
    assert worst > 0.2  # the bound is not vacuous


def test_plan_time_leaves_out_the_planners_loading(monkeypatch):
    """System.plan warms its planner up before the clock starts: loading is not planning."""
    import types

    from flyswatter.simulation import system as system_module

    clock = [0.0]  # [s], advanced by the loading alone
    monkeypatch.setattr(system_module, "time", types.SimpleNamespace(perf_counter=lambda: clock[0]))
    system = system_module.System("seed")
    loads = []

    def warm_up() -> None:
        loads.append(clock[0])
        clock[0] += 10.0

    monkeypatch.setattr(system.planner, "warm_up", warm_up)
    planned = system.plan(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)))
    assert loads, "the planner was not warmed up before planning"
    assert planned.plan is not None and planned.time_ms == 0.0
