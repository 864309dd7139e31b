"""The estimators (flyswatter.flight.estimators): consistency (NEES and NIS within their
chi-square bounds over Monte-Carlo runs) on the motions that match each filter's model,
the IMM against the constant-velocity filter on levy flight, and the prediction error
300 ms ahead for every motion kind at the default sensor, against derived bounds.

The prediction is made at the time ``WINDOW`` when the observations that have arrived by
then are taken, for ``WINDOW + AHEAD``: from the last measurement time that is AHEAD plus
the latency plus whatever was dropped, H in the docstrings below.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pytest
import scipy.stats

from flyswatter.errors import InvalidScenarioError
from flyswatter.flight.base import DEFAULT_VOLUME
from flyswatter.flight.estimators import (
    BallisticEstimator,
    ConstantVelocityEstimator,
    Estimator,
    FlightEstimator,
)
from flyswatter.flight.levy import SPEED_TIERS
from flyswatter.flight.motions import make_motion
from flyswatter.flight.sensor import Observations, Sensor
from helpers.scripts import run_code

AHEAD = 0.3  # [s]: the prediction's horizon from the time it is made
WINDOW = 1.0  # [s] observed before a prediction
TOSS_WINDOW = 0.5  # [s]: a throw is in the air for about a second
N_RUNS = 100  # Monte-Carlo runs per check of consistency or of prediction
CONFIDENCE = 0.95  # the consistency bounds' two-sided level
PREDICTION_ALPHA = 1e-3  # the prediction bounds' two-sided level is 1 - this
SETTLE = 5  # updates per run before the NIS is counted: the diffuse start's
MATCHED_SIGMA = 1e-3  # [m/s^2]: the model-matching filters' acceleration noise, see below
SENSOR = Sensor()  # the default sensor: 100 Hz, 3 mm, 20 ms, 5% lost


class Run(NamedTuple):
    """One Monte-Carlo run: the estimator after the window, and the truths to judge it."""

    estimator: Estimator
    observations: Observations
    truth: np.ndarray  # the true state (position, velocity) at the estimate's time
    predicted_error: np.ndarray  # prediction minus truth at WINDOW + AHEAD [m]
    predicted_covariance: np.ndarray  # the prediction's position covariance [m^2]
    filtered_errors: np.ndarray  # the estimate minus the truth after each update [m]


def _run(motion, estimator: Estimator, window: float, seed: int) -> Run:
    observations = SENSOR.observe(motion, window, seed=seed).arrived_by(window)
    errors = []
    for t, z in zip(observations.measured_at, observations.position, strict=True):
        estimator.update(float(t), z)
        errors.append(estimator.mean[:3] - motion.position(float(t)))
    prediction = estimator.predict([window + AHEAD])
    truth = np.concatenate(motion.state(estimator.time))
    return Run(
        estimator,
        observations,
        truth,
        prediction.position[0] - motion.position(window + AHEAD),
        prediction.position_covariance[0],
        np.array(errors),
    )


def _constant(rng: np.random.Generator):
    """A fly at a constant velocity (up to 1 m/s in any direction) that stays in the air
    past the prediction's time."""
    while True:
        start = rng.uniform(DEFAULT_VOLUME.low, DEFAULT_VOLUME.high)
        velocity = rng.normal(size=3)
        velocity *= rng.uniform(0.0, 1.0) / np.linalg.norm(velocity)
        motion = make_motion("constant", start, velocity=velocity)
        if motion.ground_time > WINDOW + AHEAD:
            return motion


def _toss(rng: np.random.Generator):
    """A throw (up to 3 m/s, upwards at 1-4 m/s) under a gravity of -0.5 to -9.81 m/s^2,
    still in the air at the prediction's time."""
    while True:
        start = rng.uniform(DEFAULT_VOLUME.low, DEFAULT_VOLUME.high)
        velocity = np.array([*rng.uniform(-3.0, 3.0, size=2), rng.uniform(1.0, 4.0)])
        gravity = -rng.uniform(0.5, 9.81)
        motion = make_motion("toss", start, velocity=velocity, gravity=gravity)
        if motion.ground_time > TOSS_WINDOW + AHEAD:
            return motion, gravity


def _nees(runs: list[Run]) -> np.ndarray:
    """Each run's normalised estimation error squared at the estimate's time (6 dof)."""
    out = []
    for run in runs:
        e = run.estimator.mean - run.truth
        out.append(e @ np.linalg.solve(run.estimator.covariance, e))
    return np.array(out)


def _chi2_mean_interval(dof: int, count: int, level: float) -> tuple[float, float]:
    """The two-sided ``level`` interval of the mean of ``count`` chi-square(dof) values."""
    low, high = scipy.stats.chi2.interval(level, dof * count)
    return low / count, high / count


def _assert_consistent(runs: list[Run]) -> None:
    """The average NEES (6 dof, one per run: the runs are independent) and the average
    NIS (3 dof, every update after SETTLE: a consistent filter's innovations are white)
    lie within their chi-square CONFIDENCE intervals."""
    low, high = _chi2_mean_interval(6, len(runs), CONFIDENCE)
    assert low <= _nees(runs).mean() <= high
    nis = np.concatenate([run.estimator.nis[SETTLE:] for run in runs])
    low, high = _chi2_mean_interval(3, len(nis), CONFIDENCE)
    assert low <= nis.mean() <= high


def test_constant_velocity_filter_is_consistent_on_a_constant_velocity_fly(rng):
    """The CV filter on ``constant`` flies. The motion has no acceleration; the filter's
    acceleration noise MATCHED_SIGMA adds a velocity variance of about window * dt *
    sigma^2 = 1e-8 m^2/s^2 over the window, 1% of what the observations leave
    (12 sigma^2 / (N window^2), about 1e-6): the model is the motion's."""
    runs = [
        _run(_constant(rng), ConstantVelocityEstimator(SENSOR.noise, MATCHED_SIGMA), WINDOW, s)
        for s in range(N_RUNS)
    ]
    _assert_consistent(runs)


def test_ballistic_filter_is_consistent_on_a_toss(rng):
    """The ballistic filter (gravity the known control input) on ``toss`` flies of random
    gravities, with the model-matching acceleration noise as above."""
    runs = []
    for s in range(N_RUNS):
        motion, gravity = _toss(rng)
        estimator = BallisticEstimator(SENSOR.noise, gravity, MATCHED_SIGMA)
        runs.append(_run(motion, estimator, TOSS_WINDOW, s))
    _assert_consistent(runs)


def _least_squares_variance(measured_at: np.ndarray, at: float) -> float:
    """The per-axis variance [m^2] of a least-squares line fit's prediction at ``at``:
    sigma^2 (1/N + (at - mean t)^2 / sum (t_i - mean t)^2), for the sensor's sigma.

    With no process noise (a constant velocity, or a throw with gravity known) the model
    is linear in (position, velocity) with Gaussian errors, and this is the Cramer-Rao
    bound: no unbiased predictor from these observations does better.
    """
    t = measured_at - measured_at.mean()
    return SENSOR.noise**2 * (1.0 / len(t) + (at - measured_at.mean()) ** 2 / np.sum(t**2))


@pytest.mark.parametrize("kind", ["hover", "constant", "toss"])
def test_prediction_300_ms_ahead_is_within_its_bounds(kind, rng):
    """Each motion with its default filter at the default sensor (hover and constant: the
    CV filter, toss: the ballistic one), N_RUNS runs. The error at WINDOW + AHEAD is
    bounded on both sides, each at the two-sided 1 - 1e-3 level of its chi-square:

    * below by the Cramer-Rao bound of the observations (each run's least-squares
      prediction variance per axis, _least_squares_variance): the sum over the runs of
      |e|^2 / sigma_LS^2 is at least the chi-square(3 N_RUNS) lower quantile -- the
      filters predict from the observations, not better;
    * above by the filter's own predicted covariance: its acceleration noise (1 m/s^2
      for the CV filter, 0.05 for the ballistic one) is at least the motion's (none)
      and its start variance at least the start's error, and a Kalman filter whose noise
      covariances bound the true ones has a covariance that bounds its error's; so the
      mean of e^T P^-1 e is at most the chi-square(3 N_RUNS) upper quantile / N_RUNS.
    """
    runs = []
    for s in range(N_RUNS):
        if kind == "toss":
            motion, gravity = _toss(rng)
            runs.append(_run(motion, BallisticEstimator(SENSOR.noise, gravity), TOSS_WINDOW, s))
            continue
        motion = _constant(rng) if kind == "constant" else make_motion(
            "hover", rng.uniform(DEFAULT_VOLUME.low, DEFAULT_VOLUME.high)
        )  # fmt: skip
        runs.append(_run(motion, ConstantVelocityEstimator(SENSOR.noise), WINDOW, s))
    window = TOSS_WINDOW if kind == "toss" else WINDOW
    normalised = [
        run.predicted_error
        @ run.predicted_error
        / _least_squares_variance(run.observations.measured_at, window + AHEAD)
        for run in runs
    ]
    low, _ = scipy.stats.chi2.interval(1 - PREDICTION_ALPHA, 3 * N_RUNS)
    assert sum(normalised) >= low
    nees = [run.predicted_error @ np.linalg.solve(run.predicted_covariance, run.predicted_error)
            for run in runs]  # fmt: skip
    _, high = _chi2_mean_interval(3, N_RUNS, 1 - PREDICTION_ALPHA)
    assert np.mean(nees) <= high


LEVY_RUNS = 12  # per speed tier: the IMM is filterpy's pure-Python mixing
LEVY_WINDOW = 0.6  # [s]
LEVY_SETTLE = 10  # updates before the filtered errors are counted


@pytest.fixture(scope="module")
def levy_runs() -> dict[float, tuple[list[Run], list[Run]]]:
    """(CV runs, IMM runs) per speed tier, the same flights and observations for both."""
    rng = np.random.default_rng(20240611)
    out = {}
    for speed in SPEED_TIERS:
        cv, imm = [], []
        for s in range(LEVY_RUNS):
            start = rng.uniform(DEFAULT_VOLUME.low, DEFAULT_VOLUME.high)
            flight = make_motion("levy", start, speed=speed, seed=s)
            cv.append(_run(flight, ConstantVelocityEstimator(SENSOR.noise), LEVY_WINDOW, s))
            imm.append(_run(flight, FlightEstimator(SENSOR.noise), LEVY_WINDOW, s))
        out[speed] = (cv, imm)
    return out


def _rms(errors: list[np.ndarray]) -> float:
    return float(np.sqrt(np.mean([np.sum(e**2, axis=-1).mean() for e in errors])))


@pytest.mark.parametrize("speed", SPEED_TIERS)
def test_imm_tracks_a_levy_fly_no_worse_than_the_cv_filter(levy_runs, speed):
    """On the same levy flights and observations: the IMM's RMS position error after each
    update (from the LEVY_SETTLE-th on) and its RMS prediction error AHEAD are at most
    the constant-velocity filter's."""
    cv, imm = levy_runs[speed]
    assert _rms([r.filtered_errors[LEVY_SETTLE:] for r in imm]) <= _rms(
        [r.filtered_errors[LEVY_SETTLE:] for r in cv]
    )
    assert _rms([r.predicted_error for r in imm]) <= _rms([r.predicted_error for r in cv])


@pytest.mark.parametrize("speed", SPEED_TIERS)
def test_levy_prediction_300_ms_ahead_is_within_the_flys_reach(levy_runs, speed):
    """A levy fly flies at its speed v whichever way it turns, so in H it ends within v H
    of where it was at the estimate's time; the IMM's prediction (both modes are
    constant-velocity) ends |v_est| H from the estimate. So its error is at most
    |p_est - p| + (v + |v_est|) H, and the bound 2 v H (the reach's diameter) plus the
    noise follows from two checks of the estimate against its own covariance P at the
    estimate's time, made in every run: its position error within 3 sqrt(trace P_pp)
    and its speed within v + 3 sqrt(trace P_vv) (the filter does not make the fly
    faster than it is). The error AHEAD is then within 2 v H + 3 sqrt(trace P_pp) +
    3 H sqrt(trace P_vv)."""
    _, imm = levy_runs[speed]
    for run in imm:
        H = LEVY_WINDOW + AHEAD - run.estimator.time
        mean, P = run.estimator.mean, run.estimator.covariance
        sigma_p, sigma_v = math.sqrt(np.trace(P[:3, :3])), math.sqrt(np.trace(P[3:, 3:]))
        assert np.linalg.norm(mean[:3] - run.truth[:3]) <= 3 * sigma_p
        assert np.linalg.norm(mean[3:]) <= speed + 3 * sigma_v
        bound = 2 * speed * H + 3 * sigma_p + 3 * sigma_v * H
        assert np.linalg.norm(run.predicted_error) <= bound


def test_the_state_is_the_flys_at_the_last_measurement_time():
    """Latency: run(observations, until) takes only what has arrived by ``until``, and the
    state refers to the last of those measurement times (``until`` - latency at the
    latest), from which predict() starts: a prediction at that time is the state itself."""
    fly = make_motion("constant", [0.9, 0.0, 0.8], velocity=[0.5, 0.0, 0.0])
    observations = SENSOR.observe(fly, 2.0, seed=3)
    for estimator in (
        ConstantVelocityEstimator(SENSOR.noise),
        FlightEstimator(SENSOR.noise),
        BallisticEstimator(SENSOR.noise, -9.81),
    ):
        estimator.run(observations, until=1.0)
        arrived = observations.arrived_by(1.0)
        assert estimator.time == arrived.measured_at[-1]
        assert estimator.time <= 1.0 - SENSOR.latency
        prediction = estimator.predict([estimator.time, 1.0 + AHEAD])
        np.testing.assert_allclose(prediction.position[0], estimator.mean[:3], atol=1e-15)
        np.testing.assert_allclose(prediction.covariance[0], estimator.covariance, atol=1e-18)
        assert prediction.covariance.shape == (2, 6, 6)
        assert np.all(np.linalg.eigvalsh(prediction.covariance) > 0)


def test_estimators_refuse_what_they_cannot_use():
    """No noise, a NaN observation, an observation older than the state, a state or a
    prediction before any observation, a prediction before the state's time, a switching
    matrix whose rows do not sum to one: the project's InvalidScenarioError, one line
    each."""
    estimator = ConstantVelocityEstimator(SENSOR.noise)
    cases = [
        lambda: ConstantVelocityEstimator(0.0),
        lambda: BallisticEstimator(SENSOR.noise, gravity=1.0),
        lambda: FlightEstimator(SENSOR.noise, switching=np.array([[0.5, 0.4], [0.1, 0.9]])),
        lambda: estimator.predict([1.0]),
        lambda: estimator.mean,
        lambda: FlightEstimator(SENSOR.noise).covariance,
        lambda: estimator.update(0.0, [0.9, math.nan, 0.8]),
        lambda: estimator.update(math.inf, [0.9, 0.0, 0.8]),
    ]
    for case in cases:
        with pytest.raises(InvalidScenarioError) as raised:
            case()
        assert "\n" not in str(raised.value)
    estimator.update(0.5, [0.9, 0.0, 0.8])
    for case in (
        lambda: estimator.update(0.4, [0.9, 0.0, 0.8]),
        lambda: estimator.predict([0.3]),
        lambda: estimator.predict([math.nan]),
    ):
        with pytest.raises(InvalidScenarioError) as raised:
            case()
        assert "\n" not in str(raised.value)


def test_filterpy_loads_with_the_first_filter_not_with_the_package():
    """A hovering fly's run needs no filter: the command line and the simulation import no
    filterpy (nor the scipy.stats it imports); an estimator's first observation does."""
    code = (
        "import sys, flyswatter.cli.__main__, flyswatter.simulation.system\n"
        "loaded = [m in sys.modules for m in ('filterpy', 'scipy.stats')]\n"
        "import numpy as np\n"
        "from flyswatter.flight.estimators import FlightEstimator\n"
        "estimator = FlightEstimator(0.003)\n"
        "estimator.update(0.0, np.array([0.5, 0.0, 0.5]))\n"
        "print(loaded, 'filterpy' in sys.modules)"
    )
    out = run_code(code)
    assert out.strip() == "[False, False] True"
