"""The compiled hull distances against the Python reference (coal's Python API, one pair a
call) on random configurations, and the compiled core's errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.errors import FlyswatterError
from flyswatter.model import ur_kinematics
from flyswatter.safety.self_collision import SelfCollision
from reference import distances as reference

SAMPLES = 10_000  # random configurations per comparison
TOLERANCE = 1e-12  # [m] and for unit directions


@pytest.fixture(scope="module")
def bodies(robot) -> SelfCollision:
    return SelfCollision(robot)


@pytest.fixture(scope="module")
def python(bodies) -> reference.Distances:
    return reference.Distances(bodies)


def _configurations(bodies, rng, n):
    """n random configurations (q uniform within the joint limits) and their placements
    (n, K, 4, 4), with one random pair each."""
    qs = rng.uniform(UR10.position_lower, UR10.position_upper, (n, 6))
    placements = bodies.placements(ur_kinematics.link_placements(qs))
    return qs, placements, rng.integers(0, len(bodies.pairs), n)


def _touching(bodies, python, placements, pairs, depths):
    """The placements with each pair's first body moved along its witness direction until
    the hulls touch (bisection on the sign of the reference distance), then pressed in by
    ``depths`` [m] (0: touching; negative: apart)."""
    out = placements.copy()
    for i, (placed, pair) in enumerate(zip(placements, pairs, strict=True)):
        a = bodies.pairs[pair][0]
        start, direction = python.witness_direction(placed, int(pair))
        towards = placed[a, :3, :3] @ direction

        def moved(s, placed=placed, a=a, towards=towards):
            shifted = placed.copy()
            shifted[a, :3, 3] -= s * towards
            return shifted

        clear, overlapping = 0.0, max(start, 0.0) + 0.01
        for _ in range(40):
            middle = 0.5 * (clear + overlapping)
            if python.pair_distance(moved(middle), int(pair)) > 0.0:
                clear = middle
            else:
                overlapping = middle
        out[i] = moved(overlapping + depths[i])
    return out


def test_pair_distances_equal_the_reference(bodies, python, rng):
    """10,000 random configurations, one random pair each (many overlapping): the batch
    and the one-pair call give the reference's distance to 1e-12."""
    _, placements, pairs = _configurations(bodies, rng, SAMPLES)
    expected = np.array(
        [python.pair_distance(p, int(k)) for p, k in zip(placements, pairs, strict=True)]
    )
    assert (expected < 0.0).sum() > 100 and (expected > 0.0).sum() > 1000
    got = bodies.pair_distances(placements, pairs)
    assert got.shape == (SAMPLES,)
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)
    for n in range(0, SAMPLES, 97):
        assert bodies.pair_distance(placements[n], int(pairs[n])) == pytest.approx(
            expected[n], abs=TOLERANCE
        )


def test_witness_directions_equal_the_reference(bodies, python, rng):
    """10,000 random configurations, and pairs pressed into contact (touching, barely and
    clearly overlapping, just apart: where the fallback to the origins' direction takes
    over): distances and directions are the reference's to 1e-12."""
    _, placements, pairs = _configurations(bodies, rng, SAMPLES)
    contact = slice(0, 200)
    depths = rng.choice([0.0, 1e-9, 1e-7, 1e-5, 1e-3, -1e-9, -1e-6], size=200)
    placements[contact] = _touching(bodies, python, placements[contact], pairs[contact], depths)
    expected = [python.witness_direction(p, int(k)) for p, k in zip(placements, pairs, strict=True)]
    distances = np.array([d for d, _ in expected])
    directions = np.array([u for _, u in expected])
    got_distances, got_directions = bodies.witness_directions(placements, pairs)
    assert got_directions.shape == (SAMPLES, 3)
    np.testing.assert_allclose(got_distances, distances, rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(got_directions, directions, rtol=0, atol=TOLERANCE)
    # the fallback: coal's nearest points coincide at a contact it reports as a touch
    fallback = 0
    for n in range(200):
        python.pair_distance(placements[n], int(pairs[n]))
        first, second = python.witnesses()
        fallback += np.linalg.norm(first - second) < 1e-9
    assert fallback > 10
    one = bodies.witness_direction(placements[0], int(pairs[0]))
    assert one[0] == pytest.approx(distances[0], abs=TOLERANCE)
    np.testing.assert_allclose(one[1], directions[0], rtol=0, atol=TOLERANCE)


def test_ball_distances_equal_the_reference(bodies, python, rng):
    """10,000 random points (inside, near and far from the hulls) to random objects at
    random configurations: the reference's distance to 1e-12, one point a call and all
    in one batch."""
    _, placements, _ = _configurations(bodies, rng, SAMPLES)
    objects = rng.integers(0, len(bodies.names), SAMPLES)
    placed = placements[np.arange(SAMPLES), objects]
    # around each object's origin: many inside its hull, some on its surface's far side
    centres = placed[:, :3, 3] + rng.normal(scale=0.1, size=(SAMPLES, 3))
    expected = np.array(
        [
            python.ball_distance(p, int(k), c)
            for p, k, c in zip(placed, objects, centres, strict=True)
        ]
    )
    assert (expected < 0.0).sum() > 500 and (expected > 0.05).sum() > 500
    got = np.array(
        [
            bodies.ball_distance(p, int(k), c)
            for p, k, c in zip(placed, objects, centres, strict=True)
        ]
    )
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)
    batch = bodies.ball_distances(placed, objects, centres)
    np.testing.assert_allclose(batch, expected, rtol=0, atol=TOLERANCE)


def test_nearest_equals_the_reference(bodies, python, rng):
    """10,000 random configurations: the same nearest pair, distance and witnesses as the
    reference's branch and bound, with no bound and with one (``below`` = 0: only
    overlaps count) that about half of them miss."""
    qs, placements, _ = _configurations(bodies, rng, SAMPLES)
    missed = 0
    for n in range(SAMPLES):
        below = np.inf if n % 2 else 0.0
        got = bodies.nearest(placements=placements[n], below=below)
        expected = python.nearest(placements=placements[n], below=below)
        if expected is None:
            assert got is None
            missed += 1
            continue
        assert got.pair == expected.pair
        assert got.distance == pytest.approx(expected.distance, abs=TOLERANCE)
        for ours, theirs in zip(got.witness, expected.witness, strict=True):
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=TOLERANCE)
    assert SAMPLES // 10 < missed < SAMPLES // 2
    near = bodies.nearest(qs[0])
    assert near is not None and near.distance == python.nearest(qs[0]).distance


def test_episode_minimum_equals_the_reference(bodies, python, rng):
    """Records of random configurations with held and exactly repeated stretches (10,000
    configurations in all): the reference's minimum, to 1e-12."""
    for _ in range(10):
        moving = rng.uniform(UR10.position_lower, UR10.position_upper, (600, 6))
        held = moving[-1] + rng.normal(scale=1e-7, size=(300, 6))
        qs = np.vstack([moving, held, moving[:100]])
        assert bodies.episode_minimum(qs) == pytest.approx(
            python.episode_minimum(qs), abs=TOLERANCE
        )


def test_episode_minimum_is_the_capsule_branch_and_bounds_to_the_bit(bodies, rng):
    """Smooth random motions sampled every 2 ms (an episode's record: 12 of 1,000
    configurations, held stretches among them) and records of random configurations, some
    of them again at the end: the
    same minimum as the branch and bound on capsule bounds alone, to the last bit, though
    the separating directions pass most candidates over."""
    from reference import self_collision as capsules_only

    for k in range(12):
        speeds = np.cumsum(rng.normal(scale=0.05, size=(1000, 6)), axis=0)
        speeds[rng.uniform(size=1000) < 0.2] = 0.0  # held periods
        start = rng.uniform(UR10.position_lower, UR10.position_upper)
        qs = start + 0.002 * np.cumsum(speeds, axis=0)
        assert bodies.episode_minimum(qs) == capsules_only.episode_minimum(bodies, qs), k
    for _ in range(5):  # the first configurations again at the end: repeated representatives
        qs = rng.uniform(UR10.position_lower, UR10.position_upper, (2000, 6))
        qs = np.vstack([qs, qs[:300]])
        assert bodies.episode_minimum(qs) == capsules_only.episode_minimum(bodies, qs)


def test_nearest_distance_refuses_a_negative_margin(bodies):
    """The margin a separating bound must leave is never negative."""
    placements = bodies.placements_at(np.zeros((1, 6)))[1]
    bounds = bodies.capsule_distances(placements)
    self_bodies, hulls = bodies.compiled
    order = np.argsort(bounds, axis=None)
    with pytest.raises(ValueError):
        hulls.nearest_distance(self_bodies, placements, bounds, order, np.zeros(1), -1.0)
    with pytest.raises(ValueError):
        hulls.nearest_distance(self_bodies, placements, bounds[:, :-1], order, np.zeros(1), 0.0)


def test_shapes_are_checked_at_the_boundary(bodies):
    """Arrays of the wrong shape and indices out of range raise ValueError, and an empty
    batch gives an empty answer."""
    K, P = len(bodies.names), len(bodies.pairs)
    placements = np.tile(np.eye(4), (2, K, 1, 1))
    core = bodies._core
    with pytest.raises(ValueError, match="placements"):
        bodies.pair_distances(placements[:, :-1], np.zeros(2, int))
    with pytest.raises(ValueError, match="placements"):
        bodies.pair_distances(placements[..., :3, :], np.zeros(2, int))
    with pytest.raises(ValueError, match=r"pairs must be an \(m,\)"):
        bodies.witness_directions(placements, np.zeros(3, int))
    with pytest.raises(ValueError, match="out of range"):
        bodies.pair_distances(placements, np.array([0, P]))
    with pytest.raises(ValueError, match="out of range"):
        bodies.witness_directions(placements, np.array([-1, 0]))
    with pytest.raises(ValueError, match="out of range"):
        bodies.ball_distance(np.eye(4), K, np.zeros(3))
    with pytest.raises(ValueError, match="centres"):
        bodies.ball_distances(placements[:, 0], np.zeros(2, int), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="objects"):
        bodies.ball_distances(placements[:, 0], np.zeros(3, int), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"placements must be an \(m, 4, 4\)"):
        bodies.ball_distances(placements, np.zeros(2, int), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="bounds"):
        core.nearest(placements, np.zeros((2, P + 1)), np.zeros(1, np.int64), np.zeros(2), 1.0)
    with pytest.raises(ValueError, match="out of range"):
        core.nearest(placements, np.zeros((2, P)), np.array([2 * P]), np.zeros(2), 1.0)
    with pytest.raises(ValueError, match="placements"):
        bodies.pair_distances(placements[0], np.zeros(2, int))  # (K, 4, 4): not a batch
    with pytest.raises(ValueError, match="pairs"):
        bodies.pair_distances(placements, np.zeros((2, 1), int))
    assert bodies.pair_distances(placements[:0], np.zeros(0, int)).shape == (0,)
    assert bodies.witness_directions(placements[:0], np.zeros(0, int))[1].shape == (0, 3)


def test_hull_shapes_refuse_what_coal_cannot_measure():
    """A hull's arrays of the wrong shape, too few points or a triangle's index out of
    range raise ValueError; so do pairs naming no object."""
    import _flyswatter_core as core

    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    faces = np.array([[0, 1, 2], [1, 2, 3], [4, 5, 6], [5, 6, 7]], np.int64)
    core.HullShape.convex(cube, faces)
    with pytest.raises(ValueError, match="at least 4"):
        core.HullShape.convex(cube[:3], faces[:, :1] * 0 + [0, 1, 2])
    with pytest.raises(ValueError, match="out of range"):
        core.HullShape.convex(cube, faces + 8)
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        core.HullShape.convex(cube[:, :2], faces)
    with pytest.raises(ValueError, match=r"\(3,\)"):
        core.HullShape.box(np.ones(2))
    box = core.HullShape.box(np.ones(3))
    with pytest.raises(ValueError, match="out of range"):
        core.HullDistances([box, box], np.array([[0, 2]], np.int64))
    with pytest.raises(ValueError, match=r"\(P, 2\)"):
        core.HullDistances([box, box], np.array([[0, 1, 1]], np.int64))


def test_the_compiled_core_loads_first_in_a_fresh_process():
    """Importing the compiled module before anything else (no coal, no Pinocchio loaded
    yet) finds coal's library by the module's own run path, and it measures."""
    code = (
        "import numpy as np, _flyswatter_core as core\n"
        "box = core.HullShape.box(np.full(3, 0.5))\n"
        "hulls = core.HullDistances([box, box], np.array([[0, 1]], np.int64))\n"
        "placed = np.tile(np.eye(4), (1, 2, 1, 1)); placed[0, 1, 0, 3] = 3.0\n"
        "print(hulls.pair_distances(placed, np.zeros(1, np.int64))[0])\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert float(done.stdout) == pytest.approx(2.0, abs=1e-9)


def test_a_core_built_against_another_coal_is_refused(robot, monkeypatch):
    """The compiled hulls follow the layout of the coal release the core was built with:
    with another release installed, SelfCollision says to rebuild instead of measuring."""
    import coal

    monkeypatch.setattr(coal, "__version__", "0.0.0")
    with pytest.raises(FlyswatterError, match=r"built against coal .* rebuild it"):
        SelfCollision(robot)
