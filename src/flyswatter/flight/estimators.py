"""The fly's state from the sensor's observations, and its predicted path: filterpy's filters.

Three estimators, each a filterpy 2.x filter (no filter of our own), on the state
x = (position, velocity) [m, m/s, world], ordered (x, y, z, vx, vy, vz):

* :class:`ConstantVelocityEstimator` -- ``filterpy.kalman.KalmanFilter`` on the
  constant-velocity model, its acceleration white noise
  (``filterpy.common.Q_discrete_white_noise``, piecewise constant over a step);
* :class:`FlightEstimator` -- ``filterpy.kalman.IMMEstimator`` of two such filters, a
  straight one (little acceleration noise) and a turning one (a saccade's: a turn of
  90 deg in 0.1 s at 1 m/s is about 16 m/s^2), switching with the probabilities of a
  levy fly's mean segment and saccade (:data:`FLIGHT_SWITCHING`);
* :class:`BallisticEstimator` -- ``KalmanFilter`` with the scenario's gravity as a
  known control input (the constant acceleration (0, 0, g)), for a toss.

Latency: an observation measured at t arrives later, but it is the fly at t. Each
estimator takes the observations in arrival order, predicts its state to each one's
*measurement* time and updates there, so its state is the fly's at the last measured
time; a prediction of the path at future times (:meth:`Estimator.predict`) is made from
there, across the latency and the horizon alike, its covariance growing by the model's
process noise taken as one step over the whole horizon (an acceleration held that long:
more than the filter's steps would add, the cautious reading). The first observation
starts the filter: its position, with the sensor's variance, and a velocity of zero
with a variance (:data:`INITIAL_SPEED_SIGMA` squared) far wider than a fly's or a
throw's speed, so that the estimate is the observations' and not the start's.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from flyswatter.errors import InvalidScenarioError
from flyswatter.flight.base import check_number, check_positive
from flyswatter.flight.sensor import Observations
from flyswatter.model.scenario import check_gravity, finite_vector

if TYPE_CHECKING:  # filterpy (and the scipy.stats it imports) loads with the first filter
    from filterpy.kalman import IMMEstimator, KalmanFilter

INITIAL_SPEED_SIGMA = 10.0  # [m/s]: the first estimate's velocity sigma, per axis
CV_ACCELERATION_SIGMA = 1.0  # [m/s^2]: a constant-velocity track of a fly that may turn
# [m/s^2]: a fly known to keep its velocity (a ``constant`` one): little beyond the model,
# so that the estimate keeps what a second of observations tells of the velocity
CONSTANT_ACCELERATION_SIGMA = 0.01
STRAIGHT_ACCELERATION_SIGMA = 0.5  # [m/s^2]: the IMM's straight mode
TURNING_ACCELERATION_SIGMA = 20.0  # [m/s^2]: its turning mode, a saccade's acceleration
BALLISTIC_ACCELERATION_SIGMA = 0.05  # [m/s^2]: what gravity alone leaves out (drag, spin)
# Per observation (0.01 s at 100 Hz): a straight segment of a levy fly lasts about 0.3 s
# (30 steps: leave with 1/30), a saccade 0.1 s (10 steps: leave with 1/10)
FLIGHT_SWITCHING = np.array([[0.97, 0.03], [0.10, 0.90]])
FLIGHT_START_MODES = np.array([0.9, 0.1])  # the fly is first taken to fly straight
NO_STATE = "an estimator has no state before its first observation"


class Prediction(NamedTuple):
    """The predicted path: the state's mean and covariance at each asked time.

    Attributes:
        times: the times [s], shape (N,).
        position: the mean positions [m, world], shape (N, 3).
        velocity: the mean velocities [m/s, world], shape (N, 3).
        covariance: the state's covariance at each time, shape (N, 6, 6), in the
            state's order (x, y, z, vx, vy, vz).
    """

    times: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    covariance: np.ndarray

    @property
    def position_covariance(self) -> np.ndarray:
        """The positions' covariance [m^2], shape (N, 3, 3)."""
        return self.covariance[:, :3, :3]


# F, Q and B are read-only and cached by their step: a sensor's steps take a few values
# (one period, two after a dropout, ...), and filterpy only reads them


@functools.lru_cache(maxsize=256)
def transition(dt: float) -> np.ndarray:
    """The constant-velocity model's F over ``dt`` [s]: p += v dt."""
    F = np.eye(6)
    F[:3, 3:] = dt * np.eye(3)
    F.flags.writeable = False
    return F


@functools.lru_cache(maxsize=256)
def process_noise(dt: float, acceleration_sigma: float) -> np.ndarray:
    """filterpy's discrete white-noise Q over ``dt`` [s] for an acceleration sigma [m/s^2]."""
    from filterpy.common import Q_discrete_white_noise

    Q = Q_discrete_white_noise(
        dim=2, dt=dt, var=acceleration_sigma**2, block_size=3, order_by_dim=False
    )
    Q.flags.writeable = False
    return Q


@functools.lru_cache(maxsize=256)
def control(dt: float) -> np.ndarray:
    """B over ``dt`` [s]: a constant acceleration's p += a dt^2 / 2, v += a dt."""
    B = np.vstack([0.5 * dt**2 * np.eye(3), dt * np.eye(3)])
    B.flags.writeable = False
    return B


def _kalman_filter(noise: float, first: np.ndarray) -> KalmanFilter:
    """A filterpy KalmanFilter on (position, velocity), started at ``first`` [m]."""
    from filterpy.kalman import KalmanFilter

    kf = KalmanFilter(dim_x=6, dim_z=3)
    kf.H = np.hstack([np.eye(3), np.zeros((3, 3))])
    kf.R = noise**2 * np.eye(3)
    kf.x = np.concatenate([first, np.zeros(3)]).reshape(6, 1)
    kf.P = np.diag([noise**2] * 3 + [INITIAL_SPEED_SIGMA**2] * 3)
    return kf


class Estimator(ABC):
    """A filter of the fly's state, fed observations in arrival order.

    Args:
        noise: the sensor's noise sigma [m], > 0 (a filter needs a measurement variance).

    Attributes:
        time: the measurement time [s] the state refers to (``None`` before the first
            observation).
        nis: the normalised innovation squared y^T S^-1 y of each update after the
            first, for the filter's consistency (empty for the IMM, whose modes each
            have their own).
    """

    def __init__(self, noise: float) -> None:
        self.noise = check_positive("estimator noise", noise, unit="m")
        self.time: float | None = None
        self.nis: list[float] = []

    @property
    @abstractmethod
    def mean(self) -> np.ndarray:
        """The state's mean at :attr:`time`, shape (6,)."""

    @property
    @abstractmethod
    def covariance(self) -> np.ndarray:
        """The state's covariance at :attr:`time`, shape (6, 6)."""

    @abstractmethod
    def _start(self, position: np.ndarray) -> None:
        """Start the filter at the first observed position."""

    @abstractmethod
    def _step(self, dt: float, position: np.ndarray) -> None:
        """Predict ``dt`` [s] ahead to the next measurement time, and update there."""

    @abstractmethod
    def _propagate(self, dt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(means (N, 6), covariances (N, 6, 6)) ``dt`` [s] after :attr:`time`."""

    def update(self, measured_at: float, position: np.ndarray) -> None:
        """Take one observation: the position [m] measured at ``measured_at`` [s].

        Raises:
            InvalidScenarioError: a position or time that is not finite, or a time
                before the state's (the sensor's latency is constant, so arrival order
                is measurement order).
        """
        z = finite_vector("observed position", position, "m")
        measured_at = check_number("measurement time", measured_at, unit="s")
        if self.time is None:
            self._start(z)
        elif measured_at < self.time:
            raise InvalidScenarioError(
                f"observation measured at {measured_at:g} s is older than the estimate's "
                f"{self.time:g} s"
            )
        else:
            self._step(measured_at - self.time, z)
        self.time = float(measured_at)

    def run(self, observations: Observations, until: float = math.inf) -> Estimator:
        """Take every observation that has arrived by ``until`` [s], in arrival order."""
        arrived = observations.arrived_by(until)
        for t, z in zip(arrived.measured_at, arrived.position, strict=True):
            self.update(float(t), z)
        return self

    def predict(self, times: np.ndarray) -> Prediction:
        """The predicted path at ``times`` [s], none before :attr:`time`, with its covariance.

        Raises:
            InvalidScenarioError: no observation yet, or a time before the state's.
        """
        if self.time is None:
            raise InvalidScenarioError(NO_STATE)
        t = np.atleast_1d(np.asarray(times, dtype=float))
        if not np.all(np.isfinite(t)) or np.any(t < self.time):
            raise InvalidScenarioError(
                f"predictions are of finite times from the estimate's {self.time:g} s on"
            )
        means, covariances = self._propagate(t - self.time)
        return Prediction(t, means[:, :3], means[:, 3:], covariances)


class _Kalman(Estimator):
    """One filterpy KalmanFilter on the constant-velocity model, with a control input."""

    def __init__(self, noise: float, acceleration_sigma: float) -> None:
        super().__init__(noise)
        self.acceleration_sigma = check_positive(
            "acceleration sigma", acceleration_sigma, unit="m/s^2"
        )
        self.filter: KalmanFilter | None = None

    def _acceleration(self) -> np.ndarray:
        """The known acceleration [m/s^2] the model adds (none: constant velocity)."""
        return np.zeros(3)

    @property
    def _kf(self) -> KalmanFilter:
        if self.filter is None:
            raise InvalidScenarioError(NO_STATE)
        return self.filter

    @property
    def mean(self) -> np.ndarray:
        """The state's mean at :attr:`time`, shape (6,)."""
        return self._kf.x.reshape(6).copy()

    @property
    def covariance(self) -> np.ndarray:
        """The state's covariance at :attr:`time`, shape (6, 6)."""
        return np.array(self._kf.P)

    def _start(self, position: np.ndarray) -> None:
        self.filter = _kalman_filter(self.noise, position)

    def _step(self, dt: float, position: np.ndarray) -> None:
        kf = self._kf
        kf.predict(
            u=self._acceleration().reshape(3, 1),
            B=control(dt),
            F=transition(dt),
            Q=process_noise(dt, self.acceleration_sigma),
        )
        kf.update(position.reshape(3, 1))
        self.nis.append((kf.y.T @ kf.SI @ kf.y).item())

    def _propagate(self, dt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, P, a = self.mean, self.covariance, self._acceleration()
        means, covariances = [], []
        for step in dt:
            F = transition(step)
            means.append(F @ x + control(step) @ a)
            covariances.append(F @ P @ F.T + process_noise(step, self.acceleration_sigma))
        return np.array(means), np.array(covariances)


class ConstantVelocityEstimator(_Kalman):
    """A constant-velocity Kalman filter (filterpy's ``KalmanFilter``).

    Args:
        noise: the sensor's noise sigma [m].
        acceleration_sigma: the white acceleration noise the model allows [m/s^2].
    """

    def __init__(self, noise: float, acceleration_sigma: float = CV_ACCELERATION_SIGMA) -> None:
        super().__init__(noise, acceleration_sigma)


class BallisticEstimator(_Kalman):
    """A Kalman filter of a ball in free flight: gravity (0, 0, g) as a known control input.

    Args:
        noise: the sensor's noise sigma [m].
        gravity: the scenario's gravity along z [m/s^2], negative.
        acceleration_sigma: the white acceleration noise beyond gravity [m/s^2].
    """

    def __init__(
        self,
        noise: float,
        gravity: float,
        acceleration_sigma: float = BALLISTIC_ACCELERATION_SIGMA,
    ) -> None:
        super().__init__(noise, acceleration_sigma)
        self.gravity = check_gravity(gravity)

    def _acceleration(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.gravity])


class FlightEstimator(Estimator):
    """An IMM of a straight and a turning constant-velocity filter (filterpy's ``IMMEstimator``).

    Both modes are constant-velocity Kalman filters; they differ in their acceleration
    noise, so that the turning one follows a saccade that the straight one would lag.
    The prediction mixes the modes' own predictions with the current mode
    probabilities (the moments of the Gaussian mixture).

    Args:
        noise: the sensor's noise sigma [m].
        straight_sigma: the straight mode's acceleration sigma [m/s^2].
        turning_sigma: the turning mode's [m/s^2].
        switching: the mode transition matrix per observation, rows summing to one.
    """

    def __init__(
        self,
        noise: float,
        straight_sigma: float = STRAIGHT_ACCELERATION_SIGMA,
        turning_sigma: float = TURNING_ACCELERATION_SIGMA,
        switching: np.ndarray = FLIGHT_SWITCHING,
    ) -> None:
        super().__init__(noise)
        self.sigmas = (
            check_positive("straight acceleration sigma", straight_sigma, unit="m/s^2"),
            check_positive("turning acceleration sigma", turning_sigma, unit="m/s^2"),
        )
        M = np.asarray(switching, dtype=float)
        if M.shape != (2, 2) or np.any(M < 0.0) or not np.allclose(M.sum(axis=1), 1.0):
            raise InvalidScenarioError("switching must be a 2x2 matrix of rows summing to one")
        self.switching = M
        self.imm: IMMEstimator | None = None

    @property
    def _imm(self) -> IMMEstimator:
        if self.imm is None:
            raise InvalidScenarioError(NO_STATE)
        return self.imm

    @property
    def modes(self) -> np.ndarray:
        """The probabilities of the straight and the turning mode."""
        return np.array(self._imm.mu)

    @property
    def mean(self) -> np.ndarray:
        """The state's mean at :attr:`time` (the modes' mixture), shape (6,)."""
        return self._imm.x.reshape(6).copy()

    @property
    def covariance(self) -> np.ndarray:
        """The state's covariance at :attr:`time` (the mixture's), shape (6, 6)."""
        return np.array(self._imm.P)

    def _start(self, position: np.ndarray) -> None:
        from filterpy.kalman import IMMEstimator

        filters = [_kalman_filter(self.noise, position) for _ in self.sigmas]
        self.imm = IMMEstimator(filters, FLIGHT_START_MODES, self.switching)

    def _step(self, dt: float, position: np.ndarray) -> None:
        imm = self._imm
        for kf, sigma in zip(imm.filters, self.sigmas, strict=True):
            kf.F = transition(dt)
            kf.Q = process_noise(dt, sigma)
        imm.predict()
        imm.update(position.reshape(3, 1))

    def _propagate(self, dt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        imm = self._imm
        means, covariances = [], []
        for step in dt:
            F = transition(step)
            xs = [F @ kf.x.reshape(6) for kf in imm.filters]
            Ps = [
                F @ kf.P @ F.T + process_noise(step, sigma)
                for kf, sigma in zip(imm.filters, self.sigmas, strict=True)
            ]
            mean = sum(mu * x for mu, x in zip(imm.mu, xs, strict=True))
            covariance = sum(
                mu * (P + np.outer(x - mean, x - mean))
                for mu, x, P in zip(imm.mu, xs, Ps, strict=True)
            )
            means.append(mean)
            covariances.append(covariance)
        return np.array(means), np.array(covariances)
