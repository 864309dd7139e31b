"""Clearance of the arm from the ground and of the swatter from the base.

SPEC.md: no collision geometry of the arm or swatter below the ground
(z = 0), and the swatter outside the base sphere. Both are measured exactly
on the collision geometry of the model:

* a mesh's lowest point is the lowest vertex of its convex hull, so each
  link's hull vertices are kept once and transformed per query;
* the handle (a cylinder) and the plate (a box) have closed forms.

The simulator uses :meth:`ClearanceMonitor.clearance` as a protective stop
(no input may drive the arm into the ground or its base); the precise
planner uses :meth:`ClearanceMonitor.batch_ground_clearance` on a whole
planned motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.spatial

from flyswatter.physics import point_box_distance
from flyswatter.robot import HANDLE_NAME, PLATE_NAME, SwatterRobot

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


def _segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    ab = b - a
    s = float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(a + s * ab - p))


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

    def clearance(self, q: np.ndarray) -> Clearance:
        """Ground and base clearance at q."""
        placements = self.robot.geometry_placements(q)
        lowest, lowest_name = np.inf, ""
        for index, name, vertices in self.meshes:
            M = placements[index]
            z = float(np.min(vertices @ M.rotation[2] + M.translation[2]))
            if z < lowest:
                lowest, lowest_name = z, name
        plate, handle = placements[self.plate_index], placements[self.handle_index]
        z_plate = float(np.min(self.plate_corners @ plate.rotation[2] + plate.translation[2]))
        if z_plate < lowest:
            lowest, lowest_name = z_plate, PLATE_NAME
        axis = handle.rotation[:, 2]
        z_handle = (
            handle.translation[2]
            - self.handle_half_length * abs(axis[2])
            - self.handle_radius * np.sqrt(max(0.0, 1.0 - axis[2] ** 2))
        )
        if z_handle < lowest:
            lowest, lowest_name = float(z_handle), HANDLE_NAME
        return Clearance(ground=lowest, base=self.swatter_base_clearance(placements), lowest=lowest_name)

    def swatter_base_clearance(self, placements: list[pin.SE3]) -> float:
        """Distance from the swatter (plate and handle) to the base sphere [m]."""
        plate, handle = placements[self.plate_index], placements[self.handle_index]
        origin = np.zeros(3)
        d_plate = point_box_distance(
            origin, plate.rotation, plate.translation, self.plate_half_extents
        )
        axis = handle.rotation[:, 2] * self.handle_half_length
        d_handle = (
            _segment_point_distance(handle.translation - axis, handle.translation + axis, origin)
            - self.handle_radius
        )
        return min(d_plate, d_handle) - self.base_radius
