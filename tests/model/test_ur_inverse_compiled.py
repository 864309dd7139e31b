"""The compiled inverse kinematics and hit poses against their NumPy form.

``UrInverse`` (``cpp/ur_inverse.cpp``) solves the eight branches pose by pose with the
NumPy form's operations (``tests/reference/ur_inverse.py``). NumPy's vectorised
``arctan2`` differs from the C library's in the last bit on some inputs, so the two agree
to 1e-12 rad, not bit for bit; which branches exist is the same.
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import UR10
from flyswatter.model import ur_inverse, ur_kinematics
from flyswatter.planning.precise import hit_states
from reference import ur_inverse as reference

N = 10_000
TOLERANCE = 1e-12  # [rad]


def _placements(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 4, 4) tool0 placements: of random joints (reachable), some pushed out of reach,
    some at the wrist singularity (q5 = 0)."""
    q = rng.uniform(-np.pi, np.pi, (n, 6))
    q[: n // 10, 4] = 0.0  # the wrist singularity
    T = ur_kinematics.link_placements(q)["tool0"].copy()
    T[n // 10 : n // 5, :3, 3] *= rng.uniform(1.0, 3.0, (n // 10, 1))  # some out of reach
    return T


def _same_angles(got: np.ndarray, want: np.ndarray) -> None:
    """Equal to TOLERANCE, an angle at the wrap's boundary on either side of it."""
    difference = np.abs(ur_kinematics.wrap_angle(got - want))
    assert np.nanmax(difference) <= TOLERANCE
    assert np.array_equal(np.isnan(got), np.isnan(want))


def test_inverse_kinematics_equals_numpy(rng):
    """10,000 placements: the same branches exist, their joints agree to 1e-12 rad."""
    T = _placements(rng, N)
    q, valid = ur_inverse.inverse_kinematics(T)
    q_want, valid_want = reference.inverse_kinematics(T)
    assert np.array_equal(valid, valid_want)
    assert 0.1 < valid.mean() < 0.95  # reachable branches and unreachable ones
    _same_angles(q, q_want)
    # batch shapes pass through
    assert ur_inverse.inverse_kinematics(T[:6].reshape(2, 3, 4, 4))[0].shape == (2, 3, 8, 6)


def test_hit_poses_equal_numpy(rng):
    """Random contacts and normals over 12 pans, 10,000 poses in all: the same rows in the
    same order (contact, pan, branch), the joints to 1e-12 rad, the orientations to 1e-15."""
    lower, upper = np.asarray(UR10.position_lower), np.asarray(UR10.position_upper)
    pans = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)
    rows = 0
    for _ in range(N // (12 * 20)):
        tips = rng.uniform(-1.4, 1.4, (20, 3))
        normals = rng.normal(size=(20, 3))
        normals[0] = (0.0, 0.0, 1.0)  # the other helper axis of the orientations
        reference_q = rng.uniform(-2.0, 2.0, 6)
        got = hit_states.hit_poses(tips, normals, reference_q, lower, upper, pans)
        want = reference.hit_poses(tips, normals, reference_q, lower, upper, pans)
        for name in ("pan", "branch", "contact"):
            assert np.array_equal(getattr(got, name), getattr(want, name)), name
        np.testing.assert_allclose(got.R_world_tip, want.R_world_tip, rtol=0.0, atol=1e-15)
        assert np.max(np.abs(got.q - want.q), initial=0.0) <= TOLERANCE
        rows += len(got)
    assert rows > N // 4


def test_malformed_arrays_are_value_errors():
    """Shapes are checked at the boundary: a ValueError, never a read out of bounds."""
    import pytest

    solver = ur_inverse.solver()
    with pytest.raises(ValueError):
        solver.solve(np.zeros((3, 4, 3)))
    eye = np.eye(4)
    with pytest.raises(ValueError, match="one normal per tip"):
        solver.hit_poses(eye, np.zeros((2, 3)), np.zeros((3, 3)), np.zeros(4), np.zeros(6),
                         np.zeros(6), np.zeros(6))  # fmt: skip
    with pytest.raises(ValueError, match=r"\(6,\)"):
        solver.hit_poses(eye, np.zeros((2, 3)), np.ones((2, 3)), np.zeros(4), np.zeros(5),
                         np.zeros(6), np.zeros(6))  # fmt: skip
