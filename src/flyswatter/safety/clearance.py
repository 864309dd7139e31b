"""Clearance of the arm from the ground and of the swatter from the base.

SPEC.md: no collision geometry of the arm or swatter below the ground
(z = 0), and the swatter outside the base sphere. :class:`ClearanceMonitor`
measures both exactly at one configuration on Pinocchio's placements of the
collision geometry (:mod:`flyswatter.safety.clearance_geometry`, whose batch
queries it inherits), and finds the points that set them, with their
Jacobians, for the safety filter (:mod:`flyswatter.safety.safety_filter`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from flyswatter.model import geometry
from flyswatter.model.robot import SwatterRobot
from flyswatter.safety.clearance_geometry import ClearanceGeometry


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


class ClearanceMonitor(ClearanceGeometry):
    """Ground and base clearance of a :class:`SwatterRobot`'s collision model."""

    def __init__(self, robot: SwatterRobot) -> None:
        super().__init__(robot)
        self.robot = robot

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
        lowest = int(ground.argmin())
        return Clearance(float(ground[lowest]), float(base.min()), self.ground_names[lowest])

    def object_clearances(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each object's clearance at q [m], exactly, on Pinocchio's placements.

        Returns:
            (the lowest point of each of :attr:`ground_names`, the plate's and
            the handle's distance to the base sphere). The collision objects are
            left placed at q (``robot.collision_data``).
        """
        placements = self.robot.geometry_placements(q)
        heights = []
        for index, _, vertices in self.meshes:  # NumPy's min, by the array's own method
            placed = placements[index]
            heights.append(float((vertices @ placed.rotation[2] + placed.translation[2]).min()))
        plate, handle = placements[self.plate_index], placements[self.handle_index]
        heights.append(float((self.plate_corners @ plate.rotation[2] + plate.translation[2]).min()))
        axis = handle.rotation[:, 2]
        heights.append(
            handle.translation[2]
            - self.handle_half_length * abs(axis[2])
            - self.handle_radius * np.sqrt(max(0.0, 1.0 - axis[2] ** 2))
        )
        return np.array(heights), self._swatter_base_clearances(placements)

    def _swatter_base_clearances(self, placements: list[pin.SE3]) -> np.ndarray:
        """(2,) the plate's and the handle's distance to the base sphere [m].

        The safety filter measures them at every exact check: the origin's distances to
        the plate's box and to the handle's axis (:mod:`flyswatter.model.geometry`'s
        ``point_box_distance`` and ``point_segment_distance``) in scalars, NumPy's
        operations in NumPy's order (``tests/reference/clearance.py`` is the NumPy form,
        compared bit for bit).
        """
        plate, handle = placements[self.plate_index], placements[self.handle_index]
        d_plate = _origin_box_distance(plate.rotation, plate.translation, self.plate_half_extents)
        axis = handle.rotation[:, 2] * self.handle_half_length
        d_handle = _origin_segment_distance(handle.translation - axis, handle.translation + axis)
        return np.array([d_plate, d_handle - self.handle_radius]) - self.base_radius


def _origin_box_distance(
    rotation: np.ndarray, centre: np.ndarray, half_extents: np.ndarray
) -> float:
    """``geometry.point_box_distance`` of the origin, for Pinocchio's (column-major) rotation.

    NumPy's einsum sums each column of such a rotation with its vector loop: the first
    and third products, then the second. A NaN takes NumPy's own path.
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation.tolist()
    d0, d1, d2 = (0.0 - c for c in centre.tolist())
    local = ((r00 * d0 + r20 * d2) + r10 * d1, (r01 * d0 + r21 * d2) + r11 * d1,
             (r02 * d0 + r22 * d2) + r12 * d1)  # fmt: skip
    excess = [abs(v) - h for v, h in zip(local, half_extents.tolist(), strict=True)]
    if any(e != e for e in excess):
        origin = np.zeros(3)
        return float(geometry.point_box_distance(origin, rotation, centre, half_extents))
    e0, e1, e2 = (max(e, 0.0) for e in excess)
    outside = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    return outside + min(max(excess), 0.0)


def _origin_segment_distance(a: np.ndarray, b: np.ndarray) -> float:
    """``geometry.point_segment_distance`` of the origin to the segment a-b, in scalars.

    Its two dot products are einsum's of contiguous 3-vectors (the first and third
    products, then the second); a NaN takes NumPy's own path.
    """
    (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
    u0, u1, u2 = b0 - a0, b1 - a1, b2 - a2  # ab
    p0, p1, p2 = 0.0 - a0, 0.0 - a1, 0.0 - a2  # the origin less a
    along = (p0 * u0 + p2 * u2) + p1 * u1
    squared = (u0 * u0 + u2 * u2) + u1 * u1
    s = along / max(squared, geometry.SEGMENT_EPSILON)
    if s != s:
        return float(geometry.point_segment_distance(np.zeros(3), a, b))
    s = min(max(s, 0.0), 1.0)
    r0, r1, r2 = p0 - s * u0, p1 - s * u1, p2 - s * u2
    return math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
