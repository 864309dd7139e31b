"""The prediction's bound (flyswatter.planning.precise.replanning.prediction_bound): the
waiting ball's margin widened by it refuses a motion the plain margin accepts, it grows
with the sensor's noise and the horizon, and from a noiseless sensor it is about zero
and the interception is the plain one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flyswatter import System
from flyswatter.flight.estimators import ConstantVelocityEstimator
from flyswatter.flight.motions import make_motion
from flyswatter.flight.sensor import Sensor
from flyswatter.planning.precise.intercept import Interception
from flyswatter.planning.precise.replanning import BOUND_SIGMAS, prediction_bound
from helpers.flies import accepted_motion, constant


@pytest.fixture(scope="module")
def system() -> System:
    return System("precise", "kinematic")


def estimate(motion, noise: float, acceleration_sigma: float = 1.0, seen: float = 0.2):
    """The constant-velocity filter after ``seen`` [s] of a sensor of sigma ``noise``."""
    observations = Sensor(noise=noise, dropout=0.0).observe(motion, seen, seed=3)
    estimator = ConstantVelocityEstimator(max(noise, 1e-4), acceleration_sigma)
    return estimator.run(observations)


def test_the_widened_margin_refuses_a_motion_the_plain_margin_accepts(system):
    """The reference's accepted motion, checked against the same path with a bound of a
    few centimetres, comes too near the ball before the final approach (without
    touching it) and is refused; with no bound it passes."""
    scenario = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
    planner = system.planner
    plan, motion = accepted_motion(planner, scenario)
    launch = plan.ballistic.launch_velocity
    aimed = Interception(planner).aimed(scenario, plan.contact_time, 0.0)
    assert aimed.uncertainty == 0.0
    assert planner.checker(aimed, plan.hit.q, launch, motion).failure is None
    widened = dataclasses.replace(aimed, uncertainty=0.1)
    verdict = planner.checker(widened, plan.hit.q, launch, motion)
    assert verdict.failure is not None
    assert verdict.failure.name in ("PLATE_NEAR", "ARM_NEAR")


def test_the_bound_grows_with_the_noise_and_the_horizon():
    motion = make_motion("constant", np.array([0.9, 0.2, 0.8]), velocity=np.array([-0.3, 0, 0]))
    noisy = estimate(motion, 0.003)
    quieter = estimate(motion, 0.001)
    assert prediction_bound(noisy, 0.5) > prediction_bound(quieter, 0.5) > 0.0
    assert prediction_bound(noisy, 0.8) > prediction_bound(noisy, 0.5)
    # at least BOUND_SIGMAS times the position's sigma where the filter stands
    sigma = np.sqrt(np.linalg.eigvalsh(noisy.covariance[:3, :3])[-1])
    assert prediction_bound(noisy, float(noisy.time)) >= BOUND_SIGMAS * sigma


def test_a_noiseless_sensor_leaves_no_bound_and_the_plain_interception(system):
    """From exact observations, a filter that allows the fly almost no acceleration
    knows its path to well under a millimetre: the bound is about zero and the
    interception planned with it is the one planned with none."""
    scenario = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
    estimator = estimate(scenario.motion, 0.0, acceleration_sigma=1e-6)
    assert prediction_bound(estimator, 1.0) < 1e-3
    interception = Interception(system.planner)
    plain, leaves = interception.intercept(scenario, scenario.impact, earliest_start=0.3)
    bounded, leaves_bounded = interception.intercept(
        scenario, scenario.impact, earliest_start=0.3,
        uncertainty=lambda contact: prediction_bound(estimator, contact),
    )  # fmt: skip
    assert leaves_bounded == leaves
    assert bounded.contact_time == plain.contact_time
    np.testing.assert_array_equal(bounded.hit.q, plain.hit.q)
    for t in np.linspace(0.0, plain.motion.duration, 50):
        np.testing.assert_array_equal(bounded.motion.at_time(t)[1], plain.motion.at_time(t)[1])
