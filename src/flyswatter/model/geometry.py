"""The swatter's geometry, and distances between simple shapes.

The swatter (SPEC.md): a handle along tool0's z to the tip, and the plate, a
box centred on the tip (``WORLD.plate_half_extents``, its normal the tip's
x). Its facts live here once: the tip's placement on tool0
(:data:`T_TOOL0_TIP`), the arm and swatter's length end to end
(:data:`SWATTER_LENGTH`), the farthest a hit puts the ball from the shoulder
(:func:`hit_reach`) and the fastest any plate point can move within the
UR10's speed limits (:data:`MAX_PLATE_SPEED`).

The distances are vectorised over a leading batch axis. Capsules (a segment
fattened by a radius, :func:`bounding_capsule`) bound the arm's links for the
broad phase of the self-collision and ball checks: the distance between two
capsules is a lower bound on the distance between anything they contain (the
self-collision's capsule-to-capsule distances are in the compiled core,
:meth:`SelfCollision.capsule_distances
<flyswatter.safety.self_collision.SelfCollision.capsule_distances>`).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from flyswatter.config import UR10, WORLD
from flyswatter.model import ur_dh

SEGMENT_EPSILON = 1e-12  # [m^2]: a segment shorter than this is a point
Point = Sequence[float] | np.ndarray  # a position or vector, as a sequence or an array

# the tip on tool0: along its z by the handle's length, same orientation
T_TOOL0_TIP = np.eye(4)
T_TOOL0_TIP[2, 3] = WORLD.tip_offset
T_TIP_TOOL0 = np.linalg.inv(T_TOOL0_TIP)
# [m]: no plate point is farther than this from a joint axis, or from the shoulder_lift
# joint's origin (the arm's lengths after the shoulder height, the handle and the plate's
# half diagonal, end to end)
_DH = ur_dh.UR10_DH
SWATTER_LENGTH = (
    abs(_DH.a2) + abs(_DH.a3) + _DH.d4 + _DH.d5 + _DH.d6 + WORLD.tip_offset
    + float(np.linalg.norm(WORLD.plate_half_extents))
)  # fmt: skip
# [m]: at contact the tip sits this far behind the ball centre along the normal (the
# plate's face on the ball)
CONTACT_OFFSET = WORLD.ball_radius + 0.5 * WORLD.plate_thickness
# [m/s]: so no plate point moves faster than this within the UR10 speed limits
MAX_PLATE_SPEED = float(np.sum(UR10.speed)) * SWATTER_LENGTH
SHOULDER = np.array([0.0, 0.0, _DH.d1])  # [m]: the shoulder_lift joint's origin, on its axis
# [m]: no ball the plate touches has its centre farther than this from SHOULDER
BALL_REACH = SWATTER_LENGTH + CONTACT_OFFSET
# [m]: no plate point is farther than this from the axis of the elbow, wrist 1, 2, 3: the
# links after each axis, end to end (from a point of the axis: DH frames 2..5's origins)
_PLATE = WORLD.tip_offset + float(np.linalg.norm(WORLD.plate_half_extents))
WRIST_REACH = np.array([
    abs(_DH.a3) + _DH.d4 + _DH.d5 + _DH.d6 + _PLATE,
    _DH.d4 + _DH.d5 + _DH.d6 + _PLATE,
    _DH.d5 + _DH.d6 + _PLATE,
    _DH.d6 + _PLATE,
])  # fmt: skip


def plate_speed_bound(point: Point, slack: float = 0.0) -> float:
    """No plate point within ``slack`` of ``point`` moves faster than this [m/s].

    Within the UR10's joint speed limits, in any configuration. A point's
    speed is at most sum |qd_i| rho_i, rho_i its distance from joint i's axis:
    the base axis is the world z axis and the shoulder_lift's passes through
    :data:`SHOULDER`, so for those two rho is known from ``point`` itself; for
    the other four it is bounded by the links after them
    (:data:`WRIST_REACH`). Every rho is at most :data:`SWATTER_LENGTH`, so the
    bound is never above :data:`MAX_PLATE_SPEED`.
    """
    p = np.asarray(point, dtype=float)
    rho = np.empty(6)
    rho[0] = np.hypot(p[0], p[1]) + slack
    rho[1] = np.linalg.norm(p - SHOULDER) + slack
    rho[2:] = WRIST_REACH
    return float(UR10.speed @ np.minimum(rho, SWATTER_LENGTH))


@functools.cache
def hit_reach() -> float:
    """The farthest a hit puts the ball's centre from :data:`SHOULDER` [m]; some pose attains it.

    A hit puts the ball on the plate's normal (the tip's x) through the tip,
    :data:`CONTACT_OFFSET` in front of it. From the shoulder the arm reaches
    the ball through: the upper arm and the forearm (at most |a2| + |a3|, in
    the plane normal to the parallel shoulder-lift, elbow and wrist-1 axes, in
    any direction of it); d4 along those axes; d5 along the wrist-2 axis, in
    that plane; d6 and the tip offset along the wrist-3 axis, normal to the
    wrist-2 axis at an angle theta out of the plane; the contact offset normal
    to the wrist-3 axis, at an angle phi about it. The arm laid along the
    in-plane part of the rest, R, is farthest, so the reach is the largest
    sqrt((|a2| + |a3| + |R_plane|)^2 + R_axes^2) over (theta, phi): found on a
    grid, refined on finer ones about the best point.

    :data:`BALL_REACH` adds the lengths end to end, a bound for a ball touching
    any point of the plate (the refusals prove with it); they are not in line,
    so this is shorter.
    """
    arm = abs(_DH.a2) + abs(_DH.a3)
    length = _DH.d6 + WORLD.tip_offset

    def distance(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
        # R along the wrist-2 axis, normal to it in the plane, and along the parallel axes
        along = _DH.d5 + CONTACT_OFFSET * np.cos(phi)
        across = length * np.cos(theta) - CONTACT_OFFSET * np.sin(phi) * np.sin(theta)
        axes = _DH.d4 + length * np.sin(theta) + CONTACT_OFFSET * np.sin(phi) * np.cos(theta)
        return np.hypot(arm + np.hypot(along, across), axes)

    best, span = np.array([np.pi, np.pi]), np.pi
    for _ in range(8):  # each grid 10 of the previous one's steps across
        steps = np.linspace(-span, span, 201)
        theta, phi = np.meshgrid(best[0] + steps, best[1] + steps)
        values = distance(theta, phi)
        k = int(np.argmax(values))
        best, span = np.array([theta.flat[k], phi.flat[k]]), span / 20
    return float(values.flat[k])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis, as ``np.cross`` computes it, without its generic overhead.

    The control loop takes a few cross products of 3-vectors every period, and
    ``np.cross``'s generality costs far more than the arithmetic.
    """
    if a.ndim == 1 and b.ndim == 1:
        return np.array(
            [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
        )
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p to segments a-b [m]; all (..., 3), broadcast."""
    ab = b - a
    s = np.einsum("...i,...i->...", p - a, ab) / np.maximum(
        np.einsum("...i,...i->...", ab, ab), SEGMENT_EPSILON
    )
    s = np.clip(s, 0.0, 1.0)
    return np.linalg.norm(p - a - s[..., None] * ab, axis=-1)


def point_box_distance(
    p: np.ndarray, R_world_box: np.ndarray, box_center_world: np.ndarray, half_extents: np.ndarray
) -> np.ndarray:
    """Signed distance from points p (..., 3) to boxes [m], broadcast.

    The boxes have orientations R_world_box (..., 3, 3), centres (..., 3) and
    half sizes (3,). Negative inside (minus the depth to the nearest face).
    """
    local = np.einsum("...ji,...j->...i", R_world_box, p - box_center_world)
    excess = np.abs(local) - half_extents
    outside = np.linalg.norm(np.maximum(excess, 0.0), axis=-1)
    inside = np.minimum(excess.max(axis=-1), 0.0)
    return outside + inside


def bounding_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """A capsule (segment end a, end b, radius [m]) that contains every point (N, 3).

    Its axis is the points' principal direction through their mean; its ends
    the extreme projections on it; its radius the largest distance from the
    axis, so every point projects inside the segment and lies within the radius.
    """
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    axis = vt[0]
    along = (points - centre) @ axis
    a, b = centre + along.min() * axis, centre + along.max() * axis
    radius = float(np.linalg.norm(points - centre - along[:, None] * axis, axis=1).max())
    return a, b, radius


def plate_ball_distance(
    ball_center: np.ndarray,
    R_world_tip: np.ndarray,
    tip_position: np.ndarray,
    ball_radius: float = WORLD.ball_radius,
    half_extents: np.ndarray = WORLD.plate_half_extents,
) -> np.ndarray:
    """Signed distance between the plate (the box centred on the tip) and the ball [m].

    Negative when they overlap; broadcast over (..., 3), (..., 3, 3), (..., 3).
    """
    distance = point_box_distance(
        np.asarray(ball_center, float), R_world_tip, tip_position, half_extents
    )
    return distance - ball_radius
