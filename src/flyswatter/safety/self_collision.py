"""How close the arm comes to itself: distances between its non-adjacent bodies.

The bodies are the URDF collision meshes of the UR10's links and the
swatter's handle and plate (:mod:`flyswatter.model.robot`). Every pair of bodies
that are not adjacent in the kinematic chain is checked, with two exceptions:

* bodies on the same joint (wrist_3, the handle and the plate) never move
  against each other;
* the handle and the plate against wrist_2, their neighbour across joint 6:
  joint 6 turns the swatter about its own axis, so these distances do not
  depend on the configuration at all (3.1 cm and 18.1 cm; a test checks that).

``ee_link_0``, a 1 cm placeholder box inside wrist_3, is left out.
:func:`~flyswatter.safety.excluded_pairs.excluded_pairs` names every pair
left out and why (the MoveIt SRDF of :mod:`flyswatter.export.moveit` disables
exactly these).

Distances are coal's (GJK/EPA, signed: negative is penetration depth)
between the convex hulls of the meshes, which contain the meshes: a hull
distance is never larger than the mesh distance, so a clearance proven on
the hulls holds for the meshes, and a hull-to-hull distance costs far less
than a mesh-to-mesh one. The compiled core (``_flyswatter_core``, on coal's
C++ API) computes them from copies of these very hulls, a batch at a time. A
capsule around each body bounds all of them cheaply: the exact distance is
computed only for the pairs whose capsules come close (the broad phase).
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from flyswatter.errors import FlyswatterError
from flyswatter.model import geometry, ur_dh, ur_kinematics
from flyswatter.model.dynamics import _compiled_core, doubles, indices
from flyswatter.model.robot import SwatterRobot
from flyswatter.safety.excluded_pairs import IGNORED, excluded_pairs

# [m]: how far below the exact minimum episode_minimum may report, for near-repeated states
EPISODE_SPREAD = 1e-5
# [m]: a separating bound passes a pair over only this far above the nearest found (coal's
# distances and the bound itself are rounded, never by nearly as much)
SEPARATION_ROUNDING = 1e-7


@dataclass(frozen=True)
class SelfDistance:
    """The smallest distance between non-adjacent bodies at one configuration.

    Attributes:
        distance: [m], negative for penetration (hull depth).
        pair: the two collision objects' names.
        witness: the nearest points on each [m, world] (for the safety filter).
    """

    distance: float
    pair: tuple[str, str]
    witness: tuple[np.ndarray, np.ndarray]


class SelfCollision:
    """Distances between the non-adjacent bodies of a :class:`SwatterRobot`.

    Attributes:
        names: the collision objects checked.
        joints: (K,) each object's parent joint (1 = shoulder_pan ... 6 = wrist_3).
        pairs: (P, 2) indices into ``names`` of the pairs checked.
        link_frames: each object's URDF link frame (``ur_dh.LINK_NAMES``
            or base_link), for the closed-form placements.
        M_link_object: (K, 4, 4) each object in its link frame.
        capsules: (K, 2, 3) capsule segment ends and (K,) ``capsule_radii`` [m],
            in the object's own frame.
        reach: (K, 7) the farthest any point of the object can be from joint
            i's axis (column i, 1..6; column 0 unused) [m], whatever the
            configuration: the lengths of the chain from joint i to the
            object's joint plus the object's extent there.
    """

    def __init__(self, robot: SwatterRobot) -> None:
        self.robot = robot
        model, collision = robot.model, robot.collision_model
        objects = [
            (index, obj)
            for index, obj in enumerate(collision.geometryObjects)
            if obj.name not in IGNORED
        ]
        self.indices = [index for index, _ in objects]
        self.names = [obj.name for _, obj in objects]
        self.joints = np.array([obj.parentJoint for _, obj in objects])
        self.shapes = []
        points = []
        for _, obj in objects:
            shape, vertices = _convex(obj.geometry)
            self.shapes.append(shape)
            points.append(vertices)
        # points whose convex hull contains each object (its own frame) [m]
        self.vertices = [_hull_vertices(p) for p in points]
        excluded = {frozenset((p.first, p.second)) for p in excluded_pairs(collision)}
        self.pairs = np.array(
            [
                (a, b)
                for a, b in itertools.combinations(range(len(objects)), 2)
                if frozenset((self.names[a], self.names[b])) not in excluded
            ]
        )
        # the object's placement in its link frame (the closed-form kinematics' frames)
        self.link_frames, M_link_object = [], []
        for _, obj in objects:
            joint = int(obj.parentJoint)
            link = _LINK_OF_JOINT[joint]
            M_joint_link = (
                model.frames[model.getFrameId(link)].placement if joint > 0 else pin.SE3.Identity()
            )
            self.link_frames.append(link)
            M_link_object.append((M_joint_link.inverse() * obj.placement).homogeneous)
        self.M_link_object = np.array(M_link_object)
        capsules = [geometry.bounding_capsule(p) for p in points]
        self.capsules = np.array([[a, b] for a, b, _ in capsules])
        self.capsule_radii = np.array([r for _, _, r in capsules])
        # reach from each joint axis: chain lengths (joint placements' translations)
        # from joint i to the object's joint, plus the object's farthest point from it
        lengths = np.array([np.linalg.norm(model.jointPlacements[j].translation) for j in range(7)])
        extent = np.array(
            [
                np.linalg.norm(
                    p @ obj.placement.rotation.T + obj.placement.translation, axis=1
                ).max()
                for p, (_, obj) in zip(points, objects, strict=True)
            ]
        )
        self.reach = np.zeros((len(objects), 7))
        for k, joint in enumerate(self.joints):
            for i in range(1, int(joint) + 1):
                self.reach[k, i] = lengths[i + 1 : joint + 1].sum() + extent[k]
        # each pair: only the joints between its bodies move one against the other
        self.pair_rates = np.zeros((len(self.pairs), 6))
        for p, (a, b) in enumerate(self.pairs):
            low, high = sorted((a, b), key=lambda k: self.joints[k])
            span = slice(self.joints[low], self.joints[high])
            self.pair_rates[p, span] = self.reach[high, 1:][span]
        # the exact distances, in the compiled core: the very hulls above, the same pairs
        core = _compiled_hulls()
        self._core = core.HullDistances(
            [_core_shape(core, shape) for shape in self.shapes], indices(self.pairs)
        )

    # --- placements ---------------------------------------------------------

    @functools.cached_property
    def _broad_phase(self):
        """The compiled core's ``SelfBodies``: these bodies' numbers, handed over once."""
        link = {name: k for k, name in enumerate(ur_dh.LINK_NAMES)} | {"base_link": -1}
        return _compiled_core().SelfBodies(
            chain=ur_kinematics.compiled_chain(),
            link=indices([link[name] for name in self.link_frames]),
            link_object=doubles(self.M_link_object),
            capsules=doubles(self.capsules),
            radii=doubles(self.capsule_radii),
            pairs=indices(self.pairs).reshape(-1, 2),
            vertices=[doubles(v) for v in self.vertices],
        )

    def placements(self, links: dict[str, np.ndarray]) -> np.ndarray:
        """(N, K, 4, 4) world placements of every object, from closed-form link placements.

        ``links`` as :func:`ur_kinematics.link_placements
        <flyswatter.model.ur_kinematics.link_placements>` gives them for N configurations.
        """
        frames = np.stack([links[name] for name in ur_dh.LINK_NAMES], axis=1)
        return self._broad_phase.placements(doubles(frames))

    def placements_at(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The link frames (N, 7, 4, 4) and every object's placement (N, K, 4, 4) at q (N, 6).

        In one call; the links in ``ur_dh.LINK_NAMES`` order, the objects as :meth:`placements`.
        """
        links, placements = self._broad_phase.placements_of_q(doubles(q))
        return np.asarray(links), np.asarray(placements)

    @property
    def compiled(self) -> tuple[object, object]:
        """The compiled core's ``SelfBodies`` and ``HullDistances`` of these bodies."""
        return self._broad_phase, self._core

    def capsule_distances(self, placements: np.ndarray) -> np.ndarray:
        """(N, P) lower bounds on each pair's distance: capsule to capsule [m].

        ``placements`` (N, K, 4, 4) as :meth:`placements` gives them.
        """
        return np.asarray(self._broad_phase.capsule_distances(doubles(placements)))

    def pair_distance(self, placements: np.ndarray, pair: int) -> float:
        """The exact (hull) distance of pair ``pair`` at one configuration (K, 4, 4) [m]."""
        return float(self.pair_distances(placements[None], np.array([pair]))[0])

    def pair_distances(self, placements: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        """(M,) the exact (hull) distance of pair ``pairs[i]`` at ``placements[i]`` [m].

        Args:
            placements: (M, K, 4, 4), one configuration per row.
            pairs: (M,) indices into :attr:`pairs`.
        """
        return self._core.pair_distances(doubles(placements), indices(pairs))

    def ball_distance(self, placement: np.ndarray, k: int, centre: np.ndarray) -> float:
        """The exact distance from a point to object k placed at ``placement`` (4, 4) [m].

        Negative inside its hull.
        """
        centres = np.reshape(np.asarray(centre, float), (1, 3))
        return float(self.ball_distances(placement[None], np.array([k]), centres)[0])

    def ball_distances(
        self, placements: np.ndarray, objects: np.ndarray, centres: np.ndarray
    ) -> np.ndarray:
        """(M,) :meth:`ball_distance` from ``centres[i]`` to object ``objects[i]`` [m].

        Args:
            placements: (M, 4, 4) each object's placement.
            objects: (M,) indices into :attr:`names`.
            centres: (M, 3) the points [m, world].
        """
        return self._core.point_distances(doubles(placements), indices(objects), doubles(centres))

    def witness_direction(self, placements: np.ndarray, pair: int) -> tuple[float, np.ndarray]:
        """(exact distance, unit direction) of one pair at one configuration (K, 4, 4).

        The direction is from the second body to the first, in the first body's
        frame. Where coal's nearest points coincide (touching, or an overlap too
        shallow for it to resolve), the direction between the bodies' origins
        stands in.
        """
        distances, directions = self.witness_directions(placements[None], np.array([pair]))
        return float(distances[0]), directions[0]

    def witness_directions(
        self, placements: np.ndarray, pairs: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`witness_direction` of pair ``pairs[i]`` at ``placements[i]`` (M, K, 4, 4).

        Returns (M,) distances and (M, 3) directions, in one call into the compiled core.
        """
        return self._core.witness_directions(doubles(placements), indices(pairs))

    def separating_bounds(
        self, placements: np.ndarray, pairs: np.ndarray, directions: np.ndarray
    ) -> np.ndarray:
        """(N, len(pairs)) lower bounds on pair distances from separating directions [m].

        For any unit direction u, no point of body a is nearer to body b than
        min_{x in a} u.x - max_{y in b} u.y (the bodies' extents along u, from
        their hulls' vertices): a valid bound whatever u, tight when u is the
        direction of the nearest points. ``pairs`` are indices into :attr:`pairs`
        (0 to P - 1); ``directions`` (N, len(pairs), 3) are in the frame of each
        pair's first body.
        """
        bounds = self._broad_phase.separating_bounds(
            doubles(placements), indices(pairs), doubles(directions)
        )
        return np.asarray(bounds)

    def nearest(
        self,
        q: np.ndarray | None = None,
        placements: np.ndarray | None = None,
        below: float = np.inf,
    ) -> SelfDistance | None:
        """The nearest pair of bodies (hulls, exact), with its witnesses.

        None if none is nearer than ``below`` [m].

        Pairs are evaluated in order of their capsule bound until the next bound
        is no nearer than the nearest exact distance found (or than ``below``).

        Args:
            q: the configuration [rad], or
            placements: (K, 4, 4) the objects' placements there (from
                :meth:`placements_from_geometry` or :meth:`placements`).
            below: only a pair nearer than this counts [m].
        """
        if placements is None:
            placements = self.placements_at(np.asarray(q, float)[None])[1][0]
        placed = doubles(placements[None])
        bounds = self.capsule_distances(placed)
        best, pair, witnesses = self._core.nearest(
            placed, bounds, indices(np.argsort(bounds[0])), np.zeros(1), float(below)
        )
        if pair < 0:
            return None
        a, b = self.pairs[pair]
        return SelfDistance(float(best), (self.names[a], self.names[b]), tuple(witnesses))

    def minimum(self, q: np.ndarray) -> SelfDistance:
        """The exact smallest distance over every pair at q, with its witnesses."""
        nearest = self.nearest(q)
        assert nearest is not None  # below = inf: some pair is always the nearest
        return nearest

    def placements_from_geometry(self, oMg) -> np.ndarray:
        """(K, 4, 4) the objects' placements from Pinocchio's ``GeometryData.oMg``.

        ``oMg`` as :meth:`SwatterRobot.geometry_placements` leaves it.
        """
        return np.array([oMg[index].homogeneous for index in self.indices])

    def episode_minimum(self, qs: np.ndarray, placements: np.ndarray | None = None) -> float:
        """The smallest distance over every pair and every configuration of qs [m].

        Never above the true minimum, and at most EPISODE_SPREAD below it:
        consecutive configurations that no pair's bodies can have moved more than
        EPISODE_SPREAD against one another from a representative
        (:attr:`pair_rates`; an arm held still by a servo barely moves) are
        stood for by it, and its distances are lowered by that much (by nothing
        for exact repeats). Over the representatives it is exact: branch and
        bound, capsule bounds for all (configuration, pair) at once, then exact
        distances in increasing order of bound until the next bound is above
        the smallest found, a pair passed over where the directions of its last exact
        distances separate its bodies by more (:meth:`separating_bounds`), or where its
        last bound or exact distance, less how far the joints have moved its bodies since
        (:attr:`pair_rates`), already does.

        Args:
            qs: (N, 6) configurations [rad].
            placements: (N, K, 4, 4) every object's placement at each, if already
                computed (:meth:`placements_at`'s; the representatives' rows are taken).
        """
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        if not len(qs):
            return float("inf")
        # each step's bound, summed from the representative: no smaller than the direct one
        steps = (np.abs(np.diff(qs, axis=0)) @ self.pair_rates.T).max(axis=1)
        representatives, spread = _compiled_core().representatives(doubles(steps), EPISODE_SPREAD)
        # a representative repeated later stands twice: its distances less the larger spread
        # are the smaller, as if it stood once with it
        if placements is None:
            placements = self.placements_at(qs[representatives])[1]
        else:
            placements = np.asarray(placements, dtype=float)[representatives]
        placements = doubles(placements)
        bounds = self.capsule_distances(placements) - spread[:, None]
        order = self._reachable_order(placements, bounds, spread)
        best = self._core.nearest_distance(
            self._broad_phase, placements, doubles(bounds), order, spread, SEPARATION_ROUNDING,
            q=doubles(qs[representatives]), rates=doubles(self.pair_rates),
        )  # fmt: skip
        return float(best)

    def _reachable_order(
        self, placements: np.ndarray, bounds: np.ndarray, spread: np.ndarray
    ) -> np.ndarray:
        """:meth:`episode_minimum`'s candidates in increasing order of bound, as far as it goes.

        The branch and bound takes the candidate of the smallest bound first: its exact
        distance (less its row's spread) is a ceiling on the minimum, and a candidate
        bounded at or above it is never reached (the search stops at the first bound above
        the smallest found). Only those below are sorted: where their bounds are distinct
        and the smallest one is below the ceiling, they are the full order's first
        candidates, in its order, and the search takes the same steps. Otherwise (equal
        bounds, a NaN, a ceiling at or below its own bound) the full order.
        """
        flat = bounds.ravel()
        first = int(np.argmin(flat))
        row, pair = divmod(first, bounds.shape[1])
        ceiling = float(self.pair_distances(placements[row][None], np.array([pair]))[0])
        ceiling -= float(spread[row])
        below = np.flatnonzero(flat < ceiling)
        order = below[np.argsort(flat[below])]
        ordered = flat[order]
        if (
            np.isnan(flat).any()
            or not flat[first] < ceiling
            or np.count_nonzero(flat == flat[first]) > 1
            or (ordered[1:] == ordered[:-1]).any()
        ):
            return indices(np.argsort(bounds, axis=None))
        return indices(order)


_LINK_OF_JOINT = ("base_link", *ur_dh.LINK_NAMES[:6])


def _compiled_hulls():
    """The compiled core, checked to use the coal release installed (the one ``coal`` is).

    Its C++ objects follow the layout of coal's headers at build time; another release of
    coal's library would not fit them.
    """
    core = _compiled_core()
    if core.coal_version != coal.__version__:
        raise FlyswatterError(
            f"flyswatter's compiled core was built against coal {core.coal_version}, but coal "
            f"{coal.__version__} is installed; rebuild it (`make install`, or "
            "pip install --no-build-isolation -e .)"
        )
    return core


def _core_shape(core, shape):
    """The compiled core's copy of one of coal's shapes (:func:`_convex`).

    The hull's very vertices and triangles, the box's half sides, the cylinder's radius
    and half length: both sides measure the same shapes.
    """
    if isinstance(shape, coal.ConvexBase):
        points = np.asarray(shape.points(), float)
        triangles = [shape.polygons(i) for i in range(shape.num_polygons)]
        return core.HullShape.convex(points, indices([[t[0], t[1], t[2]] for t in triangles]))
    if isinstance(shape, coal.Box):
        return core.HullShape.box(np.array(shape.halfSide, float))
    return core.HullShape.cylinder(float(shape.radius), float(shape.halfLength))


def _hull_vertices(points: np.ndarray) -> np.ndarray:
    """The vertices of the points' convex hull (the same hull, fewer points)."""
    import scipy.spatial

    return points[scipy.spatial.ConvexHull(points).vertices].copy()


def _convex(shape) -> tuple[object, np.ndarray]:
    """(the shape coal measures distances to, points spanning it in its own frame)."""
    if isinstance(shape, coal.BVHModelBase):
        vertices = np.asarray(shape.vertices())
        shape.buildConvexHull(True, "Qt")
        return shape.convex, vertices
    if isinstance(shape, coal.Box):
        half = np.asarray(shape.halfSide)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return shape, corners * half
    if isinstance(shape, coal.Cylinder):
        r, h = shape.radius, shape.halfLength
        angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        ring = np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1) / np.cos(np.pi / 16)
        return shape, np.concatenate([np.c_[ring, np.full(16, -h)], np.c_[ring, np.full(16, h)]])
    raise TypeError(f"unsupported collision shape {type(shape).__name__}")
