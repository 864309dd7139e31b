"""The compiled ball gaps of the motion checks against the NumPy reference: random
configurations, balls far and near, inside the plate, on its faces, edges and corners,
and on the capsules' axes; and the shapes they refuse."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.model import ur_kinematics
from flyswatter.planning.precise import PrecisePlanner
from reference import clearance as reference

SAMPLES = 10_000  # random configurations, one ball each
TOLERANCE = 1e-12  # [m]
# the kinds of balls, row by row in turn
FAR, NEAR, INSIDE, FACE, EDGE, CORNER, AXIS = range(7)


@pytest.fixture(scope="module")
def checker():
    return PrecisePlanner().checker


@pytest.fixture(scope="module")
def placements(robot, checker) -> np.ndarray:
    """(SAMPLES, K, 4, 4) every collision object at configurations uniform within the
    joint limits."""
    rng = np.random.default_rng(2025)
    model = robot.model
    q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, size=(SAMPLES, 6))
    return checker.bodies.placements(ur_kinematics.link_placements(q))


def _in(placement: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Points given in the objects' frames (N, 3), in the world."""
    return np.einsum("nij,nj->ni", placement[:, :3, :3], local) + placement[:, :3, 3]


def _balls(
    checker, placements: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One ball per configuration, of each kind in turn: far, near an object, inside the
    plate, on a face, an edge or a corner of it, on a capsule's axis (within it, at its
    ends and beyond them).

    Returns:
        (N, 3) the balls [m], (N,) their kinds, and for the axis balls the object and
        where along its capsule's segment (0 and 1 its ends).
    """
    n, objects = placements.shape[:2]
    half = np.asarray(checker.monitor.plate_half_extents, float)
    plate = placements[:, checker.plate]
    k = rng.integers(0, objects, size=n)  # an object for the near and axis balls
    chosen = placements[np.arange(n), k]
    signs = rng.choice([-1.0, 1.0], size=(n, 3))
    inside = rng.uniform(-1.0, 1.0, size=(n, 3))
    # on the plate's surface: 1 (faces), 2 (edges) or 3 (corners) coordinates at +-half
    on_faces = [np.where(np.arange(3) < c, signs, inside)[:, rng.permutation(3)] for c in (1, 2, 3)]
    capsules = checker.bodies.capsules[k]
    s = rng.choice([0.0, 1.0, -0.2, 1.2, 0.5], size=n)
    s = np.where(s == 0.5, rng.uniform(0.0, 1.0, size=n), s)
    axis = capsules[:, 0] + s[:, None] * (capsules[:, 1] - capsules[:, 0])
    kinds = [
        rng.uniform(-3.0, 3.0, size=(n, 3)),  # far
        chosen[:, :3, 3] + rng.normal(scale=0.1, size=(n, 3)),  # near an object
        _in(plate, inside * half),
        *(_in(plate, face * half) for face in on_faces),
        _in(chosen, axis),
    ]
    kind = np.arange(n) % len(kinds)
    return np.stack(kinds)[kind, np.arange(n)], kind, k, s


def test_ball_gaps_equal_the_reference(checker, placements):
    """Every object's gap to the ball, batch by batch of random sizes (1 to 400)."""
    rng = np.random.default_rng(7)
    balls = _balls(checker, placements, rng)[0]
    bodies, plate = checker.bodies, checker.plate
    half = checker.monitor.plate_half_extents
    start = 0
    while start < SAMPLES:
        rows = slice(start, min(SAMPLES, start + int(rng.integers(1, 401))))
        got = checker._ball_gaps(balls[rows], placements[rows])
        expected = reference.ball_gaps(bodies, plate, half, balls[rows], placements[rows])
        assert got.shape == expected.shape == (len(balls[rows]), len(bodies.names))
        np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)
        start = rows.stop


def test_the_balls_are_where_their_kind_says(checker, placements):
    """Inside the plate's box, on its surface, on a capsule's axis (the gap to the
    capsule minus its radius): the comparison above covers these cases."""
    balls, kind, k, s = _balls(checker, placements, np.random.default_rng(7))
    gaps = checker._ball_gaps(balls, placements) + WORLD.ball_radius
    box = gaps[:, checker.plate]
    assert np.all(box[kind == INSIDE] < 0.0)
    assert np.all(np.abs(box[np.isin(kind, [FACE, EDGE, CORNER])]) < 1e-12)
    rows = np.nonzero((kind == AXIS) & (k != checker.plate) & (s >= 0.0) & (s <= 1.0))[0]
    assert len(rows) > SAMPLES // 20
    np.testing.assert_allclose(
        gaps[rows, k[rows]], -checker.bodies.capsule_radii[k[rows]], rtol=0, atol=1e-12
    )


def test_a_broadcast_ball_is_the_same_ball_in_every_row(checker, placements):
    """The waiting ball is one centre broadcast over the samples (a read-only view)."""
    fly = np.array([0.4, -0.8, 0.6])
    rows = placements[:50]
    broadcast = checker._ball_gaps(np.broadcast_to(fly, (50, 3)), rows)
    np.testing.assert_array_equal(broadcast, checker._ball_gaps(np.tile(fly, (50, 1)), rows))


def test_a_nan_ball_gives_nan_where_the_reference_does(checker, placements):
    balls = np.tile([0.4, -0.8, 0.6], (10, 1))
    balls[3, 1] = np.nan
    rows = placements[:10].copy()
    rows[6, 2, 0, 3] = np.nan
    got = checker._ball_gaps(balls, rows)
    expected = reference.ball_gaps(
        checker.bodies, checker.plate, checker.monitor.plate_half_extents, balls, rows
    )
    assert np.isnan(expected).any()
    np.testing.assert_array_equal(np.isnan(got), np.isnan(expected))


def test_an_empty_batch_has_no_rows(checker, placements):
    assert checker._ball_gaps(np.zeros((0, 3)), placements[:0]).shape == (0, placements.shape[1])


def test_batches_of_other_shapes_are_refused(checker, placements):
    objects = placements.shape[1]
    core = checker._ball_clearance
    assert core.objects == objects
    with pytest.raises(ValueError, match=r"balls must be an \(n, 3\) array"):
        core.gaps(np.zeros((5, 2)), placements[:5])
    with pytest.raises(ValueError, match=r"balls must be an \(n, 3\) array"):
        core.gaps(np.zeros(3), placements[:1])
    for wrong in (placements[:4], placements[:5, :-1], placements[:5, :, :3], placements[:5, 0]):
        with pytest.raises(ValueError, match=rf"placements must be an \(n, {objects}, 4, 4\)"):
            core.gaps(np.zeros((5, 3)), wrong)


def test_capsules_the_core_cannot_use_are_refused(checker):
    core_type = type(checker._ball_clearance)
    capsules, radii = np.zeros((3, 2, 3)), np.ones(3)
    assert core_type(capsules, radii, 2, np.ones(3), 0.02).objects == 3
    for args, message in [
        ((np.zeros((3, 3, 3)), radii, 0, np.ones(3), 0.02), "capsules"),
        ((capsules, np.ones(2), 0, np.ones(3), 0.02), "radii"),
        ((capsules, radii, 3, np.ones(3), 0.02), "plate"),
        ((capsules, radii, -1, np.ones(3), 0.02), "plate"),
        ((capsules, radii, 0, np.ones(4), 0.02), "plate_half_extents"),
    ]:
        with pytest.raises(ValueError, match=message):
            core_type(*args)
