"""The levy flight (flyswatter.flight.levy): saccades of the stated angles and durations,
segment lengths of the inverse-square law, the tier's speed, and a flight that stays in
its volume and above the ground."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.stats

from flyswatter.config import WORLD
from flyswatter.flight.base import DEFAULT_VOLUME, Volume
from flyswatter.flight.levy import (
    SEGMENT_RANGE,
    SPEED_TIERS,
    TURN_DURATION_RANGE,
    TURN_RANGE,
    LevyFlight,
    _arc_bounds,
    segment_length_cdf,
)

FLIGHT_TIME = 30.0  # [s] per flight
SEEDS = range(6)  # flights per speed tier
KS_ALPHA = 1e-3  # a correct sampler fails one of these tests 1 time in 1000
GEOMETRY_TOLERANCE = 1e-9  # [m, rad]: arithmetic on the pieces' closed forms


@pytest.fixture(scope="module")
def flights() -> dict[float, list[LevyFlight]]:
    """Flights of every speed tier, from starts drawn anywhere in the default volume
    (near its walls too), built to :data:`FLIGHT_TIME`."""
    rng = np.random.default_rng(20240611)
    out = {}
    for speed in SPEED_TIERS:
        out[speed] = []
        for seed in SEEDS:
            start = rng.uniform(DEFAULT_VOLUME.low, DEFAULT_VOLUME.high)
            flight = LevyFlight(start, speed, seed=seed)
            flight.history(FLIGHT_TIME)
            out[speed].append(flight)
    return out


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angles [rad] between the rows of a and b."""
    cos = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.arccos(np.clip(cos, -1.0, 1.0))


@pytest.mark.parametrize("speed", SPEED_TIERS)
def test_saccades_turn_90_deg_plus_minus_30_in_70_to_130_ms(flights, speed):
    """Measured on the path itself: the heading before a saccade and after it differ by
    the drawn turn, within 60-120 deg, and the next piece starts 70-130 ms later (the
    draws' uniformity is tested where no wall conditions them, in a large volume)."""
    angles, durations = [], []
    for flight in flights[speed]:
        history = flight.history(FLIGHT_TIME)
        start, end = history.turn_start, history.turn_start + history.turn_duration
        measured = _angle(flight.velocity(start), flight.velocity(end))
        np.testing.assert_allclose(measured, history.turn_angle, atol=GEOMETRY_TOLERANCE)
        angles.append(history.turn_angle)
        durations.append(history.turn_duration)
        later = flight.history(FLIGHT_TIME + 1.0)  # the pieces after the last turn too
        following = np.concatenate([later.segment_start, later.turn_start])
        for t0, t1 in zip(start, end, strict=True):  # the next piece starts at the turn's end
            assert np.min(np.abs(following[following > t0] - t1)) < GEOMETRY_TOLERANCE
    angles, durations = np.concatenate(angles), np.concatenate(durations)
    assert len(angles) > 200
    assert TURN_RANGE[0] <= angles.min() and angles.max() <= TURN_RANGE[1]
    assert TURN_DURATION_RANGE[0] <= durations.min()
    assert durations.max() <= TURN_DURATION_RANGE[1]


@pytest.mark.parametrize("speed", SPEED_TIERS)
def test_drawn_segment_lengths_follow_the_inverse_square_law(flights, speed):
    """The drawn lengths pass a KS test (alpha 1e-3) against the truncated inverse-square
    law's CDF (1/a - 1/l) / (1/a - 1/b); and their Pareto tail exponent, the maximum
    likelihood fit of p(l) ~ l^-mu on [a, b], is 2 within 4 standard errors."""
    drawn = np.concatenate([f.history(FLIGHT_TIME).drawn_length for f in flights[speed]])
    assert len(drawn) > 200
    assert scipy.stats.kstest(drawn, segment_length_cdf).pvalue > KS_ALPHA
    a, b = SEGMENT_RANGE
    mus = np.linspace(1.01, 3.0, 2000)  # the truncated law's log-likelihood over mu
    log_norm = np.log((mus - 1.0) / (a ** (1.0 - mus) - b ** (1.0 - mus)))
    loglik = len(drawn) * log_norm - mus * np.sum(np.log(drawn))
    best = mus[np.argmax(loglik)]
    curvature = -np.gradient(np.gradient(loglik, mus), mus)[np.argmax(loglik)]
    assert abs(best - 2.0) < 4.0 / math.sqrt(curvature)


@pytest.mark.parametrize("speed", SPEED_TIERS)
def test_a_flown_segment_is_the_drawn_one_unless_the_volume_decides(flights, speed):
    """A flown length differs from the drawn one only where the segment ends on the
    shrunk volume's wall (cut short, or run on to where it enters it from outside), or is
    of no length (no heading led back in)."""
    for flight in flights[speed]:
        history = flight.history(FLIGHT_TIME)
        ends = flight.position(history.segment_start + history.length / speed)
        low, high = flight._inner
        on_wall = np.any(
            (np.abs(ends - low) < GEOMETRY_TOLERANCE) | (np.abs(ends - high) < GEOMETRY_TOLERANCE),
            axis=1,
        )
        decided = history.length != history.drawn_length
        assert np.all(on_wall[decided] | (history.length[decided] == 0.0))


@pytest.mark.parametrize("speed", SPEED_TIERS)
def test_where_no_wall_decides_the_draws_are_the_laws(speed):
    """In a volume far larger than the law's longest segment, where the walls neither cut
    a segment nor choose a turn: the flown lengths are the inverse-square law's, the turns
    uniform on 60-120 deg and the durations on 70-130 ms (KS tests, alpha 1e-3). (Near the
    walls of a small volume a fast fly's turns are conditioned on leading back in, which
    favours the sharper ones.)"""
    volume = Volume((-50.0, -50.0, 1.0), (50.0, 50.0, 101.0))
    flight = LevyFlight([0.0, 0.0, 51.0], speed, seed=3, volume=volume)
    history = flight.history(180.0 / speed)
    assert len(history.length) > 300
    assert scipy.stats.kstest(history.length, segment_length_cdf).pvalue > KS_ALPHA
    for draws, (low, high) in (
        (history.turn_angle, TURN_RANGE),
        (history.turn_duration, TURN_DURATION_RANGE),
    ):
        assert scipy.stats.kstest(draws, "uniform", args=(low, high - low)).pvalue > KS_ALPHA


@pytest.mark.parametrize("speed", SPEED_TIERS)
def test_the_fly_keeps_its_tier_speed_inside_its_volume_above_the_ground(flights, speed):
    """Every millisecond of every flight: the speed is the tier's (1e-12 relative), the
    position inside the volume (the exact arc check: no tolerance beyond rounding) and
    the ball above the ground; the velocity is the position's derivative (central
    differences, second order in the step) and the path is continuous."""
    times = np.arange(0.0, FLIGHT_TIME, 1e-3)
    for flight in flights[speed]:
        position, velocity = flight.state(times)
        np.testing.assert_allclose(np.linalg.norm(velocity, axis=1), speed, rtol=1e-12)
        assert DEFAULT_VOLUME.contains(position, tolerance=1e-12).all()
        assert position[:, 2].min() >= WORLD.ball_radius
        step = 1e-4  # [s]: the error v omega^2 step^2 / 6 is below 1e-5 m/s on an arc
        ahead, behind = flight.position(times[1:] + step), flight.position(times[1:] - step)
        slope = (ahead - behind) / (2 * step)
        # where a piece boundary (a jump of the acceleration) falls inside the step, the
        # error is up to the jump times the step: those few samples are the top percent
        assert np.percentile(np.linalg.norm(slope - velocity[1:], axis=1), 99) < 1e-5
        assert np.max(np.linalg.norm(ahead - behind, axis=1)) <= 2 * step * speed * (1 + 1e-9)


def test_arc_bounds_are_the_arcs_extremes(rng):
    """_arc_bounds's per-axis extremes of a circular arc hold every point of the arc and
    are reached by it (dense samples come within the chord's sagitta of them)."""
    for _ in range(500):
        p = rng.uniform(-1.0, 1.0, size=3)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        e = np.cross(d, rng.normal(size=3))
        e /= np.linalg.norm(e)
        r, angle = rng.uniform(0.01, 0.5), rng.uniform(*TURN_RANGE)
        low, high = _arc_bounds(p, d, e, r, angle)
        f = np.linspace(0.0, angle, 4001)[:, None]
        arc = p + r * (np.sin(f) * d + (1.0 - np.cos(f)) * e)
        assert np.all(arc >= low - 1e-12) and np.all(arc <= high + 1e-12)
        sagitta = r * (1.0 - math.cos(angle / 4000))
        assert np.all(arc.min(axis=0) - low <= sagitta + 1e-12)
        assert np.all(high - arc.max(axis=0) <= sagitta + 1e-12)


@pytest.mark.parametrize("speed", SPEED_TIERS)
def test_the_pieces_cover_the_flight_within_their_bounds(flights, speed):
    """The straight pieces tile [0, until] without gaps, a segment's is the fly's own path
    (bound 0), and at 200 instants of every piece the fly is no farther from the piece's
    point than its bound; the chords' bounds are within the tolerance asked."""
    for flight in flights[speed]:
        until = 6.0
        pieces = flight.pieces(until)
        assert pieces[0].start == 0.0 and pieces[-1].end == until
        for before, after in itertools.pairwise(pieces):
            assert before.end == after.start and after.end > after.start
        for piece in pieces:
            assert 0.0 <= piece.bound <= 1e-3 + 1e-9
            t = np.linspace(piece.start, piece.end, 200)
            true = flight.state(t)[0]
            straight = piece.position + (t - piece.start)[:, None] * piece.velocity
            gap = np.linalg.norm(true - straight, axis=1)
            assert gap.max() <= piece.bound + GEOMETRY_TOLERANCE, (piece, gap.max())
        # the saccades' chords: the bound is met, not merely the tolerance of a loose one
        chords = [p for p in pieces if p.bound > 0.0]
        assert chords and min(p.bound for p in chords) > 1e-4


def test_a_coarser_tolerance_gives_fewer_chords_each_within_it(flights):
    flight = flights[SPEED_TIERS[-1]][0]
    fine, coarse = flight.pieces(5.0, 1e-3), flight.pieces(5.0, 1e-2)
    assert len(coarse) < len(fine)
    assert max(p.bound for p in coarse) <= 1e-2 + 1e-9


@pytest.mark.parametrize("lead", [0.0, 0.04, 0.3])
def test_on_segment_gives_the_earliest_instant_flown_straight_for_the_lead(flights, lead):
    """From random instants: the time given is no earlier, the fly has flown one straight
    segment over the lead before it, and no instant between is such an instant (the
    earliest), checked on the flight's own pieces."""
    rng = np.random.default_rng(5)
    for flight in flights[1.0]:
        for t in rng.uniform(0.0, 8.0, 20):
            at = flight.on_segment(t, lead)
            assert at >= t
            start, _, _, _, _, radius = flight._table()
            ends = np.append(start[1:], flight._end)
            i = int(np.searchsorted(start, at, side="right")) - 1
            assert radius[i] == 0.0 and start[i] + lead <= at + 1e-12 and at < ends[i]
            straight = (radius == 0.0) & (ends - start > lead)
            # an earlier instant in [t, at) flown straight for the lead would be in one of
            # these segments, at or after its start + lead
            earliest = np.maximum(start + lead, t)
            assert not np.any(straight & (earliest < at - 1e-12) & (earliest < ends))
