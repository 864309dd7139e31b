"""The collision geometry the clearances are measured on, and its batch queries.

SPEC.md: no collision geometry of the arm or swatter below the ground
(z = 0), and the swatter outside the base sphere. Both are measured exactly
on the collision geometry of the model:

* a mesh's lowest point is the lowest vertex of its convex hull, so each
  link's hull vertices are kept once and transformed per query;
* the handle (a cylinder) and the plate (a box) have closed forms.

:class:`ClearanceGeometry` keeps that geometry in the URDF link frames and
measures many configurations at once on the closed-form kinematics
(:mod:`flyswatter.model.ur_kinematics`); its subclass
:class:`~flyswatter.safety.clearance.ClearanceMonitor` adds the exact queries of
one configuration on Pinocchio's placements.
"""

from __future__ import annotations

import numpy as np
import scipy.spatial

from flyswatter.model import geometry, ur_kinematics
from flyswatter.model.robot import HANDLE_NAME, PLATE_NAME, SwatterRobot
from flyswatter.safety.excluded_pairs import IGNORED

GROUND_EXEMPT = ("base_link_0",)  # stands on the ground by design


class ClearanceGeometry:
    """The hulls, the swatter's shapes and the base sphere of a :class:`SwatterRobot`.

    Batch queries take ``ur_kinematics.link_placements`` of N configurations (or
    the configurations) and answer for all N at once.
    """

    def __init__(self, robot: SwatterRobot) -> None:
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

        The same geometry as ``ClearanceMonitor.clearance``, placed by the closed-form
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
