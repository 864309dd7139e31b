"""The control step's scalar arithmetic against its NumPy reference (tests/reference/control.py):
the same operations in the same order, so equal to the last bit on random inputs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from flyswatter.config import UR10, PreciseConfig, SeedConfig
from flyswatter.controllers.precise import PreciseController
from flyswatter.model.control import (
    RepulsionGains,
    TaskSet,
    TipTarget,
    orientation_error,
    repulsion_forces,
    task_rows,
)
from flyswatter.model.robot import TipKinematics
from reference import control as reference

SAMPLES = 10_000  # random inputs per comparison
PRECISE, SEED = PreciseConfig().tracking, SeedConfig()
GAINS = (  # both branches of the tip-base force: the report's 0.1 / d and the exponential
    RepulsionGains(SEED.repulsion_gain, SEED.repulsion_decay, 0.25),
    RepulsionGains(PRECISE.repulsion_gain, PRECISE.repulsion_decay, 0.25, PRECISE.repulsion_decay),
)


@pytest.fixture
def rng():
    return np.random.default_rng(31)


def _rotation(rng) -> np.ndarray:
    return pin.exp3(rng.normal(size=3) * rng.uniform(0.0, 3.0))


def _kinematics(rng, on_plane: int | None = None) -> TipKinematics:
    """A random tip state: placement, Jacobians, elbow (not of one arm: any numbers do);
    ``on_plane``: that coordinate of the tip zero."""
    position = rng.normal(size=3) * rng.choice([1e-3, 0.1, 1.0])
    if on_plane is not None:
        position[on_plane] = 0.0
    placement = pin.SE3(_rotation(rng), position)
    J_tip = np.asfortranarray(rng.normal(size=(6, 6)))  # Pinocchio's are column-major
    J_origin = np.asfortranarray(rng.normal(size=(6, 6)))
    return TipKinematics(placement, J_tip, rng.normal(size=3) * 0.5, J_origin)


def _target(rng) -> TipTarget:
    return TipTarget(rng.normal(size=3), _rotation(rng), rng.normal(size=3), rng.normal(size=3))


def test_orientation_error_equals_the_reference_bit_for_bit(rng):
    for _ in range(SAMPLES):
        R, R_d = _rotation(rng), _rotation(rng)
        np.testing.assert_array_equal(
            orientation_error(R, R_d), reference.orientation_error(R, R_d)
        )


@pytest.mark.parametrize("tasks", [TaskSet.FULL, TaskSet.HIT])
def test_task_rows_equal_the_reference_bit_for_bit(rng, tasks):
    for _ in range(SAMPLES):
        kin, target, gain = _kinematics(rng), _target(rng), rng.uniform(0.0, 50.0)
        J, x = task_rows(tasks, kin, target, gain)
        J_ref, x_ref = reference.task_rows(tasks, kin, target, gain)
        np.testing.assert_array_equal(J, J_ref)
        np.testing.assert_array_equal(x, x_ref)


@pytest.mark.parametrize("gains", GAINS)
def test_repulsion_forces_equal_the_reference_bit_for_bit(rng, gains):
    for k in range(SAMPLES):
        kin = _kinematics(rng, on_plane=k % 3 if k % 10 == 0 else None)  # a zero sign
        force, moment = repulsion_forces(kin, gains)
        force_ref, moment_ref = reference.repulsion_forces(kin, gains)
        np.testing.assert_array_equal(force, force_ref)
        np.testing.assert_array_equal(moment, moment_ref)


def test_the_velocity_limiter_equals_the_reference_bit_for_bit(rng):
    """Within, at and beyond the limits, and NaN (which the reference turns to NaN)."""
    limit = UR10.speed
    for k in range(SAMPLES):
        qd = rng.uniform(-1.5, 1.5, 6) * limit
        if k % 7 == 0:
            qd[k % 6] = limit[k % 6] * rng.choice([-1.0, 1.0])  # on a limit exactly
        if k % 101 == 0:
            qd[k % 6] = np.nan
        np.testing.assert_array_equal(
            PreciseController.limit_velocity(None, qd), reference.limit_velocity(qd)
        )
