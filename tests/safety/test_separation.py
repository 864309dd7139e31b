"""The plate clear of the flying ball just after contact (flyswatter.safety.separation):
the second-order proof (compiled) against the exact plate-ball distance, densely sampled."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.model import ballistics, ur_kinematics
from flyswatter.model.geometry import T_TOOL0_TIP, plate_ball_distance
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.safety import separation
from flyswatter.safety.separation import SeparationProof
from helpers.hits import ball_on_the_face, hit
from reference.separation import states

WINDOW = 0.04  # [s] after contact, as the motion checks prove it
GRAVITY = -9.81


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """Its robot, its bodies' reach and its limits."""
    return PrecisePlanner()


def _opening_proof(planner, opening: float) -> SeparationProof:
    """The planner's separation proof with an ``opening`` margin [m/s^2]."""
    checker = planner.checker
    return SeparationProof(
        planner.robot,
        checker.reach[checker.plate],
        planner.limits.jerk,
        WORLD.plate_half_extents,
        WORLD.ball_radius,
        opening,
    )


@pytest.fixture(scope="module")
def proof(planner) -> SeparationProof:
    """The proof with no opening margin (the gap not below zero)."""
    return _opening_proof(planner, 0.0)


def _exact_gap(planner, pieces, contact, times, fly, launch, gravity=GRAVITY) -> np.ndarray:
    """The exact plate-ball clearance [m] at ``times``."""
    q = states(pieces, contact, times)[0]
    tips = ur_kinematics.forward_kinematics(q) @ T_TOOL0_TIP
    ball = ballistics.position_at(fly, launch, gravity, times - contact)
    return plate_ball_distance(ball, tips[:, :3, :3], tips[:, :3, 3])


def test_the_gaps_rates_and_curvatures_are_their_time_derivatives(planner, proof):
    """a_k . d's rate and curvature (from Pinocchio's frame velocity and classical
    acceleration) match central differences of a_k . d along random brakes and returns."""
    rng = np.random.default_rng(1)
    step = 1e-5
    for _ in range(40):
        q, qd, _, pieces = hit(planner, rng)
        fly, launch = ball_on_the_face(planner, q, qd, rng, rng.uniform(0.0, 0.3))
        t = rng.uniform(step, WINDOW, 5)

        def at(times, fly=fly, launch=launch, pieces=pieces):
            return proof.gap_terms(pieces, 0.0, times, fly, launch, GRAVITY)

        now, ahead, behind = at(t), at(t + step), at(t - step)
        rate = (ahead.dot - behind.dot) / (2 * step)
        curvature = (ahead.dot - 2 * now.dot + behind.dot) / step**2
        np.testing.assert_allclose(now.rate, rate, atol=1e-7)
        np.testing.assert_allclose(now.curvature, curvature, atol=2e-3)


def test_the_cubic_bound_holds_over_random_intervals(planner, proof):
    """The bound the proof rests on: from either end of a random interval within 60 ms
    of a random brake's start, h_k + h_k' u + h_k'' u^2 / 2 - L u^3 / 6 (the sides at
    that end) is never above h_k itself at 41 points of the interval, for every axis;
    and the third-derivative bound L is not vacuous (it is below 1e6 m/s^3)."""
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(400):
        q, qd, _, pieces = hit(planner, rng)
        fly, launch = ball_on_the_face(planner, q, qd, rng, rng.uniform(-0.1, 0.3))
        for _ in range(5):
            t0 = rng.uniform(0.0, 0.06)
            span = 10 ** rng.uniform(-4, -1.5)
            u = np.linspace(0.0, span, 41)
            values = proof.gap_terms(pieces, 0.0, t0 + u, fly, launch, GRAVITY)
            L = proof.third_derivative_bound(pieces, 0.0, t0, t0 + u[-1], fly, launch, GRAVITY)
            assert 0.0 < L < 1e6
            dot = values.dot
            for end, direction in ((0, 1.0), (len(u) - 1, -1.0)):
                side = np.where(dot[end] >= 0.0, 1.0, -1.0)
                actual = side * dot - proof.offset
                g, rate, curvature = (
                    side * dot[end] - proof.offset,
                    side * values.rate[end],
                    side * values.curvature[end],
                )
                w = np.abs(u - u[end])[:, None]
                bound = g + direction * rate * w + 0.5 * curvature * w**2 - L * w**3 / 6.0
                assert np.all(actual >= bound - 1e-12)
                checked += 1
    assert checked == 4000


def test_the_cubic_minimum_is_the_least_value_over_the_span():
    """cubic_minimum against a dense evaluation, on random coefficients."""
    rng = np.random.default_rng(3)
    g, rate, curvature = rng.normal(size=(3, 2000)) * np.array([[1e-3], [0.1], [5.0]])
    L = 10 ** rng.uniform(1, 5, 2000)
    span = 10 ** rng.uniform(-4, -1, 2000)
    lowest = separation.cubic_minimum(g, rate, curvature, L, span)
    u = np.linspace(0.0, 1.0, 20001)[:, None] * span
    dense = (g + rate * u + 0.5 * curvature * u**2 - L * u**3 / 6.0).min(axis=0)
    assert np.all(lowest <= dense + 1e-15)
    np.testing.assert_allclose(lowest, dense, rtol=0, atol=1e-9 * np.abs(dense).max())


def test_a_proven_separation_is_clear_at_every_dense_sample(planner, proof):
    """On random brakes with the ball on the face: a ball pushed into the plate is never
    proven clear; whenever the proof holds, the exact plate-ball distance is not below
    zero (to the proof's rounding) at every 20 us of the window. Most balls leaving the
    face are proven clear."""
    rng = np.random.default_rng(4)
    proven = pushed_in = 0
    dense = np.arange(1, round(WINDOW / 2e-5) + 1) * 2e-5
    for _ in range(300):
        q, qd, _, pieces = hit(planner, rng)
        push = rng.uniform(-0.05, 0.5)
        fly, launch = ball_on_the_face(planner, q, qd, rng, push)
        failure = proof.prove(pieces, 0.0, WINDOW, fly, launch, GRAVITY)
        if push < 0.0:
            pushed_in += 1
            assert failure is not None and failure < 1e-3
        elif failure is None:
            proven += 1
            gap = _exact_gap(planner, pieces, 0.0, dense, fly, launch)
            assert gap.min() >= -separation.ROUNDING
    assert pushed_in > 10 and proven > 0.8 * (300 - pushed_in)


def test_an_opening_proof_keeps_its_margin_at_every_dense_sample(planner, proof):
    """With the planner's opening margin a: wherever the proof holds, the exact plate-ball
    distance is at least a u^2 / 2 (to the rounding) at every 20 us of the window, u after
    contact. And the margin is not idle: where the plain proof holds, an opening above the
    gap's own (min over the samples from 2 ms on of 2 gap / u^2) is refused."""
    strict = _opening_proof(planner, planner.config.separation_opening)
    rng = np.random.default_rng(6)
    dense = np.arange(1, round(WINDOW / 2e-5) + 1) * 2e-5
    proven = refused = 0
    for _ in range(60):
        q, qd, _, pieces = hit(planner, rng)
        fly, launch = ball_on_the_face(planner, q, qd, rng, 0.0)
        # leaving the face with its velocity, under a gravity of either sign and any size:
        # the plate falls behind the ball the faster or the slower
        gravity = rng.uniform(-60.0, 60.0)
        gap = _exact_gap(planner, pieces, 0.0, dense, fly, launch, gravity)
        if strict.prove(pieces, 0.0, WINDOW, fly, launch, gravity) is None:
            proven += 1
            assert np.all(gap >= 0.5 * strict.opening * dense**2 - separation.ROUNDING)
        if proof.prove(pieces, 0.0, WINDOW, fly, launch, gravity) is None:
            # from 2 ms on, where a u^2 / 2 is far above the proof's rounding
            later = dense >= 2e-3
            own = float(np.min(2.0 * gap[later] / dense[later] ** 2))
            tight = _opening_proof(planner, 1.01 * own + 1e-3)
            assert tight.prove(pieces, 0.0, WINDOW, fly, launch, gravity) is not None
            refused += 1
    assert proven > 10 and refused > 10, (proven, refused)


def test_the_planners_hits_are_proven_and_a_slower_ball_is_caught_up(planner, proof):
    """The planner's own hits (the transfer impact: no relative speed at contact, the
    plate braking away) are proven clear; the same ball 1 mm/s slower along its launch
    is not."""
    from flyswatter.model.scenario import Scenario

    for fly in ((0.5, 0.5, 0.5), (0.8, -0.3, 0.9), (-0.4, 0.7, 0.6)):
        scenario = Scenario(fly, (2.0, -2.0, 0.0))
        plan = planner.plan(scenario)
        approach, brake, back = (segment.trajectory for segment in plan.motion.segments)
        contact, launch = approach.duration, plan.ballistic.launch_velocity
        args = (scenario.fly_position, launch, scenario.gravity)
        assert proof.prove((brake, back), contact, contact + WINDOW, *args) is None
        slower = launch - 1e-3 * launch / np.linalg.norm(launch)
        failure = proof.prove(
            (brake, back),
            contact,
            contact + WINDOW,
            scenario.fly_position,
            slower,
            scenario.gravity,
        )
        assert failure is not None and contact <= failure <= contact + WINDOW


def test_a_gap_that_cannot_be_measured_is_not_proven(planner, proof):
    """A NaN in the ball's state fails at once."""
    rng = np.random.default_rng(5)
    q, qd, _, pieces = hit(planner, rng)
    fly, launch = ball_on_the_face(planner, q, qd, rng, 0.2)
    launch[0] = np.nan
    assert proof.prove(pieces, 0.0, WINDOW, fly, launch, GRAVITY) is not None
