"""The compiled DH chain (ur_kinematics.dh_frames and link_placements, the core's
DHChain) against the numpy reference, on random and edge configurations, any batch
shape, other DH tables, and the shapes it refuses."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.model import ur_dh
from flyswatter.model import ur_kinematics as uk
from flyswatter.model.dynamics import _compiled_core
from reference import kinematics as reference

SAMPLES = 10_000  # random configurations per comparison
TOLERANCE = 1e-12  # [m] and [-] on homogeneous matrix entries
EDGE_ANGLES = (0.0, np.pi, -np.pi, 2 * np.pi, -2 * np.pi, 0.5 * np.pi, -0.5 * np.pi)


def _configurations(rng, n=SAMPLES):
    """n configurations uniform in the joint limits, then the edge ones: every joint at
    0, +-pi/2, +-pi or +-2pi (all 7^6 combinations are too many: each joint's angle
    cycles through them at its own pace, plus all joints equal)."""
    q = rng.uniform(UR10.position_lower, UR10.position_upper, size=(n, 6))
    angles = np.array(EDGE_ANGLES)
    steps = np.arange(len(angles) ** 3)
    edges = np.stack(
        [angles[(steps // len(angles) ** (j % 3) + j) % len(angles)] for j in range(6)]
    )
    same = np.repeat(angles[:, None], 6, axis=1)
    return np.concatenate([q, edges.T, same])


def _assert_links_equal(got, expected):
    assert list(got) == list(expected) == list(ur_dh.LINK_NAMES)
    for name in ur_dh.LINK_NAMES:
        assert got[name].shape == expected[name].shape
        np.testing.assert_allclose(got[name], expected[name], rtol=0, atol=TOLERANCE)


def test_dh_frames_equal_the_reference(rng):
    q = _configurations(rng)
    got = uk.dh_frames(q)
    assert got.shape == (len(q), 7, 4, 4)
    np.testing.assert_allclose(got, reference.dh_frames(q), rtol=0, atol=TOLERANCE)


def test_link_placements_equal_the_reference_from_q_and_from_frames(rng):
    q = _configurations(rng)
    expected = reference.link_placements(q)
    _assert_links_equal(uk.link_placements(q), expected)
    _assert_links_equal(uk.link_placements(frames=reference.dh_frames(q)), expected)


@pytest.mark.parametrize("shape", [(), (1,), (7,), (3, 5), (2, 1, 4)])
def test_any_leading_batch_shape_is_kept(rng, shape):
    q = rng.uniform(-2 * np.pi, 2 * np.pi, size=(*shape, 6))
    frames = uk.dh_frames(q)
    assert frames.shape == (*shape, 7, 4, 4)
    np.testing.assert_allclose(frames, reference.dh_frames(q), rtol=0, atol=TOLERANCE)
    _assert_links_equal(uk.link_placements(q), reference.link_placements(q))
    _assert_links_equal(uk.link_placements(frames=frames), reference.link_placements(q))


def test_a_list_and_a_strided_view_are_read_as_arrays(rng):
    q = rng.uniform(-np.pi, np.pi, size=(20, 12))[:, ::2]  # not contiguous
    np.testing.assert_allclose(uk.dh_frames(q), reference.dh_frames(q), rtol=0, atol=TOLERANCE)
    row = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6]
    np.testing.assert_allclose(uk.dh_frames(row), reference.dh_frames(row), rtol=0, atol=TOLERANCE)


def test_an_empty_batch_has_no_frames():
    assert uk.dh_frames(np.zeros((0, 6))).shape == (0, 7, 4, 4)
    assert uk.link_placements(np.zeros((0, 6)))["tool0"].shape == (0, 4, 4)


def test_another_dh_table_gets_its_own_chain(rng):
    """A UR5's lengths: the compiled chain is built for those numbers, not the UR10's."""
    ur5 = ur_dh.DHParameters(d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823)
    q = _configurations(rng, 1000)
    got = uk.dh_frames(q, ur5)
    np.testing.assert_allclose(got, reference.dh_frames(q, ur5), rtol=0, atol=TOLERANCE)
    assert np.abs(got - uk.dh_frames(q)).max() > 0.01
    assert uk.compiled_chain(ur5) is uk.compiled_chain(ur5)


def test_a_nan_angle_gives_nan_frames_where_the_reference_does(rng):
    q = rng.uniform(-np.pi, np.pi, size=(10, 6))
    q[3, 2] = np.nan
    q[7, 5] = np.inf
    with np.errstate(invalid="ignore"):  # numpy's cos and sin of inf warn
        expected = reference.dh_frames(q)
    np.testing.assert_allclose(uk.dh_frames(q), expected, rtol=0, atol=TOLERANCE, equal_nan=True)


@pytest.mark.parametrize("shape", [(5,), (7,), (3, 5), (3, 7), (2, 3, 0)])
def test_a_configuration_of_other_than_six_angles_is_refused(shape):
    with pytest.raises(ValueError, match="q must have shape"):
        uk.dh_frames(np.zeros(shape))
    with pytest.raises(ValueError, match="q must have shape"):
        uk.link_placements(np.zeros(shape))


@pytest.mark.parametrize("shape", [(7, 4), (6, 4, 4), (3, 8, 4, 4), (3, 7, 4, 3)])
def test_frames_of_another_shape_are_refused(shape):
    with pytest.raises(ValueError, match="frames must have shape"):
        uk.link_placements(frames=np.zeros(shape))
    with pytest.raises(ValueError, match="link_placements needs q or frames"):
        uk.link_placements()


def test_the_core_checks_every_shape_itself():
    """Called directly, the compiled chain refuses what is not (n, 6) or (n, 7, 4, 4)."""
    chain = uk.compiled_chain()
    for bad in (np.zeros(6), np.zeros((2, 5)), np.zeros((2, 6, 1))):
        for method in (chain.frames, chain.links):
            with pytest.raises(ValueError, match=r"q must have shape \(n, 6\), got"):
                method(bad)
    with pytest.raises(
        ValueError, match=r"frames must have shape \(n, 7, 4, 4\), got \(2, 6, 4, 4\)"
    ):
        chain.links_of_frames(np.zeros((2, 6, 4, 4)))


def _chain_numbers():
    return {
        "a": ur_dh.UR10_DH.a,
        "d": ur_dh.UR10_DH.d,
        "cos_alpha": np.round(np.cos(ur_dh.DH_ALPHA)),
        "sin_alpha": np.round(np.sin(ur_dh.DH_ALPHA)),
        "world_dh0": ur_dh.T_WORLD_DH0,
        "dh_link": ur_dh.T_DH_LINK,
        "link_dh_index": np.array(ur_dh.LINK_DH_INDEX),
    }


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("a", np.zeros(5), r"a must have shape \(6,\)"),
        ("sin_alpha", np.zeros((6, 1)), r"sin_alpha must have shape \(6,\)"),
        ("world_dh0", np.eye(3), r"world_dh0 must have shape \(4, 4\)"),
        ("dh_link", np.zeros((6, 4, 4)), r"dh_link must have shape \(7, 4, 4\)"),
        ("link_dh_index", np.arange(6), r"link_dh_index must have shape \(7,\)"),
        ("link_dh_index", np.array([1, 2, 3, 4, 5, 6, 7]), "a link's DH frame must be one of"),
        ("link_dh_index", np.array([-1, 2, 3, 4, 5, 6, 6]), "a link's DH frame must be one of"),
    ],
)
def test_a_chain_of_wrong_numbers_is_refused(name, value, message):
    core = _compiled_core()
    with pytest.raises(ValueError, match=message):
        core.DHChain(**(_chain_numbers() | {name: value}))
    core.DHChain(**_chain_numbers())  # the right numbers build


def _reference_point_velocities(q: np.ndarray, qd: np.ndarray, point: np.ndarray) -> np.ndarray:
    """[v; w] of a point fixed in tool0: each joint turns about its DH frame's z axis."""
    frames = reference.dh_frames(q)
    tool0 = reference.link_placements(q)["tool0"]
    p = tool0[:, :3, :3] @ point + tool0[:, :3, 3]
    axes, origins = frames[:, :6, :3, 2], frames[:, :6, :3, 3]
    linear = np.cross(axes, p[:, None, :] - origins)
    return np.concatenate(
        [np.einsum("nij,ni->nj", linear, qd), np.einsum("nij,ni->nj", axes, qd)], axis=1
    )


def test_point_velocities_equal_the_reference_and_the_jacobian(rng):
    """J(q) qd in one compiled call: the reference's, and point_jacobian's product."""
    q = _configurations(rng)
    qd = rng.uniform(-4.0, 4.0, size=q.shape)
    point = np.array([0.02, -0.01, 0.35])
    got = uk.point_velocities(q, qd, point)
    assert got.shape == (len(q), 6)
    np.testing.assert_allclose(
        got, _reference_point_velocities(q, qd, point), rtol=0, atol=TOLERANCE
    )
    product = np.einsum("nij,nj->ni", uk.point_jacobian(q, point), qd)
    np.testing.assert_allclose(got, product, rtol=0, atol=TOLERANCE)
    assert uk.point_velocities(q[0], qd[0], point).shape == (6,)


def test_point_velocities_refuse_speeds_and_points_of_other_shapes():
    chain = uk.compiled_chain()
    with pytest.raises(ValueError, match=r"qd must have shape \(2, 6\), got \(3, 6\)"):
        chain.point_velocities(np.zeros((2, 6)), np.zeros((3, 6)), np.zeros(3))
    with pytest.raises(ValueError, match=r"point must have shape \(3,\), got \(4,\)"):
        chain.point_velocities(np.zeros((2, 6)), np.zeros((2, 6)), np.zeros(4))
