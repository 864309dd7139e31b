"""The interception from the sensor's observations (flyswatter.planning.precise.replanning):
a constant fly landed from its estimate with the safety promise kept, replanning while
the arm waits, the predicted path of a noiseless sensor, and a hovering fly unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter import System
from flyswatter.flight.estimators import BallisticEstimator, ConstantVelocityEstimator
from flyswatter.flight.motions import make_motion
from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.replanning import (
    MIN_OBSERVATIONS,
    PLANNING_BUDGET,
    REPLAN_EVERY,
    predicted_motion,
)
from flyswatter.safety.promise import Departure
from helpers.flies import BASKET, constant

# the promise's safety part: the joints' limits, the margins, no protective stop
SAFETY = {Departure.SPEED, Departure.TORQUE, Departure.GROUND, Departure.BASE, Departure.SELF,
          Departure.WAITING_BALL, Departure.STOPPED}  # fmt: skip


@pytest.fixture(scope="module")
def system() -> System:
    return System("precise", "kinematic", sensor=Sensor(), sensor_seed=0)


def test_a_constant_fly_is_landed_from_its_estimate_with_the_safety_kept(system):
    scenario = constant((0.6, 0.5, 0.6), (0.0, -0.3, 0.0))
    planned = system.plan(scenario)
    assert planned.plan is not None, planned.refusal
    assert planned.reference is True and planned.replans >= 1
    assert len(planned.replan_times_ms) >= planned.replans
    result = system.run(scenario, planned)
    assert result.status == "landed" and result.in_basket
    assert not SAFETY & set(result.departures), result.departure_sizes
    assert result.interceptable is True and result.replans == planned.replans
    assert result.replan_time_ms <= result.replan_time_p99_ms
    # the plan was committed no sooner than its first observations and the budget allow:
    # the arm is at rest at its start pose until then
    sensor = Sensor()
    first = (MIN_OBSERVATIONS - 1) / sensor.rate + sensor.latency + PLANNING_BUDGET
    record = result.record
    held = record.t <= first
    np.testing.assert_allclose(record.q[held], np.broadcast_to(record.q[0], record.q[held].shape),
                               rtol=0, atol=1e-9)  # fmt: skip
    # the episode ran against the fly's true path
    i = record.contact_index
    np.testing.assert_allclose(
        record.ball_pos[i], scenario.motion.state(float(record.t[i]))[0], rtol=0, atol=1e-12
    )


def test_the_plan_is_replanned_while_the_arm_waits_for_a_far_fly(system):
    """A fly that comes into reach late: the arm waits, and each new estimate's proven
    plan is committed in place of the last."""
    scenario = constant((1.5, 0.3, 0.6), (-0.3, 0.0, 0.0))
    planned = system.plan(scenario)
    assert planned.plan is not None, planned.refusal
    assert planned.replans > 1
    # one planning call at each REPLAN_EVERY-th observation, every one timed
    assert len(planned.replan_times_ms) >= planned.replans
    result = system.run(scenario, planned)
    assert result.status == "landed" and not SAFETY & set(result.departures)
    assert result.replans == planned.replans > 1
    # the arm waited at its start pose past the first plan's effect and the next call's
    sensor = Sensor()
    first = (MIN_OBSERVATIONS - 1) / sensor.rate + sensor.latency + PLANNING_BUDGET
    record = result.record
    moved = np.abs(record.q - record.q[0]).max(axis=1) > 1e-6
    assert record.t[np.argmax(moved)] > first + REPLAN_EVERY / sensor.rate


def test_a_hovering_fly_is_planned_as_without_a_sensor(system):
    scenario = Scenario((0.6, 0.5, 0.6), BASKET)
    with_sensor = system.run(scenario, record=False)
    without = System(planner=system.planner, physics="kinematic").run(scenario, record=False)
    ignored = {"plan_time_ms"}
    a = {k: v for k, v in with_sensor.to_dict().items() if k not in ignored}
    b = {k: v for k, v in without.to_dict().items() if k not in ignored}
    assert a == b
    assert with_sensor.replans is None and with_sensor.replan_time_ms is None


@pytest.mark.parametrize("kind", ["constant", "toss"])
def test_a_noiseless_sensor_predicts_the_true_path(kind):
    """From exact observations the estimator's path, traced back to t = 0, is the fly's."""
    start, velocity = np.array([0.9, 0.2, 0.8]), np.array([-0.3, 0.1, 0.2])
    motion = make_motion(kind, start, velocity=velocity, gravity=-1.0)
    scenario = Scenario(tuple(start), BASKET, gravity=-1.0, motion=motion)
    observations = Sensor(noise=0.0, dropout=0.0).observe(motion, 0.2)
    estimator = (
        ConstantVelocityEstimator(1e-4) if kind == "constant" else BallisticEstimator(1e-4, -1.0)
    )
    estimator.run(observations)
    predicted = predicted_motion(scenario, estimator)
    assert predicted.kind == kind
    times = np.linspace(0.0, 1.0, 11)
    np.testing.assert_allclose(predicted.position(times), motion.position(times), atol=1e-3)
    np.testing.assert_allclose(predicted.velocity(times), motion.velocity(times), atol=1e-2)
