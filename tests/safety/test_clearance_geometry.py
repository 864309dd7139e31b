"""The clearances' geometry, object by object, against shapes sampled independently: every
link's lowest point, the plate's and the handle's, their distances to the base sphere, the
bounds that let a batch skip vertices, and the objects that count."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.spatial

from flyswatter.model import ur_kinematics
from flyswatter.safety.clearance import ClearanceMonitor
from helpers.configurations import configurations
from helpers.shapes import distances_to_base, handle_rim, mesh_vertices, plate_corners

# every collision object but base_link_0 (on the ground by design) and ee_link_0 (a
# placeholder inside wrist_3), in the columns' order: the meshes, then the swatter
GROUND_NAMES = [
    "shoulder_link_0",
    "upper_arm_link_0",
    "forearm_link_0",
    "wrist_1_link_0",
    "wrist_2_link_0",
    "wrist_3_link_0",
    "swatter_plate",
    "swatter_handle",
]


@pytest.fixture
def monitor(robot) -> ClearanceMonitor:
    """Built in each test, so that a test of what it measures also covers how it is built."""
    return ClearanceMonitor(robot)


@pytest.fixture(scope="module")
def qs() -> np.ndarray:
    return configurations(np.random.default_rng(7), 60)


def _exact_heights(robot, q) -> np.ndarray:
    """Each object's lowest point at q from its raw mesh, corners or rims [m]."""
    heights = [mesh_vertices(robot, q, name)[:, 2].min() for name in GROUND_NAMES[:-2]]
    heights.append(plate_corners(robot, q)[:, 2].min())
    heights.append(handle_rim(robot, q)[:, 2].min())
    return np.array(heights)


def test_the_objects_that_count_for_the_ground(monitor):
    assert monitor.ground_names == GROUND_NAMES


def test_every_objects_height_in_a_batch_is_exact(robot, monitor, qs):
    """ground_heights, column by column, against each object sampled independently."""
    heights = monitor.ground_heights(ur_kinematics.link_placements(qs))
    assert heights.shape == (len(qs), len(GROUND_NAMES))
    for row, q in zip(heights, qs, strict=True):
        np.testing.assert_allclose(row, _exact_heights(robot, q), atol=1e-6)


def test_skipped_meshes_stand_in_by_their_spheres_bottom(robot, monitor, qs):
    """Above ``exact_below`` a mesh is not evaluated: its bounding sphere's bottom stands in,
    never above its lowest point; below it, the height is exact."""
    links = ur_kinematics.link_placements(qs)
    exact = monitor.ground_heights(links)
    rough = monitor.ground_heights(links, exact_below=-np.inf)
    meshes = len(GROUND_NAMES) - 2
    assert np.all(rough <= exact + 1e-12)
    np.testing.assert_array_equal(rough[:, meshes:], exact[:, meshes:])
    assert np.all(np.any(rough[:, :meshes] < exact[:, :meshes] - 1e-3, axis=0))  # not the mesh
    middle = float(np.median(exact[:, 0]))
    some = monitor.ground_heights(links, exact_below=middle)
    np.testing.assert_array_equal(some[:, 0][some[:, 0] < middle], exact[:, 0][some[:, 0] < middle])
    ground, _ = monitor.batch_clearance(qs, exact_below=-np.inf)
    np.testing.assert_array_equal(ground, rough.min(axis=1))


def test_bounding_spheres_are_tight_and_hold_every_vertex(robot, monitor, qs):
    """Each mesh's sphere (link frame) holds its every vertex placed by the closed-form
    kinematics, and is no larger than its hull's axis-aligned box's."""
    links = ur_kinematics.link_placements(qs[:5])
    for name, link, local, centre, radius in monitor.link_hulls:
        world = local @ links[link][:, :3, :3].transpose(0, 2, 1) + links[link][:, None, :3, 3]
        for n, q in enumerate(qs[:5]):
            vertices = mesh_vertices(robot, q, name)
            assert world[n][:, 2].min() == pytest.approx(vertices[:, 2].min(), abs=1e-9)
        assert np.linalg.norm(local - centre, axis=1).max() <= radius + 1e-12
        box = local.max(axis=0) - local.min(axis=0)
        assert radius <= 0.5 * np.linalg.norm(box) + 1e-12


def test_inner_balls_are_inside_their_hulls_and_nearly_inscribed(monitor):
    """The ball that bounds the ground clearance from above lies inside its hull (its
    surface, sampled, is in the hull), and one 2 mm larger no longer does."""
    directions = _sphere_points(400)
    for (name, _, local, _, _), (_, centre, radius) in zip(
        monitor.link_hulls, monitor.inner_balls, strict=True
    ):
        hull = scipy.spatial.Delaunay(local)
        assert radius > 0.01, name
        assert np.all(hull.find_simplex(centre + radius * 0.999 * directions) >= 0), name
        assert np.any(hull.find_simplex(centre + (radius + 2e-3) * directions) < 0), name


def test_ground_upper_bound_is_the_lowest_inner_ball_bottom_or_plate_corner(robot, monitor, qs):
    """Never below the exact ground clearance, and exactly the lowest of the inner balls'
    bottoms and the plate's lowest corner."""
    links = ur_kinematics.link_placements(qs)
    bound = monitor.ground_upper_bound(links)
    exact = monitor.ground_heights(links)
    assert np.all(bound >= exact.min(axis=1) - 1e-12)
    for n, q in enumerate(qs):
        bottoms = [
            (links[link][n, :3, :3] @ centre + links[link][n, :3, 3])[2] - radius
            for link, centre, radius in monitor.inner_balls
        ]
        corner = plate_corners(robot, q)[:, 2].min()
        assert bound[n] == pytest.approx(min(*bottoms, corner), abs=1e-9)


def test_smallest_clearances_are_exact_minima(robot, monitor, qs):
    """The smallest over a batch (skipping meshes that cannot hold it) equals the exact
    minimum over every object and configuration."""
    ground, base = monitor.smallest_clearances(qs)
    exact = np.array([_exact_heights(robot, q) for q in qs])
    assert ground == pytest.approx(exact.min(), abs=1e-6)
    bases = np.array([distances_to_base(robot, q) for q in qs])
    assert base == pytest.approx(bases.min(), abs=1e-6)


def test_base_clearances_are_coals_distances(robot, monitor, qs):
    """The plate's and the handle's distance to the base sphere, in a batch and one by one,
    equal coal's box-sphere and capsule-sphere distances."""
    batch = monitor.base_clearances(ur_kinematics.link_placements(qs))
    for row, q in zip(batch, qs, strict=True):
        expected = distances_to_base(robot, q)
        np.testing.assert_allclose(row, expected, atol=1e-6)
        np.testing.assert_allclose(monitor.object_clearances(q)[1], expected, atol=1e-6)


def _sphere_points(n: int) -> np.ndarray:
    """n unit vectors spread over the sphere (a Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5.0**0.5) * k
    r = np.sqrt(1.0 - z**2)
    return np.c_[r * np.cos(phi), r * np.sin(phi), z]
