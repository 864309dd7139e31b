"""The compiled inverse dynamics against the Python reference (one ``pin.rnea`` a sample)
on random batches, the model it builds against Pinocchio's, and its errors."""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin
import pytest

from flyswatter.config import UR10
from flyswatter.errors import FlyswatterError
from flyswatter.model.dynamics import InverseDynamics, TorquePeak
from flyswatter.model.robot import SwatterRobot
from reference import torques as reference

SAMPLES = 10_000  # random states per comparison
TOLERANCE = 1e-12  # relative to the torque limits [N m / N m]
LIMITS = np.asarray(UR10.joint_torque)


@pytest.fixture(scope="module")
def robot():
    return SwatterRobot()


@pytest.fixture
def rng():
    return np.random.default_rng(24)


def _states(robot, rng, n):
    """n random (q, qd, qdd): q uniform within the joint limits, speeds up to twice the
    UR10's, accelerations up to 40 rad/s^2."""
    model = robot.model
    q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, size=(n, 6))
    qd = rng.uniform(-2.0, 2.0, size=(n, 6)) * UR10.speed
    qdd = rng.uniform(-40.0, 40.0, size=(n, 6))
    return q, qd, qdd


def _batches(rng, n):
    """Random batch sizes (1 to 400) adding up to n."""
    sizes = []
    while sum(sizes) < n:
        sizes.append(int(rng.integers(1, 401)))
    sizes[-1] -= sum(sizes) - n
    return [s for s in sizes if s > 0]


def test_torques_equal_the_reference_on_random_batches(robot, rng):
    """10,000 random states in random batches: the compiled torques are the reference's
    (per-sample pin.rnea plus damping) to 1e-12 of the limits."""
    q, qd, qdd = _states(robot, rng, SAMPLES)
    expected = reference.motor_torques(robot.model, q, qd, qdd)
    start = 0
    for size in _batches(rng, SAMPLES):
        rows = slice(start, start + size)
        got = robot.dynamics.torques(q[rows], qd[rows], qdd[rows])
        assert got.shape == (size, 6)
        np.testing.assert_allclose(got / LIMITS, expected[rows] / LIMITS, rtol=0, atol=TOLERANCE)
        start += size
    assert start == SAMPLES


def test_peak_is_the_reference_maximum_and_says_where(robot, rng):
    """Over random batches: the peak ratio is the reference's max |tau| / limit, and
    (sample, joint) is the first entry of the reference that reaches it."""
    q, qd, qdd = _states(robot, rng, SAMPLES)
    ratios = np.abs(reference.motor_torques(robot.model, q, qd, qdd)) / LIMITS
    start = 0
    for size in _batches(rng, SAMPLES):
        rows = slice(start, start + size)
        peak = robot.dynamics.peak(q[rows], qd[rows], qdd[rows])
        batch = ratios[rows]
        assert peak.ratio == pytest.approx(batch.max(), rel=TOLERANCE, abs=TOLERANCE)
        assert batch[peak.sample, peak.joint] == pytest.approx(peak.ratio, rel=TOLERANCE)
        first = np.flatnonzero(batch.ravel() >= batch.max() * (1 - TOLERANCE))[0]
        assert (peak.sample, peak.joint) == divmod(int(first), 6)
        start += size


def test_command_sequences_equal_the_reference(robot, rng):
    """SwatterRobot's command torques and peak ratio (one compiled call each) equal the
    reference on random command sequences with random periods."""
    total = 0
    while total < SAMPLES:
        n = int(rng.integers(1, 300))
        q, qd, _ = _states(robot, rng, n)
        t = np.cumsum(rng.uniform(1e-3, 5e-3, size=n))
        got = robot.peak_torque_ratio(q, qd, t)
        assert got == pytest.approx(
            reference.peak_torque_ratio(robot.model, q, qd, t), rel=TOLERANCE, abs=TOLERANCE
        )
        if n >= 2:
            np.testing.assert_allclose(
                robot.command_torques(q, qd, t) / LIMITS,
                reference.command_torques(robot.model, q, qd, t) / LIMITS,
                rtol=0,
                atol=TOLERANCE,
            )
        total += n


def test_a_single_state_is_the_first_row_of_its_batch(robot, rng):
    """inverse_dynamics of one state is the compiled batch of that one row."""
    q, qd, qdd = _states(robot, rng, 50)
    batch = robot.dynamics.torques(q, qd, qdd)
    for k in range(50):
        np.testing.assert_array_equal(robot.inverse_dynamics(q[k], qd[k], qdd[k]), batch[k])


def _chain_with_every_joint_type() -> pin.Model:
    """A 7-joint chain of every joint type the core builds, random placements and bodies."""
    rng = np.random.default_rng(7)
    model = pin.Model()
    joints = [
        pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ(),
        pin.JointModelRevoluteUnaligned(*(v := rng.normal(size=3)) / np.linalg.norm(v)),
        pin.JointModelPX(), pin.JointModelPZ(),
        pin.JointModelPrismaticUnaligned(*(w := rng.normal(size=3)) / np.linalg.norm(w)),
    ]  # fmt: skip
    parent = 0
    for k, joint in enumerate(joints):
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        parent = model.addJoint(parent, joint, placement, f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Random())
    model.armature[:] = rng.uniform(0.0, 0.5, size=model.nv)
    model.gravity.linear = np.array([0.3, -0.2, -9.81])
    return model


def test_the_compiled_model_is_pinocchios_for_every_joint_type(rng):
    """A model of every supported joint type, copied into the core number by number,
    gives pin.rnea's torques on random states."""
    model = _chain_with_every_joint_type()
    dynamics = InverseDynamics(model, np.zeros(model.nv), np.ones(model.nv))
    q = rng.uniform(-3.0, 3.0, size=(1000, model.nq))
    qd, qdd = rng.normal(size=(2, 1000, model.nv))
    data = model.createData()
    expected = np.array([pin.rnea(model, data, *s) for s in zip(q, qd, qdd, strict=True)])
    np.testing.assert_allclose(dynamics.torques(q, qd, qdd), expected, rtol=1e-12, atol=1e-12)


def test_an_empty_batch_has_no_peak(robot):
    empty = np.zeros((0, 6))
    assert robot.dynamics.peak(empty, empty, empty) == TorquePeak(0.0, -1, -1)
    assert robot.dynamics.torques(empty, empty, empty).shape == (0, 6)
    assert robot.peak_torque_ratio(empty[:1], empty[:1], np.zeros(1)) == 0.0


def test_a_nan_state_gives_a_nan_peak_as_numpys_max_does(robot, rng):
    q, qd, qdd = _states(robot, rng, 20)
    qdd[7, 2] = np.nan
    assert np.isnan(robot.dynamics.peak(q, qd, qdd).ratio)


def test_batches_of_different_lengths_are_refused(robot):
    with pytest.raises(ValueError, match="q, v and a must be"):
        robot.dynamics._core.torques(np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(ValueError, match="q, v and a must be"):
        robot.dynamics._core.peak(np.zeros((3, 5)), np.zeros((3, 5)), np.zeros((3, 5)))


def test_an_unbuilt_core_is_a_one_line_error_saying_how_to_build_it(robot, monkeypatch):
    monkeypatch.setitem(sys.modules, "_flyswatter_core", None)  # import fails
    with pytest.raises(FlyswatterError, match="compiled core cannot be loaded") as error:
        InverseDynamics(robot.model, np.zeros(6), LIMITS)
    assert "make install" in str(error.value)
    assert len(str(error.value).splitlines()) == 1


def test_a_joint_the_core_does_not_build_is_refused():
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "free")
    with pytest.raises(ValueError, match="unsupported joint type JointModelFreeFlyer"):
        InverseDynamics(model, np.zeros(model.nv), np.ones(model.nv))
