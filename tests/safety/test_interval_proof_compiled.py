"""The compiled interval proofs (MotionCheck.prove, the core's MotionProof) against the NumPy
reference (tests/reference/interval_proof.py) on random motions, samples and margins, NaN
samples included, and the inputs they refuse."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.verdicts import Proven
from flyswatter.safety.interval_proof import Motion, Samples, Timeline
from flyswatter.trajectories.ruckig_motion import time_optimal, time_optimal_stop
from helpers.motions import rest_to_rest
from reference import interval_proof as reference

MOTIONS = 250  # random motions
PER_MOTION = 40  # proofs of each: the five clearances, each with eight margins and columns
TOLERANCE = 1e-12  # [s], between the failure times
NAN_SHARE = 0.05  # of the proofs, with a NaN joint speed or placement at one sample
Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])
GRAVITY = -9.81


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    return PrecisePlanner()


def _motion(limits, rng: np.random.Generator) -> Motion:
    """An out-and-back through a random hit state, at rest or at up to 95% of the speeds."""
    q0 = Q + rng.uniform(-0.4, 0.4, 6)
    q_hit = q0 + rng.uniform(-1.2, 1.2, 6)
    qd_hit = np.asarray(limits.velocity) * rng.uniform(-0.95, 0.95, 6) * rng.integers(0, 2)
    zero = np.zeros(6)
    brake = time_optimal_stop(q_hit, qd_hit, limits)
    q_stop = brake.at_time(brake.duration)[0]
    return Motion(
        time_optimal(q0, zero, q_hit, qd_hit, limits),
        brake,
        time_optimal(q_stop, zero, q0, zero, limits),
    )


def _samples(checker, timeline: Timeline, rng: np.random.Generator, landing: float) -> Samples:
    """2 to 60 sample times over the motion and the flight after it (the ends included)."""
    count = int(rng.integers(0, 59))
    times = np.unique(np.r_[0.0, rng.uniform(0.0, landing, count), landing])
    return Samples.of(timeline, times, checker.bodies)


def _with_nan(samples: Samples, rng: np.random.Generator) -> Samples:
    """The samples with one joint speed, or one sample's placements, NaN."""
    qd, links, placements = samples.qd.copy(), samples.links.copy(), samples.placements.copy()
    k = int(rng.integers(len(samples.t)))
    if rng.random() < 0.5:
        qd[k, rng.integers(6)] = np.nan
    else:
        links[k] = np.nan
        placements[k] = np.nan
    return dataclasses.replace(samples, qd=qd, links=links, placements=placements)


def _reference(checker, kind: Proven, samples: Samples, margin: float, ball: tuple):
    """(the reference's clearance at ``margin``, its gaps at the samples)."""
    if kind is Proven.GROUND:
        clearance = reference.ground(checker)
    elif kind is Proven.BASE:
        clearance = reference.base(checker)
    elif kind is Proven.SELF:
        clearance, gaps = reference.self_distance(checker, samples, margin)
        return dataclasses.replace(clearance, margin=margin), gaps
    elif kind is Proven.WAITING_BALL:
        clearance = reference.waiting_ball(checker, ball[0], margin)
    else:
        fly, launch, gravity, contact, landing = ball
        scenario = SimpleNamespace(fly_position=fly, gravity=gravity)
        clearance = reference.flying_ball(checker, scenario, launch, contact, landing, margin)
    clearance = dataclasses.replace(clearance, margin=margin)
    return clearance, clearance.gaps(samples)


def _columns(checker, kind: Proven, rng: np.random.Generator) -> list[int] | None:
    """All columns, or a random subset (for the balls: the plate, or every other object)."""
    objects = len(checker.bodies.names)
    if kind in (Proven.WAITING_BALL, Proven.FLYING_BALL):
        choice = rng.integers(3)
        if choice == 0:
            return [checker.plate]
        if choice == 1:
            return [k for k in range(objects) if k != checker.plate]
        return None
    if rng.random() < 0.5:
        return None
    total = {Proven.GROUND: len(checker.monitor.ground_names), Proven.BASE: 2}.get(
        kind, len(checker.bodies.pairs)
    )
    picked = rng.choice(total, size=int(rng.integers(1, total + 1)), replace=False)
    return sorted(int(c) for c in picked)


def _ball(checker, timeline: Timeline, samples: Samples, kind: Proven, rng):
    """A ball 0 to 15 cm off the plate at a random sample; in flight, launched from there."""
    k = int(rng.integers(len(samples.t)))
    plate = samples.placements[k, checker.plate]
    fly = plate[:3, 3] + rng.uniform(0.0, 0.15) * plate[:3, 2] + rng.normal(0.0, 0.02, 3)
    if kind is Proven.WAITING_BALL:
        return (fly,)
    launch = rng.normal(0.0, 3.0, 3)
    contact = timeline.contact
    return (fly, launch, GRAVITY, contact, contact + float(rng.uniform(0.2, 1.5)))


def test_compiled_proofs_give_the_references_verdicts_and_failure_times(planner):
    """On MOTIONS x PER_MOTION random proofs (every clearance, random columns, margins from
    far below the smallest gap at the samples to above it, NaN samples among them): the
    same verdict as the reference, the same failure time to 1e-12 s when both fail, and
    the same smallest gap at the first samples."""
    checker, limits = planner.checker, planner.limits
    rng = np.random.default_rng(20261224)
    outcomes = {"proven": 0, "failed": 0, "nan": 0}
    for _ in range(MOTIONS):
        timeline = Timeline(_motion(limits, rng))
        landing = timeline.end + float(rng.uniform(0.0, 0.5))
        first = _samples(checker, timeline, rng, landing)
        arm = first.where(first.t <= timeline.end)
        for kind in Proven:
            for _ in range(PER_MOTION // len(Proven)):
                samples = first if kind in (Proven.WAITING_BALL, Proven.FLYING_BALL) else arm
                nan = rng.random() < NAN_SHARE
                if nan:
                    samples = _with_nan(samples, rng)
                ball = _ball(checker, timeline, samples, kind, rng) if "ball" in kind.value else ()
                columns = _columns(checker, kind, rng)
                chosen = slice(None) if columns is None else columns
                with np.errstate(invalid="ignore"):
                    _, gaps = _reference(checker, kind, samples, 0.0, ball)
                    measured = gaps[:, chosen][~np.isnan(gaps[:, chosen])]
                    smallest = float(measured.min()) if len(measured) else 0.0
                    margin = smallest + float(rng.uniform(-0.1, 0.01))
                    clearance, gaps = _reference(checker, kind, samples, margin, ball)
                    proof = reference.IntervalProof(checker.bodies, checker.acceleration)
                    expected = proof.prove(timeline, clearance, samples, columns=columns)
                    got, minimum = checker.prove(kind, timeline, samples, margin, columns, ball)
                assert (got is None) == (expected is None), (kind, margin, got, expected)
                if expected is not None:
                    assert got is not None
                    assert got == pytest.approx(expected, abs=TOLERANCE, nan_ok=True)
                np.testing.assert_equal(minimum, np.min(gaps[:, chosen]))
                outcomes["nan" if nan else "proven" if got is None else "failed"] += 1
    assert sum(outcomes.values()) >= 10_000
    assert min(outcomes.values()) > 200, outcomes  # every kind of outcome, many times


def test_a_sample_below_an_exact_margin_fails_at_the_first_such_sample(planner):
    """The ground's and the base's gaps are exact: a margin above some sample's gap fails
    the proof at the earliest of those samples."""
    checker = planner.checker
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.6, Q))
    samples = Samples.of(timeline, np.linspace(0.0, timeline.end, 30), checker.bodies)
    for kind, gaps in (
        (Proven.GROUND, checker.monitor.ground_heights(samples.links, 0.10)),
        (Proven.BASE, checker.monitor.base_clearances(samples.links)),
    ):
        margin = float(np.median(gaps.min(axis=1)))
        failure, minimum = checker.prove(kind, timeline, samples, margin)
        assert failure == samples.t[np.nonzero((gaps < margin).any(axis=1))[0][0]]
        assert minimum == gaps.min()


def test_a_dip_between_two_resting_samples_fails_near_it(planner):
    """Out and back 8 cm into the ground, handed to the ground proof as its two resting
    ends (every object clear there): refused, near the dip."""
    checker = planner.checker
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + np.array([0.0, 0.5, 0, 0, 0, 0]), Q))
    samples = Samples.of(timeline, np.array([0.0, timeline.end]), checker.bodies)
    moving = [k for k, name in enumerate(checker.monitor.ground_names) if name != "shoulder_link_0"]
    failure, minimum = checker.prove(Proven.GROUND, timeline, samples, 0.0, moving)
    assert minimum > 0.05
    assert failure is not None and abs(failure - timeline.contact) < 0.1


def test_no_samples_prove_everything_and_one_sample_is_its_own_gap(planner):
    checker = planner.checker
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.2, Q))
    none = Samples.of(timeline, np.zeros(0), checker.bodies)
    for kind in (Proven.GROUND, Proven.BASE, Proven.SELF):
        assert checker.prove(kind, timeline, none, 0.0) == (None, math.inf)
    one = Samples.of(timeline, np.array([0.25]), checker.bodies)
    failure, minimum = checker.prove(Proven.BASE, timeline, one, 0.0)
    assert failure is None and minimum == checker.monitor.base_clearances(one.links).min()
    assert checker.prove(Proven.BASE, timeline, one, minimum + 1e-9)[0] == 0.25


def test_the_proofs_refuse_what_the_reference_cannot_take(planner):
    """Wrong shapes, columns out of range and a wrong ball are ValueErrors, not reads out
    of bounds."""
    checker = planner.checker
    timeline = Timeline(rest_to_rest(planner.limits, Q, Q + 0.2, Q))
    samples = Samples.of(timeline, np.linspace(0.0, timeline.end, 5), checker.bodies)
    proven = timeline.proven(checker.acceleration)
    core = checker._proof
    arrays = (samples.t, samples.qd, samples.links, samples.placements)
    wrong = [
        (samples.t[:4], *arrays[1:]),
        (samples.t, samples.qd[:, :5].copy(), *arrays[2:]),
        (*arrays[:2], samples.links[:, :6].copy(), samples.placements),
        (*arrays[:3], samples.placements[:, 1:].copy()),
    ]
    for t, qd, links, placements in wrong:
        with pytest.raises(ValueError):
            core.ground(proven, t, qd, links, placements, None, 0.0)
    for columns in ([len(checker.monitor.ground_names)], [-1]):
        with pytest.raises(ValueError):
            core.ground(proven, *arrays, columns, 0.0)
    with pytest.raises(ValueError):
        core.base(proven, *arrays, [2], 0.0)
    with pytest.raises(ValueError):
        core.self_distance(proven, *arrays, [len(checker.bodies.pairs)], 0.0)
    with pytest.raises(ValueError):
        core.waiting_ball(proven, *arrays, None, 0.0, np.zeros(2))
    with pytest.raises(ValueError):
        core.flying_ball(proven, *arrays, None, 0.0, np.zeros(3), np.zeros(4), -9.81, 0.0, 1.0)
    with pytest.raises(ValueError):
        type(proven)(timeline.compiled(), np.zeros(3), np.zeros(2), np.zeros((3, 6)), 1.0)
    with pytest.raises(ValueError):
        type(proven)(timeline.compiled(), np.zeros(3), np.zeros(3), np.zeros((3, 5)), 1.0)


SELF_PROOFS = 10_000  # random self proofs, margins around their smallest gap
SELF_PER_MOTION = 20


def test_self_proofs_near_their_margin_give_the_references_verdicts_and_gaps(planner):
    """The self proof measures the first samples' capsules once, and raises by the
    anchors' separating directions only the gaps of the pairs it proves whose anchor has
    one. On SELF_PROOFS random self proofs, margins around the smallest gap at the samples
    (the pairs come close, samples and intervals are sharpened by exact distances, and
    the proofs fail as well as hold), about half of them on a few pairs only: the
    reference's verdict, its failure time to 1e-12 s and its smallest gap, to the bit."""
    checker, limits = planner.checker, planner.limits
    rng = np.random.default_rng(20261225)
    outcomes = {"proven": 0, "failed": 0}
    for _ in range(SELF_PROOFS // SELF_PER_MOTION):
        timeline = Timeline(_motion(limits, rng))
        samples = _samples(checker, timeline, rng, timeline.end)
        for _ in range(SELF_PER_MOTION):
            columns = _columns(checker, Proven.SELF, rng)
            chosen = slice(None) if columns is None else columns
            _, gaps = reference.self_distance(checker, samples, 0.0)
            margin = float(gaps[:, chosen].min()) + float(rng.uniform(-0.02, 0.015))
            clearance, gaps = reference.self_distance(checker, samples, margin)
            proof = reference.IntervalProof(checker.bodies, checker.acceleration)
            expected = proof.prove(timeline, clearance, samples, gaps=gaps, columns=columns)
            got, minimum = checker.prove(Proven.SELF, timeline, samples, margin, columns)
            assert (got is None) == (expected is None), (margin, got, expected)
            if expected is not None:
                assert got == pytest.approx(expected, abs=TOLERANCE)
            assert minimum == np.min(gaps[:, chosen])
            outcomes["proven" if got is None else "failed"] += 1
    assert min(outcomes.values()) > 1000, outcomes
