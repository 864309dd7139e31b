"""The sensor (flyswatter.flight.sensor): its rate, latency, dropout and noise measured
over many seeds against what was asked, reproducibility, and refused settings."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.stats

from flyswatter.errors import InvalidScenarioError
from flyswatter.flight.motions import make_motion
from flyswatter.flight.sensor import Observations, Sensor

N_SEEDS = 200
DURATION = 1.0  # [s] observed per seed
ALPHA = 1e-3  # two-sided: a correct sensor fails a bound 1 time in 1000

SETTINGS = [Sensor(), Sensor(rate=250.0, noise=0.01, latency=0.005, dropout=0.3)]


def _fly(seed: int):
    """A fly that moves (a constant velocity), so that the noise is measured on a path."""
    return make_motion("constant", [0.9, 0.0, 0.8], velocity=[0.2, -0.1, 0.3 * (seed % 3)])


@pytest.mark.parametrize("sensor", SETTINGS)
def test_rate_and_latency_are_what_was_asked(sensor):
    """Measurement times are multiples of 1 / rate from t = 0 to the duration (all of them
    with no dropout: floor(duration rate) + 1), and each arrives exactly latency later."""
    lossless = Sensor(sensor.rate, sensor.noise, sensor.latency, dropout=0.0)
    observations = lossless.observe(_fly(0), DURATION, seed=1)
    count = math.floor(DURATION * sensor.rate + 1e-9) + 1
    np.testing.assert_allclose(observations.measured_at, np.arange(count) / sensor.rate)
    np.testing.assert_array_equal(
        observations.arrives_at, observations.measured_at + sensor.latency
    )
    lossy = sensor.observe(_fly(0), DURATION, seed=1)
    multiples = lossy.measured_at * sensor.rate
    np.testing.assert_allclose(multiples, np.round(multiples), atol=1e-9)
    assert np.all(np.diff(lossy.arrives_at) > 0)  # arrival order is measurement order


@pytest.mark.parametrize("sensor", SETTINGS)
def test_dropout_fraction_matches_over_many_seeds(sensor):
    """The lost count over all seeds lies within the binomial's two-sided 1 - 1e-3 interval
    for the asked dropout."""
    per_seed = len(sensor.measurement_times(DURATION))
    kept = sum(len(sensor.observe(_fly(s), DURATION, seed=s).measured_at) for s in range(N_SEEDS))
    trials = per_seed * N_SEEDS
    low, high = scipy.stats.binom.interval(1 - ALPHA, trials, sensor.dropout)
    assert low <= trials - kept <= high


@pytest.mark.parametrize("sensor", SETTINGS)
def test_noise_is_gaussian_with_the_asked_sigma(sensor):
    """The errors (observed minus true positions) over all seeds: their sum of squares over
    sigma^2 within the chi-square's two-sided 1 - 1e-3 interval (n degrees of freedom, the
    mean being known to be zero), each axis's mean within its 1 - 1e-3 normal bound, and
    the errors normal by a KS test (alpha 1e-3)."""
    errors = []
    for seed in range(N_SEEDS):
        fly = _fly(seed)
        observations = sensor.observe(fly, DURATION, seed=seed)
        errors.append(observations.position - fly.position(observations.measured_at))
    e = np.concatenate(errors)
    n = e.size
    low, high = scipy.stats.chi2.interval(1 - ALPHA, n)
    assert low <= np.sum(e**2) / sensor.noise**2 <= high
    z = scipy.stats.norm.ppf(1 - ALPHA / 2)
    assert np.all(np.abs(e.mean(axis=0)) <= z * sensor.noise / math.sqrt(len(e)))
    assert scipy.stats.kstest(e.ravel() / sensor.noise, "norm").pvalue > ALPHA


def test_observations_are_reproducible_for_a_seed():
    """The same seed gives the same observations bit for bit, another seed others; and the
    noise on a measurement does not depend on the dropout (the kept ones of a lossy sensor
    are the lossless sensor's, for the same seed)."""
    fly, sensor = _fly(1), Sensor()
    a, b = sensor.observe(fly, DURATION, seed=5), sensor.observe(fly, DURATION, seed=5)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    c = sensor.observe(fly, DURATION, seed=6)
    assert not np.array_equal(a.position[:10], c.position[:10])
    lossless = Sensor(dropout=0.0).observe(fly, DURATION, seed=5)
    index = np.searchsorted(lossless.measured_at, a.measured_at)
    np.testing.assert_array_equal(lossless.position[index], a.position)


def test_arrived_by_gives_the_observations_that_have_arrived():
    """arrived_by(t): exactly the observations with arrival time <= t, in order."""
    observations = Sensor().observe(_fly(0), DURATION, seed=2)
    for t in (0.0, 0.02, 0.0305, 0.5, 2.0):
        arrived = observations.arrived_by(t)
        assert isinstance(arrived, Observations)
        mask = observations.arrives_at <= t
        np.testing.assert_array_equal(arrived.arrives_at, observations.arrives_at[mask])
        np.testing.assert_array_equal(arrived.position, observations.position[mask])


def test_a_still_fly_without_noise_is_observed_where_it_is():
    """Zero noise: every observation is the fly's true position."""
    fly = make_motion("hover", [0.7, 0.1, 0.5])
    observations = Sensor(noise=0.0).observe(fly, DURATION, seed=0)
    np.testing.assert_array_equal(
        observations.position, np.broadcast_to(fly.start, observations.position.shape)
    )


@pytest.mark.parametrize(
    ("settings", "says"),
    [
        ({"rate": 0.0}, "rate must be positive"),
        ({"rate": -100.0}, "rate must be positive"),
        ({"rate": math.nan}, "rate must be finite"),
        ({"noise": -0.001}, "noise must not be negative"),
        ({"noise": math.inf}, "noise must be finite"),
        ({"latency": -0.02}, "latency must not be negative"),
        ({"dropout": 1.0}, r"outside \[0, 1\)"),
        ({"dropout": -0.1}, r"outside \[0, 1\)"),
        ({"dropout": math.nan}, "dropout must be finite"),
        ({"rate": "fast"}, "rate must be a number"),
    ],
)
def test_bad_settings_are_refused_in_one_line(settings, says):
    """A negative rate or noise, a dropout outside [0, 1), a NaN: the project's
    InvalidScenarioError, one line."""
    with pytest.raises(InvalidScenarioError, match=says) as raised:
        Sensor(**settings)
    assert "\n" not in str(raised.value)


def test_a_negative_duration_is_refused():
    """Observing for a negative time is refused in one line."""
    with pytest.raises(InvalidScenarioError, match="must not be negative"):
        Sensor().observe(_fly(0), -1.0)
