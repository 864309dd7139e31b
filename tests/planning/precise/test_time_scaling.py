"""The compiled time scaling (flyswatter.planning.precise.time_scaling) against toppra's
TOPP-RA from Python (tests/reference/toppra_scaling.py): on random smooth paths in the
UR10's joint space, with end speeds feasible, infeasible and at the speed limits' edge,
the same verdict and the same speeds, bit for bit; on the planner's own approach paths
too. Bad inputs raise ValueError."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import flyswatter.planning.precise.retiming as retiming_module
from flyswatter.config import UR10
from flyswatter.errors import UnreachableError
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.planning.precise.retiming import VELOCITY_SHARE, TorqueRetiming
from flyswatter.planning.precise.time_scaling import TorqueTimeScaling
from flyswatter.simulation.registry import make_planner
from reference.toppra_scaling import ToppraScaling

PROBLEMS = 10_000  # random problems, each on a small grid
CHUNKS = 10  # tests of PROBLEMS / CHUNKS problems each, which make test's workers share
# the motors' strength relative to the planner's torque limits: weak motors make many
# paths uncontrollable from the torques alone, strong ones leave the speeds binding
STRENGTHS = (0.25, 1.0, 4.0)
TIMED = TorqueTimeScaling.speeds  # the compiled speeds, however a test wraps the method


@pytest.fixture(scope="module")
def retiming():
    planner = make_planner("precise")
    return TorqueRetiming(planner.robot, planner.config, planner.limits)


def _limits(retiming, strength):
    velocity = VELOCITY_SHARE * retiming.velocity
    torque = strength * retiming.torque
    return np.stack([-velocity, velocity], axis=1), np.stack([-torque, torque], axis=1)


@pytest.fixture(scope="module")
def pairs(retiming):
    """(compiled, reference) for each strength."""
    out = []
    for strength in STRENGTHS:
        velocity, torque = _limits(retiming, strength)
        out.append(
            (
                TorqueTimeScaling(retiming.rigid, velocity, torque),
                ToppraScaling(retiming.rigid, velocity, torque),
            )
        )
    return out


def _random_problem(rng, velocity):
    """A smooth random path (knots, waypoints, end conditions), its grid and an end speed.

    The waypoints are a random walk within the joint limits; the grid holds the knots and
    a few even steps (as the planner's does), sometimes with points next to others (steps
    below the LP's tolerances); the end speed is drawn over decades, or put
    at (or a rounding away from) the largest one the speed limits allow at the end.
    """
    count = int(rng.integers(3, 7))
    knots = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.0, count - 2)), [1.0]])
    if np.any(np.diff(knots) <= 1e-6):
        knots = np.linspace(0.0, 1.0, count)
    start = rng.uniform(UR10.position_lower, UR10.position_upper) * 0.5
    steps = rng.normal(0.0, rng.choice([0.05, 0.3, 1.0]), (count - 1, 6))
    waypoints = np.vstack([start, start + np.cumsum(steps, axis=0)])
    if rng.random() < 0.5:
        tangent = rng.normal(0.0, 1.0, 6) * rng.choice([0.1, 1.0, 3.0])
        bc_type = ("natural", (1, tangent))
    else:
        bc_type = str(rng.choice(["natural", "not-a-knot", "clamped"]))
    gridpoints = np.union1d(knots, np.linspace(0.0, 1.0, int(rng.integers(2, 9))))
    if rng.random() < 0.2:  # points a rounding away from others, as a union of grids has
        near = gridpoints[1:-1] + rng.choice([1e-13, 4e-11, 1e-10, 1e-9, 1e-7], len(gridpoints) - 2)
        gridpoints = np.union1d(gridpoints, near[near < 1.0])
    path = CubicSpline(knots, waypoints, bc_type=bc_type)
    kind = rng.random()
    if kind < 0.25:  # the end's speed limit: sqrt of toppra's single-precision bound
        slope = np.abs(path.derivative()(1.0))
        bound = np.float32(np.min(velocity[:, 1] / np.where(slope > 0, slope, np.inf)))
        end = float(np.sqrt(float(bound * bound)))
        end *= float(rng.choice([1.0, 1.0 - 1e-12, 1.0 + 1e-12, 1.0 - 1e-6]))
    else:
        end = float(10.0 ** rng.uniform(-3.0, 1.5))
    return knots, waypoints, bc_type, gridpoints, end


def _compare(compiled, reference, knots, waypoints, bc_type, gridpoints, end, own=True):
    """The same verdict and the same speeds (and, if ``own``, the same spline built with
    scipy directly, which is then timed); the verdict."""
    spline, want = reference.speeds(knots, waypoints, bc_type, gridpoints, end)
    path = spline
    if own:
        path = CubicSpline(knots, waypoints, bc_type=bc_type)
        np.testing.assert_array_equal(path.x, spline.x)
        np.testing.assert_array_equal(path.c, spline.c)
    got = TIMED(compiled, path, gridpoints, end)
    if want is None or not np.all(np.isfinite(want)):
        assert got is None
        return False
    assert got is not None
    np.testing.assert_array_equal(got, want)
    return True


@pytest.mark.parametrize("chunk", range(CHUNKS))
def test_random_problems_have_toppras_verdicts_and_speeds(retiming, pairs, chunk):
    rng = np.random.default_rng([2026, chunk])
    velocity, _ = _limits(retiming, 1.0)
    verdicts = []
    count = PROBLEMS // CHUNKS
    for k in range(count):
        compiled, reference = pairs[k % len(pairs)]
        problem = _random_problem(rng, velocity)
        verdicts.append(_compare(compiled, reference, *problem, own=k % 10 == 0))
    # both verdicts are well represented
    assert 0.2 * count < sum(verdicts) < 0.8 * count


def test_the_planners_approach_paths_have_toppras_speeds(retiming, monkeypatch):
    """Full-size problems: every path the planner re-times on 12 random scenarios."""
    planner = make_planner("precise")
    velocity, torque = _limits(retiming, 1.0)
    reference = ToppraScaling(retiming.rigid, velocity, torque)
    splines, compared = [], []
    real_spline = retiming_module.path_spline

    def spline(knots, waypoints, end_slope):
        splines.append((np.array(knots), np.array(waypoints), ("natural", (1, end_slope))))
        return real_spline(knots, waypoints, end_slope)

    def speeds(self, path, gridpoints, end_speed):
        knots, waypoints, bc_type = splines[-1]
        compared.append(_compare(self, reference, knots, waypoints, bc_type, gridpoints, end_speed))
        return TIMED(self, path, gridpoints, end_speed)

    monkeypatch.setattr(retiming_module, "path_spline", spline)
    monkeypatch.setattr(TorqueTimeScaling, "speeds", speeds)
    for spec in random_scenarios(12, seed=3):
        with contextlib.suppress(UnreachableError):
            planner.plan(spec.scenario())
    assert len(compared) >= 10 and any(compared)


def test_a_row_that_bounds_nothing_raises_as_toppra_does(retiming):
    """A path at rest (p' = p'' = 0) under motors too weak to hold the arm: a torque row
    0 u + 0 x + c > 0, on which toppra's Seidel LP divides by zero; so does the core."""
    velocity, torque = _limits(retiming, 0.01)
    knots = np.linspace(0.0, 1.0, 4)
    waypoints = np.tile(np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2]), (4, 1))
    reference = ToppraScaling(retiming.rigid, velocity, torque)
    with pytest.raises(ZeroDivisionError):
        reference.speeds(knots, waypoints, "natural", knots, 0.5)
    compiled = TorqueTimeScaling(retiming.rigid, velocity, torque)
    with pytest.raises(ZeroDivisionError):
        compiled.speeds(CubicSpline(knots, waypoints, bc_type="natural"), knots, 0.5)


def test_bad_inputs_raise_value_error(retiming, pairs):
    core = pairs[1][0]._core
    grid = np.linspace(0.0, 1.0, 5)
    p = np.zeros((5, 6))
    line = np.outer(grid, np.full(6, 0.1))  # a straight line, slow enough to be timed
    slope = np.full((5, 6), 0.1)
    assert core.speeds(line, slope, p, grid, 0.25).shape == (5,)
    bad = [
        (np.zeros((4, 6)), p, p, grid, 0.25),  # a row count that is not the grid's
        (p, np.zeros((5, 5)), p, grid, 0.25),  # not one column per joint
        (p, p, np.zeros(30), grid, 0.25),  # not 2-D
        (p, p, p, grid.reshape(5, 1), 0.25),  # a grid that is not 1-D
        (p[:1], p[:1], p[:1], grid[:1], 0.25),  # a grid of one point
        (p, p, p, grid[::-1].copy(), 0.25),  # decreasing
        (p, p, p, np.array([0.0, 0.5, 0.5, 0.7, 1.0]), 0.25),  # a repeated point
        (p, p, p, grid, -1.0),  # a negative squared end speed
        (p, p, p, grid, float("nan")),
        (np.full((5, 6), np.nan), p, p, grid, 0.25),  # a path that is not finite
    ]
    for args in bad:
        with pytest.raises(ValueError):
            core.speeds(*args)
    velocity, torque = _limits(retiming, 1.0)
    core_class = type(core)
    for v, t in [
        (velocity[:5], torque),  # a row short
        (velocity, torque.T.copy()),  # (2, nv)
        (velocity[:, ::-1].copy(), torque),  # lower limits above the upper ones
        (velocity, np.full((6, 2), np.inf)),  # not finite
    ]:
        with pytest.raises(ValueError):
            core_class(retiming.rigid._core, np.ascontiguousarray(v), np.ascontiguousarray(t))
