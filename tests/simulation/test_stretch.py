"""The compiled stretches of kinematic periods (flyswatter.simulation.stretch) against the
Python code that runs the same periods one by one: the safety filter's certificate and the
gap certificate on random states, the ball's closed forms, whole episodes record for record
and bit for bit, and the errors at the core's boundary."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from flyswatter.physics.ball import Ball, BallState
from flyswatter.physics.contact import GapCertificate
from flyswatter.physics.kinematic import KinematicPhysics
from flyswatter.planning.base import Plan
from flyswatter.safety.safety_filter import AHEAD_PERIODS
from flyswatter.simulation import episode
from flyswatter.simulation.stretch import STOPS, KinematicStretch
from flyswatter.simulation.system import System
from helpers.episodes import assert_same_episodes, assert_same_records

SAMPLES = 10_000  # random states per comparison
DT = 0.002


@pytest.fixture(scope="module")
def precise():
    """A precise kinematic system, one of its plans, and that plan's episode parts."""
    from flyswatter.evaluation.generators import random_scenarios

    system = System("precise", physics="kinematic")
    scenario = random_scenarios(1, seed=5)[0].scenario()
    planned = system.plan(scenario)
    assert planned.plan is not None
    return system, scenario, planned.plan


@dataclasses.dataclass
class _Parts:
    """An episode's parts, reset, and its stretches."""

    system: System
    plan: Plan
    safety: episode.SafetyFilter
    world: KinematicPhysics
    stretch: KinematicStretch


def _parts(precise, filtered: bool) -> _Parts:
    system, scenario, plan = precise
    planner = system.planner
    safety = episode.SafetyFilter(planner.monitor, self_collision=planner.bodies)
    world = system.physics
    world.reset(scenario, planner.start_configuration(scenario))
    stretch = KinematicStretch(system.controller, plan, safety, world, DT, 10.0, filtered)
    return _Parts(system, plan, safety, world, stretch)


def test_the_filter_certificate_passes_what_the_filters_own_passes(precise, rng):
    """On random motions from measured certificates (the pan alone swung far, to reach the
    base pairs' pan-free bounds), the compiled verdict is SafetyFilter._certified's, and the
    slacks left are NumPy's to the bit."""
    parts = _parts(precise, filtered=True)
    safety, stretch, motion = parts.safety, parts.stretch, parts.plan.motion
    q_plan = motion.sample(np.linspace(0.0, motion.duration, 25))[1]
    verdicts = {True: 0, False: 0}
    revolved = floored = 0  # covered on a pan-free bound; a slack held up by its floor
    for q_c in q_plan:
        safety._certificate = safety._after(q_c)[2]
        q_c, slack, around = safety.certificate
        for _ in range(SAMPLES // len(q_plan)):
            step = rng.normal(size=6) * 10.0 ** rng.uniform(-4, -0.5)
            if rng.random() < 0.3:  # the pan alone
                step[1:] *= 1e-3
                step[0] = rng.normal() * 2.0
            q_next = q_c + step
            covered, left = stretch._core.certified(q_c, slack, around, q_next)
            expected = safety._certified(q_next) is not None
            assert covered == expected
            verdicts[covered] += 1
            moved = np.abs(q_next - q_c)
            expected_left = np.maximum(slack - safety.stacked_rates @ moved, safety.slack_floors)
            np.testing.assert_array_equal(left, expected_left)
            revolved += covered and bool(np.any(left < 0.0))
            floored += bool(np.any(expected_left > slack - safety.stacked_rates @ moved))
    assert min(verdicts.values()) > 500 and revolved > 0 and floored > 0, (verdicts, revolved)


def test_the_compiled_lapses_are_the_filters_own(precise, rng):
    """Periods from random states with random certificates and counts of covered commands
    (near the plan and anywhere in the joints' range, where the filter changes or stops
    many commands): a period the stretch runs is one the filter passes unchanged, the
    certificate, the count and the exact checks it leaves the filter's own, to the bit;
    one it stops at for the filter is one the filter changes or stops, the state as it
    was; and each way (on its certificate, an exact check ahead, one at the period's end,
    a change) is taken."""
    parts = _parts(precise, filtered=True)
    safety, world, stretch, plan = parts.safety, parts.world, parts.stretch, parts.plan
    controller = parts.system.controller
    periods = int(plan.motion.duration / DT) - 1
    q_plan = plan.motion.sample(np.arange(periods) * DT)[1]
    ways = {"covered": 0, "ahead": 0, "end": 0, "changed": 0}
    for n in range(SAMPLES):
        k = int(rng.integers(periods))
        spread = 1e-3 if n % 2 else 1.0
        q = q_plan[k] + rng.normal(size=6) * spread
        measured_at = q + rng.normal(size=6) * 10.0 ** rng.uniform(-4, -1)
        safety._certificate = safety._after(measured_at)[2] if rng.random() < 0.9 else None
        safety._covered = int(rng.integers(0, 12))
        twin = copy.copy(safety)
        before = (safety.certificate, safety.covered, safety.exact_checks)
        certified_q, slack, around = before[0] or (np.zeros(0),) * 3
        ran, stop, _, covered, *_, kept, checks = stretch._core.run(
            q=q, period=k, certified_q=certified_q, slack=slack, revolved=around,
            covered=safety.covered, gap=world.gap_state(), ball=world.ball_numbers(),
            capacity=1, check=safety.compiled_check, ahead=AHEAD_PERIODS,
        )  # fmt: skip
        if not ran and STOPS[stop] != "filter":
            continue  # the command is not finite, or touches the ball: the loop's
        _, qd = controller.command(plan, k * DT, DT, q)
        filtered = twin(q, qd, DT)
        if not ran:
            assert filtered.modified or filtered.stopped
            assert covered == before[1] and checks == 0
            ways["changed"] += 1
            continue
        assert not filtered.modified and not filtered.stopped
        safety.resume(kept, covered, checks)
        assert (safety.covered, safety.exact_checks) == (twin.covered, twin.exact_checks)
        for ours, theirs in zip(safety.certificate, twin.certificate, strict=True):
            np.testing.assert_array_equal(ours, theirs)
        made = twin.exact_checks - before[2]
        way = "covered" if made == 0 else "end" if twin.covered == 0 else "ahead"
        ways[way] += 1
    assert min(ways.values()) > 100, ways


def test_a_nan_motion_is_never_certified(precise):
    """The filter's summary passes a NaN slack; the stretch leaves that period to it."""
    parts = _parts(precise, filtered=True)
    safety = parts.safety
    safety._certificate = safety._after(parts.world.q)[2]
    q_c, slack, around = safety.certificate
    q_next = q_c + np.array([np.nan, 0, 0, 0, 0, 0])
    covered, _ = parts.stretch._core.certified(q_c, slack, around, q_next)
    assert not covered


def test_the_plate_ball_gap_is_the_contact_models_to_the_bit(precise, rng):
    """The compiled gap against PlateContact.distance on random arms and balls near the
    plate and far from it, in it and outside."""
    parts = _parts(precise, filtered=False)
    robot, contact, stretch = parts.world.robot, parts.world.contact, parts.stretch
    for _ in range(SAMPLES):
        q = rng.uniform(-np.pi, np.pi, 6)
        centre = robot.tip_placement(q).translation + rng.normal(size=3) * rng.choice([0.02, 1.0])
        assert stretch._core.gap(q, centre) == contact.distance(robot, q, centre)


def _ball(rng, t: float, near: np.ndarray) -> Ball:
    """A ball near ``near``: waiting, flying (launched before t or at t, landing before, in or
    after the period) or resting, with random numbers."""
    ball = Ball(near + rng.normal(size=3) * 0.05, 0.04, -rng.uniform(1.0, 20.0))
    kind = rng.integers(3)
    if kind == 0:
        return ball
    ball.launch(t - rng.uniform(0.0, 0.01) * (rng.random() < 0.9), rng.normal(size=3) * 3.0)
    ball.landing_time = t + rng.uniform(-0.01, 0.1) * rng.choice([1.0, 0.01])
    if kind == 2:
        ball.landing_time = min(ball.landing_time, t)
        ball.update(t)
    return ball


def _gap(rng, ball: Ball, t: float, path: float) -> GapCertificate:
    """A gap certificate measured before t with a random gap and path (now and then of
    another flight)."""
    certificate = GapCertificate(0.0, ball, t - DT * rng.integers(0, 50), np.zeros(6), DT)
    certificate.gap = rng.uniform(0.0, 0.3) * rng.choice([1.0, 0.01])
    certificate.path = path * rng.uniform(0.0, 30.0)
    if certificate.speed is not None:
        certificate.speed = rng.uniform(0.0, 5.0)
    if rng.random() < 0.05:
        certificate.launch_time = -1.0
    return certificate


def _numbers(certificate: GapCertificate) -> np.ndarray:
    speed = np.nan if certificate.speed is None else certificate.speed
    return np.array([1.0, certificate.gap, certificate.t, speed, certificate.path])


def test_one_period_is_run_as_the_backend_would_run_it(precise, rng):
    """A period from a random state, ball and gap certificate: it runs where
    GapCertificate.covers proves it clear or else PlateContact's search finds no touch (the
    gap it measured then the new certificate), and the ball does not land in it; with the
    controller's command and the ball's position and velocity of Ball's closed forms, to
    the bit."""
    parts = _parts(precise, filtered=False)
    plan, world, stretch = parts.plan, parts.world, parts.stretch
    controller, robot, contact = parts.system.controller, world.robot, world.contact
    periods = int(plan.motion.duration / DT)
    q_plan = plan.motion.sample(np.arange(periods) * DT)[1]
    counts = dict.fromkeys(STOPS, 0)
    searched = 0
    for _ in range(SAMPLES):
        k = int(rng.integers(periods))
        t = k * DT
        q = q_plan[k] + rng.normal(size=6) * 1e-3
        phase, qd = controller.command(plan, t, DT, q)
        world.ball = ball = _ball(rng, t, robot.tip_placement(q).translation)
        world._gap = certificate = _gap(rng, ball, t, DT * float(np.abs(qd).sum()))
        gap, numbers = world.gap_state(), world.ball_numbers()
        expected = copy.copy(certificate)
        if ball.state is BallState.RESTING:
            clear, after = True, gap
        elif expected.covers(qd, ball, t, DT, contact.reach):
            clear, after = True, _numbers(expected)
        else:
            clear = contact.first_contact(robot, q, qd, t, DT, ball, phase) is None
            measured = contact.start_gap(robot, q, qd, t, ball)
            after = _numbers(GapCertificate(measured, ball, t, qd, DT))
            searched += clear
        lands = ball.state is BallState.FLYING and ball.landing_time <= (k + 1) * DT
        ran, stop, q_end, _, gap_end, peak, *rows, _, _ = stretch._core.run(
            q=q, period=k, certified_q=np.zeros(0), slack=np.zeros(0), revolved=np.zeros(0),
            covered=0, gap=gap, ball=numbers, capacity=1,
        )  # fmt: skip
        counts[STOPS[stop]] += ran == 0
        if not clear or lands:
            assert (ran, STOPS[stop]) == (0, "contact" if not clear else "landing")
            np.testing.assert_array_equal(gap_end, gap)  # left as it was
            continue
        assert ran == 1
        t_row, q_row, qd_row, where, speed, phase_row = rows
        assert t_row[0] == t and phase_row[0] == int(phase)
        np.testing.assert_array_equal(q_row[0], q)
        np.testing.assert_array_equal(qd_row[0], qd)
        np.testing.assert_array_equal(q_end, q + qd * DT)
        np.testing.assert_array_equal(where[0], ball.position(t))
        np.testing.assert_array_equal(speed[0], ball.velocity(t))
        np.testing.assert_array_equal(gap_end, after)
        assert peak == float((np.abs(qd) / controller.speed_limit).max())
    assert min(counts["contact"], counts["landing"], searched) > 300, (counts, searched)


def _episodes():
    """A seeded handful of random scenarios and two of the report's (precise mode)."""
    from flyswatter.evaluation.generators import random_scenarios, report_specs

    report = [spec.scenario() for spec in report_specs()[:2]]
    return [spec.scenario() for spec in random_scenarios(5, seed=11)] + report


def test_whole_episodes_are_recorded_the_same_with_and_without_stretches(monkeypatch):
    """Kinematic episodes run in stretches and period by period: the same records, sample for
    sample and bit for bit, the same results, and the safety filter asked the same (as many
    exact checks, as many commands covered since the last); most periods ran in stretches."""
    system = System("precise", physics="kinematic")
    stretched = 0
    run = KinematicStretch.run
    filters: list[episode.SafetyFilter] = []
    build = episode.SafetyFilter.__init__

    def counted(self, recorder):
        nonlocal stretched
        out = run(self, recorder)
        stretched += out[0]
        return out

    def kept(self, *args, **kwargs):
        build(self, *args, **kwargs)
        filters.append(self)

    monkeypatch.setattr(KinematicStretch, "run", counted)
    monkeypatch.setattr(episode.SafetyFilter, "__init__", kept)
    for scenario in _episodes():
        planned = system.plan(scenario)
        compiled = system.run(scenario, planned)
        with monkeypatch.context() as patch:
            patch.setattr(KinematicStretch, "of", classmethod(lambda cls, *args: None))
            python = system.run(scenario, planned)
        one, other = filters[-2:]
        assert (one.exact_checks, one._covered) == (other.exact_checks, other._covered)
        assert_same_episodes(compiled, python)
    assert stretched > 1000


def test_commands_the_filter_changes_are_recorded_the_same(monkeypatch):
    """A filter of its own calls (a subclass) that slows every third command it checks
    exactly (the real filter's checks, its answer changed): the stretch calls it back at
    every lapse, the command it changes in a stretch's call is the one the loop runs, and
    the records and the filter's counts are those of the periods run one by one."""
    from flyswatter.evaluation.generators import random_scenarios

    filters: list[episode.SafetyFilter] = []

    class Slowing(episode.SafetyFilter):
        def __call__(self, q, qd, dt):
            checks = self.exact_checks
            filtered = super().__call__(q, qd, dt)
            if self.exact_checks == checks:
                return filtered
            self.lapses = getattr(self, "lapses", 0) + 1
            if self not in filters:
                filters.append(self)
            if self.lapses % 3 or filtered.modified:
                return filtered
            return dataclasses.replace(filtered, qd=0.9 * filtered.qd, modified=True)

    kept = KinematicStretch.filtered
    taken = 0

    def taking(self):
        nonlocal taken
        answer = kept(self)
        taken += answer is not None
        return answer

    monkeypatch.setattr(episode, "SafetyFilter", Slowing)
    monkeypatch.setattr(KinematicStretch, "filtered", taking)
    system = System("precise", physics="kinematic")
    for spec in random_scenarios(2, seed=3):
        scenario = spec.scenario()
        planned = system.plan(scenario)
        compiled = system.run(scenario, planned)
        with monkeypatch.context() as patch:
            patch.setattr(KinematicStretch, "of", classmethod(lambda cls, *args: None))
            python = system.run(scenario, planned)
        assert compiled.filtered_periods == python.filtered_periods > 0
        assert_same_records(compiled.record, python.record)
        one, other = filters[-2:]
        assert (one.exact_checks, one._covered) == (other.exact_checks, other._covered)
    assert taken > 0  # the loop ran commands a stretch's call had filtered


def test_the_seed_contact_and_mujoco_have_no_stretches(precise):
    """Only the kinematic backend with the plate contact runs stretches."""
    plan = precise[2]
    seed = System("seed", physics="kinematic")
    safety = episode.SafetyFilter(seed.planner.monitor, self_collision=seed.planner.bodies)
    assert KinematicStretch.of(seed.controller, plan, safety, seed.physics, DT, 1.0, True) is None


@pytest.mark.parametrize(
    ("which", "value"),
    [
        ("q", np.zeros(5)),
        ("period", -1),
        ("certified_q", np.zeros(5)),
        ("slack", np.zeros(1)),
        ("gap", np.zeros(4)),
        ("ball", np.zeros(16)),
        ("ball", np.r_[3.0, np.zeros(16)]),
        ("ball", np.r_[0.5, np.zeros(16)]),
    ],
)
def test_wrong_states_are_refused(precise, which, value):
    """A wrong length, a negative period or an unknown ball state is a ValueError."""
    parts = _parts(precise, filtered=True)
    safety, world, stretch = parts.safety, parts.world, parts.stretch
    safety._certificate = safety._after(world.q)[2]
    q_c, slack, around = safety.certificate
    arguments = dict(
        q=world.q, period=0, certified_q=q_c, slack=slack, revolved=around, covered=0,
        gap=np.zeros(5), ball=world.ball_numbers(), capacity=10,
    )  # fmt: skip
    arguments[which] = value
    with pytest.raises(ValueError):
        stretch._core.run(**arguments)


def test_a_compiled_check_is_refused_with_a_callback_or_a_negative_lookahead(precise):
    """The filter's own check and a callback at once, or a negative lookahead, is a
    ValueError."""
    parts = _parts(precise, filtered=True)
    safety, world, stretch = parts.safety, parts.world, parts.stretch
    arguments = dict(
        q=world.q, period=0, certified_q=np.zeros(0), slack=np.zeros(0), revolved=np.zeros(0),
        covered=0, gap=np.zeros(5), ball=world.ball_numbers(), capacity=10,
        check=safety.compiled_check,
    )  # fmt: skip
    for wrong in ({"exact": lambda *args: None}, {"ahead": -1}):
        with pytest.raises(ValueError):
            stretch._core.run(**arguments, **wrong)
