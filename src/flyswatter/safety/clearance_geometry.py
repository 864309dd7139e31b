"""The collision geometry the clearances are measured on, and its batch queries.

SPEC.md: no collision geometry of the arm or swatter below the ground
(z = 0), and the swatter outside the base sphere. Both are measured exactly
on the collision geometry of the model:

* a mesh's lowest point is the lowest vertex of its convex hull, so each
  link's hull vertices are kept once and transformed per query;
* the handle (a cylinder) and the plate (a box) have closed forms.

:class:`ClearanceGeometry` keeps that geometry in the URDF link frames and
measures many configurations at once on the closed-form kinematics
(:mod:`flyswatter.model.ur_kinematics`), in one call into the compiled core per
batch (``GroundClearance``, built from the numbers kept here); its subclass
:class:`~flyswatter.safety.clearance.ClearanceMonitor` adds the exact queries of
one configuration on Pinocchio's placements.
"""

from __future__ import annotations

import numpy as np
import scipy.spatial

from flyswatter.model import ur_dh, ur_kinematics
from flyswatter.model.dynamics import _compiled_core as compiled_core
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
        # the batch queries run in the compiled core, on these numbers
        link_index = ur_dh.LINK_NAMES.index
        self._core = compiled_core().GroundClearance(
            mesh_links=[link_index(link) for _, link, *_ in self.link_hulls],
            mesh_vertices=[local for _, _, local, _, _ in self.link_hulls],
            mesh_centres=np.array([c for *_, c, _ in self.link_hulls]).reshape(-1, 3),
            mesh_radii=np.array([r for *_, r in self.link_hulls], float),
            inner_links=[link_index(link) for link, _, _ in self.inner_balls],
            inner_centres=np.array([c for _, c, _ in self.inner_balls]).reshape(-1, 3),
            inner_radii=np.array([r for *_, r in self.inner_balls], float),
            tool0_plate=self.M_tool0_plate,
            tool0_handle=self.M_tool0_handle,
            plate_half_extents=np.asarray(self.plate_half_extents, float),
            handle_half_length=float(self.handle_half_length),
            handle_radius=float(self.handle_radius),
            base_radius=float(self.base_radius),
        )

    @property
    def compiled(self) -> object:
        """The compiled core's ``GroundClearance`` of this geometry."""
        return self._core

    @property
    def ground_names(self) -> list[str]:
        """The collision objects, in the columns of :meth:`ground_heights`."""
        return [name for name, *_ in self.link_hulls] + [PLATE_NAME, HANDLE_NAME]

    def ground_heights(
        self, links: dict[str, np.ndarray] | np.ndarray, exact_below: float = np.inf
    ) -> np.ndarray:
        """(N, len(ground_names)) each collision object's lowest point [m].

        Each mesh's is its lowest hull vertex, the plate's its lowest corner,
        the handle's the lowest point of its cylinder's rim. Computed in the
        compiled core.

        Args:
            links: ``ur_kinematics.link_placements`` of N configurations (or
                :func:`stacked_links`).
            exact_below: a mesh whose bounding sphere stays above this height
                [m] is not evaluated vertex by vertex; its sphere's lowest
                point (a lower bound) stands in. Heights below ``exact_below``
                are therefore exact, and none is overestimated.
        """
        return self._core.ground_heights(stacked_links(links), float(exact_below))

    def base_clearances(self, links: dict[str, np.ndarray] | np.ndarray) -> np.ndarray:
        """(N, 2) the plate's and the handle's distance to the base sphere [m].

        The plate's box and the handle's cylinder exactly, in the compiled core.
        """
        return self._core.base_clearances(stacked_links(links))

    def batch_clearance(
        self,
        qs: np.ndarray,
        exact_below: float = np.inf,
        links: dict[str, np.ndarray] | np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Ground and base clearances of many configurations at once [m].

        The same geometry as ``ClearanceMonitor.clearance``, placed by the closed-form
        kinematics of :mod:`flyswatter.model.ur_kinematics` (which the tests check
        against Pinocchio), vectorised over the leading axis of ``qs``: the
        smallest of :meth:`ground_heights` and of :meth:`base_clearances`.

        Args:
            qs: (N, 6) configurations [rad].
            exact_below: see :meth:`ground_heights`.
            links: ``ur_kinematics.link_placements(qs)`` if already computed (or
                stacked, :func:`stacked_links`).

        Returns:
            ``(ground, base)``, each of shape (N,).
        """
        qs = np.atleast_2d(qs)
        if links is None:
            links = ur_kinematics.link_placements(qs)
        ground = self.ground_heights(links, exact_below).min(axis=1)
        return ground, self.base_clearances(links).min(axis=1)

    def smallest_clearances(
        self, qs: np.ndarray, links: dict[str, np.ndarray] | np.ndarray | None = None
    ) -> tuple[float, float]:
        """The smallest ground and base clearance over many configurations [m], exactly.

        Meshes whose bounding sphere stays above the lowest upper bound of the
        ground clearance (:meth:`ground_upper_bound`) cannot hold the minimum
        and are not evaluated vertex by vertex.

        Args:
            qs: (N, 6) configurations [rad].
            links: their link placements, if already computed: as ``link_placements``
                gives them, or stacked (N, 7, 4, 4) (:func:`stacked_links`).
        """
        if links is None:
            links = stacked_links(ur_kinematics.link_placements(np.atleast_2d(qs)))
        ceiling = float(self.ground_upper_bound(links).min())
        ground, base = self.batch_clearance(qs, exact_below=ceiling, links=links)
        return float(ground.min()), float(base.min())

    def ground_upper_bound(self, links: dict[str, np.ndarray] | np.ndarray) -> np.ndarray:
        """An upper bound on the ground clearance of many configurations [m].

        Each mesh reaches down at least to the bottom of a ball inside its
        hull; the plate's lowest corner is exact. A configuration whose bound
        is below a margin is certainly closer to the ground than that.
        Computed in the compiled core.

        Args:
            links: ``ur_kinematics.link_placements`` of the configurations.
        """
        return self._core.ground_upper_bound(stacked_links(links))


def stacked_links(links: dict[str, np.ndarray] | np.ndarray) -> np.ndarray:
    """(N, 7, 4, 4) link placements in ``ur_dh.LINK_NAMES`` order, as the compiled core takes them.

    Args:
        links: ``ur_kinematics.link_placements`` of N configurations, or those placements
            stacked already (``SelfCollision.placements_at``'s), which are taken as they are.
    """
    if isinstance(links, np.ndarray):
        return links
    return np.stack([links[name] for name in ur_dh.LINK_NAMES], axis=1)
