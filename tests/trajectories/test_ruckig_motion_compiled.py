"""Ruckig in the compiled core (``cpp/ruckig_motion.cpp``) against Ruckig's Python wheel.

The core builds Ruckig from the C++ sources of the release the wheel is
(``tests/reference/ruckig_motion.py`` calls the wheel as the product did before). On
10,000 random inputs of each interface, from states at rest, moving, accelerating and
beyond the limits, with and without a target acceleration and a minimum duration, the
two agree bit for bit: which inputs fail, and for the others the duration, the phase
table, the peak rates and the state at every time asked.
"""

from __future__ import annotations

import numpy as np
import pytest
import ruckig

from flyswatter.config import UR10
from flyswatter.trajectories import ruckig_motion as compiled
from reference import ruckig_motion as reference

N = 10_000
PLANNING = compiled.KinematicLimits(UR10.speed * 0.97, np.full(6, 15.0), np.full(6, 1000.0))


def _limits(rng: np.random.Generator) -> compiled.KinematicLimits:
    """The planning limits, or random ones."""
    if rng.random() < 0.5:
        return PLANNING
    return compiled.KinematicLimits(
        rng.uniform(0.5, 4.0, 6), rng.uniform(2.0, 30.0, 6), rng.uniform(20.0, 2000.0, 6)
    )


def _state(rng: np.random.Generator, limits: compiled.KinematicLimits, beyond: float):
    """A random (q, qd, qdd): at rest, or moving up to ``beyond`` times the limits."""
    q = rng.uniform(-3.0, 3.0, 6)
    kind = rng.integers(3)
    if kind == 0:
        return q, np.zeros(6), np.zeros(6)
    qd = rng.uniform(-beyond, beyond, 6) * limits.velocity
    qdd = np.zeros(6) if kind == 1 else rng.uniform(-beyond, beyond, 6) * limits.acceleration
    return q, qd, qdd


def _outcome(make):
    """The trajectory, or the TrajectoryError's type if the call fails."""
    try:
        return make()
    except compiled.TrajectoryError:
        return compiled.TrajectoryError


def _assert_equal(got: compiled.RuckigTrajectory, want: reference.RuckigTrajectory, rng) -> None:
    assert got.duration == want.duration
    table = got.compiled().table
    for name, values in reference._PhaseTable.of(want._trajectory).core_rows().items():
        np.testing.assert_array_equal(table[name], values, err_msg=name)
    for g, w in zip(got.peak_rates(), want.peak_rates(), strict=True):
        np.testing.assert_array_equal(g, w)
    times = [0.0, got.duration, got.duration + 1.0, -1.0, *rng.uniform(0.0, got.duration, 3)]
    for t in times:
        for g, w in zip(got.at_time(t), want.at_time(t), strict=True):
            np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("seed", [0, 1])
def test_reach_equals_the_wheel_bit_for_bit(seed):
    """The position interface, N / 2 inputs a seed."""
    rng = np.random.default_rng(seed)
    failed = braked = 0
    for _ in range(N // 2):
        limits = _limits(rng)
        q0, qd0, qdd0 = _state(rng, limits, 1.3)  # beyond the limits: a brake first
        q1, qd1, qdd1 = _state(rng, limits, 0.9)
        if rng.random() < 0.05:
            qd1 = qd1 * 1.5  # a target beyond the speed limit: refused by both
        longest = rng.uniform(0.0, 3.0) if rng.random() < 0.5 else None
        accelerating = rng.random() < 0.5
        args = (q0, qd0, q1, qd1, limits, qdd1, longest, qdd0 if accelerating else None)
        got = _outcome(lambda: compiled.time_optimal(*args))  # noqa: B023
        want = _outcome(lambda: reference.time_optimal(*args))  # noqa: B023
        if want is compiled.TrajectoryError:
            assert got is compiled.TrajectoryError
            failed += 1
            continue
        assert got is not compiled.TrajectoryError
        braked += bool((got.compiled().table["brake"] > 0.0).any())
        _assert_equal(got, want, rng)
    # both outcomes, and the brake pre-trajectory, were exercised
    assert 0 < failed < N // 4
    assert braked > N // 20


@pytest.mark.parametrize("seed", [2, 3])
def test_stop_equals_the_wheel_bit_for_bit(seed):
    """The velocity interface (to rest), N / 2 inputs a seed."""
    rng = np.random.default_rng(seed)
    for _ in range(N // 2):
        limits = _limits(rng)
        q0, qd0, qdd0 = _state(rng, limits, 1.3)
        args = (q0, qd0, limits, qdd0 if rng.random() < 0.5 else None)
        got = _outcome(lambda: compiled.time_optimal_stop(*args))  # noqa: B023
        want = _outcome(lambda: reference.time_optimal_stop(*args))  # noqa: B023
        assert (got is compiled.TrajectoryError) == (want is compiled.TrajectoryError)
        if want is not compiled.TrajectoryError:
            _assert_equal(got, want, rng)


def test_the_reference_is_the_same_release():
    """The wheel compared is the release whose sources the core compiles (CMakeLists.txt)."""
    from pathlib import Path

    cmake = (Path(__file__).parents[2] / "CMakeLists.txt").read_text()
    assert f"set(RUCKIG_VERSION {ruckig.__version__})" in cmake


def test_bad_input_is_a_trajectory_error_or_a_value_error():
    """Ruckig's own refusals are TrajectoryError; mismatched sizes never reach Ruckig."""
    zero = np.zeros(6)
    with pytest.raises(compiled.TrajectoryError, match="exceeds its maximum velocity"):
        compiled.time_optimal(zero, zero, zero, np.full(6, 9.0), PLANNING)
    with pytest.raises(compiled.TrajectoryError):
        compiled.time_optimal(zero, np.full(6, np.nan), zero, zero, PLANNING)
    with pytest.raises(ValueError, match="one value per joint"):
        compiled.time_optimal(zero, zero, np.zeros(5), zero, PLANNING)
    with pytest.raises(ValueError, match="at least one joint"):
        compiled.time_optimal_stop(np.zeros(0), np.zeros(0), PLANNING)
