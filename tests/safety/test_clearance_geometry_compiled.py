"""The compiled ground and base clearances against the NumPy reference on random
configurations, with every exact_below, and the shapes they refuse."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.model import ur_dh, ur_kinematics
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.safety.clearance_geometry import stacked_links
from reference import clearance as reference

SAMPLES = 10_000  # random configurations per comparison
TOLERANCE = 1e-12  # [m]


@pytest.fixture(scope="module")
def monitor(robot) -> ClearanceMonitor:
    return ClearanceMonitor(robot)


@pytest.fixture(scope="module")
def links(robot) -> dict[str, np.ndarray]:
    """The link placements of SAMPLES configurations uniform within the joint limits."""
    rng = np.random.default_rng(2024)
    model = robot.model
    q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, size=(SAMPLES, 6))
    return ur_kinematics.link_placements(q)


def _batches(links: dict[str, np.ndarray], seed: int):
    """The links in consecutive batches of random sizes (1 to 400)."""
    rng = np.random.default_rng(seed)
    start = 0
    while start < SAMPLES:
        stop = min(SAMPLES, start + int(rng.integers(1, 401)))
        yield {name: T[start:stop] for name, T in links.items()}
        start = stop


@pytest.mark.parametrize("exact_below", [-np.inf, 0.1, np.inf])
def test_ground_heights_equal_the_reference(monitor, links, exact_below):
    """Every column, batch by batch: hull vertices below exact_below, spheres above, the
    plate's corners and the handle's rim as the NumPy reference computes them."""
    rows = 0
    for batch in _batches(links, 1):
        got = monitor.ground_heights(batch, exact_below)
        expected = reference.ground_heights(monitor, batch, exact_below)
        assert got.shape == expected.shape == (len(batch["tool0"]), len(monitor.ground_names))
        np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)
        rows += len(got)
    assert rows == SAMPLES


def test_exact_below_decides_which_meshes_are_measured_vertex_by_vertex(monitor, links):
    """At 0.1 m some meshes are bounded by their spheres and some are exact, so the
    comparison above covers both branches in one batch."""
    exact = monitor.ground_heights(links)
    spheres = monitor.ground_heights(links, -np.inf)
    some = monitor.ground_heights(links, 0.1)
    meshes = slice(0, len(monitor.link_hulls))
    bounded = some[:, meshes] < exact[:, meshes]
    assert bounded.any() and (~bounded).any()
    np.testing.assert_array_equal(some[:, meshes][bounded], spheres[:, meshes][bounded])


def test_base_clearances_equal_the_reference(monitor, links):
    for batch in _batches(links, 2):
        got = monitor.base_clearances(batch)
        expected = reference.base_clearances(monitor, batch)
        assert got.shape == expected.shape == (len(batch["tool0"]), 2)
        np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)


def test_ground_upper_bounds_equal_the_reference(monitor, links):
    for batch in _batches(links, 3):
        got = monitor.ground_upper_bound(batch)
        expected = reference.ground_upper_bound(monitor, batch)
        assert got.shape == expected.shape == (len(batch["tool0"]),)
        np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)


def test_a_nan_placement_gives_nan_where_the_reference_does(monitor, links):
    """A sample NumPy cannot measure is not measured either: NaN in the same entries."""
    batch = {name: T[:40].copy() for name, T in links.items()}
    batch["forearm_link"][5, 2, 3] = np.nan
    batch["tool0"][9, 0, 0] = np.nan
    batch["tool0"][17, 2, 1] = np.nan
    for got, expected in [
        (monitor.ground_heights(batch, 0.1), reference.ground_heights(monitor, batch, 0.1)),
        (monitor.base_clearances(batch), reference.base_clearances(monitor, batch)),
        (monitor.ground_upper_bound(batch), reference.ground_upper_bound(monitor, batch)),
    ]:
        assert np.isnan(expected).any()
        np.testing.assert_array_equal(np.isnan(got), np.isnan(expected))
        np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)


def test_placements_too_large_to_measure_give_what_the_reference_gives(monitor, links):
    """Heights that overflow to infinities (and their NaN differences) come out as
    NumPy's do, whichever of the core's two vertex loops takes them."""
    batch = {name: T[:12].copy() for name, T in links.items()}
    batch["upper_arm_link"][3, 2, :3] = [1e308, -1e308, 1e308]
    batch["wrist_1_link"][4, 2, 3] = np.inf
    batch["wrist_2_link"][5, 2, 0] = 1e300
    got = monitor.ground_heights(batch)
    expected = reference.ground_heights(monitor, batch)
    assert not np.isfinite(expected).all()
    np.testing.assert_array_equal(np.isnan(got), np.isnan(expected))
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)


def test_an_empty_batch_has_no_rows(monitor):
    empty = {name: np.zeros((0, 4, 4)) for name in ur_dh.LINK_NAMES}
    assert monitor.ground_heights(empty).shape == (0, len(monitor.ground_names))
    assert monitor.base_clearances(empty).shape == (0, 2)
    assert monitor.ground_upper_bound(empty).shape == (0,)


def test_links_are_stacked_in_link_names_order(links):
    stacked = stacked_links(links)
    assert stacked.shape == (SAMPLES, len(ur_dh.LINK_NAMES), 4, 4)
    for k, name in enumerate(ur_dh.LINK_NAMES):
        np.testing.assert_array_equal(stacked[:, k], links[name])


@pytest.mark.parametrize(
    "shape", [(3, 6, 4, 4), (3, 7, 4, 3), (3, 7, 16), (7, 4, 4), (3, 7, 4, 4, 1)]
)
def test_links_of_another_shape_are_refused(monitor, shape):
    core = monitor._core
    links = np.zeros(shape)
    for call in (
        lambda: core.ground_heights(links, 0.1),
        lambda: core.base_clearances(links),
        lambda: core.ground_upper_bound(links),
    ):
        with pytest.raises(ValueError, match=r"links must be an \(n, 7, 4, 4\) array"):
            call()


def test_links_of_different_batch_sizes_are_refused(monitor, links):
    uneven = {name: T[:5] for name, T in links.items()}
    uneven["wrist_2_link"] = links["wrist_2_link"][:4]
    with pytest.raises(ValueError, match="same shape"):
        monitor.base_clearances(uneven)


def test_a_single_placement_per_link_is_refused(monitor, links):
    """A dict of (4, 4) placements, not batches of them, stacks to the wrong shape."""
    single = {name: T[0] for name, T in links.items()}
    with pytest.raises(ValueError, match="links must be"):
        monitor.ground_heights(single)


def test_geometry_the_core_cannot_use_is_refused(monitor):
    """Links outside the seven, meshes without vertices, numbers of the wrong shapes."""
    core_type = type(monitor._core)
    good = {
        "mesh_links": [0],
        "mesh_vertices": [np.zeros((4, 3))],
        "mesh_centres": np.zeros((1, 3)),
        "mesh_radii": np.ones(1),
        "inner_links": [0],
        "inner_centres": np.zeros((1, 3)),
        "inner_radii": np.ones(1),
        "tool0_plate": np.eye(4),
        "tool0_handle": np.eye(4),
        "plate_half_extents": np.ones(3),
        "handle_half_length": 0.1,
        "handle_radius": 0.01,
        "base_radius": 0.2,
    }
    assert core_type(**good).columns == 3
    for change, message in [
        ({"mesh_links": [7]}, "link index"),
        ({"inner_links": [-1]}, "link index"),
        ({"mesh_vertices": [np.zeros((0, 3))]}, "vertices"),
        ({"mesh_vertices": [np.zeros((4, 2))]}, "vertices"),
        ({"mesh_vertices": []}, "one vertex array per mesh"),
        ({"mesh_centres": np.zeros((2, 3))}, "mesh_centres"),
        ({"inner_radii": np.ones(2)}, "inner_radii"),
        ({"tool0_plate": np.eye(3)}, "tool0_plate"),
        ({"plate_half_extents": np.ones(2)}, "plate_half_extents"),
    ]:
        with pytest.raises(ValueError, match=message):
            core_type(**(good | change))
