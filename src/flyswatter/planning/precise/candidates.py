"""The hit candidates of one search: launches, hit states and their time bounds.

For each launch of a :class:`SearchGrid` (flight times around the
minimum-speed one, the ball centre aimed at z = radius over the basket
centre), the plate's face on the ball with its normal along the launch,
every pan angle about the normal and every IK branch
(:mod:`flyswatter.planning.precise.hit_states`), with a 5-task hit velocity inside the joint
speed limits where the null space allows one. :func:`candidate_stream` builds
the stream the best-first search (:mod:`flyswatter.planning.precise.planner`)
draws from, in batches, in order of a lower bound on the time to contact.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flyswatter.config import UR10, SearchConfig
from flyswatter.errors import UnreachableError
from flyswatter.model import ballistics, ur_kinematics
from flyswatter.model.geometry import CONTACT_OFFSET
from flyswatter.model.scenario import ImpactLaw, Scenario
from flyswatter.planning.precise import refusals
from flyswatter.planning.precise.hit_states import (
    HitCandidates,
    HitPoses,
    hit_poses,
    hit_velocities,
)
from flyswatter.planning.precise.incoming import launch_normals
from flyswatter.planning.precise.launches import launches
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.trajectories.ruckig_motion import KinematicLimits
from flyswatter.trajectories.time_bounds import minimum_time_bound, travel_time_bound

BATCH = 32  # poses per batch of the candidate stream
# the batch doubles, up to this, while no pose has been within the speed limits: a search
# that finds none processes every pose (to say why), in few large batches
MAX_BATCH = 1024
NULL_SAMPLES = 9  # spin rates tried per hit state
NULL_EDGE = 0.05  # share of the feasible spin interval left out at each end


@dataclass(frozen=True)
class SearchGrid:
    """The launches and paddle rotations one search tries."""

    flight_time_factors: tuple[float, ...]  # times the minimum-speed flight time
    pans: np.ndarray  # [rad] about the normal
    max_checks: int  # full motion checks before giving up
    # approaches through a pre-hit pose for candidates whose direct one is too low: only
    # in the last search, so that a slow detour found on the coarse grid does not stand
    # in for a sooner direct hit on the fine one
    pre_hit: bool = False

    @classmethod
    def of(cls, search: SearchConfig, pre_hit: bool = False) -> SearchGrid:
        """The grid of a configured search."""
        return cls(
            search.flight_time_factors,
            pans(search.pan_samples),
            search.max_candidates_checked,
            pre_hit=pre_hit,
        )


def pans(n: int) -> np.ndarray:
    """n pan angles about the normal, evenly over the circle [rad]."""
    return np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)


@dataclass(frozen=True)
class Candidate:
    """One hit option: a launch and a hit state."""

    ballistic: ballistics.BallisticSolution
    tip_position: np.ndarray  # [m, world] at contact
    q: np.ndarray  # [rad]
    qd: np.ndarray  # [rad/s]
    speed_ratio: float
    pan: float  # [rad]
    branch: int
    time_bound: float  # [s], lower bound on the time to contact


class CandidateStream(Sequence):
    """The hit states of one search, their velocities computed batch by batch.

    The IK stage (every pose) is done up front; the rest -- the hit tasks'
    velocities, the speed-limit filter, the certainly-in-the-ground filter and
    the soonest spin rate -- runs on ``BATCH`` poses at a time (doubling up to
    ``MAX_BATCH`` while none has been within the speed limits), in order of a
    travel-time bound that is below every time bound the batch can produce.
    ``frontier`` is that bound for the next batch (inf when none is left): no
    candidate yet to come can be sooner. A :class:`Candidate` is built only for
    the few the planner looks at.
    """

    def __init__(
        self,
        scenario: Scenario,
        q_start: np.ndarray,
        solutions: list[ballistics.BallisticSolution],
        tips: np.ndarray,
        tip_velocities: np.ndarray,
        poses: HitPoses,
        limits: KinematicLimits,
        monitor: ClearanceMonitor,
        ground_margin: float,
    ) -> None:
        self.scenario, self.q_start = scenario, q_start
        self.solutions, self.tips, self.tip_velocities = solutions, tips, tip_velocities
        self.limits, self.monitor, self.ground_margin = limits, monitor, ground_margin
        travel = travel_time_bound(q_start, poses.q, limits.velocity, limits.acceleration)
        order = np.argsort(travel, kind="stable")
        self.poses, self.travel = poses.take(order), travel[order]
        self.done = 0  # poses processed
        self.batch = BATCH  # poses in the next batch
        self.found: list[HitCandidates] = []
        self.bound_batches: list[np.ndarray] = []
        self.bounds = np.zeros(0)
        self.best: tuple[float, np.ndarray | None] = (math.inf, None)
        self.within_speed = 0  # candidates within the speed limits, in the ground or not

    @property
    def frontier(self) -> float:
        """A lower bound on the time bound of every candidate still to come [s]."""
        return float(self.travel[self.done]) if self.done < len(self.travel) else math.inf

    def next_batch(self) -> range:
        """Process the next batch of poses; returns the indices of its candidates."""
        rows = np.arange(self.done, min(self.done + self.batch, len(self.travel)))
        self.done = int(rows[-1]) + 1 if len(rows) else self.done
        found = hit_velocities(
            self.poses.take(rows),
            self.tip_velocities,
            self.limits.velocity,
            least_demanding=self.within_speed == 0,
        )
        if len(found):
            k = int(np.argmin(found.speed_ratio))
            if found.speed_ratio[k] < self.best[0]:
                self.best = (float(found.speed_ratio[k]), found.qd[k])
        found = found.take(found.speed_ratio <= 1.0)
        self.within_speed += len(found)
        if not self.within_speed:
            # no result depends on the batching: each pose's velocities are its own, and
            # the least demanding ones (for a refusal's reason) are found for every pose
            # as long as none has been within the limits
            self.batch = min(2 * self.batch, MAX_BATCH)
        if len(found):
            # drop the hit poses certainly in the ground (the exact test is in motion_check)
            links = ur_kinematics.link_placements(found.q)
            upper = self.monitor.ground_upper_bound(links)
            found = found.take(upper >= self.ground_margin)
        if not len(found):
            return range(len(self.bounds), len(self.bounds))
        found, bounds = soonest_null_velocity(self.q_start, found, self.limits)
        first = len(self.bounds)
        self.found.append(found)
        self.bound_batches.append(bounds)
        self.bounds = np.concatenate([self.bounds, bounds])
        self._offsets = np.cumsum([0] + [len(f) for f in self.found])
        return range(first, len(self.bounds))

    def exhaust(self) -> None:
        """Process every batch left."""
        while self.done < len(self.travel):
            self.next_batch()

    def refusal(self) -> UnreachableError:
        """Why no candidate exists (after :meth:`exhaust`; :func:`refusals.no_candidate`)."""
        in_the_ground = bool(self.within_speed and not len(self.bounds))
        return refusals.no_candidate(
            self.scenario, self.best, self.limits, in_the_ground, self.ground_margin
        )

    def __len__(self) -> int:
        return len(self.bounds)

    def __getitem__(self, i: int) -> Candidate:  # type: ignore[override]  # no slices
        if not 0 <= i < len(self.bounds):
            raise IndexError(i)
        batch = int(np.searchsorted(self._offsets, i, side="right")) - 1
        found, j = self.found[batch], i - int(self._offsets[batch])
        return Candidate(
            self.solutions[found.contact[j]],
            self.tips[found.contact[j]],
            found.q[j],
            found.qd[j],
            float(found.speed_ratio[j]),
            float(found.pan[j]),
            int(found.branch[j]),
            float(self.bounds[i]),
        )


def candidate_stream(
    scenario: Scenario,
    q_start: np.ndarray,
    grid: SearchGrid,
    limits: KinematicLimits,
    monitor: ClearanceMonitor,
    ground_margin: float,
    max_flight_time: float,
    law: ImpactLaw,
) -> CandidateStream:
    """The hit states of a grid's launches, to be processed batch by batch.

    Args:
        scenario: the fly, the basket and the gravity.
        q_start: the arm at t = 0 [rad] (the time bounds start there).
        grid: the flight times and pans tried.
        limits: the planning limits (speeds filter the hits; speeds and
            accelerations give the time bounds).
        monitor: the ground clearances (hit poses certainly in the ground are
            dropped).
        ground_margin: the planner's ground margin [m].
        max_flight_time: the longest flight planned [s].
        law: the impact law the hits are planned for (the tip velocity a launch needs).

    Raises:
        UnreachableError: when no launch of the grid leaves the fly (:func:`launches`).
    """
    fly = scenario.fly_position
    solutions = launches(scenario, grid.flight_time_factors, max_flight_time)
    normals = launch_normals(  # a moving fly's ball: the normal its incoming law needs
        law, [s.direction for s in solutions], [s.launch_velocity for s in solutions]
    )
    tips = fly - CONTACT_OFFSET * normals
    tip_velocities = np.array([law.tip_velocity_for(s.launch_velocity) for s in solutions])
    lower, upper = np.asarray(UR10.position_lower), np.asarray(UR10.position_upper)
    poses = hit_poses(tips, normals, q_start, lower, upper, grid.pans)
    return CandidateStream(
        scenario, q_start, solutions, tips, tip_velocities, poses, limits, monitor, ground_margin
    )


def soonest_null_velocity(
    q_start: np.ndarray, found: HitCandidates, limits: KinematicLimits
) -> tuple[HitCandidates, np.ndarray]:
    """Use the null space to hit sooner.

    For each candidate, take the spin rate about the normal (α along the null
    direction, inside the speed limits) whose hit velocity has the smallest
    lower bound on the time to reach it.

    α is sampled across the feasible interval (its ends excluded, so that no
    joint arrives exactly at its limit) and at the current choice.

    Returns:
        The candidates with their new hit velocities, and those bounds [s].
    """
    # finite: the null direction is a unit vector, so some joint's limits bound α
    lo, hi = found.null_range[:, 0], found.null_range[:, 1]
    fractions = np.linspace(NULL_EDGE, 1.0 - NULL_EDGE, NULL_SAMPLES)
    alphas = np.concatenate(
        [np.zeros((len(found), 1)), lo[:, None] + fractions[None, :] * (hi - lo)[:, None]],
        axis=1,
    )  # (K, 1 + NULL_SAMPLES): the current choice, then across the interval
    qd = found.qd[:, None, :] + alphas[..., None] * found.null_direction[:, None, :]
    bounds = minimum_time_bound(
        q_start,
        found.q[:, None, :],
        qd,
        limits.velocity,
        limits.acceleration,
        limits.jerk,
    )  # (K, S)
    best = np.argmin(bounds, axis=1)
    rows = np.arange(len(found))
    chosen = qd[rows, best]
    ratio = np.abs(chosen / limits.velocity).max(axis=1)
    found = dataclasses.replace(found, qd=chosen, speed_ratio=ratio)
    return found, bounds[rows, best]
