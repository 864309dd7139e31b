"""The hit motions (flyswatter.planning.precise.motions): the braking acceleration at the
hit, in the compiled core (``TipAcceleration``), against the NumPy form it replaced
(``tests/reference/hit_accelerations.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import PreciseConfig
from flyswatter.model.dynamics import _compiled_core
from flyswatter.model.robot import adjusted_jacobian
from flyswatter.planning.precise.motions import ACCELERATION_MARGIN
from reference import hit_accelerations as reference

N = 10_000
LIMITS = np.asarray(PreciseConfig().limits.max_acceleration, float) * np.ones(6)


def random_states(rng, n):
    """Joint states over the whole range, tip accelerations from gentle to far beyond the
    limits (so that both the kept and the scaled solutions are compared)."""
    q = rng.uniform(-2.0 * np.pi, 2.0 * np.pi, (n, 6))
    qd = rng.uniform(-3.0, 3.0, (n, 6))
    tip = rng.normal(size=(n, 3)) * rng.choice([1.0, 10.0, 100.0], (n, 1))
    return q, qd, tip


def test_the_tip_terms_are_pinocchios(robot, rng):
    """Rotation, Jacobian and bias as Pinocchio's Python bindings compute them."""
    core = robot.tip_accelerations
    for q, qd, _ in zip(*random_states(rng, 500), strict=True):
        expected = robot.tip_acceleration_terms(q, qd)
        got = core.terms(q, qd)
        for a, b in zip(expected, got, strict=True):
            assert np.allclose(a, b, rtol=0.0, atol=1e-12)


def test_the_hit_acceleration_is_the_references(robot, rng):
    """10,000 random states: equal to 1e-12 of the solution's size where the five tasks
    are well conditioned; near a singularity the rounding grows with the condition number,
    and so does the bound. Both branches (kept and scaled into the limits) are compared."""
    core = robot.tip_accelerations
    scaled = 0
    for q, qd, tip in zip(*random_states(rng, N), strict=True):
        expected = reference.hit_acceleration(robot, q, qd, tip, LIMITS, ACCELERATION_MARGIN)
        got = core.hit_acceleration(q, qd, tip, LIMITS, ACCELERATION_MARGIN)
        R, J, _, _ = robot.tip_acceleration_terms(q, qd)
        condition = np.linalg.cond(adjusted_jacobian(R, J))
        size = max(1.0, float(np.max(np.abs(expected))))
        assert np.max(np.abs(got - expected)) <= 1e-12 * size * max(1.0, condition / 100.0)
        scaled += bool(np.max(np.abs(expected) / LIMITS) >= ACCELERATION_MARGIN * (1 - 1e-12))
    assert 0.1 * N < scaled < 0.9 * N  # both branches were exercised


def test_a_singular_pose_gets_the_minimum_norm_solution(robot):
    """At the stretched-out pose (a singular Jacobian) the core leaves out the vanishing
    singular values as numpy's pinv does: the same solution, and a finite one."""
    q = np.array([0.0, -np.pi / 2, 0.0, 0.0, 0.0, 0.0])
    qd = np.zeros(6)
    tip = np.array([0.0, 0.0, -9.81])
    expected = reference.hit_acceleration(robot, q, qd, tip, LIMITS, ACCELERATION_MARGIN)
    got = robot.tip_accelerations.hit_acceleration(q, qd, tip, LIMITS, ACCELERATION_MARGIN)
    assert np.all(np.isfinite(got))
    assert np.allclose(got, expected, rtol=0.0, atol=1e-9)


def test_wrong_sizes_and_parents_are_refused(robot):
    """A ValueError naming what is wrong, not a crash."""
    core = robot.tip_accelerations
    with pytest.raises(ValueError, match="q and qd must have 6 values"):
        core.hit_acceleration(np.zeros(5), np.zeros(6), np.zeros(3), LIMITS, 0.9)
    with pytest.raises(ValueError, match="limits must have 6 values"):
        core.hit_acceleration(np.zeros(6), np.zeros(6), np.zeros(3), LIMITS[:4], 0.9)
    with pytest.raises(ValueError, match="tip must be a 3-vector"):
        core.hit_acceleration(np.zeros(6), np.zeros(6), np.zeros(4), LIMITS, 0.9)
    with pytest.raises(ValueError, match="parent must be a joint"):
        _compiled_core().TipAcceleration(robot.dynamics._core, 9, np.zeros(12))
    with pytest.raises(ValueError, match="placement must be 12 values"):
        _compiled_core().TipAcceleration(robot.dynamics._core, 6, np.zeros(7))
