"""How far a joint motion moves the bodies; pair bounds that hold whatever some joints do.

:class:`DisplacementRates` bounds how far a joint displacement moves the ground objects,
the swatter and each pair's bodies one against the other (the planner's proofs and the
safety filter use them).

The safety filter's certificate (:mod:`flyswatter.safety.safety_filter`) keeps each
pair's distance, measured at its exact check, less the pair's displacement bound since
then. Some pairs are proven apart by more than that:

* :class:`RevolvedBase` -- the fixed base as a solid of revolution about the pan axis: a
  body's distance to it does not change with the pan, nor, for the upper arm, with most
  of the shoulder's turn;
* :func:`constant_gaps` -- a pair whose bodies keep apart along the axis of the joint
  next to the nearer body, whatever the configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np

from flyswatter.model.robot import HANDLE_NAME, PLATE_NAME
from flyswatter.safety.self_collision import SelfCollision

REVOLVED_MARGIN = 1e-4  # [m]: a pan-free bound must leave this (coal's distances are approximate)


class RevolvedBase:
    """The fixed base body as the solid of revolution about the pan axis that holds it.

    The pan joint turns every other body about the world z axis, and this
    solid (a cylinder about that axis holding the base's hull) is the same
    after any turn: a body's distance to it changes only with the joints
    after the pan, and it is never more than the body's distance to the base
    itself. So a pair of the base with a body stays apart while that distance,
    measured at the certificate, is more than the other joints' displacement
    bound (the pair's rates without the pan's column). The arm's swing turns
    the pan fastest, and the base pair nearest the arm would lapse first.

    A body the shoulder joint alone turns (about a horizontal axis) has a
    tighter rate for it: its points' coordinates along that axis never change,
    and the cylinder lies within the slab of its radius across the axis, so
    only the body's part inside the slab (widened by REVOLVED_MARGIN) can come
    nearer than REVOLVED_MARGIN, and no point of it is farther from the axis
    than :func:`slab_reach` (the rest of the body is farther off).

    Attributes:
        pairs: (R,) the indices of the base's pairs in ``SelfCollision.pairs``.
        others: (R,) the other body of each.
        rates: (R, 6) their displacement rates, the pan's column zero.
        cylinder, placement: the solid (coal's) and its placement in the world, where
            there are base pairs (the compiled exact check measures the distances to it).
    """

    def __init__(self, bodies: SelfCollision, pair_rates: np.ndarray) -> None:
        model, collision = bodies.robot.model, bodies.robot.collision_model
        pan = model.joints[1]
        placement = model.jointPlacements[1]
        self.pairs = np.zeros(0, dtype=int)
        self.others = np.zeros(0, dtype=int)
        self.rates = np.zeros((0, 6))
        fixed = np.flatnonzero(bodies.joints == 0)
        if (
            pan.shortname() != "JointModelRZ"
            or np.any(placement.translation[:2])
            or len(fixed) != 1
        ):
            return  # no body fixed to the world, or a pan axis other than the world's z
        if not np.array_equal(placement.rotation, np.eye(3)):
            return
        base = int(fixed[0])
        M = collision.geometryObjects[bodies.indices[base]].placement  # in the world: joint 0
        world = bodies.vertices[base] @ M.rotation.T + M.translation
        radius = float(np.hypot(world[:, 0], world[:, 1]).max())
        low, high = float(world[:, 2].min()), float(world[:, 2].max())
        self.cylinder = coal.Cylinder(radius, high - low)
        self.placement = coal.Transform3s(np.eye(3), np.array([0.0, 0.0, 0.5 * (low + high)]))
        self.pairs = np.array([p for p, pair in enumerate(bodies.pairs) if base in pair], dtype=int)
        self.others = np.array([int(sum(bodies.pairs[p]) - base) for p in self.pairs], dtype=int)
        self.rates = pair_rates[self.pairs].copy()
        self.rates[:, 0] = 0.0
        shoulder = model.joints[2]
        axis = model.jointPlacements[2].rotation[:, 1]  # its y axis, in the pan's frame
        if shoulder.shortname() == "JointModelRY" and axis[2] == 0.0:
            for j, other in enumerate(self.others):
                if bodies.joints[other] != 2:
                    continue
                M = collision.geometryObjects[bodies.indices[other]].placement  # on joint 2
                points = bodies.vertices[other] @ M.rotation.T + M.translation
                along = axis @ model.jointPlacements[2].translation + points[:, 1]
                swing = slab_reach(points, along, radius + REVOLVED_MARGIN)
                self.rates[j, 1] = min(self.rates[j, 1], swing)


def slab_reach(points: np.ndarray, along: np.ndarray, half_width: float) -> float:
    """The farthest a hull's point within |along| <= half_width is from the joint's y axis [m].

    ``points`` (V, 3): the hull's vertices in the joint's frame; ``along`` (V,): their
    coordinates along the axis (it turns about it). The farthest point of the hull within
    the slab is a vertex of the hull cut by the slab's planes: a vertex inside it, or where
    a segment between two vertices crosses a plane (every edge is such a segment, and
    every such point lies in the cut hull). Zero where the hull misses the slab.
    """
    inside = np.abs(along) <= half_width
    candidates = [points[inside]]
    for plane in (-half_width, half_width):
        below = along <= plane
        a, b = np.nonzero(below[:, None] & ~below[None, :])
        share = (plane - along[a]) / (along[b] - along[a])
        candidates.append(points[a] + share[:, None] * (points[b] - points[a]))
    cut = np.concatenate(candidates)
    return float(np.hypot(cut[:, 0], cut[:, 2]).max()) if len(cut) else 0.0


# the axis of a revolute joint in its own frame, by Pinocchio's joint model
_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}


def constant_gaps(bodies: SelfCollision) -> np.ndarray:
    """(P,) a lower bound of each pair's distance at every configuration [m] (-inf: none).

    For a pair of bodies on joints i and i + 2 (i > 0), in the frame of joint i + 1 with
    its axis a: the nearer body turns with joint i + 1 about a, so its points' coordinates
    along a never change; the farther body turns about joint i + 2's axis u besides, and
    each point's coordinate along a stays within its circle's about u: the centre's
    coordinate plus or minus the circle's radius times the part of a across u. Over the
    farther hull the lowest and highest such are at its vertices (the centre is linear
    in the point, the radius convex), so where the two ranges along a do not meet, the
    bodies are at least their gap apart whatever the joints.
    """
    model, collision = bodies.robot.model, bodies.robot.collision_model
    gaps = np.full(len(bodies.pairs), -np.inf)
    for p, pair in enumerate(bodies.pairs):
        near, far = sorted((int(k) for k in pair), key=lambda k: bodies.joints[k])
        i, j = int(bodies.joints[near]), int(bodies.joints[far])
        if i == 0 or j != i + 2:
            continue
        kinds = model.joints[i + 1].shortname(), model.joints[j].shortname()
        if not all(kind in _AXES for kind in kinds):
            continue
        a, u = (np.eye(3)[_AXES[kind]] for kind in kinds)
        middle, last = model.jointPlacements[i + 1], model.jointPlacements[j]
        placed = [_in_joint_frame(bodies, collision, k) for k in (near, far)]
        # the nearer body in joint i + 1's frame, by the inverse of its placement
        fixed = ((placed[0] - middle.translation) @ middle.rotation) @ a
        w = last.rotation.T @ a  # a in joint i + 2's frame
        along = placed[1] @ u
        across = np.linalg.norm(placed[1] - along[:, None] * u, axis=1)
        centre = a @ last.translation + (w @ u) * along
        radius = np.linalg.norm(w - (w @ u) * u) * across
        low, high = float((centre - radius).min()), float((centre + radius).max())
        gaps[p] = max(low - float(fixed.max()), float(fixed.min()) - high)
    return gaps


def _in_joint_frame(bodies: SelfCollision, collision, k: int) -> np.ndarray:
    """(V, 3) the hull vertices of body k in its joint's frame [m]."""
    M = collision.geometryObjects[bodies.indices[k]].placement
    return bodies.vertices[k] @ M.rotation.T + M.translation


@dataclass(frozen=True)
class DisplacementRates:
    """How far a joint motion can move what the clearances measure [m/rad].

    For a joint displacement dq (any path between two configurations), no
    point of ground object k moves by more than ``ground[k] @ |dq|``, no point
    of the swatter's plate or handle by more than ``base[j] @ |dq|``, and the
    bodies of pair p not by more than ``pairs[p] @ |dq|`` one against the
    other (the joints between them only). The pan joint changes no height and
    no distance from the base: its columns are zero in ``ground`` and ``base``.

    Attributes:
        ground: (G, 6), one row per :attr:`ClearanceGeometry.ground_names
            <flyswatter.safety.clearance_geometry.ClearanceGeometry.ground_names>` object.
        base: (2, 6), the plate and the handle.
        pairs: (P, 6), one row per :attr:`SelfCollision.pairs`.
    """

    ground: np.ndarray
    base: np.ndarray
    pairs: np.ndarray

    @classmethod
    def of(cls, bodies: SelfCollision, ground_names: list[str]) -> DisplacementRates:
        """The rates of ``bodies`` (their :attr:`SelfCollision.reach`)."""
        names = bodies.names
        reach = bodies.reach[:, 1:]  # (K, 6): joints 1..6
        no_pan = reach.copy()
        no_pan[:, 0] = 0.0
        return cls(
            ground=no_pan[[names.index(name) for name in ground_names]],
            base=no_pan[[names.index(PLATE_NAME), names.index(HANDLE_NAME)]],
            pairs=bodies.pair_rates,
        )
