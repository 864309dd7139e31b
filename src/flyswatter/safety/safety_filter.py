"""The safety filter: no command may drive the arm into the ground, its base or itself.

The simulator passes every command through :class:`SafetyFilter`: a command
that keeps every clearance non-negative over the period goes through
unchanged; otherwise the filter finds the nearest joint velocity that does (a
velocity damper on the offending points, as in collision-avoidance limits of
differential IK), and only if none is found stops the arm (a protective stop).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import cython_blas

from flyswatter.model import geometry
from flyswatter.model.dynamics import _compiled_core, doubles, indices, model_numbers
from flyswatter.safety.clearance import Clearance, ClearanceMonitor
from flyswatter.safety.pair_bounds import (
    REVOLVED_MARGIN,
    DisplacementRates,
    RevolvedBase,
    constant_gaps,
)
from flyswatter.safety.self_collision import (
    SelfCollision,
    SelfDistance,
    _core_shape,
)

SAFETY_MARGIN = 5e-4  # [m]: the filter aims this far above the ground / outside the base
SELF_WATCH_DISTANCE = 0.05  # [m]: the filter linearises the nearest pair nearer than this
# [m]: an exact check measures the nearest pair's distance up to this (a certificate's slack)
CERTIFIED_SELF_DISTANCE = 0.05
FILTER_ROUNDS = 6  # re-linearisations before the filter gives up and stops the arm
DUAL_ITERATIONS = 200  # Hildreth sweeps of the small projection QP
# periods, at most, that an exact check is taken ahead along the command (farther, the arm
# has usually sped up since the lapsed certificate, and the check misses the period)
AHEAD_PERIODS = 4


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
        revolved: (R,) for each pair of the fixed base with a body, a lower bound
            of its distance that no pan turn changes
            (:class:`~flyswatter.safety.pair_bounds.RevolvedBase`; -inf where not measured).
        slack: (G + 2 + P,) the ground's, the base's and the pairs', end to end
            (the rows of the filter's stacked displacement rates).
    """

    q: np.ndarray
    ground: np.ndarray
    base: np.ndarray
    pairs: np.ndarray
    revolved: np.ndarray
    slack: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "slack", np.concatenate([self.ground, self.base, self.pairs]))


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
    (:class:`~flyswatter.safety.pair_bounds.DisplacementRates`, the bounds the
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
        numbers = _filter_numbers(monitor, bodies)
        self.rates = numbers.rates
        self._stacked_rates, self._floors = numbers.stacked_rates, numbers.floors
        self._revolved, self._revolved_rows = numbers.revolved, numbers.revolved_rows
        self._measure = numbers.measure
        self._certificate: _Certificate | None = None
        self._covered = 0  # commands the certificate covered since its exact check
        self._ground_names = monitor.ground_names
        self.exact_checks = 0  # exact checks made (a projected command may need several)

    @property
    def certificate(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(q_c, slack, revolved) of the last exact check that passed, or None.

        What :meth:`__call__` proves the next commands safe from (:class:`_Certificate`):
        a compiled stretch of periods (:mod:`flyswatter.simulation.stretch`) checks its
        commands against the same numbers.
        """
        certificate = self._certificate
        if certificate is None:
            return None
        return certificate.q, certificate.slack, certificate.revolved

    @property
    def stacked_rates(self) -> np.ndarray:
        """(G + 2 + P, 6) the displacement rates of every slack of the certificate."""
        return self._stacked_rates

    @property
    def slack_floors(self) -> np.ndarray:
        """(G + 2 + P,) the least each slack keeps whatever the motion [m] (-inf: none).

        The pairs :func:`~flyswatter.safety.pair_bounds.constant_gaps` proves apart by more
        than REVOLVED_MARGIN at every configuration.
        """
        return self._floors

    @property
    def revolved_rows(self) -> np.ndarray:
        """(G + 2 + P,) each slack's row in :attr:`revolved_rates` (-1: not a base pair)."""
        return self._revolved_rows

    @property
    def revolved_rates(self) -> np.ndarray:
        """(R, 6) the base pairs' pan-free rates (:class:`.pair_bounds.RevolvedBase`)."""
        return self._revolved.rates

    @property
    def compiled_check(self) -> Any:
        """The compiled core's ``FilterCheck``: the exact check :meth:`_after` measures with.

        A compiled stretch (:mod:`flyswatter.simulation.stretch`) takes the same checks
        where the certificate lapses, and :meth:`resume` hands their outcome back.
        """
        return self._measure

    @property
    def covered(self) -> int:
        """The commands the certificate covered since its exact check."""
        return self._covered

    def resume(
        self,
        certificate: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
        covered: int,
        checks: int,
    ) -> None:
        """Take the filter's state from a compiled stretch that checked its lapses itself.

        Args:
            certificate: (q_c, slack, revolved) of its last exact check that passed (as
                :attr:`certificate` gives them), or None if there is none.
            covered: the commands that certificate covered since.
            checks: the exact checks it made, counted in :attr:`exact_checks`.
        """
        if certificate is not None:
            q, slack, revolved = certificate
            ground = len(self.rates.ground)
            self._certificate = _Certificate(
                q, slack[:ground], slack[ground : ground + 2], slack[ground + 2 :], revolved
            )
        self._covered = covered
        self.exact_checks += checks

    def count_covered(self, commands: int) -> None:
        """Count ``commands`` the certificate covered elsewhere (in a compiled stretch).

        They are commands :meth:`__call__` would have passed on the certificate; the
        next lapse takes its exact check ahead by their number, as if it had.
        """
        self._covered += commands

    def _after(self, q_next: np.ndarray) -> tuple[Clearance, SelfDistance | None, _Certificate]:
        """The clearances at q_next, the nearest pair if two bodies touch, what was measured.

        Measured in the compiled core (``cpp/filter_check.cpp``): each object's ground and
        base clearance (:meth:`ClearanceMonitor.object_clearances
        <flyswatter.safety.clearance.ClearanceMonitor.object_clearances>`), each pair's
        capsule bound and, for the pairs whose capsules come within
        CERTIFIED_SELF_DISTANCE, its exact distance, and those base pairs' distances to the
        revolved base (``tests/reference/filter_check.py`` is the Python form, compared
        bit for bit).
        """
        self.exact_checks += 1
        q_next = np.ascontiguousarray(q_next, dtype=float)
        ground, base, pairs, around, placements = self._measure.measure(q_next)
        clearance = self.monitor.summary(ground, base)
        own = None
        if pairs.min() < 0.0:
            own = self.self_collision.nearest(placements=placements, below=0.0)
        return clearance, own, _Certificate(q_next, ground, base, pairs, around)

    def _certified(self, q_next: np.ndarray) -> Clearance | None:
        """Lower bounds of the clearances at q_next if the last certificate covers it."""
        certificate = self._certificate
        if certificate is None:
            return None
        # what is left of each slack (ground objects, base, pairs) after the motion from there
        moved = np.abs(q_next - certificate.q)
        left = np.maximum(certificate.slack - self._stacked_rates @ moved, self._floors)
        n_ground = len(certificate.ground)
        smallest = left.min()
        if smallest < 0.0:
            # a pair of the base may still be proven apart by its pan-free bound
            rows = self._revolved_rows[left < 0.0]
            if rows.min() < 0:
                return None
            revolved = self._revolved
            if np.any(certificate.revolved[rows] - revolved.rates[rows] @ moved < REVOLVED_MARGIN):
                return None
        if smallest != smallest:  # a NaN: NumPy's summary says where
            return self.monitor.summary(left[:n_ground], left[n_ground : n_ground + 2])
        # the summary in scalars: the first lowest object, as np.argmin finds it
        ground = left[:n_ground].tolist()
        lowest = min(ground)
        base = min(left[n_ground : n_ground + 2].tolist())
        return Clearance(lowest, base, self._ground_names[ground.index(lowest)])

    def _certified_ahead(self, q_next: np.ndarray, qd: np.ndarray, dt: float) -> Clearance | None:
        """Lower bounds at q_next from an exact check further along the command, if they hold.

        The certificate that just lapsed covered :attr:`_covered` commands from where it
        was measured, most of them ahead of it: one measured half as many periods further
        along this command covers q_next as well while the arm keeps its way, and about as
        many periods past it. If it does not cover q_next (or finds the arm unsafe there),
        the lapsed one stays and q_next is checked exactly, as without it.
        """
        lookahead = min(self._covered // 2, AHEAD_PERIODS)
        if lookahead == 0:
            return None
        after, own, measured = self._after(q_next + qd * (dt * lookahead))
        if not after.safe or own is not None:
            return None
        lapsed, self._certificate = self._certificate, measured
        bound = self._certified(q_next)
        if bound is None:
            self._certificate = lapsed
        return bound

    def __call__(self, q: np.ndarray, qd: np.ndarray, dt: float) -> FilteredCommand:
        """The safe command nearest ``qd`` for the period [t, t + dt] from q."""
        q_next = q + qd * dt
        bound = self._certified(q_next)
        if bound is None:
            bound = self._certified_ahead(q_next, qd, dt)
        if bound is not None:
            self._covered += 1
            return FilteredCommand(qd, bound, modified=False, stopped=False)
        self._covered = 0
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


@dataclass(frozen=True)
class _FilterNumbers:
    """What a safety filter of one robot's bodies checks with, the same for every episode.

    Attributes:
        rates: the displacement rates of the ground objects, the base and the pairs.
        stacked_rates: (S, 6) every slack's rates in one matrix (one product bounds all).
        floors: (S,) the least each slack keeps whatever the motion (-inf: none): the
            pairs proven apart by more than REVOLVED_MARGIN at every configuration.
        revolved: the base pairs' pan-free bounds; revolved_rows (S,) each slack's row
            in them (-1: none, not a base pair).
        measure: the compiled exact check (:func:`_compiled_check`).
    """

    rates: DisplacementRates
    stacked_rates: np.ndarray
    floors: np.ndarray
    revolved: RevolvedBase
    revolved_rows: np.ndarray
    measure: Any


@functools.lru_cache(maxsize=8)
def _filter_numbers(monitor: ClearanceMonitor, bodies: SelfCollision) -> _FilterNumbers:
    """The filter's numbers for these bodies, built once (its arrays read-only)."""
    rates = DisplacementRates.of(bodies, monitor.ground_names)
    stacked = np.vstack([rates.ground, rates.base, rates.pairs])
    revolved = RevolvedBase(bodies, rates.pairs)
    rows = np.full(len(stacked), -1)
    first_pair = len(rates.ground) + len(rates.base)
    rows[first_pair + revolved.pairs] = np.arange(len(revolved.pairs))
    gaps = constant_gaps(bodies)
    floors = np.full(len(stacked), -np.inf)
    floors[first_pair:] = np.where(gaps > REVOLVED_MARGIN, gaps, -np.inf)
    for array in (stacked, rows, floors, revolved.rates):
        array.setflags(write=False)
    measure = _compiled_check(monitor, bodies, revolved)
    return _FilterNumbers(rates, stacked, floors, revolved, rows, measure)


def _compiled_check(monitor: ClearanceMonitor, bodies: SelfCollision, revolved: RevolvedBase):
    """The compiled core's ``FilterCheck``: the exact check's numbers, handed over once.

    The robot's model and collision objects, the clearances' meshes and swatter shapes,
    the bodies' compiled bounds and distances, and the revolved base's cylinder with a
    copy of each body's hull.
    """
    core = _compiled_core()
    robot = monitor.robot
    numbers = model_numbers(robot.model)
    objects = robot.collision_model.geometryObjects
    self_bodies, hulls = bodies.compiled
    if len(revolved.pairs):
        cylinder = revolved.placement
        radius, half_length = float(revolved.cylinder.radius), float(revolved.cylinder.halfLength)
        around = np.concatenate([cylinder.getRotation().ravel(), cylinder.getTranslation()])
    else:  # no base pair: a cylinder that no pair measures
        radius, half_length, around = 0.0, 0.0, np.r_[np.eye(3).ravel(), np.zeros(3)]
    return core.FilterCheck(
        parents=numbers["parents"],
        joint_types=numbers["joint_types"],
        axes=doubles(numbers["axes"]),
        joint_placements=doubles(numbers["placements"]),
        object_joints=[int(obj.parentJoint) for obj in objects],
        object_placements=doubles([_numbers(obj.placement) for obj in objects]).reshape(-1, 12),
        meshes=indices([index for index, _, _ in monitor.meshes]),
        vertices=[doubles(vertices) for _, _, vertices in monitor.meshes],
        plate=monitor.plate_index,
        handle=monitor.handle_index,
        plate_corners=doubles(monitor.plate_corners),
        plate_half_extents=doubles(monitor.plate_half_extents),
        handle_half_length=float(monitor.handle_half_length),
        handle_radius=float(monitor.handle_radius),
        base_radius=float(monitor.base_radius),
        segment_epsilon=geometry.SEGMENT_EPSILON,
        bodies=indices(bodies.indices),
        certified=CERTIFIED_SELF_DISTANCE,
        self_bodies=self_bodies,
        hulls=hulls,
        revolved_shapes=[
            core.HullShape.cylinder(radius, half_length),
            *(_core_shape(core, shape) for shape in bodies.shapes),
        ],
        revolved_pairs=indices(revolved.pairs),
        revolved_others=indices(revolved.others),
        cylinder=doubles(around),
        dgemv=cython_blas.__pyx_capi__["dgemv"],
    )


def _numbers(M) -> np.ndarray:
    """(12,) a pin.SE3: the rotation row by row, then the translation."""
    return np.concatenate([np.asarray(M.rotation).ravel(), np.asarray(M.translation)])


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
