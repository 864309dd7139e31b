"""The trajectories' vectorised sampling against Ruckig's own ``at_time``."""

from __future__ import annotations

import numpy as np

from flyswatter.trajectory import (
    ChainedTrajectory,
    KinematicLimits,
    RuckigTrajectory,
    time_optimal,
    time_optimal_stop,
)

LIMITS = KinematicLimits(np.full(6, 2.0), np.full(6, 8.0), np.full(6, 80.0))


def _reference(trajectory: RuckigTrajectory, times: np.ndarray) -> list[np.ndarray]:
    states = [trajectory.at_time(t) for t in times]
    return [np.array([state[i] for state in states]) for i in range(3)]


def _times(duration: float) -> np.ndarray:
    return np.concatenate([np.linspace(0.0, duration, 97), [duration, duration + 0.5, -0.1]])


def _assert_same(trajectory: RuckigTrajectory) -> None:
    times = _times(trajectory.duration)
    for got, want in zip(trajectory.sample(times), _reference(trajectory, times), strict=True):
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)


def test_sample_is_ruckig_at_time_on_random_motions(rng):
    """Position interface from moving states, some beyond the speed limit (so Ruckig
    adds its brake pre-trajectory), sampled inside, at and after the duration."""
    braked = 0
    for _ in range(60):
        q0, q1 = rng.uniform(-2.0, 2.0, (2, 6))
        qd0 = rng.uniform(-2.6, 2.6, 6)  # beyond 2 rad/s on some joints: a brake first
        trajectory = time_optimal(q0, qd0, q1, rng.uniform(-1.0, 1.0, 6), LIMITS)
        profiles = trajectory._trajectory.profiles[0]
        braked += any(profile.brake.duration > 0.0 for profile in profiles)
        _assert_same(trajectory)
    assert braked > 0  # the brake branch was exercised


def test_sample_is_ruckig_at_time_on_stops_and_chains(rng):
    """The velocity interface's brake to rest, and a chain of two pieces."""
    for _ in range(20):
        q0, q1, q2 = rng.uniform(-2.0, 2.0, (3, 6))
        _assert_same(time_optimal_stop(q0, rng.uniform(-2.0, 2.0, 6), LIMITS))
        first = time_optimal(q0, np.zeros(6), q1, rng.uniform(-1.0, 1.0, 6), LIMITS)
        second = time_optimal(q1, first.at_time(first.duration)[1], q2, np.zeros(6), LIMITS)
        chain = ChainedTrajectory((first, second))
        times = _times(chain.duration)
        reference = [np.array([chain.at_time(t)[i] for t in times]) for i in range(3)]
        for got, want in zip(chain.sample(times), reference, strict=True):
            np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)
