"""The run-up optimiser's CasADi model (flyswatter.planning.precise.run_up_model): the
torques, the heights and the ball's gap equal Pinocchio's and the clearance monitor's on
random inputs, and CasADi's derivatives of them equal finite differences."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from flyswatter.model.geometry import plate_ball_distance
from flyswatter.model.robot import SwatterRobot
from flyswatter.planning.precise.run_up_model import RunUpModel
from flyswatter.safety.clearance import ClearanceMonitor

SLOTS = 3


@pytest.fixture(scope="module")
def robot():
    return SwatterRobot()


@pytest.fixture(scope="module")
def monitor(robot):
    return ClearanceMonitor(robot)


@pytest.fixture(scope="module")
def model(robot, monitor):
    return RunUpModel(robot, monitor).with_slots(SLOTS)


def states(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, 6), rng.uniform(-3.0, 3.0, 6), rng.uniform(-80, 80, 6)


def lowest_points(model: RunUpModel, robot: SwatterRobot, q: np.ndarray) -> np.ndarray:
    """(3, points): each mesh's SLOTS lowest hull vertices at q, then the plate and handle."""
    pin.forwardKinematics(robot.model, robot.data, q)
    columns = []
    for joint, local in model.meshes:
        placed = robot.data.oMi[joint]
        heights = local @ placed.rotation[2] + placed.translation[2]
        columns.append(local[np.argsort(heights)[:SLOTS]])
    return np.concatenate([*columns, model.fixed.T]).T


@pytest.mark.parametrize("seed", range(5))
def test_torques_are_pinocchios_rnea_with_the_drives(model, robot, seed):
    """RNEA (Earth gravity, the swatter) plus rotor inertia and friction, to 1e-12."""
    q, qd, qdd = states(seed)
    tau = np.asarray(model.torques(q, qd, qdd)).ravel()
    np.testing.assert_allclose(tau, robot.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-12 * 300)


@pytest.mark.parametrize("seed", range(5))
def test_heights_give_every_objects_lowest_point(model, robot, monitor, seed):
    """Each mesh's lowest chosen vertex, the plate's lowest corner and the handle's rim
    are the monitor's heights of the objects, to 1e-12."""
    q = states(seed)[0]
    heights = np.asarray(model.heights(q, lowest_points(model, robot, q))).ravel()
    per_mesh = heights[: SLOTS * len(model.meshes)].reshape(-1, SLOTS).min(axis=1)
    ours = np.concatenate([per_mesh, [heights[-10:-2].min(), heights[-2:].min()]])
    ground, _ = monitor.object_clearances(q)
    np.testing.assert_allclose(ours, ground, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_ball_gap_is_the_plates_distance_to_the_ball(model, robot, seed):
    """The plate's distance to a ball anywhere near it, less the radius, to 1e-12."""
    q = states(seed)[0]
    kinematics = robot.kinematics(q)
    centre = kinematics.position + np.random.default_rng(seed).uniform(-0.3, 0.3, 3)
    expected = plate_ball_distance(centre, kinematics.rotation, kinematics.position)
    assert float(model.ball_gap(q, centre)) == pytest.approx(float(expected), abs=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_derivatives_match_finite_differences(model, robot, seed):
    """CasADi's Jacobians of the torques, heights and ball gap, against central
    differences."""
    q, qd, qdd = states(seed)
    x = ca.SX.sym("x", 18)
    points = lowest_points(model, robot, q)
    centre = robot.kinematics(q).position + np.array([0.05, -0.02, 0.04])
    outputs = ca.vertcat(
        model.torques(x[:6], x[6:12], x[12:]), model.heights(x[:6], points),
        model.ball_gap(x[:6], centre),
    )  # fmt: skip
    value = ca.Function("value", [x], [outputs])
    jacobian = ca.Function("jacobian", [x], [ca.jacobian(outputs, x)])
    x0 = np.concatenate([q, qd, qdd])
    step = 1e-6
    columns = [
        (np.asarray(value(x0 + step * e)) - np.asarray(value(x0 - step * e))).ravel() / (2 * step)
        for e in np.eye(18)
    ]
    np.testing.assert_allclose(np.asarray(jacobian(x0)), np.array(columns).T, rtol=1e-6, atol=1e-6)
