"""Conservative advancement (flyswatter.safety.interval_proof): clearances proven over whole
intervals of a planned motion."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.planning.precise import PrecisePlanner
from flyswatter.safety.interval_proof import Timeline
from helpers.motions import assert_proof_brackets_the_plate_distance, rest_to_rest

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """Its checker (the proof, the bodies, the clearances) and limits."""
    return PrecisePlanner()


@pytest.mark.parametrize("seed", range(4))
def test_interval_proof_agrees_with_dense_sampling(planner, seed):
    """On random motions past a fixed point, the proof of "the plate stays farther than
    m from it" fails whenever a 0.1 ms sampling finds it nearer (the proof cannot miss),
    and succeeds with 1 mm to spare."""
    rng = np.random.default_rng(seed)
    checker, limits = planner.checker, planner.limits
    q0 = Q + rng.uniform(-0.3, 0.3, 6)
    q1 = q0 + rng.uniform(-1.0, 1.0, 6)
    motion = rest_to_rest(limits, q0, q1, q0)
    timeline = Timeline(motion)
    k = int(rng.integers(len(np.arange(0.0, timeline.end, 1e-4))))
    assert_proof_brackets_the_plate_distance(checker, timeline, k)


def test_timeline_holds_the_start_pose_after_the_return(planner):
    """After the return the arm rests where it ended, with zero velocity."""
    motion = rest_to_rest(planner.limits, Q, Q + 0.2, Q)
    timeline = Timeline(motion)
    q, qd = timeline.state(np.array([timeline.end + 0.5, timeline.end + 3.0]))
    np.testing.assert_allclose(q, np.repeat(Q[None], 2, axis=0), atol=1e-9)
    assert not np.any(qd)
