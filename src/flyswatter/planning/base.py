"""The planner interface shared by the seed and precise modes.

A planner turns a scenario into a :class:`Plan` once, before the arm moves:
the ballistic solution, the hit state and the joint motion. It neither
tracks the plan (:mod:`flyswatter.controllers`) nor runs it
(:mod:`flyswatter.physics`). Like Pinocchio's model, a planner is built once
(it owns the robot model and its precomputed checks) and serves any number of
scenarios.
"""

from __future__ import annotations

import abc
import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from flyswatter.errors import UnreachableError
from flyswatter.flight.sightings import Sightings
from flyswatter.model.ballistics import BallisticSolution
from flyswatter.model.robot import SwatterRobot
from flyswatter.model.scenario import ImpactLaw, Scenario
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.safety.promise import Promise
from flyswatter.safety.self_collision import SelfCollision
from flyswatter.trajectories.trajectory import MotionSequence


class HitState(NamedTuple):
    """The arm's state at the planned contact.

    Attributes:
        q: joint positions [rad].
        qd: joint velocities [rad/s].
        contact_point: where the tip (seed) or the plate (precise) meets the
            ball [m, world].
        normal: the plate normal at contact, along the launch [world, unit].
    """

    q: np.ndarray
    qd: np.ndarray
    contact_point: np.ndarray
    normal: np.ndarray


@dataclass(frozen=True)
class Plan:
    """Everything planned before the arm moves.

    Attributes:
        ballistic: the launch the ball needs.
        hit: the arm's state at contact.
        motion: setup, hit and return as joint trajectories.
        contact_time: planned time of the impact [s from start].
        q_start: the arm's configuration at t = 0 [rad].
        impact_law: the impact law the hit was planned for (the scenario's
            model, or the law of the backend that runs it).
        diagnostics: the planner's own numbers (a dataclass of its mode:
            :class:`~flyswatter.planning.seed.planner.SeedDiagnostics` or
            :class:`~flyswatter.planning.precise.planner.PreciseDiagnostics`).
    """

    ballistic: BallisticSolution
    hit: HitState
    motion: MotionSequence
    contact_time: float
    q_start: np.ndarray
    impact_law: ImpactLaw
    diagnostics: object = None


class Planner(abc.ABC):
    """Plans a swat for a scenario.

    Attributes:
        mode: the mode's name in :data:`flyswatter.simulation.registry.MODES`.
        adapts_to_physics: it plans with a physics backend's own impact law
            (:meth:`flyswatter.simulation.system.System.plan`); seed mode, the report's
            system, plans with the scenario's whatever runs it.
        reference: its verdict is the perfect-information reference's: it plans a moving
            fly on the fly's true path, and whether it accepts a scenario says whether the
            scenario is interceptable at all (precise mode; the seed's is no verdict).
        robot: the arm and swatter model it plans for; its clearances
            (:attr:`monitor`) and bodies (:attr:`bodies`) are built from it once
            and serve the planner's checks and every episode's safety filter.
    """

    mode: str
    adapts_to_physics: bool = False
    reference: bool = False

    def __init__(self, robot: SwatterRobot | None = None) -> None:
        self.robot = robot or SwatterRobot()

    @functools.cached_property
    def monitor(self) -> ClearanceMonitor:
        """The model's ground and base clearances, built once per planner."""
        return ClearanceMonitor(self.robot)

    @functools.cached_property
    def bodies(self) -> SelfCollision:
        """The model's bodies for self-collision distances, built once per planner."""
        return SelfCollision(self.robot)

    @abc.abstractmethod
    def plan(self, scenario: Scenario, law: ImpactLaw | None = None) -> Plan:
        """Plan the swat for ``law`` (by default the scenario's impact model).

        The scenario is never rewritten; the plan records the law
        (:attr:`Plan.impact_law`).

        Raises:
            UnreachableError: when no feasible hit exists (precise mode).
        """

    @abc.abstractmethod
    def start_configuration(self, scenario: Scenario) -> np.ndarray:
        """The arm's configuration at t = 0 [rad]."""

    def promise(self) -> Promise | None:
        """What an accepted plan promises (None: nothing, the seed)."""
        return None

    def warm_up(self) -> None:
        """Load now what the first plan would otherwise load on demand (libraries).

        :meth:`flyswatter.simulation.system.System.plan` calls it before its clock
        starts, so that a plan's reported time is planning alone. Loads nothing by
        default.
        """
        return None


@dataclass(frozen=True)
class Planned:
    """A planner's answer for one scenario, timed: its plan, or why there is none.

    Attributes:
        plan: the plan, or None if the planner refused the scenario.
        refusal: the planner's :class:`~flyswatter.errors.UnreachableError`, if it refused.
        time_ms: wall time of planning (scenario in, trajectory out) [ms].
        reference: for a plan made from the sensor's observations, the
            perfect-information reference's verdict on the same scenario (whether it
            accepted it); None when the plan is the reference's own.
        replans: for a plan made from the sensor's observations, how many plans were
            committed while the arm waited; None otherwise.
        replan_times_ms: the wall time of each of those planning calls [ms].
        sightings: for a plan made from the sensor's observations, the observations and
            every planning call's estimate and aim
            (:class:`~flyswatter.flight.sightings.Sightings`); None otherwise.
    """

    plan: Plan | None
    refusal: UnreachableError | None
    time_ms: float
    reference: bool | None = None
    replans: int | None = None
    replan_times_ms: tuple[float, ...] = ()
    sightings: Sightings | None = None
