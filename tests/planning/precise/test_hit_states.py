"""Precise mode's hit states (flyswatter.planning.precise.hit_states): the plate on the
ball over pans and IK branches, with the five hit tasks' velocity."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.model.robot import adjusted_jacobian
from flyswatter.planning.precise.hit_states import (
    hit_poses,
    hit_velocities,
    minimax_null_velocity,
    tip_orientations,
)

PANS = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)


def test_minimax_finds_the_best_point_on_the_line(rng):
    """Where the L2 choice is infeasible, the refined α matches a dense scan of f(α),
    also for lines far outside the limit box (a reason's "least demanding hit")."""
    a = rng.normal(scale=2.0, size=(200, 6)) * np.repeat([1.0, 4.0], 100)[:, None]
    b = rng.normal(size=(200, 6))
    qd, ratio = minimax_null_velocity(a, b, UR10.speed)
    alphas = np.linspace(-80.0, 80.0, 160001)
    for i in range(0, 200, 5):
        f = np.abs((a[i] + alphas[:, None] * b[i]) / UR10.speed).max(axis=1)
        assert (ratio[i] <= 1.0) == (f.min() <= 1.0 + 1e-6)
        if ratio[i] > 1.0:
            assert ratio[i] == pytest.approx(f.min(), abs=2e-3)
        assert np.allclose(qd[i], a[i] + b[i] * np.dot(qd[i] - a[i], b[i]) / np.dot(b[i], b[i]))


def test_tip_orientations_have_the_normal_as_x(rng):
    """Every pan rotation is a rotation whose x axis is the normal."""
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    for R in tip_orientations(n, PANS):
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        assert np.allclose(R[:, 0], n)


def test_hit_states_put_the_tip_on_the_contact_with_the_task_velocity(robot):
    """Each hit state places the tip at the contact, normal along n, and moves it with
    v_tip and no tilt/roll rate (the five hit tasks), within the speed limits."""
    n = np.array([0.4, -0.6, 0.69])
    n /= np.linalg.norm(n)
    tip = np.array([0.5, 0.5, 0.5]) - 0.025 * n
    v = 1.7 * n
    poses = hit_poses(
        tip, n, np.zeros(6), np.array(UR10.position_lower), np.array(UR10.position_upper),
        PANS,
    )  # fmt: skip
    found = hit_velocities(poses, v, UR10.speed, least_demanding=True)
    feasible = found.take(found.speed_ratio <= 1.0)
    assert len(feasible) > 10
    for q, qd in zip(feasible.q, feasible.qd, strict=True):
        kin = robot.kinematics(q)
        assert np.allclose(kin.position, tip, atol=1e-9)
        assert np.allclose(kin.normal, n, atol=1e-9)
        J5 = adjusted_jacobian(kin.rotation, kin.J_tip)
        assert np.allclose(J5 @ qd, np.concatenate([v, [0.0, 0.0]]), atol=1e-7)
        assert np.all(np.abs(qd) <= UR10.speed + 1e-9)
