"""The safety filter's compiled exact check (the core's FilterCheck, SafetyFilter._after's
measurements) against the Python reference, bit for bit: random configurations, others
along planned motions (near the ground, the base and the arm itself), non-finite ones,
and the shapes it refuses."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.safety.safety_filter import CERTIFIED_SELF_DISTANCE, SafetyFilter
from reference.filter_check import measure

SAMPLES = 10_000  # random configurations
NAMES = ("ground", "base", "pairs", "revolved", "placements")


@pytest.fixture(scope="module")
def safety(robot) -> SafetyFilter:
    """A safety filter of the session's robot."""
    return SafetyFilter(ClearanceMonitor(robot))


def _assert_same(safety: SafetyFilter, q: np.ndarray) -> tuple[np.ndarray, ...]:
    compiled = safety._measure.measure(q)
    for name, ours, theirs in zip(NAMES, compiled, measure(safety, q), strict=True):
        np.testing.assert_array_equal(ours, theirs, err_msg=f"{name} at {q.tolist()}")
    return compiled


def test_the_exact_check_is_the_pythons_to_the_bit(safety, rng):
    """10,000 random configurations in the joint limits, and as many about the folded and
    low ones where pairs come close and the arm nears the ground and the base: every
    clearance, pair distance, revolved distance and placement equal to the last bit, and
    each of the check's branches taken (pairs measured exactly, base pairs against the
    revolved base, objects below the ground, the swatter in the base sphere)."""
    uniform = rng.uniform(UR10.position_lower, UR10.position_upper, (SAMPLES, 6))
    folded = rng.normal(size=(SAMPLES, 6)) * np.array([3.0, 1.0, 2.5, 1.5, 1.5, 3.0])
    exact = revolved = below = inside = 0
    for q in np.concatenate([uniform, folded]):
        ground, base, pairs, around, _ = _assert_same(safety, q)
        exact += int(np.sum(pairs < CERTIFIED_SELF_DISTANCE))
        revolved += int(np.sum(np.isfinite(around)))
        below += bool(ground.min() < 0.0)
        inside += bool(base.min() < 0.0)
    assert min(exact, revolved, below, inside) > 100, (exact, revolved, below, inside)


def test_the_filters_own_checks_along_an_episode_are_the_pythons(safety):
    """Every exact check of a whole episode's filter, its periods run one by one (the
    checks it takes ahead and at the periods its certificate does not cover), measures as
    the reference does."""
    from flyswatter.evaluation.generators import report_specs
    from flyswatter.simulation import episode
    from flyswatter.simulation.system import System

    system = System("precise", physics="kinematic")
    checked: list[np.ndarray] = []
    after = episode.SafetyFilter._after

    def kept(self, q_next):
        checked.append(np.array(q_next, dtype=float))
        return after(self, q_next)

    scenario = report_specs()[0].scenario()
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(episode.SafetyFilter, "_after", kept)
        patch.setattr(episode.KinematicStretch, "of", classmethod(lambda cls, *args: None))
        system.run(scenario, system.plan(scenario))
    assert len(checked) > 10
    for q in checked:
        _assert_same(safety, q)


def test_non_finite_configurations_measure_as_the_pythons(safety):
    """A NaN or infinite joint gives the reference's numbers (NaN where it has NaN)."""
    for value in (np.nan, np.inf, -np.inf):
        for joint in range(6):
            q = np.zeros(6)
            q[joint] = value
            compiled = safety._measure.measure(q)
            for name, ours, theirs in zip(NAMES, compiled, measure(safety, q), strict=True):
                np.testing.assert_array_equal(ours, theirs, err_msg=name)


def test_a_wrong_configuration_is_refused(safety):
    """q of other than 6 values, or not a vector, is a ValueError (not a crash)."""
    for q in (np.zeros(5), np.zeros(7)):
        with pytest.raises(ValueError):
            safety._measure.measure(q)
    with pytest.raises((ValueError, TypeError)):
        safety._measure.measure(np.zeros((2, 6)))


@pytest.mark.parametrize(
    ("attribute", "value"),
    [("plate_corners", np.zeros((7, 3))), ("plate_half_extents", np.zeros(2))],
)
def test_wrong_numbers_are_refused(safety, attribute, value):
    """The check's numbers of a wrong shape are a ValueError where they enter the core."""
    import copy

    from flyswatter.safety.safety_filter import _compiled_check

    wrong = copy.copy(safety.monitor)
    setattr(wrong, attribute, value)
    with pytest.raises(ValueError):
        _compiled_check(wrong, safety.self_collision, safety._revolved)
