"""SelfCollision.episode_minimum, which sorts only the candidates its branch and bound can
reach and passes over a pair its last bound proves apart still (less how far the joints
have moved its bodies since), against the search that sorted them all and measured each
one's separating directions (tests/reference/self_collision.py): the same distance to the
bit, on random motions (10,000 configurations in all) and on its edge cases (held arms,
exact repeats, NaN); and the shapes the compiled search refuses."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.safety.self_collision import EPISODE_SPREAD, SelfCollision
from reference import self_collision as reference

CONFIGURATIONS = 10_000  # over all the motions


@pytest.fixture(scope="module")
def bodies(robot) -> SelfCollision:
    return SelfCollision(robot)


def _motions(rng: np.random.Generator):
    """Random walks from random configurations, 1 to 600 steps each, some held still."""
    low, high = np.array(UR10.position_lower), np.array(UR10.position_upper)
    left = CONFIGURATIONS
    while left > 0:
        n = min(left, int(rng.integers(1, 600)))
        left -= n
        steps = rng.normal(0.0, 10.0 ** rng.uniform(-6, -1), (n, 6))
        steps[rng.random(n) < 0.3] = 0.0  # held periods: exact repeats
        yield rng.uniform(low, high) + np.cumsum(steps, axis=0)


def test_the_reachable_order_finds_what_the_full_order_finds(bodies):
    rng = np.random.default_rng(2412)
    motions = 0
    for qs in _motions(rng):
        assert bodies.episode_minimum(qs) == reference.episode_minimum_fully_sorted(bodies, qs)
        motions += 1
    assert motions > 20


def test_edge_cases_are_the_full_orders(bodies, rng):
    q = rng.uniform(UR10.position_lower, UR10.position_upper)
    held = np.tile(q, (40, 1))
    assert bodies.episode_minimum(held) == reference.episode_minimum_fully_sorted(bodies, held)
    one = q[None]
    assert bodies.episode_minimum(one) == reference.episode_minimum_fully_sorted(bodies, one)
    assert bodies.episode_minimum(np.zeros((0, 6))) == np.inf
    broken = rng.uniform(UR10.position_lower, UR10.position_upper, (30, 6))
    broken[7, 2] = np.nan
    with np.errstate(invalid="ignore"):
        found, expected = (
            bodies.episode_minimum(broken),
            reference.episode_minimum_fully_sorted(bodies, broken),
        )
    assert found == expected or (np.isnan(found) and np.isnan(expected))


def test_the_compiled_search_refuses_wrong_motions(bodies, rng):
    from flyswatter.model.dynamics import doubles, indices

    qs = rng.uniform(UR10.position_lower, UR10.position_upper, (5, 6))
    broad_phase, hulls = bodies.compiled
    _, placements = bodies.placements_at(qs)
    bounds = bodies.capsule_distances(placements)
    order = indices(np.argsort(bounds, axis=None))
    spread = np.zeros(len(qs))
    rates = doubles(bodies.pair_rates)
    call = functools.partial(hulls.nearest_distance, broad_phase, placements, bounds, order,
                             spread, 1e-7)  # fmt: skip
    assert call(q=doubles(qs), rates=rates) == call()
    for q, r in ((doubles(qs), None), (None, rates), (doubles(qs[:4]), rates),
                 (doubles(qs), rates[:-1]), (doubles(qs), -rates),
                 (doubles(qs), np.full_like(rates, np.nan))):  # fmt: skip
        with pytest.raises(ValueError):
            call(q=q, rates=r)


def test_the_compiled_grouping_is_the_references_to_the_bit(bodies):
    """The representatives and their spreads, compiled, are the reference's Python loop's."""
    from flyswatter.model.dynamics import _compiled_core, doubles

    rng = np.random.default_rng(2512)
    grouped = 0
    for qs in _motions(rng):
        if len(qs) > 3 and rng.random() < 0.2:
            qs[rng.integers(1, len(qs))] = np.nan  # a NaN step starts a new representative
        steps = (np.abs(np.diff(qs, axis=0)) @ bodies.pair_rates.T).max(axis=1)
        indices, spreads = _compiled_core().representatives(doubles(steps), EPISODE_SPREAD)
        expected, expected_spreads = reference._representatives(bodies, qs)
        assert indices.tolist() == expected
        assert spreads.tolist() == expected_spreads
        grouped += len(expected) < len(qs)
    assert grouped > 10  # motions where a representative stood for others
