"""A hit's motions in the compiled core against their Python form (``reference.hit_motions``).

``HitMotions`` times a candidate's approach (aligned to the middle of a control period, at
the braking scales in turn), its continued and pre-hit approaches (aligned after an offset,
at least a duration long) and its brake and return, each in one call into the core. On
10,000 random inputs each, the core's motions equal the ones Python computed from the same
Ruckig calls bit for bit (the duration, the phase table, the final acceleration), and the
same inputs fail.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from flyswatter.config import UR10, PreciseConfig
from flyswatter.model.dynamics import _compiled_core
from flyswatter.model.robot import SwatterRobot
from flyswatter.planning.precise.motions import (
    ALIGNMENT_TOLERANCE,
    ALIGNMENT_TRIES,
    HIT_ACCELERATION_SCALES,
    HitMotions,
)
from flyswatter.trajectories.ruckig_motion import KinematicLimits, TrajectoryError
from reference import hit_motions as reference

N = 10_000
LIMITS = KinematicLimits(UR10.speed * 0.97, np.full(6, 15.0), np.full(6, 1000.0))
DT = PreciseConfig().control_period


@pytest.fixture(scope="module")
def motions() -> HitMotions:
    return HitMotions(SwatterRobot(), PreciseConfig(), LIMITS)


def _hit(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A start pose, a hit pose and a hit velocity within the speed limits."""
    q_start, q = rng.uniform(-3.0, 3.0, (2, 6))
    return q_start, q, rng.uniform(-1.0, 1.0, 6) * LIMITS.velocity


def _outcome(make):
    try:
        return make()
    except TrajectoryError:
        return TrajectoryError


def _assert_same(got, want) -> None:
    assert (got is TrajectoryError) == (want is TrajectoryError)
    if want is TrajectoryError:
        return
    assert got.duration == want.duration
    table, expected = got.compiled().table, want.compiled().table
    for name in expected:
        np.testing.assert_array_equal(table[name], expected[name], err_msg=name)


def test_approach_equals_python_bit_for_bit():
    """From rest, braking at up to 1.5 times the acceleration limits: some scales fail."""
    rng = np.random.default_rng(0)
    core = _compiled_core()
    scales = {scale: 0 for scale in (*HIT_ACCELERATION_SCALES, 0.0)}
    failed = 0
    for _ in range(N):
        q_start, q, qd = _hit(rng)
        braking = rng.uniform(-1.5, 1.5, 6) * LIMITS.acceleration

        def compiled(q_start=q_start, q=q, qd=qd, braking=braking):
            try:
                return core.hit_approach(
                    q_start, q, qd, braking, HIT_ACCELERATION_SCALES, *LIMITS.core(), DT,
                    ALIGNMENT_TOLERANCE, ALIGNMENT_TRIES,
                )  # fmt: skip
            except core.RuckigFailure:
                return TrajectoryError

        got = compiled()
        want = _outcome(lambda: reference.approach(q_start, q, qd, braking, LIMITS, DT))  # noqa: B023
        if want is TrajectoryError:
            assert got is TrajectoryError
            failed += 1
            continue
        (motion, qdd), (trajectory, qdd_want) = got, want
        np.testing.assert_array_equal(qdd, qdd_want)
        scales[next(s for s in scales if np.array_equal(qdd_want, s * braking))] += 1
        assert motion.duration == trajectory.duration
        for name, values in trajectory.compiled().table.items():
            np.testing.assert_array_equal(motion.phases.table[name], values, err_msg=name)
    assert all(count > 0 for count in scales.values()), scales  # every scale and none
    assert failed < N // 10


def test_aligned_between_states_equals_python_bit_for_bit(motions):
    """Continued motions: from moving, accelerating states, after an offset, with and
    without a least duration."""
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(N):
        _, q, qd = _hit(rng)
        start = (rng.uniform(-3.0, 3.0, 6), *_hit(rng)[2:], rng.uniform(-0.9, 0.9, 6) * 15.0)
        target = (q, qd, rng.uniform(-0.5, 0.5, 6) * LIMITS.acceleration)
        offset = float(rng.uniform(0.0, 1.0))
        least = float(rng.uniform(0.0, 2.0)) if rng.random() < 0.5 else None
        got = _outcome(lambda: motions.aligned(start, target, LIMITS, offset, least))  # noqa: B023
        want = _outcome(
            lambda: reference.aligned_between(start, target, LIMITS, DT, offset, least)  # noqa: B023
        )
        _assert_same(got, want)
        if got is not TrajectoryError:
            middle = (offset + got.duration) / DT - 0.5
            assert abs(middle - round(middle)) < 1e-6  # on the middle of a period
            ended += 1
    assert ended > N // 2


def test_brake_and_return_equal_python_bit_for_bit(motions):
    """The follow-through and the way back, from hit states braking within the limits."""
    rng = np.random.default_rng(2)
    for _ in range(N):
        q_start, q, qd = _hit(rng)
        qdd = rng.uniform(-0.9, 0.9, 6) * LIMITS.acceleration
        candidate = SimpleNamespace(q=q, qd=qd)
        got = _outcome(lambda: motions.motion(q_start, candidate, None, qdd))  # noqa: B023
        want = _outcome(lambda: reference.brake_and_return(q, qd, qdd, q_start, LIMITS))  # noqa: B023
        if want is TrajectoryError:
            assert got is TrajectoryError
            continue
        _assert_same(got.brake, want[0])
        _assert_same(got.back, want[1])
