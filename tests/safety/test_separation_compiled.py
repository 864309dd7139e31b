"""The compiled separation proof (cpp/separation.cpp) against the NumPy proof it replaced
(tests/reference/separation.py): the same answer, None or the same failure time, on random
brakes and balls, balls pushed into the plate and NaN inputs; the same gap terms and
third-derivative bounds; and its refusals of malformed input."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.model.dynamics import _compiled_core
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.safety import separation
from flyswatter.safety.separation import SeparationProof
from helpers.hits import ball_on_the_face, hit
from reference import separation as reference

TOLERANCE = 1e-12  # [s] between the two failure times; relative for the terms
WINDOW = 0.04  # [s] after contact, as the motion checks prove it
GRAVITY = -9.81


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """Its robot, its bodies' reach and its limits."""
    return PrecisePlanner()


def _proofs(planner, opening: float) -> tuple[SeparationProof, reference.SeparationProof]:
    """The compiled proof and the reference, on the same numbers and opening."""
    checker = planner.checker
    args = (
        planner.robot,
        checker.reach[checker.plate],
        planner.limits.jerk,
        WORLD.plate_half_extents,
        WORLD.ball_radius,
        opening,
    )
    return SeparationProof(*args), reference.SeparationProof(*args)


@pytest.fixture(scope="module")
def proofs(planner) -> tuple[SeparationProof, reference.SeparationProof]:
    """The compiled proof and the reference, with no opening margin."""
    return _proofs(planner, 0.0)


@pytest.fixture(scope="module")
def opening_proofs(planner) -> tuple[SeparationProof, reference.SeparationProof]:
    """The two with the planner's opening margin."""
    return _proofs(planner, planner.config.separation_opening)


def _case(planner, rng: np.random.Generator, pieces, q, qd):
    """A random window and ball for a hit at q: on the face with a random push (none, out
    of the face, into it), now and then a NaN, a window that is empty or not after 0."""
    kind = rng.integers(10)
    push = (0.0, rng.uniform(-0.05, 0.0), rng.uniform(0.0, 0.5))[rng.integers(3)]
    fly, launch = ball_on_the_face(planner, q, qd, rng, push)
    contact = 0.0 if rng.integers(2) else float(rng.uniform(0.0, 3.0))
    until = contact + (WINDOW if rng.integers(2) else float(rng.uniform(1e-4, 0.08)))
    gravity = GRAVITY
    if kind == 0:  # a NaN somewhere
        which = rng.integers(5)
        if which == 0:
            fly[rng.integers(3)] = np.nan
        elif which == 1:
            launch[rng.integers(3)] = np.nan
        elif which == 2:
            gravity = np.nan
        elif which == 3:
            contact = np.nan
        else:
            until = np.nan
    elif kind == 1:  # an empty window, or one ending before the contact
        until = contact - float(rng.uniform(0.0, 0.01))
    elif kind == 2:  # a ball a little away from the face, or sunk into the plate
        fly = fly + rng.normal(0.0, 2e-3, 3)
    return contact, until, fly, launch, gravity


def test_the_proofs_equal_the_reference_on_random_brakes_and_balls(planner, proofs, opening_proofs):
    """10,000 random proofs (2,000 random brakes and returns, five balls each), with and
    without the opening margin in turn: the compiled proof answers as the reference does,
    None or the same failure time to 1e-12 s; both prove some, refuse some, and every NaN
    is refused or the window empty."""
    rng = np.random.default_rng(11)
    count = proven = refused = 0
    for _ in range(2000):
        q, qd, _, pieces = hit(planner, rng)
        for _ in range(5):
            compiled, numpy_proof = (proofs, opening_proofs)[count % 2]
            contact, until, fly, launch, gravity = _case(planner, rng, pieces, q, qd)
            args = (pieces, contact, until, fly, launch, gravity)
            got, want = compiled.prove(*args), numpy_proof.prove(*args)
            if want is None:
                assert got is None, args
                proven += until > contact
            else:
                assert got is not None, args
                assert got == pytest.approx(want, abs=TOLERANCE, nan_ok=True)
                refused += 1
            count += 1
    assert count >= 10_000
    assert proven > 1000 and refused > 1000


@pytest.mark.parametrize("margin", [False, True], ids=["no opening", "opening"])
def test_the_planners_transfer_hits_equal_the_reference(planner, proofs, opening_proofs, margin):
    """Balls leaving the face with its own velocity (the transfer impact: the proof's
    hardest case, many rounds of splitting), and 1 mm/s slower into it: the same answers,
    with and without the opening margin."""
    compiled, numpy_proof = opening_proofs if margin else proofs
    rng = np.random.default_rng(12)
    for _ in range(100):
        q, qd, _, pieces = hit(planner, rng)
        fly, launch = ball_on_the_face(planner, q, qd, rng, 0.0)
        for ball in (launch, launch - 1e-3 * launch / np.linalg.norm(launch)):
            args = (pieces, 0.0, WINDOW, fly, ball, GRAVITY)
            got, want = compiled.prove(*args), numpy_proof.prove(*args)
            assert (got is None) == (want is None)
            if want is not None:
                assert abs(got - want) <= TOLERANCE


def test_the_gap_terms_and_bounds_equal_the_reference(planner, proofs):
    """The joints, a_k . d, its rate and curvature, |d| and |d'| at 10,000 random times
    (before, inside and after the pieces), and the third-derivative bound over random
    intervals: the reference's (Pinocchio's Python frame kinematics), to 1e-12 relative."""
    compiled, numpy_proof = proofs
    rng = np.random.default_rng(13)
    count = 0
    for _ in range(100):
        q, qd, _, pieces = hit(planner, rng)
        fly, launch = ball_on_the_face(planner, q, qd, rng, rng.uniform(-0.1, 0.3))
        end = sum(piece.duration for piece in pieces)
        times = rng.uniform(-0.01, end + 0.1, 100)
        got = compiled.gap_terms(pieces, 0.0, times, fly, launch, GRAVITY)
        want = numpy_proof._values(pieces, 0.0, times, fly, launch, GRAVITY)
        for name in got._fields:
            value, expected = getattr(got, name), getattr(want, name)
            scale = max(1.0, float(np.abs(expected).max()))
            np.testing.assert_allclose(value, expected, rtol=0.0, atol=TOLERANCE * scale)
        t0 = rng.uniform(0.0, 0.06)
        span = 10 ** rng.uniform(-6, -1.5)
        bound = compiled.third_derivative_bound(pieces, 0.0, t0, t0 + span, fly, launch, GRAVITY)
        ends = numpy_proof._values(pieces, 0.0, np.array([t0, t0 + span]), fly, launch, GRAVITY)
        expected = numpy_proof._third_derivative_bound(
            ends, np.array([0]), np.array([1]), np.array([(t0 + span) - t0])
        )[0]
        assert bound == pytest.approx(expected, rel=TOLERANCE)
        count += len(times)
    assert count >= 10_000


def test_the_cubic_minimum_equals_the_reference():
    """10,000 random cubics (NaN among them): the compiled minimum is the reference's."""
    rng = np.random.default_rng(14)
    g, rate, curvature = rng.normal(size=(3, 10_000)) * np.array([[1e-3], [0.1], [5.0]])
    L = 10 ** rng.uniform(1, 5, 10_000)
    span = 10 ** rng.uniform(-4, -1, 10_000)
    rate[::97] = np.nan
    got = separation.cubic_minimum(g, rate, curvature, L, span)
    want = reference.cubic_minimum(g, rate, curvature, L, span)
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-18)
    assert np.isnan(got[::97]).all()


def test_malformed_input_is_refused_at_the_boundary(planner, proofs):
    """Wrong shapes and pieces that do not move the model's joints: ValueError (or
    TypeError for what is not a trajectory), never a read out of bounds."""
    compiled, _ = proofs
    rng = np.random.default_rng(15)
    q, qd, _, pieces = hit(planner, rng)
    fly, launch = ball_on_the_face(planner, q, qd, rng, 0.2)
    core, motion = compiled._core, [piece.compiled() for piece in pieces]
    with pytest.raises(ValueError, match="fly must be"):
        core.prove(motion, 0.0, WINDOW, fly[:2].copy(), launch, GRAVITY)
    with pytest.raises(ValueError, match="launch must be"):
        core.prove(motion, 0.0, WINDOW, fly, launch[None], GRAVITY)
    with pytest.raises(ValueError, match="times must be"):
        core.values(motion, 0.0, np.zeros((2, 2)), fly, launch, GRAVITY)
    other = _compiled_core().RuckigPhases(**_three_joints(pieces[0]), duration=pieces[0].duration)
    with pytest.raises(ValueError, match="model's 6 joints"):
        core.prove([other], 0.0, WINDOW, fly, launch, GRAVITY)
    with pytest.raises((TypeError, ValueError)):
        core.prove([None], 0.0, WINDOW, fly, launch, GRAVITY)
    robot = planner.robot
    tip = robot.model.frames[robot.tip_frame_id]
    numbers = {
        "dynamics": robot.dynamics._core, "tip_joint": int(tip.parentJoint),
        "tip_rotation": np.ascontiguousarray(tip.placement.rotation),
        "tip_translation": np.ascontiguousarray(tip.placement.translation),
        "reach": compiled.reach, "jerk": compiled.jerk, "offset": compiled.offset,
        "first_samples": separation.FIRST_SAMPLES, "rounding": separation.ROUNDING,
        "min_interval": separation.MIN_INTERVAL, "max_rounds": separation.MAX_ROUNDS,
        "opening": 0.1,
    }  # fmt: skip
    _compiled_core().SeparationProof(**numbers)  # well-formed: built
    for name, wrong in (("tip_joint", 7), ("tip_joint", 0), ("reach", compiled.reach[:5].copy()),
                        ("tip_rotation", np.eye(4)), ("offset", np.zeros(2)),
                        ("first_samples", np.zeros(0)), ("opening", -0.1),
                        ("opening", np.nan), ("opening", np.inf)):  # fmt: skip
        with pytest.raises(ValueError):
            _compiled_core().SeparationProof(**{**numbers, name: wrong})


def _three_joints(trajectory) -> dict[str, np.ndarray]:
    """The phase table of a trajectory's first three joints, as RuckigPhases takes it."""
    rows = trajectory.compiled().table
    return {name: np.ascontiguousarray(x[:3]) for name, x in rows.items()}
