"""The motion check's torque peak in the compiled core (``InverseDynamics.command_peak``)
against the reference (the timeline sampled and differenced in NumPy, the inverse dynamics
of every control period): random timelines, the bounds of random boxes of states, the
best-first search on random batches, and its errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flyswatter.config import UR10, WORLD, PreciseConfig
from flyswatter.model.dynamics import _compiled_core
from flyswatter.model.robot import SwatterRobot
from flyswatter.safety.interval_proof import Motion, Timeline
from flyswatter.trajectories.ruckig_motion import (
    KinematicLimits,
    TrajectoryError,
    time_optimal,
    time_optimal_stop,
)
from reference import torques as reference

TIMELINES = 10_000  # random commanded motions compared with the reference
VARIANTS = 4  # of each random timeline: control periods and hit velocities
BOXES = 10_000  # random boxes of states whose bounds are checked
TOLERANCE = 1e-12  # [N m / N m]
LIMITS = np.asarray(UR10.joint_torque)
PERIOD = WORLD.control_period
MARGIN = 0.995  # the motion check's TORQUE_MARGIN


@pytest.fixture(scope="module")
def robot() -> SwatterRobot:
    return SwatterRobot()


@pytest.fixture(scope="module")
def core(robot):
    return _compiled_core().CommandTorques(robot.dynamics._core)


def _limits(rng) -> KinematicLimits:
    """The planning limits, their accelerations and jerks scaled by 0.3 to 3 (some motions
    then pass the torque limits)."""
    config = PreciseConfig().limits
    scale = rng.uniform(0.3, 3.0)
    return KinematicLimits(
        velocity=np.asarray(UR10.speed) * config.speed_margin,
        acceleration=np.asarray(config.max_acceleration) * scale,
        jerk=np.asarray(config.max_jerk) * scale,
    )


def _random_timeline(rng) -> tuple[Timeline, np.ndarray]:
    """A short hit: from rest at a random pose to a random hit state up to 0.4 rad away
    (the hit velocity up to half the speeds, zero for a quarter of them), braked, and back;
    and its hit velocity."""
    while True:
        limits = _limits(rng)
        q_start = rng.uniform(-3.0, 3.0, 6)
        q_hit = q_start + rng.uniform(-0.4, 0.4, 6)
        qd_hit = rng.uniform(-0.5, 0.5, 6) * limits.velocity * (rng.uniform() > 0.25)
        try:
            approach = time_optimal(q_start, np.zeros(6), q_hit, qd_hit, limits)
            brake = time_optimal_stop(q_hit, qd_hit, limits)
            stop = brake.at_time(brake.duration)[0]
            back = time_optimal(stop, np.zeros(6), q_start, np.zeros(6), limits)
        except TrajectoryError:
            continue
        return Timeline(Motion(approach, brake, back)), qd_hit


def _arguments(timeline: Timeline, period: float) -> tuple[int, int]:
    """(periods, the contact's period), as the motion check gives them."""
    return math.ceil(timeline.end / period) + 1, int(timeline.contact // period)


def test_commands_are_the_references_bit_for_bit(robot, core):
    """On random timelines and periods: the states the torques are measured at are those of
    the reference's command sequence (q[1:], qd[1:], the differences), to the last bit."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        timeline, qd_hit = _random_timeline(rng)
        period = PERIOD * rng.choice([0.5, 1.0, 3.0])
        q, qd, t = reference.timeline_commands(timeline, period, qd_hit)
        got = core.commands(timeline.compiled(), period, *_arguments(timeline, period), qd_hit)
        expected = (q[1:], qd[1:], np.diff(qd, axis=0) / np.diff(t)[:, None])
        for array, wanted in zip(got, expected, strict=True):
            assert np.array_equal(array, wanted)


def test_peak_is_the_references_on_random_timelines(robot, core):
    """10,000 random commanded motions (2,500 timelines, each at the control period with
    its hit velocity and at three random periods and hit velocities; some above the torque
    margin): the compiled peak is the reference's (every period evaluated) to 1e-12, and
    the check's verdict the same."""
    rng = np.random.default_rng(7)
    above = evaluated = periods = 0
    for _ in range(TIMELINES // VARIANTS):
        timeline, qd_hit = _random_timeline(rng)
        for variant in range(VARIANTS):
            period = PERIOD if variant == 0 else PERIOD * rng.choice([0.5, 2.0, 4.0])
            hit = qd_hit if variant == 0 else rng.uniform(-1.0, 1.0, 6) * UR10.speed
            expected = reference.timeline_peak_torque_ratio(robot, timeline, period, hit)
            n, contact = _arguments(timeline, period)
            got = robot.dynamics.command_peak(timeline.compiled(), period, n, contact, hit)
            assert got == pytest.approx(expected, rel=TOLERANCE, abs=TOLERANCE)
            assert (got <= MARGIN) == (expected <= MARGIN)
            above += expected > MARGIN
            periods += n
            evaluated += core.peak(timeline.compiled(), period, n, contact, hit)[1]
    assert 0 < above < TIMELINES  # both verdicts were compared
    assert evaluated < periods / 2  # the bounds spared most of the inverse dynamics


def test_bounds_hold_at_every_state_of_their_box(robot, core):
    """10,000 random boxes, of widths from a point to a wide span: the bound of each joint
    is at least |tau_i| / limit_i at the box's states and at random corners of it; a
    box of one state is bounded to within 1e-6 of its torques."""
    rng = np.random.default_rng(11)
    model = robot.model
    for k in range(BOXES):
        centre_q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        centre_qd = rng.uniform(-1.0, 1.0, 6) * UR10.speed
        centre_qdd = rng.uniform(-30.0, 30.0, 6)
        width = 0.0 if k % 10 == 0 else 10.0 ** rng.uniform(-4, 0)
        spread = np.array([0.1, 1.0, 20.0]) * width
        states = [
            centre + rng.uniform(-s, s, (8, 6))
            for centre, s in zip((centre_q, centre_qd, centre_qdd), spread, strict=True)
        ]
        bound = core.bound(*states)
        # random corners of the box as well as the states that span it
        corners = [
            np.where(rng.uniform(size=(16, 6)) < 0.5, x.min(axis=0), x.max(axis=0)) for x in states
        ]
        for batch in (states, corners):
            ratios = np.abs(robot.dynamics.torques(*batch)) / LIMITS
            assert np.all(ratios.max(axis=0) <= bound)
            if width == 0.0:  # the box is one state
                assert np.all(bound - ratios.max(axis=0) <= 1e-6)


def test_states_beyond_the_bounded_ranges_are_not_bounded(core):
    """A speed above 100 rad/s, an acceleration above 1e4 rad/s^2, an angle above 1e3 rad
    or a NaN: no bound is proven (inf), so those states are evaluated exactly."""
    state = [np.full((2, 6), 0.1) for _ in range(3)]
    assert np.all(np.isfinite(core.bound(*state)))
    for which, value in ((0, 2e3), (1, 150.0), (2, 2e4), (1, np.nan)):
        beyond = [x.copy() for x in state]
        beyond[which][1, 2] = value
        assert np.all(np.isinf(core.bound(*beyond)))


def test_peak_of_any_batch_is_the_exact_peak(robot, core):
    """Smooth batches (a timeline's commands), random ones (which the bounds hardly prune)
    and batches with a NaN or a huge state: the best-first peak is InverseDynamics.peak's
    ratio, to the last bit, NaN included."""
    rng = np.random.default_rng(13)
    for k in range(400):
        if k % 2:
            timeline, qd_hit = _random_timeline(rng)
            states = core.commands(
                timeline.compiled(), PERIOD, *_arguments(timeline, PERIOD), qd_hit
            )
        else:
            n = int(rng.integers(0, 200))
            states = tuple(rng.uniform(-3.0, 3.0, (n, 6)) * s for s in (1.0, 2.0, 20.0))
        states = [np.array(x) for x in states]
        if k % 7 == 0 and len(states[0]):
            row, joint = int(rng.integers(len(states[0]))), int(rng.integers(6))
            states[int(rng.integers(3))][row, joint] = rng.choice([np.nan, 1e300, -np.inf])
        got, evaluated, _ = core.peak_of(*states)
        expected = robot.dynamics.peak(*states).ratio if len(states[0]) else 0.0
        assert got == expected or (math.isnan(got) and math.isnan(expected))
        assert evaluated <= len(states[0])


def test_a_search_that_stops_above_a_limit_gives_the_peak_or_a_ratio_above_the_limit(robot, core):
    """10,000 random commanded motions, each with a limit drawn around its exact peak (below
    it, at it or above it): the search that stops at the first ratio above the limit gives
    the exact peak when the peak is within the limit, and otherwise a ratio above the limit
    and at most the peak (the check's verdict, peak <= limit, is the same), evaluating no
    more states than the whole search."""
    rng = np.random.default_rng(19)
    commands = robot.dynamics
    stopped = 0
    for _ in range(TIMELINES // VARIANTS):
        timeline, qd_hit = _random_timeline(rng)
        n, contact = _arguments(timeline, PERIOD)
        peak, evaluated, _ = core.peak(timeline.compiled(), PERIOD, n, contact, qd_hit)
        for limit in (peak * rng.uniform(0.5, 1.0), peak, peak * rng.uniform(1.0, 1.5), MARGIN):
            got = commands.command_peak(timeline.compiled(), PERIOD, n, contact, qd_hit, limit)
            fewer = core.peak(timeline.compiled(), PERIOD, n, contact, qd_hit, limit)
            assert fewer[0] == got and fewer[1] <= evaluated
            if peak <= limit:
                assert got == peak
            else:
                assert limit < got <= peak
                stopped += fewer[1] < evaluated
    assert stopped > TIMELINES // VARIANTS // 2  # most searches above their limit stop early


def test_a_hit_velocity_that_is_not_a_number_makes_the_peak_nan(robot):
    """A NaN in the hit velocity gives a NaN peak, as the reference's."""
    timeline, _ = _random_timeline(np.random.default_rng(17))
    qd_hit = np.full(6, np.nan)
    n, contact = _arguments(timeline, PERIOD)
    assert math.isnan(robot.dynamics.command_peak(timeline.compiled(), PERIOD, n, contact, qd_hit))
    assert math.isnan(reference.timeline_peak_torque_ratio(robot, timeline, PERIOD, qd_hit))


@pytest.mark.parametrize(
    ("period", "periods", "contact", "joints", "message"),
    [
        (0.0, 10, 0, 6, "control period"),
        (math.nan, 10, 0, 6, "control period"),
        (PERIOD, 0, 0, 6, "contact"),
        (PERIOD, 10, 10, 6, "contact"),
        (PERIOD, 10, -1, 6, "contact"),
        (PERIOD, 10, 0, 5, "qd_hit"),
    ],
)
def test_wrong_arguments_are_value_errors(core, period, periods, contact, joints, message):
    """A period that is not positive, a contact outside the periods or a hit velocity of
    other joints: a ValueError saying which, never a read out of bounds."""
    timeline, _ = _random_timeline(np.random.default_rng(19))
    for method in (core.peak, core.commands):
        with pytest.raises(ValueError, match=message):
            method(timeline.compiled(), period, periods, contact, np.zeros(joints))


def test_batches_of_other_shapes_are_value_errors(core):
    """States of other joints or of unequal lengths: a ValueError."""
    good = np.zeros((4, 6))
    for q, qd, qdd in ((np.zeros((4, 5)), good, good), (good, np.zeros((3, 6)), good)):
        for method in (core.peak_of, core.bound):
            with pytest.raises(ValueError, match="arrays of one n"):
                method(q, qd, qdd)
