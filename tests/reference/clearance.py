"""The clearances of sampled motions as they were in NumPy.

The reference of the compiled :class:`flyswatter.safety.clearance_geometry.ClearanceGeometry`
queries (``ground_heights``, ``base_clearances``, ``ground_upper_bound``) and of the ball
gaps of :class:`flyswatter.planning.precise.motion_check.MotionCheck` (``_ball_gaps``),
computed from the same geometry: the Python objects' attributes.
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.model import geometry
from flyswatter.safety.clearance_geometry import ClearanceGeometry
from flyswatter.safety.self_collision import SelfCollision


def _swatter(shapes: ClearanceGeometry, links: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    tool0 = links["tool0"]
    return tool0 @ shapes.M_tool0_plate, tool0 @ shapes.M_tool0_handle


def ground_heights(
    shapes: ClearanceGeometry, links: dict[str, np.ndarray], exact_below: float = np.inf
) -> np.ndarray:
    """(N, len(ground_names)) each collision object's lowest point [m]."""
    columns = []
    for _name, link, local, centre, radius in shapes.link_hulls:
        T = links[link]
        bound = T[:, 2, :3] @ centre + T[:, 2, 3] - radius
        near = np.nonzero(bound < exact_below)[0]
        if len(near):
            Tn = T[near]
            z = np.einsum("nj,vj->nv", Tn[:, 2, :3], local) + Tn[:, 2, 3][:, None]
            bound[near] = z.min(axis=1)
        columns.append(bound)
    plate, handle = _swatter(shapes, links)
    z_plate = np.einsum("nj,vj->nv", plate[:, 2, :3], shapes.plate_corners).min(axis=1)
    columns.append(z_plate + plate[:, 2, 3])
    axis = handle[:, :3, 2]
    columns.append(
        handle[:, 2, 3]
        - shapes.handle_half_length * np.abs(axis[:, 2])
        - shapes.handle_radius * np.sqrt(np.clip(1.0 - axis[:, 2] ** 2, 0.0, None))
    )
    return np.stack(columns, axis=1)


def base_clearances(shapes: ClearanceGeometry, links: dict[str, np.ndarray]) -> np.ndarray:
    """(N, 2) the plate's and the handle's distance to the base sphere [m]."""
    plate, handle = _swatter(shapes, links)
    origin = np.zeros(3)
    d_plate = geometry.point_box_distance(
        origin, plate[:, :3, :3], plate[:, :3, 3], shapes.plate_half_extents
    )
    axis = handle[:, :3, 2] * shapes.handle_half_length
    d_handle = geometry.point_segment_distance(
        origin, handle[:, :3, 3] - axis, handle[:, :3, 3] + axis
    )
    return np.stack([d_plate, d_handle - shapes.handle_radius], axis=1) - shapes.base_radius


def ground_upper_bound(shapes: ClearanceGeometry, links: dict[str, np.ndarray]) -> np.ndarray:
    """(N,) the lowest inner-ball bottom or plate corner [m]."""
    bound = np.full(len(links["tool0"]), np.inf)
    for link, centre, radius in shapes.inner_balls:
        T = links[link]
        bound = np.minimum(bound, T[:, 2, :3] @ centre + T[:, 2, 3] - radius)
    plate = links["tool0"] @ shapes.M_tool0_plate
    z_plate = np.einsum("nj,vj->nv", plate[:, 2, :3], shapes.plate_corners).min(axis=1)
    return np.minimum(bound, z_plate + plate[:, 2, 3])


def ball_gaps(
    bodies: SelfCollision,
    plate: int,
    plate_half_extents: np.ndarray,
    ball: np.ndarray,
    placements: np.ndarray,
) -> np.ndarray:
    """(N, K): the ball's clearance to every object [m], the plate's exact (its box)."""
    R, t = placements[..., :3, :3], placements[..., :3, 3]
    ends = np.einsum("nkij,kej->nkei", R, bodies.capsules) + t[:, :, None, :]
    out = geometry.point_segment_distance(ball[:, None, :], ends[:, :, 0], ends[:, :, 1])
    out = out - bodies.capsule_radii
    box = placements[:, plate]
    out[:, plate] = geometry.point_box_distance(
        ball, box[:, :3, :3], box[:, :3, 3], plate_half_extents
    )
    return out - WORLD.ball_radius


def swatter_base_clearances(monitor, placements) -> np.ndarray:
    """(2,) the plate's and the handle's distance to the base sphere [m], in NumPy
    (ClearanceMonitor._swatter_base_clearances as it was)."""
    plate, handle = placements[monitor.plate_index], placements[monitor.handle_index]
    origin = np.zeros(3)
    d_plate = float(
        geometry.point_box_distance(
            origin, plate.rotation, plate.translation, monitor.plate_half_extents
        )
    )
    axis = handle.rotation[:, 2] * monitor.handle_half_length
    d_handle = float(
        geometry.point_segment_distance(
            origin, handle.translation - axis, handle.translation + axis
        )
    )
    return np.array([d_plate, d_handle - monitor.handle_radius]) - monitor.base_radius
