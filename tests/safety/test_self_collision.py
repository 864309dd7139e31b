"""Self-collision: the pairs, the capsule broad phase, the hull distances and their bounds."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
import scipy.spatial

from flyswatter.config import UR10, SeedConfig
from flyswatter.model import geometry, ur_kinematics
from flyswatter.model.robot import HANDLE_NAME, PLATE_NAME
from flyswatter.safety import self_collision
from flyswatter.safety.excluded_pairs import CONSTANT_PAIRS
from flyswatter.safety.pair_bounds import DisplacementRates
from flyswatter.safety.self_collision import (
    EPISODE_SPREAD,
    SelfCollision,
    _convex,
)
from reference import distances as reference
from reference.self_collision import segment_segment_distance


@pytest.fixture
def bodies(robot) -> SelfCollision:
    """The session's robot's bodies, built anew for each test (a fraction of a second
    once the meshes are loaded): every test then runs the constructor, whose hulls,
    capsules and rates it checks, and a mutation run credits a function only to the
    tests during which it runs."""
    return SelfCollision(robot)


def _random_placements(bodies, rng, n=40):
    qs = rng.uniform(UR10.position_lower, UR10.position_upper, (n, 6))
    return qs, bodies.placements(ur_kinematics.link_placements(qs))


def test_segment_distance_matches_coal_capsules(rng):
    """The reference segment-segment distance (the compiled capsule distances equal it,
    test_self_collision_compiled.py) is coal's capsule distance plus radii."""
    a = rng.normal(size=(50, 3))
    b = a + rng.normal(size=(50, 3))
    c = rng.normal(size=(50, 3))
    d = c + rng.normal(size=(50, 3)) * rng.choice([0.0, 1.0], size=(50, 1))  # some points
    ours = segment_segment_distance(a, b, c, d)
    for k in range(50):
        ref = _coal_segment_distance(a[k], b[k], c[k], d[k])
        assert ours[k] == pytest.approx(ref, abs=1e-6)


def _coal_segment_distance(a, b, c, d):
    """coal's distance between two thin capsules along the segments, plus their radii."""
    radius = 1e-3

    def capsule(p, q):
        length = float(np.linalg.norm(q - p))
        z = (q - p) / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
        x = np.cross(z, [1.0, 0.0, 0.0])
        if np.linalg.norm(x) < 1e-6:
            x = np.cross(z, [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
        return coal.Capsule(radius, length), coal.Transform3s(R, 0.5 * (p + q))

    (s1, t1), (s2, t2) = capsule(a, b), capsule(c, d)
    result = coal.DistanceResult()
    return coal.distance(s1, t1, s2, t2, coal.DistanceRequest(), result) + 2 * radius


def test_capsules_and_separating_bounds_never_exceed_the_hull_distance(bodies, rng):
    """Both broad-phase bounds are at most coal's exact hull distance, for every pair."""
    _, placements = _random_placements(bodies, rng)
    capsules = bodies.capsule_distances(placements)
    pairs = np.arange(len(bodies.pairs))
    directions = rng.normal(size=(len(placements), len(pairs), 3))
    directions /= np.linalg.norm(directions, axis=2, keepdims=True)
    separating = bodies.separating_bounds(placements, pairs, directions)
    for n in range(len(placements)):
        for p in pairs:
            exact = bodies.pair_distance(placements[n], int(p))
            assert capsules[n, p] <= exact + 1e-9
            assert separating[n, p] <= exact + 1e-9


def test_separating_bound_is_tight_along_the_witness_direction(bodies, rng):
    """Along the nearest points' direction the separating bound is the distance, for a
    batch of configurations and every pair, overlapping or not: to GJK's tolerance for
    the meshes' hulls and the plate's box, and to the handle's polygon (its points
    circumscribe the cylinder coal measures) for the handle."""
    qs, placements = _random_placements(bodies, rng, 20)
    pairs = np.arange(len(bodies.pairs))
    exact = np.empty((len(qs), len(pairs)))
    directions = np.empty((len(qs), len(pairs), 3))
    for n in range(len(qs)):
        for p in pairs:
            exact[n, p], directions[n, p] = bodies.witness_direction(placements[n], int(p))
    assert (exact < 0.0).any() and (exact > 0.0).any()
    bound = bodies.separating_bounds(placements, pairs, directions)
    handle = bodies.names.index(HANDLE_NAME)
    cylinder = bodies.shapes[handle]
    polygon = cylinder.radius * (1.0 / np.cos(np.pi / 16) - 1.0)  # [m]
    slack = np.where((bodies.pairs == handle).any(axis=1), polygon, 0.0) + 1e-6
    assert np.all(bound <= exact + 1e-9)
    assert np.all(bound >= exact - slack)


def test_hull_distance_is_at_most_the_mesh_distance(robot, bodies, rng):
    """The hulls contain the URDF meshes: their distance never exceeds Pinocchio's
    mesh-to-mesh distance (computeDistances on the collision model)."""
    model, collision = robot.model, robot.collision_model
    geometry_model = pin.GeometryModel()
    for obj in collision.geometryObjects:
        geometry_model.addGeometryObject(obj)
    index = {obj.name: k for k, obj in enumerate(collision.geometryObjects)}
    for a, b in bodies.pairs[:6]:
        geometry_model.addCollisionPair(
            pin.CollisionPair(index[bodies.names[a]], index[bodies.names[b]])
        )
    data = pin.GeometryData(geometry_model)
    qs, placements = _random_placements(bodies, rng, 5)
    for n, q in enumerate(qs):
        pin.computeDistances(model, robot.data, geometry_model, data, q)
        for k, result in enumerate(data.distanceResults):
            mesh = result.min_distance
            hull = bodies.pair_distance(placements[n], k)
            assert hull <= mesh + 1e-6


def test_excluded_neighbour_pairs_do_not_depend_on_the_configuration(bodies, rng):
    """wrist_2 against the handle and the plate: the same distance at every configuration
    (joint 6 turns the swatter about its own axis), so the pair is left out."""
    names = bodies.names
    everything = SelfCollision.__new__(SelfCollision)
    everything.__dict__.update(bodies.__dict__)
    for pair in CONSTANT_PAIRS:
        a, b = names.index(pair[0]), names.index(pair[1])
        everything.pairs = np.array([[a, b]])
        measured = reference.Distances(everything)  # coal's distance of the left-out pair
        _, placements = _random_placements(bodies, rng, 30)
        d = [measured.pair_distance(placements[n], 0) for n in range(30)]
        assert max(d) - min(d) < 1e-4  # GJK tolerance
        assert min(d) > 0.02


def test_start_pose_keeps_the_self_margin(bodies):
    """The report's home pose is 1.8 cm from itself: precise plans may start there."""
    distance = bodies.minimum(np.array(SeedConfig().home_positive_y)).distance
    assert 0.01 < distance < 0.03


def test_reach_bounds_every_point_speed(bodies, rng):
    """A body point moves no faster than sum_i reach[k, i] |qd_i| (random states)."""
    qs, placements = _random_placements(bodies, rng, 20)
    qd = rng.uniform(-3.0, 3.0, qs.shape)
    eps = 1e-7
    later = bodies.placements(ur_kinematics.link_placements(qs + eps * qd))
    for k in range(len(bodies.names)):
        corners = bodies.vertices[k]
        now = (
            np.einsum("nij,vj->nvi", placements[:, k, :3, :3], corners)
            + placements[:, k, None, :3, 3]
        )
        then = np.einsum("nij,vj->nvi", later[:, k, :3, :3], corners) + later[:, k, None, :3, 3]
        speed = np.linalg.norm(then - now, axis=2).max(axis=1) / eps
        bound = np.abs(qd) @ bodies.reach[k, 1:]
        assert np.all(speed <= bound + 1e-6)


def test_episode_minimum_is_within_its_spread_below_the_exact_minimum(bodies, rng):
    """A record with a held, jittering arm: the minimum is never above the exact one
    and at most EPISODE_SPREAD below it."""
    start = np.array(SeedConfig().home_positive_y)
    moving = start + np.linspace(0.0, 1.0, 60)[:, None] * rng.normal(scale=0.6, size=6)
    held = moving[-1] + rng.normal(scale=1e-7, size=(200, 6))  # a servo holding the arm
    qs = np.vstack([moving, held, moving[::-1]])
    placements = bodies.placements(ur_kinematics.link_placements(qs))
    exact = min(
        bodies.pair_distance(placements[n], p)
        for n in range(len(qs))
        for p in range(len(bodies.pairs))
    )
    found = bodies.episode_minimum(qs)
    assert exact - EPISODE_SPREAD <= found <= exact


def _pressed_together(bodies, placements, pair, depth):
    """The placements with the pair's first body moved against the second, along their
    witness direction, until the hulls overlap by ``depth`` [m] (0: just touching).

    The contact is found by bisection on the sign of coal's distance; ``depth`` is then
    added along the same line.
    """
    a = bodies.pairs[pair][0]
    start, direction = bodies.witness_direction(placements, pair)
    towards = placements[a, :3, :3] @ direction

    def moved(s):
        out = placements.copy()
        out[a, :3, 3] -= s * towards
        return out

    clear, overlapping = 0.0, start + 0.01
    assert bodies.pair_distance(moved(overlapping), pair) < 0.0
    for _ in range(60):
        middle = 0.5 * (clear + overlapping)
        if bodies.pair_distance(moved(middle), pair) > 0.0:
            clear = middle
        else:
            overlapping = middle
    return moved(overlapping + depth)


def _nearest_points(bodies, placements, pair):
    """coal's nearest points of a pair (its Python API: the reference) [m, world]."""
    measured = reference.Distances(bodies)
    measured.pair_distance(placements, pair)
    return measured.witnesses()


@pytest.mark.parametrize("depth", [0.0, 1e-8, 1e-7, 3e-7, 1e-6, 3e-6, 1e-5, 1e-4])
def test_witness_direction_separates_touching_and_barely_overlapping_bodies(bodies, depth):
    """At and just past contact the direction still points from the second body to the
    first: moving the first body along it separates the pair. Where coal's nearest points
    coincide (a contact too shallow for it to resolve), it is the direction between the
    bodies' origins."""
    q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])
    clear = bodies.placements(ur_kinematics.link_placements(q[None]))[0]
    step = 1e-3  # [m]
    coincident = 0
    for pair in (0, 6, 21):  # base-upper arm, base-plate, forearm-plate
        a, b = bodies.pairs[pair]
        placements = _pressed_together(bodies, clear, pair, depth)
        distance, direction = bodies.witness_direction(placements, pair)
        first, second = _nearest_points(bodies, placements, pair)
        assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-12)
        assert distance <= 0.0
        apart = placements.copy()
        apart[a, :3, 3] += step * (placements[a, :3, :3] @ direction)
        assert bodies.pair_distance(apart, pair) - distance > 0.5 * step
        if np.linalg.norm(first - second) < 1e-9:
            coincident += 1
            centres = placements[a, :3, 3] - placements[b, :3, 3]
            expected = placements[a, :3, :3].T @ centres / np.linalg.norm(centres)
            assert np.allclose(direction, expected, atol=1e-12)
    if depth <= 1e-7:
        assert coincident == 3  # coal reports the contact as a touch


def _world_points(placements, vertices):
    """(N, V, 3) the vertices (V, 3) of one object placed at (N, 4, 4) [m]."""
    return np.einsum("nij,vj->nvi", placements[:, :3, :3], vertices) + placements[:, None, :3, 3]


def test_placements_from_geometry_equal_the_closed_form_ones(bodies, rng):
    """The objects placed from Pinocchio's geometry placements (the robot's own model)
    and from the closed-form link placements agree."""
    qs, placements = _random_placements(bodies, rng, 10)
    for n, q in enumerate(qs):
        from_geometry = bodies.placements_from_geometry(bodies.robot.geometry_placements(q))
        assert np.allclose(from_geometry, placements[n], atol=1e-9)


def test_reach_is_the_chain_length_plus_the_extent(bodies, robot):
    """reach[k, i]: the joint placements' lengths from joint i to the object's joint, plus
    the object's farthest point from its joint; zero for joints that do not carry the
    object (and column 0, no joint)."""
    model, collision = robot.model, robot.collision_model
    lengths = [np.linalg.norm(model.jointPlacements[j].translation) for j in range(7)]
    for k, name in enumerate(bodies.names):
        obj = collision.geometryObjects[collision.getGeometryId(name)]
        joint = int(obj.parentJoint)
        assert bodies.joints[k] == joint
        local = bodies.vertices[k] @ obj.placement.rotation.T + obj.placement.translation
        extent = np.linalg.norm(local, axis=1).max()
        expected = np.zeros(7)
        for i in range(1, joint + 1):
            expected[i] = sum(lengths[i + 1 : joint + 1]) + extent
        assert np.allclose(bodies.reach[k], expected, atol=1e-12)


def test_reach_bounds_the_motion_of_every_point(bodies, rng):
    """No hull vertex moves farther than reach @ |dq| for a joint displacement dq (each
    joint alone, and all together), from random configurations."""
    qs, placements = _random_placements(bodies, rng, 30)
    displacements = [np.eye(6)[i] * rng.uniform(-0.5, 0.5, (len(qs), 1)) for i in range(6)]
    displacements.append(rng.uniform(-0.5, 0.5, qs.shape))
    for dq in displacements:
        later = bodies.placements(ur_kinematics.link_placements(qs + dq))
        for k in range(len(bodies.names)):
            vertices = bodies.vertices[k]
            moved = _world_points(later[:, k], vertices) - _world_points(placements[:, k], vertices)
            distance = np.linalg.norm(moved, axis=2).max(axis=1)
            assert np.all(distance <= np.abs(dq) @ bodies.reach[k, 1:] + 1e-12)


def test_pair_rates_bound_the_relative_motion_of_each_pair(bodies, rng):
    """A pair's bodies move one against the other (the second's vertices seen from the
    first, or the other way round) by no more than pair_rates @ |dq|; the joints
    outside the pair's span move them not at all, and their rates are zero."""
    qs, placements = _random_placements(bodies, rng, 30)
    dq = rng.uniform(-0.5, 0.5, qs.shape)
    later = bodies.placements(ur_kinematics.link_placements(qs + dq))
    for p, (a, b) in enumerate(bodies.pairs):
        low, high = (a, b) if bodies.joints[a] <= bodies.joints[b] else (b, a)
        span = np.zeros(6, dtype=bool)
        span[bodies.joints[low] : bodies.joints[high]] = True  # joints low+1 .. high
        assert np.all(bodies.pair_rates[p, ~span] == 0.0)
        assert np.all(bodies.pair_rates[p, span] > 0.0)

        def seen_from_low(M, high=high, low=low):
            return _world_points(np.linalg.inv(M[:, low]) @ M[:, high], bodies.vertices[high])

        relative = np.linalg.norm(seen_from_low(later) - seen_from_low(placements), axis=2)
        assert np.all(relative.max(axis=1) <= np.abs(dq) @ bodies.pair_rates[p] + 1e-12)
        outside = bodies.placements(ur_kinematics.link_placements(qs + dq * ~span))
        assert np.allclose(seen_from_low(outside), seen_from_low(placements), atol=1e-9)


def test_capsules_contain_every_hull_vertex(bodies):
    """Every vertex of an object's hull is within its capsule (own frame)."""
    for k in range(len(bodies.names)):
        (start, end), radius = bodies.capsules[k], bodies.capsule_radii[k]
        vertices = bodies.vertices[k]
        distance = geometry.point_segment_distance(vertices, start, end)
        assert np.all(distance <= radius + 1e-12)


def test_plate_hull_is_its_box(bodies):
    """The plate is a box: its hull's vertices are the box's eight corners."""
    k = bodies.names.index(PLATE_NAME)
    box = bodies.shapes[k]
    assert isinstance(box, coal.Box)
    half = np.asarray(box.halfSide)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    vertices = bodies.vertices[k]
    assert len(vertices) == 8
    assert np.allclose(np.sort(vertices, axis=0), np.sort(corners, axis=0), atol=1e-15)
    assert {tuple(v) for v in vertices} == {tuple(c) for c in corners}


def test_handle_hull_contains_its_cylinder(bodies):
    """The handle is a cylinder (coal measures the cylinder itself): the hull of its points
    contains both end circles, and is no more than 2 % wider."""
    k = bodies.names.index(HANDLE_NAME)
    cylinder = bodies.shapes[k]
    assert isinstance(cylinder, coal.Cylinder)
    r, h = cylinder.radius, cylinder.halfLength
    vertices = bodies.vertices[k]
    hull = scipy.spatial.ConvexHull(vertices)
    angles = np.linspace(0.0, 2.0 * np.pi, 721)
    circle = np.c_[r * np.cos(angles), r * np.sin(angles)]
    for z in (-h, h):
        rim = np.c_[circle, np.full(len(angles), z)]
        assert np.all(rim @ hull.equations[:, :3].T + hull.equations[:, 3] <= 1e-12)
    assert np.all(np.linalg.norm(vertices[:, :2], axis=1) <= 1.02 * r)
    assert np.allclose(np.abs(vertices[:, 2]), h)


def test_unsupported_collision_shapes_are_refused():
    """Only meshes, boxes and cylinders have hulls here: any other shape is an error
    that names it."""
    with pytest.raises(TypeError, match="unsupported collision shape Sphere"):
        _convex(coal.Sphere(0.1))


def test_displacement_rates_are_the_reach_without_the_pan_joint(bodies, rng):
    """DisplacementRates.of: the ground and base rows are the objects' reach with the pan
    column zero, the pairs' rows their pair_rates. They bound what they are for: an
    object's height change and the plate's and handle's change of distance from the base
    (the origin, on the pan axis), which the pan joint alone leaves unchanged."""
    names = ["upper_arm_link_0", "wrist_3_link_0", PLATE_NAME, HANDLE_NAME]
    rates = DisplacementRates.of(bodies, names)
    index = [bodies.names.index(name) for name in names]
    assert np.all(rates.ground[:, 0] == 0.0) and np.all(rates.base[:, 0] == 0.0)
    assert np.array_equal(rates.ground[:, 1:], bodies.reach[index, 2:])
    swatter = [bodies.names.index(PLATE_NAME), bodies.names.index(HANDLE_NAME)]
    assert np.array_equal(rates.base[:, 1:], bodies.reach[swatter, 2:])
    assert np.array_equal(rates.pairs, bodies.pair_rates)
    qs, placements = _random_placements(bodies, rng, 30)
    pan = np.zeros_like(qs)
    pan[:, 0] = rng.uniform(-2.0, 2.0, len(qs))
    for dq in (rng.uniform(-0.5, 0.5, qs.shape), pan):
        later = bodies.placements(ur_kinematics.link_placements(qs + dq))
        for rows, objects, measure in (
            (rates.ground, index, lambda x: x[..., 2]),
            (rates.base, swatter, lambda x: np.linalg.norm(x, axis=-1)),
        ):
            for row, k in zip(rows, objects, strict=True):
                before = measure(_world_points(placements[:, k], bodies.vertices[k]))
                after = measure(_world_points(later[:, k], bodies.vertices[k]))
                assert np.all(np.abs(after - before).max(axis=1) <= np.abs(dq) @ row + 1e-9)


def _hull_signed_distance(vertices, point):
    """The signed distance [m] from a point to the convex hull of vertices (own frame):
    the distance to the nearest of the hull's triangles, negative inside."""
    hull = scipy.spatial.ConvexHull(vertices)
    a, b, c = (vertices[hull.simplices[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    height = np.einsum("ti,ti->t", point - a, normal)
    foot = point - height[:, None] * normal
    inside = np.ones(len(a), dtype=bool)  # the foot within the triangle: on each edge's inner side
    for p, q in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ti,ti->t", np.cross(q - p, foot - p), normal) >= 0.0
    edges = np.min(
        [geometry.point_segment_distance(point, p, q) for p, q in ((a, b), (b, c), (c, a))],
        axis=0,
    )
    distance = np.where(inside, np.abs(height), edges).min()
    outside = np.any(hull.equations[:, :3] @ point + hull.equations[:, 3] > 0.0)
    return float(distance if outside else -distance)


def _cylinder_signed_distance(radius, half_length, point):
    """The signed distance [m] from a point to a cylinder about z (own frame)."""
    radial = np.hypot(point[0], point[1]) - radius
    axial = abs(point[2]) - half_length
    if radial <= 0.0 and axial <= 0.0:
        return float(max(radial, axial))
    return float(np.hypot(max(radial, 0.0), max(axial, 0.0)))


def test_ball_distance_is_the_distance_from_the_point_to_the_hull(bodies, rng):
    """ball_distance from points inside (negative: minus the depth), near and far from
    each object placed anywhere, against the hull's (the meshes, the plate's box) or the
    cylinder's signed distance."""
    for k in range(len(bodies.names)):
        rotation = pin.Quaternion(rng.normal(size=4)).normalized().matrix()
        placement = np.eye(4)
        placement[:3, :3], placement[:3, 3] = rotation, rng.normal(scale=0.5, size=3)
        vertices = bodies.vertices[k]
        middle = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
        directions = rng.normal(size=(4, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        size = np.linalg.norm(vertices - middle, axis=1).max()
        local = [middle, *(middle + directions * size * np.array([[0.3], [1.1], [1.5], [3.0]]))]
        shape = bodies.shapes[k]
        for point in local:
            if isinstance(shape, coal.Cylinder):
                expected = _cylinder_signed_distance(shape.radius, shape.halfLength, point)
            else:
                expected = _hull_signed_distance(vertices, point)
            centre = rotation @ point + placement[:3, 3]
            found = bodies.ball_distance(placement, k, centre)
            assert found == pytest.approx(expected, abs=1e-6)
        assert bodies.ball_distance(placement, k, placement[:3, :3] @ middle + placement[:3, 3]) < 0


def test_witness_direction_is_the_distance_gradient(bodies, rng):
    """The direction is that of coal's nearest points (from the second body to the first;
    swapped for an overlap), and moving the first body along it by e changes the
    distance by e: the gradient of the signed distance, for separated and overlapping
    pairs alike."""
    qs, placements = _random_placements(bodies, rng, 20)
    step = 1e-4  # [m]
    overlapping = 0
    for n in range(len(qs)):
        for p, (a, _) in enumerate(bodies.pairs):
            distance, direction = bodies.witness_direction(placements[n], p)
            first, second = _nearest_points(bodies, placements[n], p)
            assert distance == bodies.pair_distance(placements[n], p)
            world = placements[n, a, :3, :3] @ direction
            gap = (first - second) / np.linalg.norm(first - second)
            assert np.allclose(world, gap if distance > 0.0 else -gap, atol=1e-12)
            moved = placements[n].copy()
            moved[a, :3, 3] += step * world
            assert bodies.pair_distance(moved, p) - distance == pytest.approx(step, abs=1e-7)
            overlapping += distance < 0.0
    assert overlapping > 0


def test_nearest_counts_only_pairs_strictly_below(bodies):
    """nearest(below=d): None unless some pair is nearer than d, else the nearest pair,
    its distance and its witnesses; the same from q or from the placements."""
    q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])
    placements = bodies.placements(ur_kinematics.link_placements(q[None]))[0]
    distances = [bodies.pair_distance(placements, p) for p in range(len(bodies.pairs))]
    p = int(np.argmin(distances))
    d = distances[p]
    assert bodies.nearest(q, below=d) is None
    assert bodies.nearest(placements=placements, below=d - 0.01) is None
    for near in (
        bodies.nearest(q, below=np.nextafter(d, np.inf)),
        bodies.nearest(placements=placements),
        bodies.minimum(q),
    ):
        assert near.distance == d
        assert near.pair == (bodies.names[bodies.pairs[p][0]], bodies.names[bodies.pairs[p][1]])
        assert np.linalg.norm(near.witness[0] - near.witness[1]) == pytest.approx(abs(d))


HOME = np.array(SeedConfig().home_positive_y)  # wrist_3 at 0; the forearm-wrist_2 pair nearest


def _step_bound(bodies, qs):
    """Each step's bound on how far any pair's bodies moved one against the other [m]."""
    return (np.abs(np.diff(qs, axis=0)) @ bodies.pair_rates.T).max(axis=1)


def _exact_minimum(bodies, qs):
    """The brute-force smallest hull distance over every pair and configuration [m]."""
    placements = bodies.placements(ur_kinematics.link_placements(qs))
    return min(
        bodies.pair_distance(placements[n], p)
        for n in range(len(qs))
        for p in range(len(bodies.pairs))
    )


def test_episode_minimum_of_no_configuration_is_infinite(bodies):
    """An empty record has no distance: +inf, below which every record's minimum lies."""
    assert bodies.episode_minimum(np.empty((0, 6))) == np.inf


def test_episode_minimum_is_exact_for_exact_repeats_and_distinct_states(bodies):
    """Repeats lower nothing; configurations that moved apart are each measured exactly,
    the first and the last included."""
    d = bodies.minimum(HOME).distance
    far = HOME + np.array([0.0, 0.0, 0.0, 0.4, 0.0, 0.0])
    assert bodies.minimum(far).distance > d + 1e-4
    assert bodies.episode_minimum(HOME) == d
    assert bodies.episode_minimum(np.stack([HOME] * 3)) == d
    assert bodies.episode_minimum(np.stack([HOME, far])) == d
    assert bodies.episode_minimum(np.stack([far, HOME])) == d
    assert bodies.episode_minimum(np.stack([far, HOME, far, HOME])) == d


def test_episode_minimum_lowers_a_representative_by_its_near_repeats_bound(bodies):
    """A configuration stands for the near-repeats that follow it: its distances are
    lowered by their summed step bound, at the start of a record, after a move, and
    when the same representative comes back exactly."""
    d = bodies.minimum(HOME).distance
    far = HOME + np.array([0.0, 0.0, 0.0, 0.4, 0.0, 0.0])
    jitter = np.array([1e-7, -2e-7, 1e-7, 3e-7, -1e-7, 2e-7])
    near = np.stack([HOME, HOME + jitter, HOME - jitter])
    spread = _step_bound(bodies, near).sum()
    assert 0.0 < spread <= EPISODE_SPREAD
    for qs in (near, np.vstack([far, near]), np.vstack([near, far, HOME])):
        found = bodies.episode_minimum(qs)
        assert found == pytest.approx(d - spread, abs=1e-15)
        assert _exact_minimum(bodies, qs) - EPISODE_SPREAD <= found


def test_episode_minimum_stands_for_a_step_of_exactly_the_spread(bodies):
    """A step whose bound is exactly EPISODE_SPREAD is still stood for (lowered by
    it). Turning wrist_3 from 0 keeps the step exact, so that its bound can be made
    exactly the spread."""
    rate = bodies.pair_rates[:, 5].max()
    turn = EPISODE_SPREAD / rate
    later = HOME.copy()
    for _ in range(20):
        later[5] = turn
        bound = _step_bound(bodies, np.stack([HOME, later]))[0]
        if bound == EPISODE_SPREAD:
            break
        turn = np.nextafter(turn, np.inf if bound < EPISODE_SPREAD else -np.inf)
    assert bound == EPISODE_SPREAD
    found = bodies.episode_minimum(np.stack([HOME, later]))
    assert found == bodies.minimum(HOME).distance - EPISODE_SPREAD


def test_episode_minimum_follows_a_slow_approach(bodies):
    """Steps each within EPISODE_SPREAD add up: a slow approach (wrist_1 turning by
    10 mrad in 1,000 steps, wrist_3 closing on the forearm by over 50 spreads) is not
    stood for by its start."""
    start = np.array([1.53, 0.27, -1.88, 0.24, -2.63, -4.7])
    qs = start + np.linspace(0.0, 0.01, 1001)[:, None] * np.eye(6)[3]
    assert _step_bound(bodies, qs).max() < EPISODE_SPREAD
    ends = [bodies.minimum(q).distance for q in (qs[0], qs[-1])]
    assert ends[1] < ends[0] - 50 * EPISODE_SPREAD
    exact = min(bodies.minimum(q).distance for q in qs)
    assert exact - EPISODE_SPREAD <= bodies.episode_minimum(qs) <= exact


def test_episode_minimum_keeps_its_rules_at_a_coarse_spread(bodies, monkeypatch):
    """With a spread of 10 cm (far coarser than the capsules' slack) the representative's
    lowering and the branch and bound are still exact: the result is the representative's
    distance less its near-repeat's bound, below a distinct state at the same distance."""
    spread = 0.1
    monkeypatch.setattr(self_collision, "EPISODE_SPREAD", spread)
    wrist = HOME + np.array([0.0, 0.0, 0.0, 0.06 / bodies.pair_rates[:, 3].max(), 0.0, 0.0])
    turned = HOME + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # not the nearest pair's joint
    qs = np.stack([HOME, wrist, turned])
    bounds = _step_bound(bodies, qs)
    assert bounds[0] <= spread < bounds[1]
    d = bodies.minimum(HOME).distance
    assert bodies.minimum(turned).distance == d
    found = bodies.episode_minimum(qs)
    assert found == pytest.approx(d - bounds[0], abs=1e-15)
    assert _exact_minimum(bodies, qs) - spread <= found
