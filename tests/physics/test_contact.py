"""The contact models (flyswatter.physics.contact): the exact plate-sphere contact of
precise mode over one control period, and the report's box of seed mode."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.model.geometry import SWATTER_LENGTH
from flyswatter.model.scenario import ImpactModel
from flyswatter.physics.ball import Ball
from flyswatter.physics.contact import (
    BISECTION_TOLERANCE,
    SUBSTEPS,
    GapCertificate,
    PlateContact,
    SeedContact,
)
from flyswatter.trajectories.trajectory import Phase

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])  # a pose with the plate well clear of the arm
DT = WORLD.control_period
FACE = WORLD.plate_half_extents[0] + WORLD.ball_radius  # tip to ball centre when touching [m]


@pytest.fixture
def contact() -> PlateContact:
    """The exact contact with the configured plate (built in the test, not at import)."""
    return PlateContact(WORLD.plate_half_extents, WORLD.ball_radius)


def translating(robot, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """(normal, qd): the paddle moving along its normal at ``speed`` [m/s], no rotation."""
    kin = robot.kinematics(Q)
    qd = np.linalg.solve(kin.J_tip, np.concatenate([speed * kin.normal, np.zeros(3)]))
    return kin.normal, qd


def ball_ahead(robot, gap: float, flying: bool) -> Ball:
    """A ball on the face's normal, ``gap`` from touching it (negative: overlapping)."""
    kin = robot.kinematics(Q)
    ball = Ball(kin.position + (FACE + gap) * kin.normal, WORLD.ball_radius, -1.0)
    if flying:
        ball.launch(0.0, np.zeros(3))  # struck, and at the top of its flight
    return ball


def test_first_touch_of_a_waiting_ball_is_where_the_gap_closes(robot, contact):
    """Plate driven at 2 m/s at a ball 1.5 mm away: touch after 0.75 ms, to the tolerance."""
    _, qd = translating(robot, 2.0)
    ball = ball_ahead(robot, 1.5e-3, flying=False)
    touch = contact.first_contact(robot, Q, qd, 0.0, DT, ball, Phase.HIT)
    # the plate's own rotation-free path is linear in q only to first order
    assert touch == pytest.approx(0.75e-3, abs=2e-6 + BISECTION_TOLERANCE)


@pytest.mark.parametrize("substep", range(SUBSTEPS))
@pytest.mark.parametrize("flying", [False, True])
def test_a_touch_in_any_substep_is_found_and_timed(robot, contact, substep, flying):
    """A touch three quarters into substep k of the period (the last included) is found,
    at the time the gap closes, for a waiting and for a flying ball."""
    speed = 2.0  # [m/s]
    touch_at = DT * (substep + 0.75) / SUBSTEPS  # [s] into the period
    _, qd = translating(robot, speed)
    ball = ball_ahead(robot, speed * touch_at, flying)  # a flying one at its apex at t = 0
    touch = contact.first_contact(robot, Q, qd, 0.0, DT, ball, Phase.HIT)
    assert touch is not None
    # the ball falls by at most |g| dt^2 / 2 = 2 um in the period (g = -1 m/s^2 here)
    assert touch == pytest.approx(touch_at, abs=2e-6 + BISECTION_TOLERANCE)


def test_plate_moving_away_from_a_waiting_ball_never_touches_it(robot, contact):
    """The same ball with the plate driven away: no touch in the period."""
    _, qd = translating(robot, -2.0)
    ball = ball_ahead(robot, 1.5e-3, flying=False)
    assert contact.first_contact(robot, Q, qd, 0.0, DT, ball, Phase.HIT) is None


def test_plate_overlapping_a_flying_ball_and_closing_on_it_strikes_it(robot, contact):
    """A plate 0.2 mm into a flying ball, driven deeper at 2 m/s, hits it then and there:
    it does not pass through (the ball leaves with the plate's normal speed)."""
    normal, qd = translating(robot, 2.0)
    ball = ball_ahead(robot, -2e-4, flying=True)
    touch = contact.first_contact(robot, Q, qd, 0.01, DT, ball, Phase.HIT)
    assert touch == 0.01
    tip_velocity = robot.kinematics(Q).J_tip[:3] @ qd
    after = contact.ball_velocity_after(ImpactModel(), ball, touch, tip_velocity, normal)
    assert after is not None
    assert np.dot(after, normal) == pytest.approx(2.0, rel=1e-9)


def test_plate_overlapping_a_flying_ball_and_leaving_it_is_no_impact(robot, contact):
    """The same overlap with the plate moving away: the touch is no impact."""
    normal, qd = translating(robot, -2.0)
    ball = ball_ahead(robot, -2e-4, flying=True)
    touch = contact.first_contact(robot, Q, qd, 0.01, DT, ball, Phase.HIT)
    tip_velocity = robot.kinematics(Q).J_tip[:3] @ qd
    assert contact.ball_velocity_after(ImpactModel(), ball, touch, tip_velocity, normal) is None


def test_a_touch_just_after_the_period_belongs_to_the_next(robot, contact):
    """A touch 0.1 period past the period's end is not found in it (the search samples
    [t, t + dt] only)."""
    _, qd = translating(robot, 2.0)
    ball = ball_ahead(robot, 2.0 * 1.1 * DT, flying=False)
    assert contact.first_contact(robot, Q, qd, 0.0, DT, ball, Phase.HIT) is None
    touch = contact.first_contact(robot, Q + qd * DT, qd, DT, DT, ball, Phase.HIT)
    assert touch == pytest.approx(1.1 * DT, abs=2e-6 + BISECTION_TOLERANCE)


def test_a_ball_flying_onto_a_still_plate_is_touched_when_it_arrives(robot, contact):
    """The ball's own motion closes the gap: a ball 2 mm from a still plate, flying at it at
    1.6 m/s, touches it after 1.25 ms."""
    kin = robot.kinematics(Q)
    ball = ball_ahead(robot, 2e-3, flying=False)
    ball.gravity = 0.0
    ball.launch(0.0, -1.6 * kin.normal)
    touch = contact.first_contact(robot, Q, np.zeros(6), 0.0, DT, ball, Phase.HIT)
    assert touch == pytest.approx(1.25e-3, abs=BISECTION_TOLERANCE * 2)


def test_a_graze_of_a_plate_corner_is_found_when_it_spans_a_sample(robot, contact):
    """A ball grazing a corner of the still plate by 10 um at 2 m/s touches it for 0.63 ms,
    less than two substeps, around the first substep's end: found, from where it begins."""
    T = robot.tip_placement(Q)
    corner = np.asarray(WORLD.plate_half_extents, float)
    depth, speed = 1e-5, 2.0  # [m], [m/s]
    nearest = corner + (WORLD.ball_radius - depth) * np.ones(3) / np.sqrt(3.0)
    direction = np.array([1.0, -1.0, 0.0]) / np.sqrt(2.0)  # across the corner's diagonal
    half = np.sqrt(WORLD.ball_radius**2 - (WORLD.ball_radius - depth) ** 2) / speed  # [s]
    middle = DT / SUBSTEPS  # [s]: the touch is centred on the first substep's end
    ball = Ball(T.translation + T.rotation @ (nearest - speed * middle * direction), 0.02, 0.0)
    ball.launch(0.0, T.rotation @ (speed * direction))
    assert DT / SUBSTEPS < 2.0 * half < 2.0 * DT / SUBSTEPS
    touch = contact.first_contact(robot, Q, np.zeros(6), 0.0, DT, ball, Phase.HIT)
    assert touch == pytest.approx(middle - half, abs=1e-7)


def test_the_closing_bound_adds_the_plate_reach_and_the_ball_speed(robot, contact):
    """How much the gap can shrink in a period: sum |qd_i| times the plate's reach, plus the
    ball's speed and what gravity adds to it in the period if it flies, times the period."""
    qd = np.array([0.5, -1.0, 0.3, 0.2, -0.4, 1.0])
    plate = np.abs(qd).sum() * SWATTER_LENGTH
    assert contact.reach == pytest.approx(SWATTER_LENGTH, abs=1e-12)
    waiting = Ball(np.array([1.0, 0.0, 1.0]), WORLD.ball_radius, -9.81)
    assert contact.closing_bound(qd, waiting, 0.3, DT) == pytest.approx(plate * DT, rel=1e-12)
    flying = Ball(np.array([1.0, 0.0, 1.0]), WORLD.ball_radius, -9.81)
    flying.launch(0.0, np.array([3.0, 0.0, 4.0]))
    speed = np.linalg.norm(flying.velocity(0.3)) + 9.81 * DT
    bound = contact.closing_bound(qd, flying, 0.3, DT)
    assert bound == pytest.approx((plate + speed) * DT, rel=1e-12)


def test_a_larger_plate_reaches_farther_and_touches_beyond_the_configured_edge(robot):
    """The plate's size is its own: a plate of twice the configured size reaches farther by
    its half diagonal and touches a ball beside the configured plate's edge."""
    half = 2.0 * np.asarray(WORLD.plate_half_extents, float)
    large = PlateContact(half, WORLD.ball_radius)
    grown = np.linalg.norm(half) - np.linalg.norm(WORLD.plate_half_extents)
    assert large.reach == pytest.approx(SWATTER_LENGTH + grown, abs=1e-12)
    T = robot.tip_placement(Q)
    beside = np.array([half[0] + WORLD.ball_radius + 1e-3, 0.0, 1.5 * WORLD.plate_half_extents[2]])
    assert large.distance(robot, Q, T.translation + T.rotation @ beside) == pytest.approx(1e-3)


# --- the report's contact (seed mode) ------------------------------------------------

SEED_TOLERANCE = WORLD.ball_radius + 0.1  # [m], the report's box


@pytest.fixture
def seed() -> SeedContact:
    return SeedContact(SEED_TOLERANCE)


def test_seed_contact_fires_at_the_period_start_in_the_hit_only(robot, seed):
    """The report's box holds at the period's start: a touch at t, in the hit sequence
    only, and never for a ball at rest."""
    ball = Ball(robot.tip_placement(Q).translation + 0.05, WORLD.ball_radius, -1.0)
    assert seed.first_contact(robot, Q, np.zeros(6), 0.4, DT, ball, Phase.HIT) == 0.4
    assert seed.first_contact(robot, Q, np.zeros(6), 0.4, DT, ball, Phase.SETUP) is None
    far = Ball(robot.tip_placement(Q).translation + 0.2, WORLD.ball_radius, -1.0)
    assert seed.first_contact(robot, Q, np.zeros(6), 0.4, DT, far, Phase.HIT) is None


def test_seed_contact_restrikes_a_flying_ball_unless_told_not_to(robot, seed):
    """Re-tested every period (the report), the box also fires for a flying ball; with
    ``restrike=False`` only for the waiting one (bench/seed_analysis.py)."""
    tip = robot.tip_placement(Q).translation
    ball = Ball(tip + 0.05, WORLD.ball_radius, -1.0)
    ball.launch(0.0, np.array([1e-3, 0.0, 0.0]))
    assert seed.first_contact(robot, Q, np.zeros(6), 0.002, DT, ball, Phase.HIT) == 0.002
    once = SeedContact(SEED_TOLERANCE, restrike=False)
    assert once.first_contact(robot, Q, np.zeros(6), 0.002, DT, ball, Phase.HIT) is None
    tip_velocity = np.array([0.3, -0.2, 0.5])
    after = seed.ball_velocity_after(ImpactModel(), ball, 0.002, tip_velocity, np.eye(3)[0])
    np.testing.assert_allclose(after, tip_velocity)  # the report's transfer, flying or not
    mirror = seed.ball_velocity_after(
        ImpactModel("mirror", 0.5), ball, 0.002, tip_velocity, np.eye(3)[0]
    )
    np.testing.assert_allclose(mirror, [0.45, 0.0, 0.0])  # the law's own, given the normal


def test_a_gap_certificate_covers_only_periods_the_search_finds_clear(robot, contact, rng):
    """Random walks of a few periods from 10,000 measured gaps (waiting and flying balls):
    every period the certificate covers is one where the search finds no touch and the
    gap, sampled finely over the period, stays positive; and it covers many of them."""
    covered = touched = 0
    for k in range(10_000):
        q = Q + rng.uniform(-0.3, 0.3, 6)
        tip = robot.kinematics(q)
        offset = rng.normal(size=3)
        where = tip.position + rng.uniform(0.0, 0.08) * offset / np.linalg.norm(offset)
        ball = Ball(where + (FACE + rng.uniform(-0.01, 0.08)) * tip.normal, WORLD.ball_radius, -1.0)
        t = 0.0
        if k % 2:
            ball.launch(0.0, rng.uniform(-1.0, 1.0, 3))
            t = rng.uniform(0.0, 0.05)
        qd = rng.uniform(-1.0, 1.0, 6)
        gap = contact.start_gap(robot, q, qd, t, ball)
        certificate = GapCertificate(gap, ball, t, qd, DT)
        for _ in range(3):  # the next periods, each with its own command
            q, t, qd = q + qd * DT, t + DT, rng.uniform(-1.0, 1.0, 6)
            if not certificate.covers(qd, ball, t, DT, contact.reach):
                touched += contact.first_contact(robot, q, qd, t, DT, ball, Phase.HIT) is not None
                break
            covered += 1
            assert contact.first_contact(robot, q, qd, t, DT, ball, Phase.HIT) is None
            samples = DT * np.linspace(0.0, 1.0, 5)
            assert (
                min(contact.distance(robot, q + qd * s, ball.position(t + s)) for s in samples) > 0
            )
    assert covered > 10_000 and touched > 1_000


def test_a_gap_certificate_lapses_with_the_flight_it_was_measured_in(robot, contact):
    """A launch changes the ball's path: the certificate of the wait no longer covers."""
    ball = ball_ahead(robot, 0.05, flying=False)
    certificate = GapCertificate(
        contact.start_gap(robot, Q, 0 * Q, 0.0, ball), ball, 0.0, 0 * Q, DT
    )
    assert certificate.covers(0 * Q, ball, DT, DT, contact.reach)
    ball.launch(2 * DT, np.zeros(3))
    assert not certificate.covers(0 * Q, ball, 2 * DT, DT, contact.reach)
