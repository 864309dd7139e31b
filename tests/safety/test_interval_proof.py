"""Conservative advancement (flyswatter.safety.interval_proof): clearances proven over whole
intervals of a planned motion. The check's own clearances by the compiled proofs
(MotionCheck.prove); the refinement's rules, on hand-made clearances, by the reference loop
that the compiled one is compared with (test_interval_proof_compiled.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from flyswatter.model import ur_kinematics
from flyswatter.model.geometry import T_TOOL0_TIP, plate_ball_distance
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.verdicts import Proven
from flyswatter.safety.interval_proof import (
    Motion,
    Samples,
    Timeline,
    acceleration_bound,
)
from flyswatter.trajectories.ruckig_motion import time_optimal, time_optimal_stop
from flyswatter.trajectories.trajectory import ChainedTrajectory
from helpers.motions import assert_proof_brackets_the_plate_distance, rest_to_rest
from reference.interval_proof import Clearance, IntervalProof
from reference.motion_check import SampleRuns

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """Its checker (the proof, the bodies, the clearances) and limits."""
    return PrecisePlanner()


@pytest.mark.parametrize("seed", range(4))
def test_interval_proof_agrees_with_dense_sampling(planner, seed):
    """On random motions past a fixed point, the proof of "the plate stays farther than
    m from it" fails whenever a 0.1 ms sampling finds it nearer (the proof cannot miss),
    and succeeds with 1 mm to spare."""
    rng = np.random.default_rng(seed)
    checker, limits = planner.checker, planner.limits
    q0 = Q + rng.uniform(-0.3, 0.3, 6)
    q1 = q0 + rng.uniform(-1.0, 1.0, 6)
    motion = rest_to_rest(limits, q0, q1, q0)
    timeline = Timeline(motion)
    k = int(rng.integers(len(np.arange(0.0, timeline.end, 1e-4))))
    assert_proof_brackets_the_plate_distance(checker, timeline, k)


def test_timeline_holds_the_start_pose_after_the_return(planner):
    """After the return the arm rests where it ended, with zero velocity."""
    motion = rest_to_rest(planner.limits, Q, Q + 0.2, Q)
    timeline = Timeline(motion)
    q, qd = timeline.state(np.array([timeline.end + 0.5, timeline.end + 3.0]))
    np.testing.assert_allclose(q, np.repeat(Q[None], 2, axis=0), atol=1e-9)
    assert not np.any(qd)


# --- adversarial soundness: the fewest samples, rest-to-rest and at full speed ----------
#
# A proof may refuse a safe motion, never accept an unsafe one. Each motion is handed to
# it with two or three samples only, and its verdict is compared with the clearance
# evaluated every 0.1 ms: with the margin just above that dense minimum (an unsafe
# motion) it must refuse; with the margin below, it may go either way. (Any exact value
# at a sample bounds the true minimum from above, so a sparser dense sampling is still a
# fair test, only a less sharp one.)

DENSE_STEP = 1e-4  # [s]
SELF_STRIDE = 10  # dense steps between exact self-distances (coal's GJK, every 1 ms)
GROUND_DOWN = Q + np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])  # the plate 8 cm in the ground


def _motion(limits, rng: np.random.Generator, full_speed: bool) -> Motion:
    """An out-and-back: rest, a hit state (at rest, or with every joint at 60-95% of its
    speed limit), the brake, back to the start."""
    q0 = Q + rng.uniform(-0.3, 0.3, 6)
    q_hit = q0 + rng.uniform(-1.0, 1.0, 6)
    speed = np.asarray(limits.velocity) * rng.uniform(0.6, 0.95, 6) * rng.choice([-1, 1], 6)
    qd_hit = speed if full_speed else np.zeros(6)
    zero = np.zeros(6)
    brake = time_optimal_stop(q_hit, qd_hit, limits)
    q_stop = brake.at_time(brake.duration)[0]
    return Motion(
        time_optimal(q0, zero, q_hit, qd_hit, limits),
        brake,
        time_optimal(q_stop, zero, q0, zero, limits),
    )


def _sample_times(timeline: Timeline, rng: np.random.Generator, count: int, ends: bool):
    """``count`` sample times: the motion's ends (and the contact), or random instants."""
    if ends:
        times = [0.0, timeline.contact, timeline.end][:: 2 if count == 2 else 1]
    else:
        times = np.sort(rng.uniform(0.0, timeline.end, count))
    return np.asarray(times, float)


def _dense(timeline: Timeline, times: np.ndarray) -> dict[str, np.ndarray]:
    """The link placements every DENSE_STEP over the samples' span."""
    dense = np.append(np.arange(times[0], times[-1], DENSE_STEP), times[-1])
    return ur_kinematics.link_placements(timeline.state(dense)[0])


def _moving_ground_columns(monitor) -> list[int]:
    """The ground objects whose height a motion changes (the shoulder turns in place)."""
    return [k for k, name in enumerate(monitor.ground_names) if name != "shoulder_link_0"]


def _dense_self_minimum(bodies, placements: np.ndarray) -> float:
    """The exact smallest hull distance over every pair and placement (branch and bound
    on the capsules, which never exceed it)."""
    capsules = bodies.capsule_distances(placements)
    best = np.inf
    for flat in np.argsort(capsules, axis=None):
        n, p = np.unravel_index(flat, capsules.shape)
        if capsules[n, p] >= best:
            break
        best = min(best, bodies.pair_distance(placements[n], int(p)))
    return best


def _verdict(checker, kind: str, timeline: Timeline, times: np.ndarray, margin_offset: float):
    """(the proof's verdict, the dense minimum, the margin) for one clearance of the check."""
    bodies, monitor = checker.bodies, checker.monitor
    samples = Samples.of(timeline, times, bodies)
    links = _dense(timeline, times)
    columns, ball = None, ()
    if kind == "ground":
        proven, columns = Proven.GROUND, _moving_ground_columns(monitor)
        true_min = float(monitor.ground_heights(links)[:, columns].min())
    elif kind == "base":
        proven = Proven.BASE
        true_min = float(monitor.base_clearances(links).min())
    elif kind == "self":
        proven = Proven.SELF
        every = {name: T[::SELF_STRIDE] for name, T in links.items()}
        true_min = _dense_self_minimum(bodies, bodies.placements(every))
    else:  # the waiting ball 6 cm off the plate's face at the span's middle
        tip = ur_kinematics.forward_kinematics(timeline.state([times.mean()])[0])[0] @ T_TOOL0_TIP
        fly = tip[:3, 3] + 0.06 * tip[:3, 0]
        proven, columns, ball = Proven.WAITING_BALL, [checker.plate], (fly,)
        tips = links["tool0"] @ T_TOOL0_TIP
        true_min = float(plate_ball_distance(fly, tips[:, :3, :3], tips[:, :3, 3]).min())
    margin = true_min + margin_offset
    failure, _ = checker.prove(proven, timeline, samples, margin, columns, ball)
    return failure, true_min, margin


@settings(max_examples=12, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    kind=st.sampled_from(["ground", "base", "self", "plate"]),
    full_speed=st.booleans(),
    count=st.sampled_from([2, 3]),
    ends=st.booleans(),
    margin_offset=st.floats(-3e-3, 3e-3),
)
def test_a_proof_from_the_fewest_samples_never_accepts_an_unsafe_motion(
    planner, seed, kind, full_speed, count, ends, margin_offset
):
    """Given two or three samples of a motion (at rest or at full speed), a clearance proof
    that accepts it is right: the 0.1 ms minimum of that clearance is above the margin."""
    rng = np.random.default_rng(seed)
    timeline = Timeline(_motion(planner.limits, rng, full_speed))
    times = _sample_times(timeline, rng, count, ends)
    failure, true_min, margin = _verdict(planner.checker, kind, timeline, times, margin_offset)
    event("accepted" if failure is None else "refused")
    if failure is None:
        assert true_min >= margin, (kind, true_min, margin)
    else:
        assert times[0] <= failure <= times[-1]


@pytest.mark.parametrize("kind", ["ground", "base", "self", "plate"])
@pytest.mark.parametrize("full_speed", [False, True])
def test_a_proof_from_its_two_end_samples_refuses_just_above_the_minimum(planner, kind, full_speed):
    """Two samples, the motion's ends: the proof of each clearance refuses a margin 0.1 mm
    above the 0.1 ms minimum, and proves one 3 mm below it."""
    rng = np.random.default_rng(7)
    timeline = Timeline(_motion(planner.limits, rng, full_speed))
    times = np.array([0.0, timeline.end])
    assert _verdict(planner.checker, kind, timeline, times, 1e-4)[0] is not None
    assert _verdict(planner.checker, kind, timeline, times, -3e-3)[0] is None


def test_ground_proof_from_two_resting_samples_refuses_a_dip_into_the_ground(planner):
    """Out and back, 8 cm into the ground and out, handed to the ground proof as its two
    resting ends (every moving object 5 cm clear there): refused, at the dip."""
    checker = planner.checker
    motion = rest_to_rest(planner.limits, Q, GROUND_DOWN, Q)
    timeline = Timeline(motion)
    samples = Samples.of(timeline, np.array([0.0, timeline.end]), checker.bodies)
    columns, margin = _moving_ground_columns(checker.monitor), checker.config.margins.ground
    failure, minimum = checker.prove(Proven.GROUND, timeline, samples, margin, columns)
    assert minimum > 0.05
    assert failure is not None
    assert abs(failure - timeline.contact) < 0.1


# --- the pieces of a proof: acceleration bounds, the timeline, samples, sharpening -------


class _Bounded:
    """A trajectory that brings its own bound on |qdd| (as a re-timed path does)."""

    def __init__(self, trajectory, bound) -> None:
        self.trajectory, self.bound = trajectory, np.asarray(bound, float)
        self.duration = trajectory.duration

    def acceleration_bound(self) -> np.ndarray:
        return self.bound

    def sample(self, times):
        return self.trajectory.sample(times)

    def at_time(self, t):
        return self.trajectory.at_time(t)


def test_an_acceleration_bound_is_the_trajectorys_own_the_chains_largest_or_the_limits(
    planner,
):
    """A re-timed path gives its own bound (never below zero), a chain the largest of its
    pieces', a Ruckig trajectory the planning limits."""
    limits = np.asarray(planner.limits.acceleration, float)
    ruckig = rest_to_rest(planner.limits, Q, Q + 0.2, Q).approach
    own = np.array([-1.0, 2.0, 30.0, 0.5, 0.0, 7.0])
    np.testing.assert_array_equal(acceleration_bound(ruckig, limits), limits)
    np.testing.assert_array_equal(acceleration_bound(_Bounded(ruckig, own), limits), own.clip(0))
    chain = ChainedTrajectory((ruckig, _Bounded(ruckig, own)))
    np.testing.assert_array_equal(acceleration_bound(chain, limits), np.maximum(limits, own))


def test_an_interval_takes_the_bounds_of_the_pieces_it_overlaps(planner):
    """[t0, t1] gets the largest bound of the pieces it touches (an end on a boundary
    touches both pieces), zero at rest after the end; the peak is the largest of all."""
    limits = np.asarray(planner.limits.acceleration, float)
    plain = rest_to_rest(planner.limits, Q, Q + 0.2, Q)
    approach, back = limits * [3, 1, 1, 1, 1, 1], limits * [1, 2, 1, 1, 1, 1]
    timeline = Timeline(
        Motion(
            _Bounded(plain.approach, approach),
            time_optimal_stop(Q + 0.2, np.full(6, 0.5), planner.limits),  # a real brake
            _Bounded(plain.back, back),
        )
    )
    brake, rest = timeline.pieces[1][0], timeline.pieces[2][0]
    assert 0.0 < timeline.contact == brake < rest < timeline.end
    middle = 0.5 * (brake + rest)
    intervals = {
        (0.0, 0.5 * brake): approach,
        (brake, middle): np.maximum(approach, limits),  # starts on the contact
        (0.9 * brake, brake): np.maximum(approach, limits),  # ends on it
        (middle, 0.5 * (middle + rest)): limits,  # inside the brake only
        (middle, rest): np.maximum(limits, back),  # ends on the return's start
        (rest, timeline.end): np.maximum(limits, back),
        (timeline.end + 1.0, timeline.end + 2.0): np.zeros(6),
    }
    t0, t1 = (np.array(ends) for ends in zip(*intervals, strict=True))
    np.testing.assert_array_equal(
        timeline.acceleration(t0, t1, limits), np.array(list(intervals.values()))
    )
    np.testing.assert_array_equal(
        timeline.peak_acceleration(limits), np.maximum(np.maximum(approach, limits), back)
    )


def test_samples_where_a_mask_holds_are_those_samples(planner):
    """Selecting samples keeps their times, speeds, link and body placements together."""
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.2, Q))
    times = np.linspace(0.0, timeline.end, 5)
    mask = np.array([True, False, True, True, False])
    bodies = planner.checker.bodies
    some, direct = (
        Samples.of(timeline, times, bodies).where(mask),
        Samples.of(timeline, times[mask], bodies),
    )
    np.testing.assert_array_equal(some.t, direct.t)
    np.testing.assert_array_equal(some.qd, direct.qd)
    np.testing.assert_array_equal(some.placements, direct.placements)
    np.testing.assert_array_equal(some.links, direct.links)
    assert some.links.shape == (3, 7, 4, 4)


@pytest.mark.parametrize("seed", range(6))
def test_sample_runs_give_the_samples_of_all_the_times_at_once(planner, seed):
    """The reference check's runs (the compiled check takes the same): spans asked in any
    order, each sampling only the times not yet taken, hold the very numbers of sampling
    every time at once (each sample is of its own instant)."""
    rng = np.random.default_rng(seed)
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + rng.uniform(-0.5, 0.5, 6), Q))
    times = np.unique(rng.uniform(0.0, timeline.end + 1.0, 60))
    bodies = planner.checker.bodies
    whole = Samples.of(timeline, times, bodies)
    runs = SampleRuns(timeline, times, bodies)
    for _ in range(8):
        bounds = np.sort(rng.uniform(-0.1, timeline.end + 1.1, 2))
        start, stop = runs.since(bounds[0]), runs.upto(bounds[1])
        span = runs.span(start, stop)
        mask = (times >= bounds[0]) & (times <= bounds[1])
        expected = whole.where(mask)
        for field in ("t", "qd", "links", "placements"):
            np.testing.assert_array_equal(getattr(span, field), getattr(expected, field))
    assert len(runs.span(0, len(times) + 5).t) == len(times)


def _reference(checker) -> IntervalProof:
    """The reference refinement loop, on the checker's bodies and acceleration bound."""
    return IntervalProof(checker.bodies, checker.acceleration)


def _clock(margin: float, exact=None, loose=None) -> Clearance:
    """A clearance whose value at a sample is its time [s as m], changing by 1 m per radian
    of joint 1 in the proof's rate bound, with exact values if given."""
    return Clearance(
        margin=margin,
        rates=np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]]),
        gaps=lambda samples: samples.t[:, None].copy(),
        exact=exact,
        loose=loose,
    )


def test_one_sample_below_the_margin_fails_there_and_no_samples_prove_nothing_wrong(planner):
    """A single sample is checked like any other (the margin itself allowed, the columns
    asked for only); an empty set has nothing to refuse."""
    checker = planner.checker
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.2, Q))
    one = Samples.of(timeline, np.array([0.25]), checker.bodies)
    assert _reference(checker).prove(timeline, _clock(0.5), one) == 0.25
    assert _reference(checker).prove(timeline, _clock(0.1), one) is None
    assert _reference(checker).prove(timeline, _clock(0.25), one) is None  # the margin is allowed
    two = dataclasses.replace(  # only the columns asked for are proven
        _clock(0.1),
        rates=np.zeros((2, 6)),
        gaps=lambda samples: np.column_stack([samples.t, samples.t - 1.0]),
    )
    assert _reference(checker).prove(timeline, two, one, columns=[0]) is None
    assert _reference(checker).prove(timeline, two, one) == 0.25
    none = Samples.of(timeline, np.zeros(0), checker.bodies)
    assert _reference(checker).prove(timeline, _clock(0.5), none) is None


def test_a_clearance_that_cannot_be_measured_is_not_proven(planner):
    """A NaN clearance, at a sample or between two (a NaN rate), fails where it is."""
    checker = planner.checker
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.2, Q))
    samples = Samples.of(timeline, np.array([0.1, 0.2, 0.3]), checker.bodies)
    at_sample = dataclasses.replace(
        _clock(0.0), gaps=lambda s: np.where(s.t[:, None] == 0.2, np.nan, 1.0)
    )
    assert _reference(checker).prove(timeline, at_sample, samples) == 0.2
    between = dataclasses.replace(_clock(0.0), rates=np.full((1, 6), np.nan),
                                  gaps=lambda s: np.ones((len(s.t), 1)))  # fmt: skip
    assert (
        _reference(checker).prove(timeline, between, samples) == 0.1
    )  # the first interval's start


def test_loose_bounds_are_sharpened_by_exact_values_at_their_own_times(planner):
    """Where a loose bound is below the margin, the exact value at that sample's time
    decides; without exact values there is nothing to sharpen, and the error says so."""
    checker = planner.checker
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.2, Q))
    samples = Samples.of(timeline, np.array([0.5, 0.6]), checker.bodies)
    asked = []

    def exact(times, placements, columns):
        assert len(placements) == len(times) == len(columns)
        asked.extend(zip(times.tolist(), columns.tolist(), strict=True))
        return times + 1.0  # the loose bound is 1 m below the exact value

    loose = dataclasses.replace(_clock(1.2, exact), gaps=lambda s: s.t[:, None] - 0.5)
    assert _reference(checker).prove(timeline, loose, samples) is None
    assert sorted(asked)[0] == (0.5, 0)
    with pytest.raises(
        ValueError, match=r"^a clearance without exact values has no bounds to sharpen$"
    ):
        IntervalProof._tighten(
            _clock(1.0), [0], np.zeros((1, 1)), np.zeros((1, 1), bool), np.zeros(1),
            samples.placements, np.ones((1, 1), bool),
        )  # fmt: skip


def _counted(clearance: Clearance) -> tuple[Clearance, list[int]]:
    """The clearance, and a list that grows by the number of samples at each evaluation."""
    calls: list[int] = []

    def gaps(samples):
        calls.append(len(samples.t))
        return clearance.gaps(samples)

    return dataclasses.replace(clearance, gaps=gaps), calls


@pytest.mark.parametrize("case", ["moving", "at rest", "with a ball"])
def test_an_interval_is_proven_from_its_ends_exactly_when_its_bound_clears_the_margin(
    planner, case
):
    """The bound of an interval is min(g0, g1, (g0 + g1 - r h) / 2), r the rates times the
    mean end speeds plus half the acceleration bound times h (none at rest after the end),
    plus the ball's speed bound on the interval: a margin just below it is proven from the
    two ends, one just above needs a split."""
    proof = _reference(planner.checker)
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.4, Q))
    at_rest = case == "at rest"
    a, b = (timeline.end, timeline.end + 1.0) if at_rest else (0.3, 0.4) * np.array(timeline.end)
    samples = Samples.of(timeline, np.array([a, b]), planner.checker.bodies)
    h, v = b - a, np.abs(samples.qd)
    acceleration = timeline.acceleration(np.array([a]), np.array([b]), proof.acceleration)[0]
    rate = 0.5 * (v[0, 0] + v[1, 0]) + (0.0 if at_rest else 0.5 * acceleration[0] * h)
    ball_speed = None
    if case == "with a ball":  # [m/s], a bound that depends on both ends of the interval

        def ball_speed(t0, t1):
            return 1.0 + t0 + 2.0 * t1

        rate += 1.0 + a + 2.0 * b
    lower = min(1.0, 0.5 * (2.0 - rate * h))
    assert (lower == 1.0) == at_rest
    cases = ((lower - 1e-9, False),) if at_rest else ((lower - 1e-9, False), (lower + 1e-9, True))
    for margin, splits in cases:  # (at rest, a margin above 1 m is below the samples)
        level = dataclasses.replace(
            _clock(margin), gaps=lambda s: np.ones((len(s.t), 1)), ball_speed=ball_speed
        )
        counted, calls = _counted(level)
        proof.prove(timeline, counted, samples)
        assert (len(calls) > 1) == splits, (margin, lower, calls)


def test_an_interval_that_cannot_be_proven_fails_at_the_shortest_unproven_interval(planner):
    """A clearance exactly at its margin, changing: no split proves it; once an interval is
    shorter than MIN_INTERVAL the proof fails there (in the shorter of two intervals)."""
    proof = _reference(planner.checker)
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.4, Q))
    a = 0.3 * timeline.end
    times = np.array([a, a + 2e-5, a + 3e-5])  # the second interval half the first
    samples = Samples.of(timeline, times, planner.checker.bodies)
    level = dataclasses.replace(_clock(1.0), gaps=lambda s: np.ones((len(s.t), 1)))
    failure = proof.prove(timeline, level, samples)
    assert failure is not None
    assert times[1] <= failure < times[2]


def test_both_ends_of_a_risky_interval_are_sharpened(planner):
    """Loose bounds at the margin at both ends, exact values 1 m above it, and a rate bound
    that only the two exact ends together prove (r h = 1.5 m): proven without a split."""
    checker = planner.checker
    proof = _reference(checker)
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.4, Q))
    a, b = 0.3 * timeline.end, 0.35 * timeline.end
    samples = Samples.of(timeline, np.array([a, b]), checker.bodies)
    v = np.abs(samples.qd[:, 0])
    acceleration = timeline.acceleration(np.array([a]), np.array([b]), proof.acceleration)[0, 0]
    per_radian = 1.5 / ((0.5 * (v[0] + v[1]) + 0.5 * acceleration * (b - a)) * (b - a))
    clearance = Clearance(
        margin=1.0,
        rates=np.array([[per_radian, 0.0, 0.0, 0.0, 0.0, 0.0]]),
        gaps=lambda s: np.ones((len(s.t), 1)),
        exact=lambda t, placements, columns: np.full(len(t), 2.0),
    )
    counted, calls = _counted(clearance)
    assert proof.prove(timeline, counted, samples) is None
    assert calls == [2]


def test_the_timeline_is_in_the_hit_state_at_the_contact_and_stopped_when_the_return_starts(
    planner,
):
    """The contact instant is the approach's end (the hit state, at speed); the return's
    start is where the brake stopped."""
    rng = np.random.default_rng(3)
    motion = _motion(planner.limits, rng, full_speed=True)
    timeline = Timeline(motion)
    back = timeline.pieces[2][0]
    durations = (motion.approach.duration, motion.brake.duration, motion.back.duration)
    assert motion.brake.duration > 0.0
    assert timeline.end == pytest.approx(sum(durations), abs=1e-12)
    q, qd = timeline.state(np.array([timeline.contact, back]))
    hit = motion.approach.at_time(motion.approach.duration)
    stop = motion.brake.at_time(motion.brake.duration)
    np.testing.assert_allclose(q[0], hit[0], atol=1e-9)
    np.testing.assert_allclose(qd[0], hit[1], atol=1e-9)
    assert np.abs(qd[0]).max() > 1.0
    np.testing.assert_allclose(q[1], stop[0], atol=1e-9)
    np.testing.assert_allclose(qd[1], 0.0, atol=1e-9)
