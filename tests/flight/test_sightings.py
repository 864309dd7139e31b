"""What the sensor-driven planning saw and decided (flyswatter.flight.sightings): the
observations and each planning call's estimate and aim, on the result of a sensor-planned
fly, consistent with its plan; none for a hovering fly."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter import System
from flyswatter.flight.estimators import ConstantVelocityEstimator
from flyswatter.flight.sensor import Sensor
from flyswatter.flight.sightings import PlanningCall, Sightings
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.replanning import MIN_OBSERVATIONS
from helpers.flies import BASKET, constant


@pytest.fixture(scope="module")
def system() -> System:
    return System("precise", "kinematic", sensor=Sensor(), sensor_seed=0)


@pytest.fixture(scope="module")
def far_fly(system: System):
    """A fly that comes into reach late: several plans committed while the arm waits."""
    scenario = constant((1.5, 0.3, 0.6), (-0.3, 0.0, 0.0))
    planned = system.plan(scenario)
    return scenario, planned, system.run(scenario, planned)


def test_the_result_carries_every_planning_call_and_the_observations(far_fly):
    _, planned, result = far_fly
    sightings = result.sightings
    assert isinstance(sightings, Sightings) and sightings is planned.sightings
    assert len(sightings.calls) == len(planned.replan_times_ms)
    assert sum(call.committed for call in sightings.calls) == result.replans > 1
    times = [call.time for call in sightings.calls]
    assert times == sorted(times)
    # the first call waited for MIN_OBSERVATIONS observations; each call's estimate is of
    # its last one, measured a latency before it arrived
    observations = sightings.observations
    assert sightings.calls[0].time == pytest.approx(observations.arrives_at[MIN_OBSERVATIONS - 1])
    for call in sightings.calls:
        assert call.effect > call.time
        assert call.time - call.estimate_time == pytest.approx(Sensor().latency)
        assert len(sightings.seen_by(call.time).measured_at) >= MIN_OBSERVATIONS
    assert "sightings" not in result.to_dict()


def test_the_committed_call_aims_where_the_plan_meets_the_ball(far_fly):
    """The last committed call is the executed plan's: its contact time, its aim on the
    predicted path within its bound of the true ball there."""
    scenario, planned, result = far_fly
    committed = result.sightings.committed
    assert committed is not None and committed.committed
    assert committed.contact_time == pytest.approx(planned.plan.contact_time)
    assert committed.aim is not None and committed.bound is not None
    np.testing.assert_allclose(committed.predicted(np.array([committed.contact_time]))[0],
                               committed.aim, rtol=0, atol=1e-12)  # fmt: skip
    truth = scenario.motion.state(committed.contact_time)[0]
    assert np.linalg.norm(committed.aim - truth) < committed.bound
    # the bound is the tube's worse end, from the last observation to the contact
    ends = result.sightings.bound_along(committed, np.array([committed.estimate_time,
                                                             committed.contact_time]))  # fmt: skip
    assert committed.bound == pytest.approx(ends.max())
    assert result.sightings.calls_by(committed.time)[-1] is committed


def test_a_call_keeps_the_estimate_it_planned_on():
    """The call's mean and covariance are the estimator's; a refused call has no aim."""
    estimator = ConstantVelocityEstimator(0.003)
    for k in range(25):
        t = k / 100
        estimator.update(t, np.array([0.5 + 0.2 * t, 0.1, 0.6]))
    call = PlanningCall.of(estimator, 0.26, 0.31, np.zeros(3), None, None, committed=False)
    np.testing.assert_allclose(call.position, estimator.mean[:3])
    np.testing.assert_allclose(call.velocity, estimator.mean[3:])
    np.testing.assert_allclose(call.covariance, estimator.covariance)
    # its spread grows along the path as the velocity's uncertainty carries it
    spread = call.spread(np.array([call.estimate_time, call.estimate_time + 0.5]))
    assert spread[0] == pytest.approx(np.sqrt(np.linalg.eigvalsh(call.covariance[:3, :3])[-1]))
    assert spread[1] > spread[0]
    assert call.aim is None and call.contact_time is None and call.bound is None
    # the predicted path follows the model: a toss's falls by gravity
    falling = PlanningCall.of(estimator, 0.26, 0.31, np.array([0.0, 0.0, -9.81]), 0.5, 0.01,
                              committed=True)  # fmt: skip
    dt = 0.5 - falling.estimate_time
    expected = estimator.mean[:3] + estimator.mean[3:] * dt + np.array([0, 0, -0.5 * 9.81 * dt**2])
    np.testing.assert_allclose(falling.aim, expected, rtol=0, atol=1e-12)


def test_a_hovering_fly_has_no_sightings(system: System):
    result = system.run(Scenario((0.6, 0.5, 0.6), BASKET), record=False)
    assert result.sightings is None


def _same_calls(a: PlanningCall, b: PlanningCall) -> None:
    for name in ("time", "effect", "estimate_time", "contact_time", "bound", "committed"):
        assert getattr(a, name) == getattr(b, name), name
    for name in ("position", "velocity", "acceleration", "covariance", "aim"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None and y is None) or np.array_equal(x, y), name


def test_the_sightings_round_trip_through_their_arrays(far_fly):
    """Sightings.arrays, read back by from_arrays: every observation and call to the bit,
    a refused call's missing aim, contact and bound included."""
    sightings = far_fly[2].sightings
    refused = PlanningCall(**{**sightings.calls[0].__dict__, "aim": None,
                              "contact_time": None, "bound": None, "committed": False})  # fmt: skip
    sightings = Sightings(sightings.observations, (refused, *sightings.calls), sightings.sigmas)
    arrays = sightings.arrays()
    assert all(name.startswith("sightings_") for name in arrays)
    assert all(value.dtype != object for value in arrays.values())
    back = Sightings.from_arrays(arrays)
    assert back is not None and back.sigmas == sightings.sigmas
    for x, y in zip(back.observations, sightings.observations, strict=True):
        assert np.array_equal(x, y)
    assert len(back.calls) == len(sightings.calls)
    for a, b in zip(back.calls, sightings.calls, strict=True):
        _same_calls(a, b)
    assert Sightings.from_arrays({"t": np.zeros(3)}) is None  # a hovering fly's record
    del arrays["sightings_call_aim"]
    with pytest.raises(KeyError):
        Sightings.from_arrays(arrays)
