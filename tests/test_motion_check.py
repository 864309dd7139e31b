"""The checks of a planned motion: the geometric pieces, on hand-made states."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter import ur_kinematics
from flyswatter.config import WORLD
from flyswatter.controllers.precise import PreciseController
from flyswatter.motion_check import T_TOOL0_TIP, Motion, arm_gap, plate_gap
from flyswatter.scenario import Scenario
from flyswatter.trajectory import time_optimal, time_optimal_stop

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])
ARM, HANDLE = 0.09 + WORLD.ball_radius, WORLD.handle_radius + WORLD.ball_radius  # [m]


def placements():
    links = ur_kinematics.link_placements(Q[None, :])
    return links, links["tool0"][0]


def test_ball_on_the_plate_face_is_clear_of_the_arm_and_handle():
    """At contact (the ball resting on the face's centre) the gap is positive: the arm
    and handle are well away, and the plate gap is zero."""
    links, flange = placements()
    tip = flange @ T_TOOL0_TIP
    ball = tip[:3, 3] + (WORLD.ball_radius + WORLD.plate_thickness / 2) * tip[:3, 0]
    assert arm_gap(links, ball[None, :], ARM, HANDLE)[0] > 0.05
    assert abs(plate_gap(tip[None], ball[None, :], WORLD.ball_radius)[0]) < 1e-12


def test_ball_against_the_handle_is_caught():
    """A ball touching the handle near the plate (beyond the arm's clearance around the
    flange) has a negative gap; 2 mm farther out it is clear."""
    links, flange = placements()
    on_handle = flange[:3, 3] + 0.85 * WORLD.handle_length * flange[:3, 2]
    ball = on_handle + (HANDLE - 1e-3) * flange[:3, 0]  # 1 mm inside the handle's clearance
    assert arm_gap(links, ball[None, :], ARM, HANDLE)[0] < 0.0
    beside = on_handle + (HANDLE + 1e-3) * flange[:3, 0]
    assert arm_gap(links, beside[None, :], ARM, HANDLE)[0] > 0.0


def test_ball_at_the_flange_is_caught():
    """The flange segment (wrist_3 to tool0) belongs to the arm's chain."""
    links, flange = placements()
    wrist_3 = links["wrist_3_link"][0, :3, 3]
    ball = 0.5 * (wrist_3 + flange[:3, 3]) + 0.05 * flange[:3, 0]
    assert arm_gap(links, ball[None, :], ARM, HANDLE)[0] < 0.0


@pytest.fixture(scope="module")
def controller() -> PreciseController:
    """Its checker, monitor and limits (one robot model for the module)."""
    return PreciseController()


FAR_FLY = Scenario((0.0, -1.0, 1.0), (2.0, -2.0, 0.0))  # the fly well away from the arm
LAUNCH = np.array([1.0, 0.0, 1.0])  # [m/s], any: these motions fail before the flight check


def _motion(limits, q_start, q_hit, q_end):
    """Rest-to-rest pieces: start -> hit (the approach), a zero-length brake, hit -> end."""
    zero = np.zeros(6)
    return Motion(
        time_optimal(q_start, zero, q_hit, zero, limits),
        time_optimal_stop(q_hit, zero, limits),
        time_optimal(q_hit, zero, q_end, zero, limits),
    )


def test_motion_beyond_a_joint_limit_fails_the_check(controller):
    """A return that turns the base past +2 pi is refused for the joint limits."""
    q_end = Q.copy()
    q_end[0] = 2.0 * np.pi + 0.1
    motion = _motion(controller.limits, Q, Q, q_end)
    verdict = controller.checker(FAR_FLY, Q, LAUNCH, motion)
    assert verdict.failure == "beyond the joint position limits"


def test_motion_through_the_base_sphere_fails_the_check(controller):
    """A return that folds the swatter into the base sphere is refused (the hit pose and
    the approach being clear)."""
    folded = np.array([-0.62, -2.99, 2.65, 0.77, 2.16, 0.49])  # the plate 9 cm into the base
    assert controller.monitor.clearance(folded).base < 0.0
    assert controller.monitor.clearance(folded).ground > controller.config.ground_margin
    verdict = controller.checker(FAR_FLY, Q, LAUNCH, _motion(controller.limits, Q, Q, folded))
    assert verdict.failure == "approach or return too close to the base"
