"""Joint trajectories (flyswatter.trajectories.trajectory): Ruckig's motions, their bounds and their
vectorised sampling against Ruckig's own ``at_time``."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flyswatter.config import UR10
from flyswatter.trajectories.ruckig_motion import (
    KinematicLimits,
    RuckigTrajectory,
    TrajectoryError,
    time_optimal,
    time_optimal_stop,
)
from flyswatter.trajectories.time_bounds import minimum_time_bound
from flyswatter.trajectories.trajectory import ChainedTrajectory

LIMITS = KinematicLimits(np.full(6, 2.0), np.full(6, 8.0), np.full(6, 80.0))
PLANNING = KinematicLimits(UR10.speed * 0.97, np.full(6, 15.0), np.full(6, 1000.0))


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
        braked += bool((trajectory.compiled().table["brake"] > 0.0).any())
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


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
    st.lists(st.floats(-1.9, 1.9), min_size=6, max_size=6),
    st.lists(st.floats(-13.5, 13.5), min_size=6, max_size=6),
    st.booleans(),
)
def test_minimum_time_bound_is_below_ruckig(target, velocity, acceleration, braking):
    """The double-integrator bound never exceeds Ruckig's time-optimal duration, with a
    zero final acceleration or any other (the planner's approaches end braking)."""
    q0 = np.zeros(6)
    q1, v1 = np.array(target), np.array(velocity)
    a1 = np.array(acceleration) if braking else np.zeros(6)
    try:
        trajectory = time_optimal(q0, q0, q1, v1, PLANNING, a1)
    except TrajectoryError:  # a final acceleration that would push a joint past its speed
        assume(False)
    bound = minimum_time_bound(q0, q1, v1, PLANNING.velocity, PLANNING.acceleration, PLANNING.jerk)
    assert bound <= trajectory.duration + 1e-9


def test_ruckig_reaches_the_target_state_within_limits(rng):
    """time_optimal ends at the target position and velocity and respects the limits."""
    q0, q1 = rng.uniform(-2, 2, 6), rng.uniform(-2, 2, 6)
    v1 = rng.uniform(-1.5, 1.5, 6)
    trajectory = time_optimal(q0, np.zeros(6), q1, v1, PLANNING)
    q, qd, _ = trajectory.at_time(trajectory.duration)
    assert np.allclose(q, q1, atol=1e-9)
    assert np.allclose(qd, v1, atol=1e-9)
    times = np.linspace(0.0, trajectory.duration, 200)
    _, speeds, accelerations = trajectory.sample(times)
    assert np.all(np.abs(speeds) <= PLANNING.velocity + 1e-9)
    assert np.all(np.abs(accelerations) <= PLANNING.acceleration + 1e-9)


def test_chained_trajectory_runs_its_pieces_in_turn(rng):
    """A chain is its first piece, then its second from where the first ends."""
    q0, q1, q2 = rng.uniform(-2, 2, (3, 6))
    v2 = rng.uniform(-1.5, 1.5, 6)
    first = time_optimal(q0, np.zeros(6), q1, np.zeros(6), PLANNING)
    second = time_optimal(q1, np.zeros(6), q2, v2, PLANNING)
    chain = ChainedTrajectory((first, second))
    assert chain.duration == pytest.approx(first.duration + second.duration)
    times = np.array([0.0, 0.3 * first.duration, first.duration + 0.5 * second.duration])
    q, qd, _ = chain.sample(times)
    assert np.allclose(q[1], first.at_time(times[1])[0])
    assert np.allclose(q[2], second.at_time(0.5 * second.duration)[0])
    assert np.allclose(qd[2], chain.at_time(times[2])[1])
    end_q, end_qd, _ = chain.at_time(chain.duration + 1.0)  # held after the end
    assert np.allclose(end_q, q2) and np.allclose(end_qd, v2)


@pytest.mark.parametrize("seed", range(8))
def test_position_extrema_hold_over_dense_samples(seed):
    """The phase-table extrema contain every position sampled every 20 us and are reached,
    over whole trajectories (approach-like: from rest to a moving state; and a stop from a
    moving, accelerating state) and over a tail of one."""
    rng = np.random.default_rng(seed)
    q0, q1 = rng.uniform(-2, 2, (2, 6))
    v1 = rng.uniform(-0.9, 0.9, 6) * PLANNING.velocity
    a1 = rng.uniform(-5.0, 5.0, 6)
    approach = time_optimal(q0, np.zeros(6), q1, v1, PLANNING, a1)
    stop = time_optimal_stop(q1, v1, PLANNING, a1)
    for trajectory, start in ((approach, 0.0), (stop, 0.0), (approach, 0.6 * approach.duration)):
        t = np.arange(start, trajectory.duration, 2e-5)
        q = trajectory.sample(np.append(t, trajectory.duration))[0]
        extrema = np.array(trajectory.position_extrema(start))
        assert np.all(q.min(axis=0) >= extrema[:, 0] - 1e-9)
        assert np.all(q.max(axis=0) <= extrema[:, 1] + 1e-9)
        np.testing.assert_allclose(q.min(axis=0), extrema[:, 0], atol=1e-7)
        np.testing.assert_allclose(q.max(axis=0), extrema[:, 1], atol=1e-7)


def test_peak_rates_are_the_trajectorys_largest_speeds_and_accelerations(rng):
    """From moving states with accelerations (some beyond the speed or acceleration limits,
    so that Ruckig brakes through them first): the exact peaks are no lower than any of
    4,001 samples' and within what the samples' spacing can hide of the largest; inside
    the limits when Ruckig stays inside them, beyond them when it brakes through."""
    beyond = 0
    for _ in range(200):
        q0, q1 = rng.uniform(-2.0, 2.0, (2, 6))
        qd0 = rng.uniform(-2.4, 2.4, 6)
        qdd0 = rng.uniform(-14.0, 14.0, 6)
        try:
            trajectory = time_optimal(q0, qd0, q1, rng.uniform(-1.0, 1.0, 6), LIMITS,
                                      qdd_start=qdd0)  # fmt: skip
        except TrajectoryError:
            continue
        speed, acceleration = trajectory.peak_rates()
        times = np.linspace(0.0, trajectory.duration, 4001)
        _, qd, qdd = trajectory.sample(times)
        step = times[1]
        np.testing.assert_array_less(np.abs(qd).max(axis=0), speed + 1e-9)
        np.testing.assert_array_less(np.abs(qdd).max(axis=0), acceleration + 1e-9)
        # between samples qdd moves by at most jerk * step, qd by at most |qdd| * step
        np.testing.assert_array_less(speed, np.abs(qd).max(axis=0) + acceleration * step + 1e-9)
        np.testing.assert_array_less(acceleration, np.abs(qdd).max(axis=0) + 80.0 * step + 1e-9)
        beyond += bool(
            np.any(speed > LIMITS.velocity + 1e-9)
            or np.any(acceleration > LIMITS.acceleration + 1e-9)
        )
    assert beyond > 0  # the brake through the limits was met
