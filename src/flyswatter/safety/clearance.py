"""Clearance of the arm from the ground and of the swatter from the base.

SPEC.md: no collision geometry of the arm or swatter below the ground
(z = 0), and the swatter outside the base sphere. Both are measured exactly
on the collision geometry of the model:

* a mesh's lowest point is the lowest vertex of its convex hull, so each
  link's hull vertices are kept once and transformed per query;
* the handle (a cylinder) and the plate (a box) have closed forms.

The simulator passes every command through :class:`SafetyFilter` (no input
may drive the arm into the ground or its base): a command that keeps every
clearance non-negative over the period goes through unchanged; otherwise the
filter finds the nearest joint velocity that does (a velocity damper on the
offending points, as in collision-avoidance limits of differential IK), and
only if none is found stops the arm (a protective stop).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.spatial

from flyswatter.model import geometry, ur_kinematics
from flyswatter.model.robot import HANDLE_NAME, PLATE_NAME, SwatterRobot
from flyswatter.safety.self_collision import DisplacementRates, SelfCollision, SelfDistance

SAFETY_MARGIN = 5e-4  # [m]: the filter aims this far above the ground / outside the base
SELF_WATCH_DISTANCE = 0.05  # [m]: the filter linearises the nearest pair nearer than this
# [m]: an exact check measures the nearest pair's distance up to this (a certificate's slack)
CERTIFIED_SELF_DISTANCE = 0.05
FILTER_ROUNDS = 6  # re-linearisations before the filter gives up and stops the arm
DUAL_ITERATIONS = 200  # Hildreth sweeps of the small projection QP
GROUND_EXEMPT = ("base_link_0",)  # stands on the ground by design
IGNORED = ("ee_link_0",)  # a 1 cm placeholder box inside wrist_3


@dataclass(frozen=True)
class Clearance:
    """Clearances at one configuration [m]; negative means penetration.

    Attributes:
        ground: height of the lowest point of the arm and swatter.
        base: distance from the swatter to the base sphere's surface.
        lowest: name of the collision object that is lowest.
    """

    ground: float
    base: float
    lowest: str

    @property
    def safe(self) -> bool:
        """Nothing below the ground, the swatter out of the base sphere."""
        return self.ground >= 0.0 and self.base >= 0.0


class ClearanceMonitor:
    """Ground and base clearance of a :class:`SwatterRobot`'s collision model."""

    def __init__(self, robot: SwatterRobot) -> None:
        self.robot = robot
        world = robot.world
        self.base_radius = world.base_radius
        self.plate_half_extents = world.plate_half_extents
        self.handle_half_length = world.handle_length / 2
        self.handle_radius = world.handle_radius
        names = [g.name for g in robot.collision_model.geometryObjects]
        self.plate_index = names.index(PLATE_NAME)
        self.handle_index = names.index(HANDLE_NAME)
        # (index, name, hull vertices in the object's frame) of every mesh checked.
        self.meshes: list[tuple[int, str, np.ndarray]] = []
        for index, obj in enumerate(robot.collision_model.geometryObjects):
            if obj.name in GROUND_EXEMPT + IGNORED or index in (
                self.plate_index,
                self.handle_index,
            ):
                continue
            vertices = np.asarray(obj.geometry.vertices())
            hull = scipy.spatial.ConvexHull(vertices)
            self.meshes.append((index, obj.name, vertices[hull.vertices].copy()))
        corners = np.array(
            [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float
        )
        self.plate_corners = corners * self.plate_half_extents
        # For batch queries on the closed-form kinematics: each mesh's hull vertices
        # in its URDF link frame, and the swatter's placements in tool0.
        model = robot.model
        objects = robot.collision_model.geometryObjects
        # (name, link frame, hull vertices, bounding-sphere centre, radius), link frame [m]
        self.link_hulls: list[tuple[str, str, np.ndarray, np.ndarray, float]] = []
        # (link frame, centre, radius) of a ball inside each hull [m]
        self.inner_balls: list[tuple[str, np.ndarray, float]] = []
        for index, name, vertices in self.meshes:
            obj = objects[index]
            frame = model.frames[obj.parentFrame]
            M_link_obj = frame.placement.inverse() * obj.placement
            local = vertices @ M_link_obj.rotation.T + M_link_obj.translation
            centre = 0.5 * (local.min(axis=0) + local.max(axis=0))
            radius = float(np.linalg.norm(local - centre, axis=1).max())
            self.link_hulls.append((name, frame.name, local, centre, radius))
            # a ball inside the hull: around the vertex centroid, as far as the nearest facet
            inner = local.mean(axis=0)
            facets = scipy.spatial.ConvexHull(local).equations  # n . x + offset <= 0 inside
            inner_radius = float(-(facets[:, :3] @ inner + facets[:, 3]).max())
            self.inner_balls.append((frame.name, inner, max(inner_radius, 0.0)))
        tool0 = model.frames[robot.tool0_frame_id]
        plate = objects[self.plate_index]
        handle = objects[self.handle_index]
        self.M_tool0_plate = (tool0.placement.inverse() * plate.placement).homogeneous
        self.M_tool0_handle = (tool0.placement.inverse() * handle.placement).homogeneous

    def critical_points(
        self, q: np.ndarray
    ) -> tuple[list[tuple[int, np.ndarray, float]], tuple[int, np.ndarray, np.ndarray, float]]:
        """The points that set the clearances at q.

        Returns:
            ``ground``: per object, (parent joint, its lowest point [m, world],
            its height [m]); ``base``: (parent joint, the swatter's point
            closest to the origin [m, world], the outward unit direction,
            its clearance [m]).
        """
        objects = self.robot.collision_model.geometryObjects
        placements = self.robot.geometry_placements(q)
        self.robot.compute_joint_jacobians(q)
        ground = []
        for index, _name, vertices in self.meshes:
            M = placements[index]
            points = vertices @ M.rotation.T + M.translation
            k = int(np.argmin(points[:, 2]))
            ground.append((objects[index].parentJoint, points[k], float(points[k, 2])))
        plate = placements[self.plate_index]
        corners = self.plate_corners @ plate.rotation.T + plate.translation
        k = int(np.argmin(corners[:, 2]))
        joint = objects[self.plate_index].parentJoint
        ground.append((joint, corners[k], float(corners[k, 2])))
        handle = placements[self.handle_index]
        axis = handle.rotation[:, 2] * self.handle_half_length
        end = handle.translation - np.sign(axis[2] or 1.0) * axis
        ground.append((joint, end, float(end[2]) - self.handle_radius))
        # base: the plate point nearest the origin (the handle is never nearer in practice,
        # and both are checked exactly by clearance())
        local = np.clip(
            plate.rotation.T @ -plate.translation, -self.plate_half_extents, self.plate_half_extents
        )
        point = plate.rotation @ local + plate.translation
        distance = float(np.linalg.norm(point))
        direction = point / distance if distance > 0 else np.array([0.0, 0.0, 1.0])
        base = (joint, point, direction, distance - self.base_radius)
        return ground, base

    def point_jacobian(self, joint: int, point_world: np.ndarray) -> np.ndarray:
        """(3, 6) world-frame Jacobian of a point fixed to ``joint``'s body.

        Uses the placements of the last :meth:`critical_points` call.
        """
        return self.robot.point_jacobian(joint, point_world)

    def clearance(self, q: np.ndarray) -> Clearance:
        """Ground and base clearance at q."""
        ground, base = self.object_clearances(q)
        return self.summary(ground, base)

    def summary(self, ground: np.ndarray, base: np.ndarray) -> Clearance:
        """The :class:`Clearance` of per-object ones (:meth:`object_clearances`' order)."""
        lowest = int(np.argmin(ground))
        return Clearance(float(ground[lowest]), float(base.min()), self.ground_names[lowest])

    def object_clearances(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each object's clearance at q [m], exactly, on Pinocchio's placements.

        Returns:
            (the lowest point of each of :attr:`ground_names`, the plate's and
            the handle's distance to the base sphere). The collision objects are
            left placed at q (``robot.collision_data``).
        """
        placements = self.robot.geometry_placements(q)
        heights = [
            float(
                np.min(vertices @ placements[index].rotation[2] + placements[index].translation[2])
            )
            for index, _, vertices in self.meshes
        ]
        plate, handle = placements[self.plate_index], placements[self.handle_index]
        heights.append(float(np.min(self.plate_corners @ plate.rotation[2] + plate.translation[2])))
        axis = handle.rotation[:, 2]
        heights.append(
            handle.translation[2]
            - self.handle_half_length * abs(axis[2])
            - self.handle_radius * np.sqrt(max(0.0, 1.0 - axis[2] ** 2))
        )
        return np.array(heights), self._swatter_base_clearances(placements)

    @property
    def ground_names(self) -> list[str]:
        """The collision objects, in the columns of :meth:`ground_heights`."""
        return [name for name, *_ in self.link_hulls] + [PLATE_NAME, HANDLE_NAME]

    def ground_heights(
        self, links: dict[str, np.ndarray], exact_below: float = np.inf
    ) -> np.ndarray:
        """(N, len(ground_names)) each collision object's lowest point [m].

        Args:
            links: ``ur_kinematics.link_placements`` of N configurations.
            exact_below: a mesh whose bounding sphere stays above this height
                [m] is not evaluated vertex by vertex; its sphere's lowest
                point (a lower bound) stands in. Heights below ``exact_below``
                are therefore exact, and none is overestimated.
        """
        columns = []
        for _name, link, local, centre, radius in self.link_hulls:
            T = links[link]
            bound = T[:, 2, :3] @ centre + T[:, 2, 3] - radius
            near = np.nonzero(bound < exact_below)[0]
            if len(near):
                Tn = T[near]
                z = np.einsum("nj,vj->nv", Tn[:, 2, :3], local) + Tn[:, 2, 3][:, None]
                bound[near] = z.min(axis=1)
            columns.append(bound)
        plate, handle = self._swatter(links)
        z_plate = np.einsum("nj,vj->nv", plate[:, 2, :3], self.plate_corners).min(axis=1)
        columns.append(z_plate + plate[:, 2, 3])
        axis = handle[:, :3, 2]
        columns.append(
            handle[:, 2, 3]
            - self.handle_half_length * np.abs(axis[:, 2])
            - self.handle_radius * np.sqrt(np.clip(1.0 - axis[:, 2] ** 2, 0.0, None))
        )
        return np.stack(columns, axis=1)

    def base_clearances(self, links: dict[str, np.ndarray]) -> np.ndarray:
        """(N, 2) the plate's and the handle's distance to the base sphere [m]."""
        plate, handle = self._swatter(links)
        origin = np.zeros(3)
        d_plate = geometry.point_box_distance(
            origin, plate[:, :3, :3], plate[:, :3, 3], self.plate_half_extents
        )
        axis = handle[:, :3, 2] * self.handle_half_length
        d_handle = geometry.point_segment_distance(
            origin, handle[:, :3, 3] - axis, handle[:, :3, 3] + axis
        )
        return np.stack([d_plate, d_handle - self.handle_radius], axis=1) - self.base_radius

    def _swatter(self, links: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        tool0 = links["tool0"]
        return tool0 @ self.M_tool0_plate, tool0 @ self.M_tool0_handle

    def batch_clearance(
        self,
        qs: np.ndarray,
        exact_below: float = np.inf,
        links: dict[str, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Ground and base clearances of many configurations at once [m].

        The same geometry as :meth:`clearance`, placed by the closed-form
        kinematics of :mod:`flyswatter.model.ur_kinematics` (which the tests check
        against Pinocchio), vectorised over the leading axis of ``qs``: the
        smallest of :meth:`ground_heights` and of :meth:`base_clearances`.

        Args:
            qs: (N, 6) configurations [rad].
            exact_below: see :meth:`ground_heights`.
            links: ``ur_kinematics.link_placements(qs)`` if already computed.

        Returns:
            ``(ground, base)``, each of shape (N,).
        """
        qs = np.atleast_2d(qs)
        if links is None:
            links = ur_kinematics.link_placements(qs)
        ground = self.ground_heights(links, exact_below).min(axis=1)
        return ground, self.base_clearances(links).min(axis=1)

    def smallest_clearances(self, qs: np.ndarray) -> tuple[float, float]:
        """The smallest ground and base clearance over many configurations [m], exactly.

        Meshes whose bounding sphere stays above the lowest upper bound of the
        ground clearance (:meth:`ground_upper_bound`) cannot hold the minimum
        and are not evaluated vertex by vertex.
        """
        links = ur_kinematics.link_placements(np.atleast_2d(qs))
        ceiling = float(self.ground_upper_bound(links).min())
        ground, base = self.batch_clearance(qs, exact_below=ceiling, links=links)
        return float(ground.min()), float(base.min())

    def ground_upper_bound(self, links: dict[str, np.ndarray]) -> np.ndarray:
        """An upper bound on the ground clearance of many configurations [m].

        Each mesh reaches down at least to the bottom of a ball inside its
        hull; the plate's lowest corner is exact. A configuration whose bound
        is below a margin is certainly closer to the ground than that.

        Args:
            links: ``ur_kinematics.link_placements`` of the configurations.
        """
        bound = np.full(len(links["tool0"]), np.inf)
        for link, centre, radius in self.inner_balls:
            T = links[link]
            bound = np.minimum(bound, T[:, 2, :3] @ centre + T[:, 2, 3] - radius)
        plate = links["tool0"] @ self.M_tool0_plate
        z_plate = np.einsum("nj,vj->nv", plate[:, 2, :3], self.plate_corners).min(axis=1)
        return np.minimum(bound, z_plate + plate[:, 2, 3])

    def _swatter_base_clearances(self, placements: list[pin.SE3]) -> np.ndarray:
        """(2,) the plate's and the handle's distance to the base sphere [m]."""
        plate, handle = placements[self.plate_index], placements[self.handle_index]
        origin = np.zeros(3)
        d_plate = float(
            geometry.point_box_distance(
                origin, plate.rotation, plate.translation, self.plate_half_extents
            )
        )
        axis = handle.rotation[:, 2] * self.handle_half_length
        d_handle = float(
            geometry.point_segment_distance(
                origin, handle.translation - axis, handle.translation + axis
            )
        )
        return np.array([d_plate, d_handle - self.handle_radius]) - self.base_radius


@dataclass(frozen=True)
class FilteredCommand:
    """What the safety filter did to one command.

    Attributes:
        qd: the joint velocity to apply [rad/s].
        clearance: the clearances at the end of the period with it (lower bounds
            of them when the filter's certificate covered the command).
        modified: the command had to be changed to stay safe.
        stopped: no safe command was found near it; the arm stops.
        self_distance: the nearest pair of non-adjacent bodies at the end of the
            period if they would touch, else None.
    """

    qd: np.ndarray
    clearance: Clearance
    modified: bool
    stopped: bool
    self_distance: SelfDistance | None = None


@dataclass(frozen=True)
class _Certificate:
    """An exact check that passed: where, and what it measured there [m].

    Attributes:
        q: the configuration checked [rad].
        ground: (G,) each ground object's lowest point.
        base: (2,) the plate's and the handle's distance to the base sphere.
        pairs: (P,) a lower bound of each pair's distance (exact for the pairs
            whose capsules come within CERTIFIED_SELF_DISTANCE).
    """

    q: np.ndarray
    ground: np.ndarray
    base: np.ndarray
    pairs: np.ndarray


class SafetyFilter:
    """Keeps every command out of the ground and the base sphere.

    The constraints are linearised at the period's start: a point p with
    height h and Jacobian J_p keeps h + dt e_z^T J_p qd >= margin; the
    swatter's point nearest the origin keeps its distance likewise. The
    nearest such qd (least squares) is found by Hildreth's dual coordinate
    ascent, and the exact clearance at q + qd dt is checked again; a few
    re-linearisations settle the curvature of the links' motion.

    Most commands need no exact check (conservative advancement): the last
    exact check that passed, at q_c, left every clearance with some slack,
    and no body can have moved further from there, nor two bodies one against
    the other, than the chain's reach times |q - q_c|
    (:class:`~flyswatter.safety.self_collision.DisplacementRates`, the bounds the
    planner's proofs use). While those bounds stay inside every slack (the
    ground's, the base's, each pair's), the command is certainly safe; once
    one does not, the filter checks exactly again.
    """

    def __init__(
        self,
        monitor: ClearanceMonitor,
        margin: float = SAFETY_MARGIN,
        self_collision: SelfCollision | None = None,
    ) -> None:
        self.monitor = monitor
        self.margin = margin
        self.self_collision = bodies = self_collision or SelfCollision(monitor.robot)
        self.rates = DisplacementRates.of(bodies, monitor.ground_names)
        self._certificate: _Certificate | None = None
        self.exact_checks = 0  # exact checks made (a projected command may need several)

    def _after(self, q_next: np.ndarray) -> tuple[Clearance, SelfDistance | None, _Certificate]:
        """The clearances at q_next, the nearest pair if two bodies touch, what was measured."""
        self.exact_checks += 1
        monitor, bodies = self.monitor, self.self_collision
        ground, base = monitor.object_clearances(q_next)  # places the objects at q_next
        clearance = monitor.summary(ground, base)
        placements = bodies.placements_from_geometry(monitor.robot.collision_data.oMg)
        pairs = bodies.capsule_distances(placements[None])[0]
        for p in np.flatnonzero(pairs < CERTIFIED_SELF_DISTANCE):
            pairs[p] = bodies.pair_distance(placements, int(p))
        own = bodies.nearest(placements=placements, below=0.0) if pairs.min() < 0.0 else None
        return clearance, own, _Certificate(q_next, ground, base, pairs)

    def _certified(self, q_next: np.ndarray) -> Clearance | None:
        """Lower bounds of the clearances at q_next if the last certificate covers it."""
        certificate = self._certificate
        if certificate is None:
            return None
        moved = np.abs(q_next - certificate.q)
        rates = self.rates
        ground = certificate.ground - rates.ground @ moved
        base = certificate.base - rates.base @ moved
        if ground.min() < 0.0 or base.min() < 0.0:
            return None
        if np.any(certificate.pairs < rates.pairs @ moved):
            return None
        return self.monitor.summary(ground, base)

    def __call__(self, q: np.ndarray, qd: np.ndarray, dt: float) -> FilteredCommand:
        """The safe command nearest ``qd`` for the period [t, t + dt] from q."""
        q_next = q + qd * dt
        bound = self._certified(q_next)
        if bound is not None:
            return FilteredCommand(qd, bound, modified=False, stopped=False)
        after, own, measured = self._after(q_next)
        if after.safe and own is None:
            self._certificate = measured
            return FilteredCommand(qd, after, modified=False, stopped=False)
        rows: list[np.ndarray] = []
        bounds: list[float] = []
        ground, base = self.monitor.critical_points(q)
        # every point, not only the offending ones: the projection must not push another under
        for joint, point, height in ground:
            rows.append(self.monitor.point_jacobian(joint, point)[2] * dt)
            bounds.append(self.margin - height)
        joint, point, direction, clearance = base
        rows.append(direction @ self.monitor.point_jacobian(joint, point) * dt)
        bounds.append(self.margin - clearance)
        near = self.self_collision.nearest(q, below=SELF_WATCH_DISTANCE)
        if near is not None:  # the nearest pair moves apart along its witness direction
            bodies = self.self_collision
            body_a, body_b = (bodies.names.index(name) for name in near.pair)
            p_a, p_b = near.witness
            gap = p_b - p_a if near.distance >= 0.0 else p_a - p_b
            n = gap / max(float(np.linalg.norm(gap)), 1e-12)
            J_a = self.monitor.point_jacobian(int(bodies.joints[body_a]), p_a)
            J_b = self.monitor.point_jacobian(int(bodies.joints[body_b]), p_b)
            rows.append(n @ (J_b - J_a) * dt)
            bounds.append(self.margin - near.distance)
        A, b = np.array(rows), np.array(bounds)
        candidate = qd
        for _ in range(FILTER_ROUNDS):
            candidate = _project(candidate, A, b)
            q_next = q + candidate * dt
            after, own, measured = self._after(q_next)
            if after.safe and own is None:
                self._certificate = measured
                return FilteredCommand(candidate, after, modified=True, stopped=False)
            b = b + self.margin  # the linearisation fell short: aim higher
        zero = np.zeros_like(qd)
        return FilteredCommand(
            zero, self.monitor.clearance(q), modified=True, stopped=True, self_distance=own
        )


def _project(x0: np.ndarray, A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """argmin ||x - x0||^2 subject to A x >= b (Hildreth's method)."""
    x = x0.copy()
    lam = np.zeros(len(b))
    norms = np.einsum("ij,ij->i", A, A)
    for _ in range(DUAL_ITERATIONS):
        change = 0.0
        for i in range(len(b)):
            if norms[i] == 0.0:
                continue
            step = max(-lam[i], (b[i] - A[i] @ x) / norms[i])
            if step:
                lam[i] += step
                x = x + step * A[i]
                change = max(change, abs(step))
        if change < 1e-12:
            break
    return x
