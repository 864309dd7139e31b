"""The compiled self-collision broad phase (SelfCollision.placements, placements_at,
capsule_distances and separating_bounds, the core's SelfBodies) against the numpy
reference: random and edge configurations, constructed placements whose capsules are
points or parallel segments, and the shapes it refuses."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.model import ur_dh, ur_kinematics
from flyswatter.model.dynamics import _compiled_core
from flyswatter.safety.self_collision import SelfCollision
from reference import kinematics as reference_kinematics
from reference import self_collision as reference

SAMPLES = 10_000  # random configurations per comparison
TOLERANCE = 1e-12  # [m] and [-]
EDGE_ANGLES = (0.0, np.pi, -np.pi, 2 * np.pi, -2 * np.pi, 0.5 * np.pi, -0.5 * np.pi)


@pytest.fixture(scope="module")
def bodies(robot) -> SelfCollision:
    return SelfCollision(robot)


@pytest.fixture(scope="module")
def configurations(robot) -> np.ndarray:
    """SAMPLES configurations uniform in the joint limits, then edge ones (each joint at
    0, +-pi/2, +-pi or +-2pi, cycling at its own pace)."""
    rng = np.random.default_rng(2404)
    q = rng.uniform(UR10.position_lower, UR10.position_upper, size=(SAMPLES, 6))
    angles = np.array(EDGE_ANGLES)
    steps = np.arange(len(angles) ** 3)
    edges = np.stack(
        [angles[(steps // len(angles) ** (j % 3) + j) % len(angles)] for j in range(6)]
    )
    return np.concatenate([q, edges.T, np.repeat(angles[:, None], 6, axis=1)])


@pytest.fixture(scope="module")
def placed(bodies, configurations) -> np.ndarray:
    """The reference placements of the configurations (N, K, 4, 4)."""
    return reference.placements(bodies, reference_kinematics.link_placements(configurations))


def _rotations(rng, n):
    """n random rotation matrices (n, 3, 3)."""
    Q, R = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    return Q * np.sign(np.diagonal(R, axis1=1, axis2=2))[:, None, :]


def _constructed(rng, bodies, n):
    """(n, K, 4, 4) placements that make capsules points and parallel segments.

    A zero rotation block puts both ends of a capsule on its translation (a point); a
    rank-one block u w^T lays every capsule along u (all parallel, some antiparallel);
    objects sharing a placement have collinear or coinciding segments; translations
    are small, so the segments overlap, cross and touch.
    """
    K = len(bodies.names)
    M = np.tile(np.eye(4), (n, K, 1, 1))
    kind = rng.integers(0, 5, size=(n, K))
    u = rng.normal(size=(n, 1, 3, 1))
    w = rng.normal(size=(n, K, 1, 3))
    M[..., :3, :3] = np.where(
        (kind == 0)[..., None, None],
        0.0,
        np.where((kind == 1)[..., None, None], u * w, _rotations(rng, n * K).reshape(n, K, 3, 3)),
    )
    M[..., :3, 3] = rng.normal(scale=0.05, size=(n, K, 3)) * (kind != 2)[..., None]
    shared = kind == 3  # the placement of object 0 (which may itself be a point or a line)
    M[shared] = np.broadcast_to(M[:, :1], M.shape)[shared]
    return M


def test_placements_equal_the_reference(bodies, configurations, placed):
    links = reference_kinematics.link_placements(configurations)
    got = bodies.placements(links)
    assert got.shape == (len(configurations), len(bodies.names), 4, 4)
    np.testing.assert_allclose(got, placed, rtol=0, atol=TOLERANCE)


def test_placements_at_q_are_the_links_and_objects_of_one_call(bodies, configurations, placed):
    links, got = bodies.placements_at(configurations)
    np.testing.assert_allclose(got, placed, rtol=0, atol=TOLERANCE)
    expected = reference_kinematics.link_placements(configurations)
    assert links.shape == (len(configurations), len(ur_dh.LINK_NAMES), 4, 4)
    for k, name in enumerate(ur_dh.LINK_NAMES):
        np.testing.assert_allclose(links[:, k], expected[name], rtol=0, atol=TOLERANCE)
    again = bodies.placements(ur_kinematics.link_placements(configurations[:50]))
    np.testing.assert_array_equal(bodies.placements_at(configurations[:50])[1], again)


def test_capsule_distances_equal_the_reference(bodies, placed):
    got = bodies.capsule_distances(placed)
    assert got.shape == (len(placed), len(bodies.pairs))
    expected = reference.capsule_distances(bodies, placed)
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)
    assert (expected < 0).any() and (expected > 0).any()


def test_capsule_distances_of_points_and_parallel_segments_equal_the_reference(bodies, rng):
    """Constructed placements: points against points and segments, parallel, collinear
    and coinciding segments, as well as generic ones."""
    placements = _constructed(rng, bodies, SAMPLES)
    got = bodies.capsule_distances(placements)
    np.testing.assert_allclose(
        got, reference.capsule_distances(bodies, placements), rtol=0, atol=TOLERANCE
    )
    # every case is there: both ends of both segments on one point, and parallel lines
    ends = np.einsum("nkij,kej->nkei", placements[..., :3, :3], bodies.capsules)
    lengths = np.linalg.norm(ends[:, :, 1] - ends[:, :, 0], axis=-1)
    a, b = bodies.pairs.T
    assert ((lengths[:, a] == 0) & (lengths[:, b] == 0)).any()
    assert ((lengths[:, a] == 0) & (lengths[:, b] > 0)).any()
    assert ((lengths[:, a] > 0) & (lengths[:, b] == 0)).any()
    directions = ends[:, :, 1] - ends[:, :, 0]
    cross = np.linalg.norm(np.cross(directions[:, a], directions[:, b]), axis=-1)
    assert ((cross < 1e-12 * lengths[:, a] * lengths[:, b]) & (lengths[:, a] > 0.1)).any()


def test_separating_bounds_equal_the_reference(bodies, placed, rng):
    """Every pair, random unit directions; then random pairs (repeated, in any order),
    with zero directions among them (the motion check's 'no direction')."""
    pairs = np.arange(len(bodies.pairs))
    directions = rng.normal(size=(len(placed), len(pairs), 3))
    directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
    got = bodies.separating_bounds(placed, pairs, directions)
    assert got.shape == (len(placed), len(pairs))
    expected = reference.separating_bounds(bodies, placed, pairs, directions)
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)

    some = rng.integers(0, len(bodies.pairs), size=40)
    directions = rng.normal(size=(len(placed), len(some), 3))
    directions[rng.random(directions.shape[:2]) < 0.2] = 0.0
    np.testing.assert_allclose(
        bodies.separating_bounds(placed, some, directions),
        reference.separating_bounds(bodies, placed, some, directions),
        rtol=0,
        atol=TOLERANCE,
    )


def _scalar_separating_bounds(bodies, placements, pairs, directions):
    """The separating bounds as the core's scalar loop computes them, operation by
    operation: each product and sum of three in the same order, elementwise (NumPy's
    elementwise products and sums are the scalar ones), the extreme a min or a max over
    every vertex (which does not depend on the order, but for the sign of a zero)."""
    a, b = bodies.pairs[pairs].T
    rows = np.arange(len(placements))[:, None]
    M_a, M_b = placements[rows, a], placements[rows, b]  # (N, C, 4, 4)
    d = directions

    def three(x, y):  # x[..., 0] y[..., 0] + x[..., 1] y[..., 1] + x[..., 2] y[..., 2]
        return x[..., 0] * y[..., 0] + x[..., 1] * y[..., 1] + x[..., 2] * y[..., 2]

    u = np.stack([three(M_a[..., i, :3], d) for i in range(3)], axis=-1)
    w_a = np.stack([three(M_a[..., :3, i], u) for i in range(3)], axis=-1)
    w_b = np.stack([three(M_b[..., :3, i], u) for i in range(3)], axis=-1)
    bounds = np.empty(d.shape[:2])
    for c, (first, second) in enumerate(zip(a, b, strict=True)):
        low = three(w_a[:, c, None, :], bodies.vertices[first][None]).min(axis=1)
        high = three(w_b[:, c, None, :], bodies.vertices[second][None]).max(axis=1)
        bounds[:, c] = (three(u[:, c], M_a[:, c, :3, 3]) + low) - (
            three(u[:, c], M_b[:, c, :3, 3]) + high
        )
    return bounds


def test_separating_bounds_are_the_scalar_loops_to_the_bit(bodies, placed, rng):
    """The hulls' extremes run two vertices at a time where the machine has SSE2: on
    SAMPLES configurations, every pair, random directions (some zero), the bounds are
    those of the scalar loop bit for bit (a zero of either sign), NaN where a placement is NaN."""
    pairs = np.arange(len(bodies.pairs))
    placements = placed.copy()
    placements[rng.random(len(placements)) < 0.01, rng.integers(len(bodies.names))] = np.nan
    directions = rng.normal(size=(len(placements), len(pairs), 3))
    directions[rng.random(directions.shape[:2]) < 0.05] = 0.0
    with np.errstate(invalid="ignore"):
        expected = _scalar_separating_bounds(bodies, placements, pairs, directions)
    got = bodies.separating_bounds(placements, pairs, directions)
    assert got.size >= 10_000 and np.isnan(expected).any()
    np.testing.assert_array_equal(got, expected)


def test_separating_bounds_of_constructed_placements_equal_the_reference(bodies, rng):
    placements = _constructed(rng, bodies, 2000)
    pairs = np.arange(len(bodies.pairs))
    directions = rng.normal(size=(len(placements), len(pairs), 3))
    np.testing.assert_allclose(
        bodies.separating_bounds(placements, pairs, directions),
        reference.separating_bounds(bodies, placements, pairs, directions),
        rtol=0,
        atol=TOLERANCE,
    )


def test_one_pair_as_a_list_and_no_pair_at_all(bodies, placed, rng):
    directions = rng.normal(size=(len(placed), 1, 3))
    np.testing.assert_allclose(
        bodies.separating_bounds(placed, [3], directions),
        reference.separating_bounds(bodies, placed, [3], directions),
        rtol=0,
        atol=TOLERANCE,
    )
    assert bodies.separating_bounds(placed, [], np.zeros((len(placed), 0, 3))).shape == (
        len(placed),
        0,
    )


def test_empty_batches_and_nan_placements(bodies, placed):
    K, P = len(bodies.names), len(bodies.pairs)
    assert bodies.capsule_distances(np.zeros((0, K, 4, 4))).shape == (0, P)
    links, placements = bodies.placements_at(np.zeros((0, 6)))
    assert placements.shape == (0, K, 4, 4) and links.shape == (0, 7, 4, 4)
    nan = placed[:20].copy()
    nan[3, 2, 0, 1] = np.nan
    nan[9, 5, 1, 3] = np.inf
    with np.errstate(invalid="ignore"):
        expected = reference.capsule_distances(bodies, nan)
        directions = np.ones((20, P, 3))
        bounds = reference.separating_bounds(bodies, nan, np.arange(P), directions)
    np.testing.assert_allclose(
        bodies.capsule_distances(nan), expected, rtol=0, atol=TOLERANCE, equal_nan=True
    )
    np.testing.assert_allclose(
        bodies.separating_bounds(nan, np.arange(P), directions),
        bounds,
        rtol=0,
        atol=TOLERANCE,
        equal_nan=True,
    )
    assert np.isnan(expected[3]).any() and not np.isfinite(bounds[9]).all()


def test_arrays_of_other_shapes_are_refused(bodies, placed):
    K, P = len(bodies.names), len(bodies.pairs)
    some = placed[:4]
    for bad in (some[0], some[:, :-1], some[..., :3, :]):
        with pytest.raises(ValueError, match=rf"placements must have shape \(n, {K}, 4, 4\)"):
            bodies.capsule_distances(bad)
        with pytest.raises(ValueError, match="placements must have shape"):
            bodies.separating_bounds(bad, [0], np.zeros((4, 1, 3)))
    for directions in (np.zeros((4, 2, 3)), np.zeros((3, 1, 3)), np.zeros((4, 1, 2))):
        with pytest.raises(ValueError, match=r"directions must have shape \(4, 1, 3\)"):
            bodies.separating_bounds(some, [0], directions)
    for pairs in ([P], [-1], [0, P + 5]):
        with pytest.raises(ValueError, match="pairs must be indices of the bodies' pairs"):
            bodies.separating_bounds(some, pairs, np.zeros((4, len(pairs), 3)))
    with pytest.raises(ValueError, match=r"pairs must have shape \(J,\)"):
        bodies.separating_bounds(some, [[0, 1]], np.zeros((4, 2, 3)))
    with pytest.raises(ValueError, match=r"q must have shape \(n, 6\)"):
        bodies.placements_at(np.zeros((3, 5)))
    with pytest.raises(ValueError, match=r"q must have shape \(n, 6\)"):
        bodies.placements_at(np.zeros(6))
    links = ur_kinematics.link_placements(np.zeros((3, 6)))
    with pytest.raises(ValueError, match=r"links must have shape \(n, 7, 4, 4\)"):
        bodies.placements({name: T[..., :3, :] for name, T in links.items()})


def _numbers(bodies):
    return {
        "chain": ur_kinematics.compiled_chain(),
        "link": np.array([-1, 0, 1, 2, 3, 4, 5, 5, 5]),
        "link_object": bodies.M_link_object,
        "capsules": bodies.capsules,
        "radii": bodies.capsule_radii,
        "pairs": bodies.pairs,
        "vertices": list(bodies.vertices),
    }


@pytest.mark.parametrize(
    ("name", "change", "message"),
    [
        ("link", lambda x: x[:-1], "one entry per object"),
        ("link", lambda x: x + 2, "an object's link must be -1"),
        ("link_object", lambda x: x[:, :3], r"link_object must have shape \(9, 4, 4\)"),
        ("capsules", lambda x: x[:, :, :2], r"capsules must have shape \(9, 2, 3\)"),
        ("radii", lambda x: x[:3], "one entry per object"),
        ("pairs", lambda x: x[:, :1], r"pairs must have shape \(P, 2\)"),
        ("pairs", lambda x: x + 1, "a pair's objects must be indices of the objects"),
        ("vertices", lambda x: x[:-1], "one entry per object"),
        ("vertices", lambda x: [*x[:-1], np.zeros((0, 3))], r"hull needs vertices \(V, 3\)"),
        ("vertices", lambda x: [*x[:-1], np.zeros((4, 2))], r"vertices must have shape \(V, 3\)"),
    ],
)
def test_bodies_of_wrong_numbers_are_refused(bodies, name, change, message):
    numbers = _numbers(bodies)
    core = _compiled_core()
    with pytest.raises(ValueError, match=message):
        core.SelfBodies(**(numbers | {name: change(numbers[name])}))
    assert core.SelfBodies(**numbers).pairs == len(bodies.pairs)
