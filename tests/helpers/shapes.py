"""The swatter's and the links' shapes sampled independently of the clearance code, at a
configuration, from Pinocchio's placements and coal's shapes."""

from __future__ import annotations

import coal
import numpy as np

from flyswatter.model.robot import HANDLE_NAME, PLATE_NAME, SwatterRobot


def handle_rim(robot: SwatterRobot, q: np.ndarray, n: int = 720) -> np.ndarray:
    """(2n, 3) points of the handle cylinder's two rims at q [m, world]: its lowest point is
    among them to within radius * (1 - cos(pi / n))."""
    handle = robot.geometry_placements(q)[robot.collision_model.getGeometryId(HANDLE_NAME)]
    r, h = robot.world.handle_radius, robot.world.handle_length / 2
    angles = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rim = np.c_[r * np.cos(angles), r * np.sin(angles), np.zeros(n)]
    ends = np.array([[0.0, 0.0, -h], [0.0, 0.0, h]])
    local = np.concatenate([rim + ends[0], rim + ends[1]])
    return local @ handle.rotation.T + handle.translation


def plate_corners(robot: SwatterRobot, q: np.ndarray) -> np.ndarray:
    """(8, 3) the plate box's corners at q [m, world], from the world's half extents."""
    plate = robot.tip_placement(q)
    half = np.asarray(robot.world.plate_half_extents)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return (signs * half) @ plate.rotation.T + plate.translation


def mesh_vertices(robot: SwatterRobot, q: np.ndarray, name: str) -> np.ndarray:
    """(V, 3) every vertex of one collision mesh at q [m, world] (the mesh, not its hull)."""
    index = robot.collision_model.getGeometryId(name)
    M = robot.geometry_placements(q)[index]
    vertices = np.asarray(robot.collision_model.geometryObjects[index].geometry.vertices())
    return vertices @ M.rotation.T + M.translation


def distances_to_base(robot: SwatterRobot, q: np.ndarray) -> tuple[float, float]:
    """coal's distances from the base sphere to the plate (a box) and to the handle's
    capsule (the cylinder with its rounded ends) at q [m]."""
    world = robot.world
    placements = robot.geometry_placements(q)
    sphere = (coal.Sphere(world.base_radius), coal.Transform3s(np.eye(3), np.zeros(3)))
    out = []
    for name, shape in (
        (PLATE_NAME, coal.Box(*(2.0 * np.asarray(world.plate_half_extents)))),
        (HANDLE_NAME, coal.Capsule(world.handle_radius, world.handle_length)),
    ):
        M = placements[robot.collision_model.getGeometryId(name)]
        result = coal.DistanceResult()
        out.append(
            coal.distance(
                shape,
                coal.Transform3s(M.rotation, M.translation),
                *sphere,
                coal.DistanceRequest(),
                result,
            )
        )
    return float(out[0]), float(out[1])
