"""The compiled sampling of the planner's trajectories (cpp/trajectories.cpp) against the
NumPy reference (tests/reference/trajectories.py) and Ruckig's own ``at_time``, on random
motions within the UR10's planning limits, and its refusals of malformed input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from flyswatter.config import UR10, PreciseConfig
from flyswatter.model.dynamics import _compiled_core
from flyswatter.safety.interval_proof import Motion, Timeline
from flyswatter.trajectories.path_timing import AccelerationSpline, PathTiming, TrajectoryTail
from flyswatter.trajectories.ruckig_motion import (
    KinematicLimits,
    RuckigTrajectory,
    TrajectoryError,
    time_optimal,
    time_optimal_stop,
)
from flyswatter.trajectories.trajectory import ChainedTrajectory
from reference import trajectories as reference
from reference.ruckig_motion import _PhaseTable

TOLERANCE = 1e-12  # [rad, rad/s, rad/s^2]
CONFIG = PreciseConfig().limits
LIMITS = KinematicLimits(
    UR10.speed * CONFIG.speed_margin,
    np.asarray(CONFIG.max_acceleration),
    np.asarray(CONFIG.max_jerk),
)
LOWER, UPPER = np.asarray(UR10.position_lower), np.asarray(UR10.position_upper)


def _random_ruckig(rng: np.random.Generator) -> RuckigTrajectory:
    """A random Ruckig motion from a random state within the joint limits: to a moving
    target (some starting beyond the speed limit, so that Ruckig brakes first; some ending
    with an acceleration; some stretched to a minimum duration) or a brake to rest."""
    while True:
        q0, q1 = rng.uniform(LOWER, UPPER, (2, 6)) * 0.5
        qd0 = rng.uniform(-1.2, 1.2, 6) * LIMITS.velocity  # beyond the limit on some joints
        kind = rng.integers(4)
        try:
            if kind == 0:
                return time_optimal_stop(q0, qd0, LIMITS, rng.uniform(-1, 1, 6) * 10.0)
            qd1 = rng.uniform(-0.8, 0.8, 6) * LIMITS.velocity
            qdd1 = rng.uniform(-5.0, 5.0, 6) if kind == 2 else None
            longer = float(rng.uniform(1.0, 3.0)) if kind == 3 else None
            return time_optimal(q0, qd0, q1, qd1, LIMITS, qdd1, longer)
        except TrajectoryError:
            continue


def _boundaries(trajectory: RuckigTrajectory) -> np.ndarray:
    """Every joint's phase starts and ends (the brake's included) from the start [s]."""
    table = _PhaseTable.of_rows(trajectory.compiled().table)
    return np.concatenate(
        [table.brake_starts.ravel(), (table.brake[:, None] + table.starts).ravel()]
    )


def _times(rng: np.random.Generator, duration: float, marks: np.ndarray, n: int) -> np.ndarray:
    """n times: inside, at the marks and the floats beside them, at 0, at the duration and
    beyond both ends."""
    marks = np.concatenate([marks, [0.0, duration]])
    near = np.concatenate([marks, np.nextafter(marks, -np.inf), np.nextafter(marks, np.inf)])
    picked = rng.choice(near, size=n // 3)
    outside = [-1.0, -1e-300, duration + 1e-9, duration + 2.0, np.inf]
    inside = rng.uniform(0.0, duration, n - len(picked) - len(outside))
    return rng.permutation(np.concatenate([picked, inside, outside]))


def _assert_close(got, want) -> None:
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.shape == w.shape
        np.testing.assert_allclose(g, w, rtol=0.0, atol=TOLERANCE)


@pytest.fixture(scope="module")
def motions() -> list[RuckigTrajectory]:
    """400 random Ruckig motions (a fixed seed)."""
    rng = np.random.default_rng(2412)
    return [_random_ruckig(rng) for _ in range(400)]


def test_the_random_motions_cover_brakes_and_every_kind(motions):
    """Some motions brake before their profile (the brake pre-trajectory), some do not."""
    braked = [bool((m.compiled().table["brake"] > 0.0).any()) for m in motions]
    assert 40 <= sum(braked) <= len(motions) - 40


def test_ruckig_sampling_equals_the_reference_and_ruckig(motions, rng):
    """12,000 times of 400 random motions (inside, on every joint's phase boundaries and
    beside them, at 0, at the duration, beyond): the compiled (q, qd, qdd) are the
    reference's and Ruckig's own at_time (clamped to the duration), to 1e-12."""
    count = 0
    for motion in motions:
        times = _times(rng, motion.duration, _boundaries(motion), 30)
        got = motion.sample(times)
        _assert_close(got, reference.ruckig_sample(motion, times))
        states = [motion.at_time(t) for t in times]
        _assert_close(got, [np.array([s[i] for s in states]) for i in range(3)])
        count += len(times)
    assert count >= 10_000


def test_ruckig_position_extrema_equal_the_reference(motions, rng):
    """The whole motion's extrema and those of 26 random spans per motion (10,000 in all,
    some starting before 0 or ending after the duration) are the reference's, to 1e-12,
    and bound dense samples of the span."""
    count = 0
    for motion in motions:
        spans = [(0.0, None)] + [
            tuple(np.sort(rng.uniform(-0.1, motion.duration + 0.1, 2))) for _ in range(26)
        ]
        for start, end in spans:
            if end is not None and max(start, 0.0) > min(end, motion.duration):
                continue
            got = np.array(motion.position_extrema(start, end))
            np.testing.assert_allclose(
                got, reference.position_extrema(motion, start, end), rtol=0.0, atol=TOLERANCE
            )
            count += 1
        dense = motion.sample(np.linspace(0.0, motion.duration, 2001))[0]
        whole = np.array(motion.position_extrema())
        assert np.all(dense >= whole[:, 0] - TOLERANCE)
        assert np.all(dense <= whole[:, 1] + TOLERANCE)
    assert count >= 10_000


def test_a_span_with_no_time_is_refused_as_the_reference_refuses_it(motions):
    motion = motions[0]
    for start, end in ((0.5, 0.2), (0.0, -1.0), (motion.duration + 1.0, None), (0.0, np.nan)):
        with pytest.raises(ValueError):
            reference.position_extrema(motion, start, end)
        with pytest.raises(ValueError, match="holds no time"):
            motion.position_extrema(start, end)


def test_a_tail_is_its_trajectory_from_its_start(motions, rng):
    """Tails from random starts, 10,000 times: the reference's, to 1e-12."""
    count = 0
    for motion in motions[:200]:
        tail = TrajectoryTail(motion, float(rng.uniform(0.0, motion.duration)))
        times = _times(rng, tail.duration, _boundaries(motion) - tail.start, 50)
        _assert_close(tail.sample(times), reference.tail_sample(tail, times))
        count += len(times)
    assert count >= 10_000


def _random_timing(rng: np.random.Generator) -> PathTiming:
    """A random spline path (natural or clamped) on random knots and a random path-speed
    profile on a random grid, as TOPP-RA gives them, after a random hold."""
    knots = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.0, rng.integers(2, 20))), [1.0]])
    bc = "natural" if rng.integers(2) else ("natural", (1, rng.uniform(-1.0, 1.0, 6)))
    path = CubicSpline(knots, rng.uniform(LOWER, UPPER, (len(knots), 6)) * 0.5, bc_type=bc)
    grid = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.0, rng.integers(5, 60))), [1.0]])
    speeds = rng.uniform(0.2, 3.0, len(grid))
    speeds[0] = 0.0
    return PathTiming(path, grid, speeds, hold=float(rng.uniform(0.0, 0.002)) * rng.integers(2))


def test_path_timing_sampling_equals_the_reference(rng):
    """100 random timings, 10,000 times (inside, on the grid's times, at the hold's end
    and the duration, beyond): the reference's (scipy's spline), to 1e-12."""
    count = 0
    for _ in range(100):
        timing = _random_timing(rng)
        times = _times(rng, timing.duration, np.append(timing._starts, timing.hold), 100)
        _assert_close(timing.sample(times), reference.path_timing_sample(timing, times))
        count += len(times)
    assert count >= 10_000


def _bounds_timing(rng: np.random.Generator) -> PathTiming:
    """A random timing for the bounds: a few grid points on knots (the cuts' union keeps
    one) or a rounding beside them (pieces of a few ulps), path speeds of zero between
    moving ones, and now and then a NaN speed."""
    timing = _random_timing(rng)
    if rng.integers(3) == 0:  # grid points on knots, or beside them
        inner = timing.path.x[1:-1]
        points = rng.choice(inner, size=min(3, len(inner)))
        if rng.integers(2):
            points = np.nextafter(points, rng.choice([-np.inf, np.inf], size=len(points)))
        grid = np.union1d(timing.grid, points)
        speeds = rng.uniform(0.2, 3.0, len(grid))
        speeds[0] = 0.0
        if len(grid) > 4 and rng.integers(2):  # at rest at an inner grid point
            speeds[2] = 0.0
        timing = PathTiming(timing.path, grid, speeds, hold=timing.hold)
    if rng.integers(50) == 0:
        speeds = timing.speeds.copy()
        speeds[rng.integers(len(speeds))] = np.nan
        timing = PathTiming(timing.path, timing.grid, speeds, hold=timing.hold)
    return timing


def test_path_timing_bounds_equal_the_reference(rng):
    """10,000 random timings: the compiled bounds on |qd| and |qdd| over the whole motion
    are the reference's bit for bit (NaN where it is NaN), so never smaller."""
    nans = 0
    for _ in range(10_000):
        timing = _bounds_timing(rng)
        speed, acceleration = timing.speed_bound(), timing.acceleration_bound()
        want_speed, want_acceleration = reference.path_timing_bounds(timing)
        np.testing.assert_array_equal(speed, want_speed)
        np.testing.assert_array_equal(acceleration, want_acceleration)
        nans += bool(np.isnan(speed).any())
    assert nans > 0


def test_path_timing_bounds_refuse_an_empty_subdivision(rng):
    """The pieces per interval are at least one: ValueError at the boundary."""
    with pytest.raises(ValueError, match="at least one piece"):
        _random_timing(rng).compiled().bounds(0, 1e-9)


def _random_spline(rng: np.random.Generator) -> AccelerationSpline:
    knots = rng.uniform(-40.0, 40.0, (int(rng.integers(2, 30)), 6))
    knots[0] = 0.0
    hold = float(rng.uniform(0.0, 0.002)) * rng.integers(2)
    return AccelerationSpline(
        rng.uniform(LOWER, UPPER) * 0.5, float(rng.uniform(0.1, 0.6)), knots, hold
    )


def test_acceleration_spline_sampling_equals_the_reference(rng):
    """100 random run-up splines, 10,000 times (inside, on the knots, beyond): the
    reference's, to 1e-12."""
    count = 0
    for _ in range(100):
        spline = _random_spline(rng)
        knots = spline.hold + np.arange(len(spline.knots)) * spline.h
        times = _times(rng, spline.duration, knots, 100)
        _assert_close(spline.sample(times), reference.spline_sample(spline, times))
        count += len(times)
    assert count >= 10_000


def _random_chain(rng: np.random.Generator, motions: list[RuckigTrajectory]) -> ChainedTrajectory:
    """A chain as the planner builds them: [Ruckig's motion,] a re-timed path and a
    Ruckig tail, or a Ruckig motion and a run-up spline, or Ruckig motions."""
    first, second = (motions[i] for i in rng.choice(len(motions), 2, replace=False))
    kind = rng.integers(3)
    if kind == 0:
        tail = TrajectoryTail(second, float(rng.uniform(0.0, second.duration)))
        pieces: tuple = (first, _random_timing(rng), tail)[int(rng.integers(2)) :]
    elif kind == 1:
        pieces = (first, _random_spline(rng))
    else:
        pieces = (first, second, motions[int(rng.integers(len(motions)))])
    return ChainedTrajectory(pieces)


def _chain_marks(chain: ChainedTrajectory) -> np.ndarray:
    return np.asarray(chain._starts)


def test_chain_sampling_equals_the_reference(motions, rng):
    """150 random chains, 10,000 times (inside, on and beside the pieces' junctions, at
    0, at the duration, beyond): the reference's, to 1e-12; a chain of Ruckig motions is
    also Ruckig's at_time of the piece running then."""
    count = 0
    for _ in range(150):
        chain = _random_chain(rng, motions)
        times = _times(rng, chain.duration, _chain_marks(chain), 70)
        got = chain.sample(times)
        _assert_close(got, reference.chain_sample(chain, times))
        if all(isinstance(p, RuckigTrajectory) for p in chain.pieces):
            states = [chain.at_time(t) for t in times]
            _assert_close(got, [np.array([s[i] for s in states]) for i in range(3)])
        count += len(times)
    assert count >= 10_000


def _random_motion(rng: np.random.Generator, motions: list[RuckigTrajectory]) -> Motion:
    """An approach (a Ruckig motion or a chain), the brake from its end state, and a
    Ruckig motion back to rest; some brakes last no time (the approach ends at rest)."""
    approach = motions[int(rng.integers(len(motions)))]
    if rng.integers(2):
        approach = _random_chain(rng, motions)
    q, qd, qdd = approach.at_time(approach.duration)
    if rng.integers(4) == 0:
        qd, qdd = np.zeros(6), np.zeros(6)
    brake = time_optimal_stop(q, qd, LIMITS, qdd)
    rest = brake.at_time(brake.duration)[0]
    while True:
        try:
            target = rng.uniform(LOWER, UPPER) * 0.5
            return Motion(approach, brake, time_optimal(rest, 0 * q, target, 0 * q, LIMITS))
        except TrajectoryError:
            continue


def test_timeline_state_equals_the_reference(motions, rng):
    """150 random planned motions, 10,000 times (inside each piece, at the contact, the
    return's start and the end and beside them, beyond): the compiled (q, qd) are the
    reference's stitching of the reference's pieces, to 1e-12; zero-length brakes
    included."""
    count, instant = 0, 0
    for _ in range(150):
        motion = _random_motion(rng, motions)
        timeline = Timeline(motion)
        instant += motion.brake.duration == 0.0
        marks = np.array([timeline.contact, timeline.pieces[2][0], timeline.end])
        times = _times(rng, timeline.end, marks, 70)
        _assert_close(timeline.state(times), reference.timeline_state(timeline, times))
        count += len(times)
    assert count >= 10_000
    assert instant > 0


def test_timeline_acceleration_bounds_equal_the_reference(motions, rng):
    """150 random planned motions, 10,000 random intervals (inside, across and on the
    pieces' junctions, after the end): the bounds on |qdd| are the reference's, exactly,
    and the peak is the largest piece bound."""
    limits = LIMITS.acceleration
    count = 0
    for _ in range(150):
        timeline = Timeline(_random_motion(rng, motions))
        marks = np.array([0.0, timeline.contact, timeline.pieces[2][0], timeline.end])
        ends = np.sort(_times(rng, timeline.end, marks, 140).reshape(-1, 2), axis=1)
        got = timeline.acceleration(ends[:, 0], ends[:, 1], limits)
        want = reference.timeline_acceleration(timeline, ends[:, 0], ends[:, 1], limits)
        np.testing.assert_array_equal(got, want)
        peak = reference.timeline_acceleration(timeline, [0.0], [timeline.end], limits)[0]
        np.testing.assert_array_equal(timeline.peak_acceleration(limits), peak)
        count += len(ends)
    assert count >= 10_000


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast")  # the reference's
def test_nan_times_are_nan_or_at_rest_as_in_the_reference(motions, rng):
    """A NaN time gives what the reference gives (NaN states; at rest after a timeline)."""
    times = np.array([0.1, np.nan, 0.2])
    motion = _random_motion(rng, motions)
    chain = _random_chain(rng, motions)
    for trajectory in (motions[0], chain, _random_timing(rng), _random_spline(rng)):
        _assert_close(trajectory.sample(times), reference.sample(trajectory, times))
    timeline = Timeline(motion)
    _assert_close(timeline.state(times), reference.timeline_state(timeline, times))
    assert np.array_equal(timeline.state(times)[0][1], timeline.q_end)
    with np.errstate(divide="ignore", invalid="ignore"):  # a spline of no length: h = 0
        instant = AccelerationSpline(np.zeros(6), 0.0, rng.uniform(-1.0, 1.0, (5, 6)))
        _assert_close(instant.sample(times), reference.spline_sample(instant, times))


def test_an_empty_batch_is_empty(motions, rng):
    empty = np.zeros(0)
    for trajectory in (motions[0], _random_chain(rng, motions), _random_timing(rng)):
        assert all(x.shape == (0, 6) for x in trajectory.sample(empty))
    assert all(x.shape == (0, 6) for x in Timeline(_random_motion(rng, motions)).state(empty))


def test_times_that_are_not_a_vector_are_refused(motions, rng):
    """A scalar or a 2-D array of times: ValueError (the reference fails on both)."""
    timeline = Timeline(_random_motion(rng, motions))
    for times in (np.float64(0.1), np.zeros((3, 2))):
        with pytest.raises((IndexError, ValueError)):
            reference.ruckig_sample(motions[0], times)
        with pytest.raises(ValueError, match="times must be a 1-D array"):
            motions[0].sample(times)
        with pytest.raises(ValueError, match="times must be a 1-D array"):
            timeline.state(times)


def test_malformed_numbers_are_refused_at_the_boundary(motions, rng):
    """Arrays of the wrong shapes never reach the C++ loops: ValueError, naming them."""
    compiled = _compiled_core()
    core = motions[0].compiled()
    rows = motions[0].compiled().table
    compiled.RuckigPhases(**rows, duration=motions[0].duration)  # well-formed: built
    for name, wrong in (("starts", rows["starts"][:, :7]), ("brake_j", rows["brake_j"][:5]),
                        ("p", rows["p"].ravel()), ("brake", rows["brake"][None])):  # fmt: skip
        with pytest.raises(ValueError):
            compiled.RuckigPhases(**{**rows, name: np.ascontiguousarray(wrong)}, duration=1.0)
    timing = _random_timing(rng)
    numbers = {
        "breakpoints": timing.path.x, "coefficients": timing.path.c, "grid": timing.grid,
        "speeds": timing.speeds, "accelerations": timing.accelerations,
        "starts": timing._starts,
    }  # fmt: skip
    numbers = {name: np.ascontiguousarray(x, float) for name, x in numbers.items()}
    for name, wrong in (("coefficients", numbers["coefficients"][1:]),
                        ("breakpoints", numbers["breakpoints"][1:]),
                        ("accelerations", numbers["accelerations"][1:]),
                        ("speeds", numbers["speeds"][:, None]),
                        ("grid", numbers["grid"][:1])):  # fmt: skip
        with pytest.raises(ValueError):
            compiled.PathTiming(**{**numbers, name: np.ascontiguousarray(wrong)}, hold=0.0)
    spline = _random_spline(rng)
    knots = np.ascontiguousarray(spline.knots)
    with pytest.raises(ValueError):
        compiled.AccelerationSpline(knots, spline.v[:-1].copy(), spline.p, spline.h, 0.0, 1.0)
    with pytest.raises(ValueError):
        compiled.AccelerationSpline(
            knots[:1], spline.v[:1].copy(), spline.p[:1].copy(), 1.0, 0.0, 1.0
        )
    chain = compiled.Chain([core])
    with pytest.raises(ValueError, match="at least one piece"):
        compiled.Chain([])
    other = compiled.RuckigPhases(
        **{n: np.ascontiguousarray(x[:3]) for n, x in rows.items()}, duration=1.0
    )
    with pytest.raises(ValueError, match="same joints"):
        compiled.Chain([core, other])
    with pytest.raises(ValueError, match="same joints"):
        compiled.Timeline(chain, core, core, np.zeros(5))
    with pytest.raises(ValueError, match="same joints"):
        compiled.Chain([core, None])
    with pytest.raises((TypeError, ValueError)):
        compiled.Timeline(None, core, core, np.zeros(6))
    spans, bounds = np.array([0.0, 1.0, 2.0]), np.ones((3, 6))
    with pytest.raises(ValueError, match="one length"):
        compiled.interval_bounds(np.zeros(3), np.zeros(2), spans, spans + 1.0, bounds)
    with pytest.raises(ValueError, match="bounds must be"):
        compiled.interval_bounds(np.zeros(3), np.zeros(3), spans, spans + 1.0, np.ones(3))
    with pytest.raises(ValueError, match="starts must be"):
        compiled.interval_bounds(np.zeros(3), np.zeros(3), spans[:2], spans + 1.0, bounds)
