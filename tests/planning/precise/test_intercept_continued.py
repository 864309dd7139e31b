"""Replanning while the arm moves: a committed approach cut at a time (TrajectoryHead,
head_of) and continued from the arm's state there (MovingStart, Interception.continued),
the continuation proven, run in the kinematic world and keeping its promise."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter import System
from flyswatter.errors import UnreachableError
from flyswatter.flight.base import FlyMotion
from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import intercept
from flyswatter.planning.precise.intercept import Interception
from flyswatter.planning.precise.motions import MovingStart
from flyswatter.planning.precise.replanning import HORIZON, REPLAN_LEAD, Replanning
from flyswatter.safety.promise import Departure
from flyswatter.trajectories.trajectory import ChainedTrajectory, TrajectoryHead, head_of
from helpers.flies import BASKET, constant

FLY, VELOCITY = (0.6, 0.5, 0.6), np.array([0.0, -0.3, 0.0])


@pytest.fixture(scope="module")
def system() -> System:
    return System("precise", "kinematic")


@pytest.fixture(scope="module")
def committed(system):
    scenario = constant(FLY, VELOCITY)
    planned = system.plan(scenario)
    assert planned.plan is not None, planned.refusal
    return planned.plan


def test_a_head_is_its_trajectory_until_its_end_and_held_there(committed):
    """Sampled in the compiled core and by at_time: the trajectory's own states until the
    head's end, bit for bit, and the end state after it; a chain's head keeps the whole
    pieces before the cut as they are."""
    approach = committed.motion.segments[0].trajectory
    rng = np.random.default_rng(3)
    for end in rng.uniform(0.0, approach.duration, 8):
        pieces = head_of(approach, end)
        head = ChainedTrajectory(pieces)
        assert head.duration == pytest.approx(end, abs=1e-12)
        times = np.sort(np.concatenate([rng.uniform(0.0, end, 50), [0.0, end]]))
        for got, want in zip(head.sample(times), approach.sample(times), strict=True):
            np.testing.assert_array_equal(got, want)
        for t in times[::10]:
            for got, want in zip(head.at_time(t), approach.at_time(t), strict=True):
                np.testing.assert_array_equal(got, want)
        later = head.sample(np.array([end + 0.3]))
        for got, want in zip(later, approach.sample(np.array([end])), strict=True):
            np.testing.assert_array_equal(got, want)
        assert all(isinstance(p, TrajectoryHead) for p in pieces[-1:])
    with pytest.raises(ValueError, match="inside"):
        TrajectoryHead(approach.pieces[-1] if hasattr(approach, "pieces") else approach, -1.0)


def test_a_continuation_keeps_the_committed_motion_until_it_takes_effect(system, committed):
    """A fly that turns (the same start, another velocity from the start): the plan that
    continues the committed one at t_e runs the committed approach until t_e bit for bit,
    is continuous there in q, qd and qdd, meets the turned fly on its path at its contact,
    and its episode against that fly keeps the whole promise."""
    turned = constant(FLY, VELOCITY + np.array([0.0, 0.0, 0.08]))
    approach = committed.motion.segments[0].trajectory
    effect = 0.5 * committed.contact_time
    start = MovingStart.of(approach, effect, committed.contact_time)
    plan = Interception(system.planner).continued(turned, turned.impact, start)
    assert plan.diagnostics.approach == "continued"
    new = plan.motion.segments[0].trajectory
    times = np.linspace(0.0, effect, 40, endpoint=False)
    for got, want in zip(new.sample(times), approach.sample(times), strict=True):
        np.testing.assert_array_equal(got, want)
    before = approach.at_time(effect)
    after = new.at_time(effect)
    for a, b in zip(before, after, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
    dt = system.planner.config.control_period
    assert (plan.contact_time / dt - 0.5) % 1.0 == pytest.approx(0.0, abs=1e-6)
    result = system.run(turned, plan)
    assert result.departures == [], result.departure_sizes
    assert result.status == "landed" and result.in_basket
    record = result.record
    touched = record.ball_pos[record.contact_index]
    path = turned.motion.state(float(record.t[record.contact_index]))[0]
    np.testing.assert_allclose(touched, path, rtol=0, atol=1e-12)


def test_a_continuation_too_late_to_make_is_refused(system, committed):
    """From a moment just before the committed contact, a fly far off the committed aim
    cannot be met: refused as no interception from the motion under way."""
    far = constant((0.9, -0.4, 0.9), VELOCITY)
    approach = committed.motion.segments[0].trajectory
    effect = committed.contact_time - 0.01
    start = MovingStart.of(approach, effect, committed.contact_time)
    interception = Interception(system.planner)
    # aims only up to the committed contact + 0.05 s: the arm cannot be there so soon
    with (
        pytest.raises(UnreachableError, match="from the motion under way") as refused,
        pytest.MonkeyPatch.context() as patch,
    ):
        patch.setattr(intercept, "HORIZON", committed.contact_time + 0.05)
        interception.continued(far, far.impact, start)
    assert refused.value.numbers["aims"] >= 1


def test_continuations_stay_within_the_limits_their_proofs_assume(system, committed):
    """From several instants of the committed approach (a re-timed one accelerates beyond
    the planning limits): every proven continuation's new piece keeps the planning speeds
    and the acceleration bound it carries (the proofs' own), and its episode keeps the
    whole promise against the fly it was planned for."""
    approach = committed.motion.segments[0].trajectory
    planner = system.planner
    assert committed.diagnostics.timing == "torque-limited"  # it accelerates beyond Ruckig's
    kept, raised = 0, 0
    for share, lift in ((0.15, 0.05), (0.25, -0.05), (0.3, 0.1), (0.45, 0.0), (0.55, 0.03)):
        turned = constant(FLY, VELOCITY + np.array([0.0, 0.0, lift]))
        effect = share * committed.contact_time
        start = MovingStart.of(approach, effect, committed.contact_time)
        try:
            plan = Interception(planner).continued(turned, turned.impact, start)
        except UnreachableError:
            continue
        rest = plan.motion.segments[0].trajectory.pieces[-1]
        speed, acceleration = rest.peak_rates()
        assert np.all(speed <= planner.limits.velocity * (1 + 1e-12))
        assert np.all(acceleration <= rest.acceleration_limit * (1 + 1e-12))
        assert np.all(rest.acceleration_limit >= planner.limits.acceleration)
        raised += bool(np.any(rest.acceleration_limit > planner.limits.acceleration * 1.001))
        result = system.run(turned, plan, record=False)
        assert result.departures == [], (share, result.departure_sizes)
        kept += 1
    assert kept >= 3 and raised >= 1, (kept, raised)


class TurningFly(FlyMotion):
    """A fly that flies straight, then, from ``turn`` [s] on, straight on another heading
    (a saccade of no duration): seen by the flight IMM, as a levy fly is."""

    kind = "levy"

    def __init__(self, start, before, after, turn: float) -> None:
        self.start, self.turn = np.asarray(start, float), float(turn)
        self.before, self.after = np.asarray(before, float), np.asarray(after, float)

    def state(self, t):
        times = np.asarray(t, float)
        tau = times[..., None]
        first = self.start + self.before * tau
        second = self.start + self.before * self.turn + self.after * (tau - self.turn)
        turned = tau > self.turn
        position = np.where(turned, second, first)
        velocity = np.where(turned, self.after, self.before) * np.ones_like(tau)
        return position, velocity

    def speed_bound(self, t, dt):
        return float(max(np.linalg.norm(self.before), np.linalg.norm(self.after)))


def test_a_fly_that_turns_after_the_arm_left_is_met_by_a_continuation(system):
    """The fly turns after the committed plan has left the start pose: a later step sees it
    drift from the aim and commits a continuation, which the episode runs against the
    true (turned) fly with the safety part of the promise kept."""
    motion = TurningFly(FLY, VELOCITY, VELOCITY + np.array([0.0, 0.0, 0.12]), turn=0.5)
    scenario = Scenario(FLY, BASKET, motion=motion)
    sensor = Sensor(dropout=0.0)
    observations = sensor.observe(motion, HORIZON, seed=2)
    replanned = Replanning(system.planner).plan(
        scenario, scenario.impact, observations, sensor.noise
    )
    assert replanned.plan is not None, replanned.refusal
    later = [call for call in replanned.sightings.calls
             if call.committed and call.effect > replanned.departure]  # fmt: skip
    assert later, [(c.effect, c.committed) for c in replanned.sightings.calls]
    plan = replanned.plan
    assert plan.diagnostics.approach == "continued"
    # every call after the departure took effect at least the lead before the contact of
    # the plan then in force
    in_force = None
    for call in replanned.sightings.calls:
        if in_force is not None and call.effect > replanned.departure:
            assert call.effect <= in_force - REPLAN_LEAD
        if call.committed:
            in_force = call.contact_time
    pieces = plan.motion.segments[0].trajectory.pieces
    assert any(isinstance(piece, TrajectoryHead) for piece in pieces)
    result = system.run(scenario, plan, record=False)
    safety = {Departure.SPEED, Departure.TORQUE, Departure.GROUND, Departure.BASE,
              Departure.SELF, Departure.STOPPED}  # fmt: skip
    assert not safety & set(result.departures), result.departure_sizes
    assert result.impacts == 1 and result.in_basket, result.departure_sizes
