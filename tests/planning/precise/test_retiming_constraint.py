"""The reference time scaling's batched torque constraint against TOPP-RA's own (one
``pin.rnea`` a call) on random paths: the same constraint coefficients."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.planning.precise.retiming import TorqueRetiming
from flyswatter.simulation.registry import make_planner
from reference.retiming import torque_constraint
from reference.toppra_scaling import batched_torque_constraint
from reference.toppra_scaling import toppra as load_toppra

PATHS = 55  # random paths of GRID points: 11,000 grid points in all
GRID = 200
TOLERANCE = 1e-12  # relative to the torque limits


@pytest.fixture(scope="module")
def toppra():
    return load_toppra()


@pytest.fixture(scope="module")
def retiming():
    planner = make_planner("precise")
    return TorqueRetiming(planner.robot, planner.config, planner.limits)


def _random_path(ta, rng):
    """A cubic-spline path through 6 random waypoints within the joint limits."""
    waypoints = rng.uniform(UR10.position_lower, UR10.position_upper, size=(6, 6))
    return ta.SplineInterpolator(np.linspace(0.0, 1.0, 6), waypoints)


@pytest.mark.parametrize("scheme", ["Interpolation", "Collocation"])
def test_the_batched_constraint_has_the_references_coefficients(retiming, toppra, scheme):
    rng = np.random.default_rng(24)
    limits = np.stack([-retiming.torque, retiming.torque], axis=1)
    kind = getattr(toppra.constraint.DiscretizationType, scheme)
    batched = batched_torque_constraint()(
        retiming.rigid, limits, np.zeros(6), discretization_scheme=kind
    )
    expected = torque_constraint(toppra, retiming.robot.model, limits)
    expected.set_discretization_type(kind)
    scale = np.concatenate([UR10.torque, UR10.torque])
    for _ in range(PATHS):
        path = _random_path(toppra, rng)
        grid = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.0, 1.0, GRID - 2)]))
        got = batched.compute_constraint_params(path, grid)
        want = expected.compute_constraint_params(path, grid)
        assert len(got) == len(want) == 7
        for mine, theirs in zip(got, want, strict=True):
            if theirs is None:
                assert mine is None
                continue
            assert mine.shape == theirs.shape
            if mine.shape[-1] == scale.size:  # torque rows: relative to the limits
                np.testing.assert_allclose(mine / scale, theirs / scale, rtol=0, atol=TOLERANCE)
            else:
                np.testing.assert_allclose(mine, theirs, rtol=TOLERANCE, atol=TOLERANCE)


def test_dry_friction_is_refused(retiming, toppra):
    limits = np.stack([-retiming.torque, retiming.torque], axis=1)
    batched = batched_torque_constraint()(retiming.rigid, limits, np.ones(6))
    path = _random_path(toppra, np.random.default_rng(0))
    with pytest.raises(ValueError, match="no dry friction"):
        batched.compute_constraint_params(path, np.linspace(0.0, 1.0, 10))
