"""The pairs self-collision leaves out: exactly the URDF's neighbours, rigid bodies, the
placeholder and the two constant pairs, each with its own reason."""

from __future__ import annotations

import itertools

import pytest

from flyswatter.safety.excluded_pairs import (
    CONSTANT_PAIRS,
    IGNORED,
    ExcludedPair,
    Exclusion,
    excluded_pairs,
)
from flyswatter.safety.self_collision import SelfCollision

A, C, P, R = Exclusion.ADJACENT, Exclusion.CONSTANT, Exclusion.PLACEHOLDER, Exclusion.RIGID
# written out from the UR10's chain (base 0, shoulder 1, ... wrist_3 6) and the swatter on 6
EXPECTED = {
    ("base_link_0", "shoulder_link_0"): A,
    ("base_link_0", "ee_link_0"): P,
    ("shoulder_link_0", "upper_arm_link_0"): A,
    ("shoulder_link_0", "ee_link_0"): P,
    ("upper_arm_link_0", "forearm_link_0"): A,
    ("upper_arm_link_0", "ee_link_0"): P,
    ("forearm_link_0", "wrist_1_link_0"): A,
    ("forearm_link_0", "ee_link_0"): P,
    ("wrist_1_link_0", "wrist_2_link_0"): A,
    ("wrist_1_link_0", "ee_link_0"): P,
    ("wrist_2_link_0", "wrist_3_link_0"): A,
    ("wrist_2_link_0", "ee_link_0"): A,  # consecutive joints come first
    ("wrist_2_link_0", "swatter_handle"): C,
    ("wrist_2_link_0", "swatter_plate"): C,
    ("wrist_3_link_0", "ee_link_0"): R,
    ("wrist_3_link_0", "swatter_handle"): R,
    ("wrist_3_link_0", "swatter_plate"): R,
    ("ee_link_0", "swatter_handle"): R,
    ("ee_link_0", "swatter_plate"): R,
    ("swatter_handle", "swatter_plate"): R,
}


@pytest.fixture(scope="module")
def excluded(robot) -> list[ExcludedPair]:
    return excluded_pairs(robot.collision_model)


def test_every_pair_left_out_and_its_reason(excluded):
    """The pairs left out, in the model's order, each with the first reason that applies."""
    assert [(p.first, p.second) for p in excluded] == list(EXPECTED)
    assert {(p.first, p.second): p.why for p in excluded} == EXPECTED
    assert all(isinstance(p.first, str) and isinstance(p.second, str) for p in excluded)


def test_every_other_pair_is_checked(robot, excluded):
    """Left out and checked together make every pair of objects, each once: no pair of
    non-adjacent moving bodies escapes the check."""
    names = [obj.name for obj in robot.collision_model.geometryObjects]
    every = {frozenset(pair) for pair in itertools.combinations(names, 2)}
    left_out = [frozenset((p.first, p.second)) for p in excluded]
    bodies = SelfCollision(robot)
    checked = [frozenset((bodies.names[a], bodies.names[b])) for a, b in bodies.pairs]
    assert len(set(left_out)) == len(left_out) and len(set(checked)) == len(checked)
    assert set(left_out) | set(checked) == every
    assert not set(left_out) & set(checked)
    assert ("forearm_link_0", "wrist_2_link_0") in {tuple(sorted(pair)) for pair in checked}
    assert not any(name in IGNORED for pair in checked for name in pair)


def test_the_constant_pairs_are_the_swatter_against_wrist_2():
    """The two pairs left out as constant, and the one object left out altogether."""
    assert {frozenset(pair) for pair in CONSTANT_PAIRS} == {
        frozenset(("wrist_2_link_0", "swatter_handle")),
        frozenset(("wrist_2_link_0", "swatter_plate")),
    }
    assert set(IGNORED) == {"ee_link_0"}
