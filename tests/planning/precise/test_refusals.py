"""Why precise mode refuses (flyswatter.planning.precise.refusals): words, numbers, kind."""

from __future__ import annotations

from collections import Counter

import pytest

from flyswatter.errors import Refusal, UnreachableError
from flyswatter.model.geometry import (
    CONTACT_OFFSET,
    MAX_PLATE_SPEED,
    SWATTER_LENGTH,
    plate_speed_bound,
)
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.refusals import (
    ARM_IN_BALL_AT_START,
    checks_failed,
    failure_label,
    refuse_without_search,
)
from flyswatter.planning.precise.verdicts import CheckFailure, CheckResult


def test_a_fly_on_the_aim_point_has_nothing_to_throw():
    """The fly resting at z = radius over the basket centre: refused before any search."""
    with pytest.raises(UnreachableError) as refusal:
        refuse_without_search(Scenario((1.0, 1.0, 0.02), (1.0, 1.0, 0.0)))
    assert refusal.value.kind is Refusal.NOTHING_TO_THROW
    assert "nothing to throw" in str(refusal.value)


def test_a_throw_faster_than_any_plate_point_is_refused_with_its_numbers():
    """A basket 900 m off needs a throw faster than the fastest plate point can move."""
    with pytest.raises(UnreachableError) as refusal:
        refuse_without_search(Scenario((0.5, 0.5, 0.5), (900.0, 0.0, 0.0), gravity=-12.0))
    numbers = refusal.value.numbers
    assert refusal.value.kind is Refusal.TOO_FAST
    assert numbers["swatter_speed"] > numbers["fastest_plate_point"]
    assert numbers["fastest_plate_point"] == plate_speed_bound((0.5, 0.5, 0.5), CONTACT_OFFSET)
    assert numbers["fastest_plate_point"] < MAX_PLATE_SPEED
    assert f"{numbers['swatter_speed']:.3g} m/s" in str(refusal.value)


def test_a_fly_beyond_the_swatter_length_is_out_of_reach_without_a_search():
    with pytest.raises(UnreachableError) as refusal:
        refuse_without_search(Scenario((0.0, 2.1, 0.5), (2.0, -2.0, 0.0)))
    assert refusal.value.kind is Refusal.OUT_OF_REACH
    assert refusal.value.numbers["distance"] > SWATTER_LENGTH + CONTACT_OFFSET
    assert "out of reach" in str(refusal.value)


def test_a_reachable_throw_is_left_to_the_search():
    assert refuse_without_search(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))) is None


def test_checks_failed_counts_each_failure_and_names_the_closest_to_the_ground():
    failures = Counter({"approach too close to the ground": 3, "arm too close to itself": 1})
    kinds = Counter({CheckFailure.APPROACH_GROUND: 3, CheckFailure.SELF: 1})
    deepest = CheckResult(CheckFailure.APPROACH_GROUND, min_ground=0.004, lowest="wrist_3_link")
    refusal = checks_failed(failures, kinds, deepest, ground_margin=0.01)
    assert refusal.kind is Refusal.CHECKS_FAILED
    assert refusal.numbers["tried"] == 4
    assert refusal.numbers["failures"] == {CheckFailure.APPROACH_GROUND: 3, CheckFailure.SELF: 1}
    assert refusal.numbers["closest_to_ground"] == 0.004
    assert str(refusal) == (
        "no hit within the speed limits passes the checks (4 tried: 3 approach too close to "
        "the ground, 1 arm too close to itself); closest to the ground: the wrist_3_link at "
        "z = 4.0 mm (the plan keeps 10 mm)"
    )


def test_a_detour_through_the_pre_hit_pose_is_named_in_the_count():
    ground = str(CheckFailure.APPROACH_GROUND)
    assert failure_label(ground, via_pre_hit=False) == ground
    assert (
        failure_label(ground, via_pre_hit=True)
        == f"{ground}, directly and through the pre-hit pose"
    )
    torque = str(CheckFailure.TORQUE)
    assert failure_label(torque, via_pre_hit=True).endswith(f"through the pre-hit pose: {torque}")


def test_a_search_stopped_at_the_start_pose_says_so_in_its_reason_and_numbers():
    failures = Counter({str(CheckFailure.ARM_EARLY): 2})
    kinds = Counter({CheckFailure.ARM_EARLY: 2})
    refusal = checks_failed(failures, kinds, None, ground_margin=0.01, at_start=True)
    assert refusal.kind is Refusal.CHECKS_FAILED
    assert refusal.numbers["tried"] == 2
    assert refusal.numbers[ARM_IN_BALL_AT_START] is True
    assert str(refusal) == (
        "no hit within the speed limits passes the checks (2 tried: 2 arm or handle touches "
        "the ball before contact); the ball is within the waiting ball's margin of the arm at "
        "the start pose, where every approach begins, so no other hit was tried"
    )
    assert ARM_IN_BALL_AT_START not in checks_failed(failures, kinds, None, 0.01).numbers
