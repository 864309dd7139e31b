"""The contact models (flyswatter.physics.contact): the exact plate-sphere contact of
precise mode over one control period, and the report's box of seed mode."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.model.scenario import ImpactModel
from flyswatter.physics.ball import Ball
from flyswatter.physics.contact import BISECTION_TOLERANCE, SUBSTEPS, PlateContact, SeedContact
from flyswatter.trajectories.trajectory import Phase

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])  # a pose with the plate well clear of the arm
DT = WORLD.control_period
CONTACT = PlateContact(WORLD.plate_half_extents, WORLD.ball_radius)
FACE = WORLD.plate_half_extents[0] + WORLD.ball_radius  # tip to ball centre when touching [m]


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


def test_first_touch_of_a_waiting_ball_is_where_the_gap_closes(robot):
    """Plate driven at 2 m/s at a ball 1.5 mm away: touch after 0.75 ms, to the tolerance."""
    _, qd = translating(robot, 2.0)
    ball = ball_ahead(robot, 1.5e-3, flying=False)
    touch = CONTACT.first_contact(robot, Q, qd, 0.0, DT, ball, Phase.HIT)
    # the plate's own rotation-free path is linear in q only to first order
    assert touch == pytest.approx(0.75e-3, abs=2e-6 + BISECTION_TOLERANCE)


@pytest.mark.parametrize("substep", range(SUBSTEPS))
@pytest.mark.parametrize("flying", [False, True])
def test_a_touch_in_any_substep_is_found_and_timed(robot, substep, flying):
    """A touch three quarters into substep k of the period (the last included) is found,
    at the time the gap closes, for a waiting and for a flying ball."""
    speed = 2.0  # [m/s]
    touch_at = DT * (substep + 0.75) / SUBSTEPS  # [s] into the period
    _, qd = translating(robot, speed)
    ball = ball_ahead(robot, speed * touch_at, flying)  # a flying one at its apex at t = 0
    touch = CONTACT.first_contact(robot, Q, qd, 0.0, DT, ball, Phase.HIT)
    assert touch is not None
    # the ball falls by at most |g| dt^2 / 2 = 2 um in the period (g = -1 m/s^2 here)
    assert touch == pytest.approx(touch_at, abs=2e-6 + BISECTION_TOLERANCE)


def test_plate_moving_away_from_a_waiting_ball_never_touches_it(robot):
    """The same ball with the plate driven away: no touch in the period."""
    _, qd = translating(robot, -2.0)
    ball = ball_ahead(robot, 1.5e-3, flying=False)
    assert CONTACT.first_contact(robot, Q, qd, 0.0, DT, ball, Phase.HIT) is None


def test_plate_overlapping_a_flying_ball_and_closing_on_it_strikes_it(robot):
    """A plate 0.2 mm into a flying ball, driven deeper at 2 m/s, hits it then and there:
    it does not pass through (the ball leaves with the plate's normal speed)."""
    normal, qd = translating(robot, 2.0)
    ball = ball_ahead(robot, -2e-4, flying=True)
    touch = CONTACT.first_contact(robot, Q, qd, 0.01, DT, ball, Phase.HIT)
    assert touch == 0.01
    tip_velocity = robot.kinematics(Q).J_tip[:3] @ qd
    after = CONTACT.ball_velocity_after(ImpactModel(), ball, touch, tip_velocity, normal)
    assert after is not None
    assert np.dot(after, normal) == pytest.approx(2.0, rel=1e-9)


def test_plate_overlapping_a_flying_ball_and_leaving_it_is_no_impact(robot):
    """The same overlap with the plate moving away: the touch is no impact."""
    normal, qd = translating(robot, -2.0)
    ball = ball_ahead(robot, -2e-4, flying=True)
    touch = CONTACT.first_contact(robot, Q, qd, 0.01, DT, ball, Phase.HIT)
    tip_velocity = robot.kinematics(Q).J_tip[:3] @ qd
    assert CONTACT.ball_velocity_after(ImpactModel(), ball, touch, tip_velocity, normal) is None


# --- the report's contact (seed mode) ------------------------------------------------

SEED = SeedContact(WORLD.ball_radius + 0.1)


def test_seed_contact_fires_at_the_period_start_in_the_hit_only(robot):
    """The report's box holds at the period's start: a touch at t, in the hit sequence
    only, and never for a ball at rest."""
    ball = Ball(robot.tip_placement(Q).translation + 0.05, WORLD.ball_radius, -1.0)
    assert SEED.first_contact(robot, Q, np.zeros(6), 0.4, DT, ball, Phase.HIT) == 0.4
    assert SEED.first_contact(robot, Q, np.zeros(6), 0.4, DT, ball, Phase.SETUP) is None
    far = Ball(robot.tip_placement(Q).translation + 0.2, WORLD.ball_radius, -1.0)
    assert SEED.first_contact(robot, Q, np.zeros(6), 0.4, DT, far, Phase.HIT) is None


def test_seed_contact_restrikes_a_flying_ball_unless_told_not_to(robot):
    """Re-tested every period (the report), the box also fires for a flying ball; with
    ``restrike=False`` only for the waiting one (bench/seed_analysis.py)."""
    tip = robot.tip_placement(Q).translation
    ball = Ball(tip + 0.05, WORLD.ball_radius, -1.0)
    ball.launch(0.0, np.array([1e-3, 0.0, 0.0]))
    assert SEED.first_contact(robot, Q, np.zeros(6), 0.002, DT, ball, Phase.HIT) == 0.002
    once = SeedContact(WORLD.ball_radius + 0.1, restrike=False)
    assert once.first_contact(robot, Q, np.zeros(6), 0.002, DT, ball, Phase.HIT) is None
    tip_velocity = np.array([0.3, -0.2, 0.5])
    after = SEED.ball_velocity_after(ImpactModel(), ball, 0.002, tip_velocity, np.eye(3)[0])
    np.testing.assert_allclose(after, tip_velocity)  # the report's transfer, flying or not
