"""What a camera-like tracker sees of the fly: noisy positions, late, some of them lost.

A :class:`Sensor` measures the fly's position at a fixed rate, from t = 0 on, with
independent Gaussian noise of the same sigma on each axis (a stereo rig's error, taken
as isotropic); each measurement of time t arrives at t + latency, the time its images
take to be read and processed; and each is lost, independently, with the dropout
probability (an occlusion, a frame the tracker missed). The defaults are those of a
100 Hz tracker of the kind the ball-catching and table-tennis robots use: 3 mm, 20 ms,
5% lost.

The noise is drawn for every measurement time, kept or dropped, and the dropouts
from their own draws first, so that the same seed gives the same observations and
the same noise on each of them whatever the dropout rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from flyswatter.errors import InvalidScenarioError
from flyswatter.flight.base import FlyMotion, check_non_negative, check_number, check_positive

DEFAULT_RATE = 100.0  # [Hz]
DEFAULT_NOISE = 0.003  # [m], sigma per axis
DEFAULT_LATENCY = 0.02  # [s]
DEFAULT_DROPOUT = 0.05  # the probability that an observation is lost
MAX_RATE = 10_000.0  # [Hz]: each observation is one filter update in Python
MAX_NOISE = 1.0  # [m]: a sigma beyond the arm's reach sees no fly (and squares finitely)


class Observations(NamedTuple):
    """The observations that were not dropped, in measurement (and arrival) order.

    Attributes:
        measured_at: when each position was measured [s], shape (N,).
        arrives_at: when it reaches the estimator [s], measured_at + latency.
        position: the measured positions [m, world], shape (N, 3).
    """

    measured_at: np.ndarray
    arrives_at: np.ndarray
    position: np.ndarray

    def arrived_by(self, t: float) -> Observations:
        """The observations that have arrived by time ``t`` [s] (arrives_at <= t)."""
        n = int(np.searchsorted(self.arrives_at, t, side="right"))
        return Observations(self.measured_at[:n], self.arrives_at[:n], self.position[:n])


@dataclass(frozen=True)
class Sensor:
    """A position sensor: its rate, noise, latency and dropout.

    Attributes:
        rate: measurements per second [Hz], > 0 and at most :data:`MAX_RATE` (the
            observations of a planning horizon are filtered one by one).
        noise: the Gaussian noise's sigma on each axis [m], >= 0 and at most
            :data:`MAX_NOISE`.
        latency: from a measurement to its arrival [s], >= 0.
        dropout: the probability that a measurement is lost, in [0, 1).
    """

    rate: float = DEFAULT_RATE
    noise: float = DEFAULT_NOISE
    latency: float = DEFAULT_LATENCY
    dropout: float = DEFAULT_DROPOUT

    def __post_init__(self) -> None:
        object.__setattr__(self, "rate", check_positive("sensor rate", self.rate, unit="Hz"))
        object.__setattr__(self, "noise", check_non_negative("sensor noise", self.noise, unit="m"))
        latency = check_non_negative("latency", self.latency, unit="s")
        object.__setattr__(self, "latency", latency)
        dropout = check_number("dropout", self.dropout, unit="probability")
        if not 0.0 <= dropout < 1.0:
            raise InvalidScenarioError(f"dropout {dropout:g} is outside [0, 1)")
        object.__setattr__(self, "dropout", dropout)
        if self.rate > MAX_RATE:
            raise InvalidScenarioError(f"sensor rate {self.rate:g} Hz is above {MAX_RATE:g} Hz")
        if self.noise > MAX_NOISE:
            raise InvalidScenarioError(f"sensor noise {self.noise:g} m is above {MAX_NOISE:g} m")

    def measurement_times(self, duration: float) -> np.ndarray:
        """Every measurement time k / rate in [0, ``duration``] [s], dropped or not."""
        span = check_non_negative("observation duration", duration, unit="s")
        # the last k with k / rate <= span, safe against k / rate landing a rounding above
        count = math.floor(span * self.rate) + 1
        times = np.arange(count) / self.rate
        return times[times <= span]

    def observe(self, motion: FlyMotion, duration: float, seed: int = 0) -> Observations:
        """The observations of ``motion`` measured in [0, ``duration``] [s], for ``seed``."""
        times = self.measurement_times(duration)
        rng = np.random.default_rng(seed)
        kept = rng.uniform(size=times.size) >= self.dropout
        noise = rng.normal(0.0, self.noise, size=(times.size, 3))
        measured = motion.position(times) + noise
        return Observations(times[kept], times[kept] + self.latency, measured[kept])
