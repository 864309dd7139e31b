"""Clearances and the safety filter: no command takes the arm into the ground or base."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from flyswatter.model.robot import PLATE_NAME
from flyswatter.model.scenario import Scenario
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.safety.safety_filter import FILTER_ROUNDS, SafetyFilter, _project
from flyswatter.simulation.system import simulate
from helpers.motions import on_segment
from helpers.shapes import handle_rim, plate_corners
from reference.filter_check import revolved_distances

DT = 0.002  # [s]
Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])  # clear of the ground, the base and itself


@pytest.fixture(scope="module")
def monitor(robot) -> ClearanceMonitor:
    """The clearance monitor of the session's robot."""
    return ClearanceMonitor(robot)


def test_batch_clearance_matches_pinocchio_placements(monitor, rng):
    """The vectorised clearances (closed-form kinematics) equal the Pinocchio-based ones."""
    qs = rng.uniform(-np.pi, np.pi, size=(100, 6))
    ground, base = monitor.batch_clearance(qs)
    reference = [monitor.clearance(q) for q in qs]
    assert np.allclose(ground, [c.ground for c in reference], atol=1e-9)
    assert np.allclose(base, [c.base for c in reference], atol=1e-9)


def test_sphere_bounds_never_overestimate(monitor, rng):
    """With exact_below, clearances are exact below the threshold and never larger."""
    qs = rng.uniform(-np.pi, np.pi, size=(200, 6))
    exact, _ = monitor.batch_clearance(qs)
    bounded, _ = monitor.batch_clearance(qs, exact_below=0.05)
    assert np.all(bounded <= exact + 1e-12)
    assert np.allclose(bounded[exact < 0.05], exact[exact < 0.05])


def test_plate_clearance_is_its_lowest_corner(monitor, robot):
    """With the plate hanging straight down, the ground clearance is its lower edge."""
    q = np.array([0.0, -np.pi / 2, np.pi / 2, 0.0, np.pi / 2, 0.0])
    tip = robot.tip_placement(q)
    clearance = monitor.clearance(q)
    half = robot.world.plate_half_extents
    corners = [
        tip.rotation @ (np.array([sx, sy, sz]) * half) + tip.translation
        for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)
    ]  # fmt: skip
    assert clearance.ground <= min(c[2] for c in corners) + 1e-12


def test_each_objects_clearance_is_its_lowest_point(monitor, robot, rng):
    """Per object, against its shape sampled independently: a mesh's lowest hull vertex, the
    plate's lowest corner, the handle cylinder's lowest rim point; and the name of the
    lowest object is reported with the clearance."""
    objects = robot.collision_model.geometryObjects
    names = monitor.ground_names
    for q in rng.uniform(-np.pi, np.pi, size=(40, 6)):
        ground, _ = monitor.object_clearances(q)
        placements = robot.geometry_placements(q)
        for k, name in enumerate(names[:-2]):
            M = placements[robot.collision_model.getGeometryId(name)]
            vertices = np.asarray(
                objects[robot.collision_model.getGeometryId(name)].geometry.vertices()
            )
            assert ground[k] == pytest.approx(
                np.min(vertices @ M.rotation[2] + M.translation[2]), abs=1e-12
            )
        assert ground[-2] == pytest.approx(plate_corners(robot, q)[:, 2].min(), abs=1e-12)
        assert ground[-1] == pytest.approx(handle_rim(robot, q)[:, 2].min(), abs=1e-6)
        clearance = monitor.summary(ground, np.ones(2))
        assert clearance.lowest == names[int(np.argmin(ground))]
        assert clearance.ground == ground.min() and clearance.base == 1.0


def test_critical_points_are_where_the_clearances_are_set(monitor, robot, rng):
    """The points the safety filter linearises: each object's lowest point on its body, at
    its clearance (the handle's lower end less its radius, a bound below the exact
    height), and the plate's point nearest the base with the outward direction and the
    plate's base clearance."""
    objects = robot.collision_model.geometryObjects
    joints = {obj.name: int(obj.parentJoint) for obj in objects}
    radius = robot.world.handle_radius
    for q in rng.uniform(-np.pi, np.pi, size=(40, 6)):
        heights, bases = monitor.object_clearances(q)
        ground, (joint, point, direction, clearance) = monitor.critical_points(q)
        assert [j for j, _, _ in ground] == [joints[name] for name in monitor.ground_names]
        for (_, p, h), exact in zip(ground[:-1], heights[:-1], strict=True):
            assert h == p[2] and h == pytest.approx(exact, abs=1e-12)
        _, end, h = ground[-1]
        rim = handle_rim(robot, q)
        assert h == pytest.approx(end[2] - radius, abs=1e-15)
        assert h <= heights[-1] + 1e-12 and h >= heights[-1] - radius - 1e-12
        assert end[2] <= rim[:, 2].min() + radius + 1e-6  # the lower of the two ends
        assert joint == joints[PLATE_NAME]
        assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(point, np.linalg.norm(point) * direction, atol=1e-12)
        assert clearance == pytest.approx(bases[0], abs=1e-9)


def _safe_configuration(monitor, rng, bodies=None):
    """A random configuration near the ground (< 15 cm), clear of it, the base and itself."""
    while True:
        q = rng.uniform(-np.pi, np.pi, 6)
        c = monitor.clearance(q)
        if c.safe and c.ground < 0.15 and (bodies is None or bodies.minimum(q).distance > 0.0):
            return q


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.floats(0.5, 20.0))
def test_filtered_command_keeps_the_arm_clear(monitor, seed, speed):
    """From any safe configuration, whatever the command, the filtered step stays safe:
    above the ground, out of the base sphere, and clear of itself."""
    rng = np.random.default_rng(seed)
    safety = SafetyFilter(monitor)
    q = _safe_configuration(monitor, rng, safety.self_collision)
    qd = rng.normal(size=6) * speed
    command = safety(q, qd, DT)
    after = monitor.clearance(q + command.qd * DT)
    assert after.ground >= 0.0
    assert after.base >= 0.0
    assert safety.self_collision.minimum(q + command.qd * DT).distance >= 0.0
    if not command.modified:
        assert np.array_equal(command.qd, qd)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.floats(0.2, 4.0))
def test_a_certified_command_is_safe_and_its_bounds_hold(monitor, seed, speed):
    """Along a random walk of commands, each one the certificate lets through without an
    exact check is safe there, and its clearances are no lower than the bounds it gives."""
    rng = np.random.default_rng(seed)
    q = _safe_configuration(monitor, rng)
    safety = SafetyFilter(monitor)
    bodies = safety.self_collision
    direction = rng.normal(size=6)
    for _ in range(60):
        qd = (direction + 0.3 * rng.normal(size=6)) * speed
        checks = safety.exact_checks
        command = safety(q, qd, DT)
        q_next = q + command.qd * DT
        if safety.exact_checks == checks:  # the certificate vouched for it
            exact = monitor.clearance(q_next)
            assert exact.ground >= command.clearance.ground >= 0.0
            assert exact.base >= command.clearance.base >= 0.0
            assert bodies.minimum(q_next).distance >= 0.0
        if command.stopped:
            break
        q = q_next


def test_a_slow_motion_in_the_open_reuses_its_certificate(monitor):
    """Far from the ground, the base and itself, one exact check vouches for many periods."""
    q = np.array([np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])
    qd = np.full(6, 0.2)
    safety = SafetyFilter(monitor)
    for _ in range(20):
        command = safety(q, qd, DT)
        assert command.modified is False and command.stopped is False
        q = q + command.qd * DT
    assert safety.exact_checks == 1


def test_filter_passes_safe_commands_unchanged(monitor):
    """A command that stays clear is not touched."""
    q = np.array([np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])
    qd = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    command = SafetyFilter(monitor)(q, qd, DT)
    assert command.modified is False and command.stopped is False
    assert np.array_equal(command.qd, qd)
    assert command.clearance == monitor.clearance(q + qd * DT)


def test_seed_low_fly_is_held_above_ground():
    """A report case whose unfiltered seed motion goes below the ground stays above z = 0."""
    result = simulate(Scenario((1.3, 0.2, 0.2), (3.0, -2.0, 0.0)), mode="seed")
    assert result.filtered_periods > 0
    assert result.min_ground_clearance >= 0.0


def test_smallest_clearances_are_the_batch_minima(monitor, rng):
    """The record's smallest clearances equal the minima of every configuration's."""
    for _ in range(20):
        qs = rng.uniform(-np.pi, np.pi, (40, 6))
        ground, base = monitor.batch_clearance(qs)
        assert monitor.smallest_clearances(qs) == (ground.min(), base.min())


def test_random_walks_are_mostly_certified_and_every_certified_command_is_safe(monitor):
    """Over fixed random walks, most commands need no exact check, and none of those is
    unsafe."""
    certified = total = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        q = _safe_configuration(monitor, rng)
        safety = SafetyFilter(monitor)
        direction = rng.normal(size=6)
        for _ in range(40):
            checks = safety.exact_checks
            command = safety(q, direction + 0.3 * rng.normal(size=6), DT)
            q = q + command.qd * DT
            total += 1
            if safety.exact_checks == checks:
                certified += 1
                assert monitor.clearance(q).safe
                assert safety.self_collision.minimum(q).distance >= 0.0
            if command.stopped:
                break
    assert certified > total / 2


# --- commands into each obstacle: from 1 mm clear to 3 mm into it in one period ----------

SELF_FOLDED = np.array([1.08, -2.03, -0.49, 1.09, 0.39, -0.54])  # wrist_2 9 mm in the forearm
SELF_OPEN = SELF_FOLDED + np.array([0.0, 0.0, 0.0, -0.5, -0.5, 0.0])  # 5 mm apart
BASE_FOLDED = np.array([-0.62, -2.99, 2.65, 0.77, 2.16, 0.49])  # the plate 9 cm in the base
GROUND_DOWN = Q + np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])  # the plate 8 cm in the ground


def _obstacle(monitor, bodies, kind: str):
    """(a clearance function of q, a segment from clear to inside) for one obstacle."""
    if kind == "ground":
        return (lambda q: monitor.clearance(q).ground), (Q, GROUND_DOWN)
    if kind == "base":
        return (lambda q: monitor.clearance(q).base), (Q, BASE_FOLDED)
    return (lambda q: bodies.minimum(q).distance), (SELF_OPEN, SELF_FOLDED)


@pytest.mark.parametrize("kind", ["ground", "base", "self"])
def test_a_command_into_an_obstacle_is_projected_or_stopped(monitor, kind):
    """A command that would take the arm 3 mm into the ground, the base sphere or itself
    (from 1 mm clear) is changed: the arm ends the period clear of all three, or stops."""
    safety = SafetyFilter(monitor)
    bodies = safety.self_collision
    clearance, (clear, inside) = _obstacle(monitor, bodies, kind)
    q = on_segment(clear, inside, clearance, 1e-3)
    q_into = on_segment(clear, inside, clearance, -3e-3)
    assert monitor.clearance(q).safe and bodies.minimum(q).distance > 0.0
    command = safety(q, (q_into - q) / DT, DT)
    assert command.modified
    q_next = q + command.qd * DT
    if command.stopped:
        np.testing.assert_array_equal(command.qd, np.zeros(6))
    assert monitor.clearance(q_next).safe
    assert bodies.minimum(q_next).distance >= 0.0
    assert clearance(q_next) > clearance(q_into) + 2e-3  # held out of it, not just elsewhere


@pytest.mark.parametrize("kind", ["ground", "base", "self"])
def test_a_command_into_an_obstacle_is_projected_to_the_margin(monitor, kind):
    """The same commands are projected, not stopped: the nearest command that keeps the
    margin, so the arm ends the period at it (to the linearisation's error: 0.1 mm, 0.5 mm
    for a pair) and no farther; what the filter reports is what it measured there, after two
    exact checks (the command, the projection), and that measure certifies the arm held
    there in the next period."""
    safety = SafetyFilter(monitor)
    bodies = safety.self_collision
    clearance, (clear, inside) = _obstacle(monitor, bodies, kind)
    q = on_segment(clear, inside, clearance, 1e-3)
    q_into = on_segment(clear, inside, clearance, -3e-3)
    command = safety(q, (q_into - q) / DT, DT)
    assert command.modified and command.stopped is False
    q_next = q + command.qd * DT
    # the pair's witness points move along the links, so its linearisation errs more
    error = 5e-4 if kind == "self" else 1e-4
    assert clearance(q_next) >= 0.0 and abs(clearance(q_next) - safety.margin) <= error
    assert command.clearance == monitor.clearance(q_next)
    assert command.self_distance is None
    assert safety.exact_checks == 2
    held = safety(q_next, np.zeros(6), DT)
    assert not held.modified and safety.exact_checks == 2


@pytest.mark.parametrize("seed", range(3))
def test_the_projection_is_the_nearest_command_that_keeps_every_row(seed):
    """The filter's small QP, argmin |x - x0|^2 with A x >= b, against a general solver,
    on three coupled rows of which some bind."""
    rng = np.random.default_rng(seed)
    x0, A = rng.normal(size=6), rng.normal(size=(3, 6))
    b = A @ x0 + rng.uniform(-0.5, 1.0, 3)  # most rows violated at x0
    solved = scipy.optimize.minimize(
        lambda x: np.sum((x - x0) ** 2),
        x0,
        jac=lambda x: 2.0 * (x - x0),
        constraints=[{"type": "ineq", "fun": lambda x: A @ x - b, "jac": lambda x: A}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    x = _project(x0, A, b)
    assert np.all(A @ x >= b - 1e-9)
    np.testing.assert_allclose(x, solved.x, atol=1e-6)


# --- starting inside the arm itself: pushed out over several linearisations, or stopped ---


@pytest.mark.parametrize("depth", [1e-3, 5e-3])
def test_a_start_inside_the_arm_is_pushed_out(monitor, depth):
    """Held still 1 mm or 5 mm inside itself (wrist_2 in the forearm), the arm is moved
    apart within one period; 5 mm needs more than one linearisation of the pair (the
    filter aims higher each round) and still ends clear, not stopped."""
    safety = SafetyFilter(monitor)
    bodies = safety.self_collision
    q = on_segment(SELF_OPEN, SELF_FOLDED, lambda q: bodies.minimum(q).distance, -depth)
    command = safety(q, np.zeros(6), DT)
    assert command.modified and not command.stopped
    q_next = q + command.qd * DT
    assert bodies.minimum(q_next).distance >= 0.0
    assert monitor.clearance(q_next).safe
    assert command.clearance == monitor.clearance(q_next)
    assert command.self_distance is None
    rounds = safety.exact_checks - 1
    assert (rounds == 1) if depth < 2e-3 else (1 < rounds <= FILTER_ROUNDS)


def test_no_safe_command_found_stops_the_arm(monitor):
    """9 mm inside itself, no projection within FILTER_ROUNDS ends the period clear: the
    filter stops the arm (zero velocity), reports the clearances where it stands and the
    pair still touching, and certifies nothing, so the next command is checked exactly."""
    safety = SafetyFilter(monitor)
    bodies = safety.self_collision
    assert bodies.minimum(SELF_FOLDED).distance < -8e-3
    command = safety(SELF_FOLDED, np.full(6, 0.1), DT)
    assert command.stopped and command.modified
    assert command.qd.shape == (6,) and command.qd.dtype == np.float64
    np.testing.assert_array_equal(command.qd, np.zeros(6))
    assert command.clearance == monitor.clearance(SELF_FOLDED)
    assert command.self_distance is not None
    assert command.self_distance.distance < 0.0
    assert set(command.self_distance.pair) == {"forearm_link_0", "wrist_2_link_0"}
    assert safety.exact_checks == 1 + FILTER_ROUNDS
    safety(SELF_FOLDED, np.zeros(6), DT)
    assert safety.exact_checks > 1 + FILTER_ROUNDS  # no certificate was left by the stop


def test_the_revolved_base_bounds_every_base_pair_whatever_the_pan(monitor, rng):
    """10,000 random configurations: each base pair's distance to the revolved base is no
    more than its exact distance, and the same with the pan turned anywhere (coal's
    distances, to their tolerance: GJK's, some 1e-6 of the larger ones, far inside
    REVOLVED_MARGIN)."""
    safety = SafetyFilter(monitor)
    bodies, revolved = safety.self_collision, safety._revolved
    assert len(revolved.pairs) > 0 and not revolved.rates[:, 0].any()
    qs = rng.uniform(-np.pi, np.pi, (10_000, 6))
    turned = qs.copy()
    turned[:, 0] = rng.uniform(-np.pi, np.pi, len(qs))
    placements = bodies.placements_at(qs)[1]
    turned_placements = bodies.placements_at(turned)[1]
    every = np.ones(len(revolved.pairs), dtype=bool)
    for k in range(len(qs)):
        around = revolved_distances(revolved, bodies, placements[k], every)
        exact = bodies.pair_distances(
            np.broadcast_to(placements[k], (len(revolved.pairs), *placements[k].shape)),
            revolved.pairs,
        )
        assert np.all(around <= np.maximum(exact, 0.0) + 1e-5)
        turned_around = revolved_distances(revolved, bodies, turned_placements[k], every)
        np.testing.assert_allclose(turned_around, around, atol=1e-5)


def test_a_swing_of_the_pan_by_the_base_is_certified_and_safe(monitor):
    """The arm's upper arm close over the base, the pan swinging fast: the pan-free bound
    lets most periods through without an exact check, and every one it lets through is
    clear of the base."""
    safety = SafetyFilter(monitor)
    bodies = safety.self_collision
    q = Q.copy()  # the upper arm 19 mm over the base, whatever the pan
    base_pair = safety._revolved.pairs
    qd = np.array([3.0, 0.05, 0.0, 0.0, 0.0, 0.0])
    periods = 300
    for _ in range(periods):
        checks = safety.exact_checks
        command = safety(q, qd, DT)
        assert not command.modified
        q = q + command.qd * DT
        if safety.exact_checks == checks:
            placements = bodies.placements_at(q[None])[1]
            exact = bodies.pair_distances(
                np.broadcast_to(placements[0], (len(base_pair), *placements[0].shape)), base_pair
            )
            assert exact.min() >= 0.0
    assert safety.exact_checks < periods / 10


def test_exact_checks_taken_ahead_cover_steady_motions_with_fewer_checks(monitor, monkeypatch):
    """A steady motion past the base and over the ground: checked ahead along the command,
    the filter lets the same commands through with fewer exact checks, and every command it
    lets through on a certificate is safe where it leads."""
    from flyswatter.safety import safety_filter

    qd = np.array([0.5, 1.0, -1.5, 1.0, 0.5, 0.5])
    checks = {}
    for ahead in (0, safety_filter.AHEAD_PERIODS):
        monkeypatch.setattr(safety_filter, "AHEAD_PERIODS", ahead)
        safety = SafetyFilter(monitor)
        q = Q.copy()
        for _ in range(400):
            before = safety.exact_checks
            command = safety(q, qd, DT)
            assert not command.modified
            q = q + command.qd * DT
            if safety.exact_checks == before:
                assert monitor.clearance(q).safe
                assert safety.self_collision.minimum(q).distance >= 0.0
        checks[ahead] = safety.exact_checks
    assert checks[0] > 10 and checks[safety_filter.AHEAD_PERIODS] < checks[0]
