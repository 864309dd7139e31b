"""The swatter's geometry and the shape distances (flyswatter.model.geometry)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from flyswatter.config import UR10, WORLD
from flyswatter.model import ur_dh, ur_kinematics
from flyswatter.model.geometry import (
    BALL_REACH,
    CONTACT_OFFSET,
    MAX_PLATE_SPEED,
    SHOULDER,
    SWATTER_LENGTH,
    T_TIP_TOOL0,
    T_TOOL0_TIP,
    hit_reach,
    plate_ball_distance,
    plate_speed_bound,
    point_box_distance,
    point_segment_distance,
)
from flyswatter.model.robot import SwatterRobot

RADIUS = WORLD.ball_radius  # 0.02 m
HYPOTHESIS_SETTINGS = settings(max_examples=50, deadline=None, derandomize=True)
SURFACE_GRID = 41  # samples per box edge in the brute-force distance
EXACT = 1e-12  # [m]: closed-form arithmetic


def box_surface_samples(half_extents: np.ndarray, n: int = SURFACE_GRID) -> np.ndarray:
    """Points on a box's surface (its frame), an n x n grid on each of the 6 faces."""
    grid = np.linspace(-1.0, 1.0, n)
    u, v = (a.ravel() for a in np.meshgrid(grid, grid))
    faces = []
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        for side in (-1.0, 1.0):
            face = np.empty((u.size, 3))
            face[:, axis] = side
            face[:, others[0]] = u
            face[:, others[1]] = v
            faces.append(face)
    return np.concatenate(faces) * half_extents


def grid_resolution(half_extents: np.ndarray, n: int = SURFACE_GRID) -> float:
    """Largest distance from a surface point to its nearest sample [m]."""
    cell = 2.0 * half_extents / (n - 1)
    return 0.5 * float(np.linalg.norm(np.sort(cell)[1:]))


box_strategy = st.tuples(
    st.tuples(*[st.floats(-np.pi, np.pi)] * 3).map(np.array),  # rotation vector
    st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array),  # centre [m]
    st.tuples(*[st.floats(0.005, 0.3)] * 3).map(np.array),  # half extents [m]
)
point_strategy = st.tuples(*[st.floats(-1.5, 1.5)] * 3).map(np.array)


# --- the swatter -----------------------------------------------------------------------


def test_tip_on_tool0_is_the_models_tip_frame(rng):
    """T_TOOL0_TIP puts the closed-form flange on Pinocchio's tip frame, and T_TIP_TOOL0
    undoes it."""
    robot = SwatterRobot()
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        tip = ur_kinematics.forward_kinematics(q) @ T_TOOL0_TIP
        np.testing.assert_allclose(tip, robot.tip_placement(q).homogeneous, atol=1e-9)
    np.testing.assert_allclose(T_TOOL0_TIP @ T_TIP_TOOL0, np.eye(4), atol=EXACT)


def test_no_plate_point_is_farther_or_faster_than_the_bounds(rng):
    """Over random configurations, every plate corner stays within SWATTER_LENGTH of the
    shoulder_lift joint's origin, and moves no faster than MAX_PLATE_SPEED at the speed
    limits (finite differences)."""
    shoulder = np.array([0.0, 0.0, ur_dh.UR10_DH.d1])
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T * WORLD.plate_half_extents
    h = 1e-6  # [s]
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.choice([-1.0, 1.0], 6) * UR10.speed
        T0, T1 = (ur_kinematics.forward_kinematics(x) @ T_TOOL0_TIP for x in (q, q + h * qd))
        p0 = corners @ T0[:3, :3].T + T0[:3, 3]
        p1 = corners @ T1[:3, :3].T + T1[:3, 3]
        assert np.linalg.norm(p0 - shoulder, axis=1).max() <= SWATTER_LENGTH
        assert (np.linalg.norm(p1 - p0, axis=1) / h).max() <= MAX_PLATE_SPEED


def _hit_ball(q: np.ndarray) -> np.ndarray:
    """The ball's centre [m] where a hit at joint angles q (..., 6) puts it: on the tip's x,
    CONTACT_OFFSET in front of the tip."""
    tip = ur_kinematics.forward_kinematics(q) @ T_TOOL0_TIP
    return tip[..., :3, 3] + CONTACT_OFFSET * tip[..., :3, 0]


def test_hit_reach_is_the_farthest_ball_any_pose_hits(rng):
    """No configuration puts the hit ball farther from the shoulder than hit_reach, and
    a local search from random configurations climbs to it: the bound is attained, well
    inside BALL_REACH (the lengths end to end)."""
    reach = hit_reach()
    q = rng.uniform(-np.pi, np.pi, (20_000, 6))
    assert np.linalg.norm(_hit_ball(q) - SHOULDER, axis=-1).max() <= reach + EXACT
    farthest = 0.0
    for start in rng.uniform(-np.pi, np.pi, (5, 6)):
        found = minimize(lambda x: -np.linalg.norm(_hit_ball(x) - SHOULDER), start,
                         method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-12,
                                                        "maxiter": 6000})  # fmt: skip
        assert -found.fun <= reach + EXACT
        farthest = max(farthest, -found.fun)
    assert farthest == pytest.approx(reach, abs=1e-6)
    assert reach < BALL_REACH - 0.1


def test_plate_speed_bound_holds_for_every_plate_point(rng):
    """Every plate corner and the plate's centre move no faster than plate_speed_bound of
    where they are, at random speeds within the limits (finite differences), and the bound
    is below MAX_PLATE_SPEED near the base: where it saves a search."""
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T * WORLD.plate_half_extents
    points = np.vstack([corners, np.zeros(3)])
    h = 1e-7  # [s]
    worst = 0.0
    for _ in range(500):
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.uniform(-1.0, 1.0, 6) * UR10.speed
        if rng.uniform() < 0.3:
            qd = np.sign(qd) * UR10.speed  # the corners of the speed box
        T0, T1 = (ur_kinematics.forward_kinematics(x) @ T_TOOL0_TIP for x in (q, q + h * qd))
        p0 = points @ T0[:3, :3].T + T0[:3, 3]
        p1 = points @ T1[:3, :3].T + T1[:3, 3]
        speeds = np.linalg.norm(p1 - p0, axis=1) / h
        for p, v in zip(p0, speeds, strict=True):
            bound = plate_speed_bound(p)
            assert v <= bound * (1 + 1e-6)
            assert bound <= plate_speed_bound(p, 0.02) <= MAX_PLATE_SPEED
            worst = max(worst, v / bound)
    assert worst > 0.3  # the bound is not loose everywhere
    assert plate_speed_bound((0.5, 0.0, 0.3)) < 0.6 * MAX_PLATE_SPEED


def test_point_segment_distance_is_the_distance_to_the_nearest_segment_point(rng):
    """Against a dense sampling of the segment (and a point for a zero-length one)."""
    for _ in range(50):
        p, a, b = rng.normal(size=(3, 3))
        s = np.linspace(0.0, 1.0, 20001)[:, None]
        brute = np.linalg.norm(a + s * (b - a) - p, axis=1).min()
        assert point_segment_distance(p, a, b) == pytest.approx(brute, abs=1e-7)
        assert point_segment_distance(p, a, a) == pytest.approx(np.linalg.norm(p - a), abs=EXACT)


# --- point-box distance --------------------------------------------------------------


@HYPOTHESIS_SETTINGS
@given(box=box_strategy, point=point_strategy)
def test_point_box_distance_equals_brute_force_distance_to_the_surface(box, point):
    """|distance| is the distance to the box surface (dense sample), negative inside."""
    rotation_vector, centre, half = box
    R = pin.exp3(rotation_vector)
    distance = point_box_distance(point, R, centre, half)
    surface_world = box_surface_samples(half) @ R.T + centre
    brute_force = float(np.min(np.linalg.norm(surface_world - point, axis=1)))
    assert abs(distance) <= brute_force + EXACT
    assert brute_force - abs(distance) <= grid_resolution(half) + EXACT
    local = R.T @ (point - centre)
    inside = bool(np.all(np.abs(local) < half))
    if inside:
        assert distance <= EXACT
    else:
        assert distance >= -EXACT


@HYPOTHESIS_SETTINGS
@given(box=box_strategy, point=point_strategy)
def test_point_box_distance_outside_is_distance_to_the_clamped_point(box, point):
    """Outside, the distance is |p - clamp(p)|, clamp being the nearest box point."""
    rotation_vector, centre, half = box
    R = pin.exp3(rotation_vector)
    local = R.T @ (point - centre)
    nearest = R @ np.clip(local, -half, half) + centre
    expected = float(np.linalg.norm(point - nearest))
    distance = point_box_distance(point, R, centre, half)
    if expected > EXACT:
        assert distance == pytest.approx(expected, abs=EXACT)
    else:  # inside or on the surface, up to rounding of the rotation
        assert distance <= EXACT


def test_point_box_distance_inside_is_minus_the_depth_to_the_nearest_face():
    """At (0.01, 0, 0.02) in a 0.05 x 0.1 x 0.2 half-extent box the depth is 0.04 m."""
    half = np.array([0.05, 0.1, 0.2])
    distance = point_box_distance(np.array([0.01, 0.0, 0.02]), np.eye(3), np.zeros(3), half)
    assert distance == pytest.approx(-0.04, abs=EXACT)


def test_point_box_distance_at_the_centre_is_minus_the_smallest_half_extent():
    """The box centre is as deep as the smallest half extent."""
    R = pin.exp3(np.array([0.3, -0.2, 1.0]))
    centre = np.array([0.4, 0.1, 0.6])
    half = WORLD.plate_half_extents
    distance = point_box_distance(centre, R, centre, half)
    assert distance == pytest.approx(-half.min(), abs=EXACT)


def test_plate_ball_distance_is_zero_for_a_ball_resting_on_the_face(rng):
    """A ball whose centre is one radius off the plate face along its normal just touches."""
    R = pin.exp3(rng.normal(size=3))
    tip = rng.normal(size=3)
    half = WORLD.plate_half_extents
    centre = tip + (half[0] + RADIUS) * R[:, 0]  # along the normal, the tip's +x
    assert plate_ball_distance(centre, R, tip, RADIUS, half) == pytest.approx(0.0, abs=EXACT)
    nearer = tip + (half[0] + 0.5 * RADIUS) * R[:, 0]
    assert plate_ball_distance(nearer, R, tip, RADIUS, half) == pytest.approx(
        -0.5 * RADIUS, abs=EXACT
    )


def test_ball_on_the_plate_face_has_zero_gap():
    """A ball resting on the face's centre touches the plate: gap zero."""
    flange = ur_kinematics.forward_kinematics(np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2]))
    tip = flange @ T_TOOL0_TIP
    ball = tip[:3, 3] + (WORLD.ball_radius + WORLD.plate_thickness / 2) * tip[:3, 0]
    assert abs(plate_ball_distance(ball, tip[:3, :3], tip[:3, 3])) < 1e-12
