"""The system: a mode's planner and controller and a physics backend, composed once.

A :class:`System` is built once from (mode, physics, config) and serves any
number of scenarios: :meth:`System.plan` plans one (for the impact law of the
backend that will run it), :meth:`System.run` runs it. The command line, the
viewer, the executors' workers, the examples and the bench scripts all go
through it; :func:`simulate` is the one-call convenience.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError, UnreachableError
from flyswatter.flight.base import FlyMotion
from flyswatter.flight.sensor import Sensor
from flyswatter.model.robot import SwatterRobot
from flyswatter.model.scenario import ImpactLaw, Scenario
from flyswatter.physics.base import ArmAtTouch, Physics
from flyswatter.physics.perturbation import Perturbation
from flyswatter.planning.base import Plan, Planned, Planner
from flyswatter.simulation.episode import MAX_EPISODE_TIME, run_episode
from flyswatter.simulation.registry import (
    DEFAULT_MODE,
    DEFAULT_PHYSICS,
    make_controller,
    make_physics,
    make_planner,
)
from flyswatter.simulation.result import EpisodeResult


class System:
    """A planner, its mode's controller and a physics backend, on one robot model.

    Args:
        mode: "seed" or "precise" (:data:`~flyswatter.simulation.registry.MODES`);
            by default the given planner's, else "precise".
        physics: a backend's name (:data:`~flyswatter.simulation.registry.PHYSICS`)
            or a backend built on the planner's robot.
        config: the mode's configuration (:class:`~flyswatter.config.SeedConfig`
            or :class:`~flyswatter.config.PreciseConfig`; default: the mode's own).
        robot: the arm and swatter model (default: a new one).
        planner: a planner to reuse instead (it owns the robot model and its
            checks; building one takes a while); then ``config`` and ``robot``
            must be left out.
        perturbation: how the world the backend executes differs from the
            model the planner and controller use
            (:class:`~flyswatter.physics.perturbation.Perturbation`; MuJoCo only,
            with ``physics`` a backend's name); the results carry its values.
        sensor: what the planner sees of a moving fly: with a sensor, a precise
            planner plans a ``constant`` or ``toss`` fly from its observations
            (:mod:`flyswatter.planning.precise.replanning`), and the results carry
            the perfect-information reference's verdict beside; without (the
            default), it plans on the fly's true path. A hovering fly is planned as
            ever either way.
        sensor_seed: the seed of the sensor's noise and dropouts.

    Attributes:
        planner: the mode's planner.
        controller: the mode's tracking controller.
        physics: the backend that runs the episodes.

    Raises:
        InvalidScenarioError: for an unknown mode or backend, or a mode that is
            not the given planner's.
    """

    def __init__(
        self,
        mode: str | None = None,
        physics: str | Physics = DEFAULT_PHYSICS,
        *,
        config: Any = None,
        robot: SwatterRobot | None = None,
        planner: Planner | None = None,
        perturbation: Perturbation | None = None,
        sensor: Sensor | None = None,
        sensor_seed: int = 0,
    ) -> None:
        self.sensor, self.sensor_seed = sensor, sensor_seed
        if planner is None:
            planner = make_planner(mode or DEFAULT_MODE, robot, config)
        elif mode is not None and mode != planner.mode:
            raise InvalidScenarioError(
                f"mode {mode!r} differs from the planner's, {planner.mode!r}"
            )
        elif config is not None or robot is not None:
            raise InvalidScenarioError("a System given a planner takes neither config nor robot")
        self.planner = planner
        self.controller = make_controller(planner)
        if isinstance(physics, Physics) and perturbation is not None:
            raise InvalidScenarioError("a perturbation needs the backend's name, not a backend")
        if isinstance(physics, Physics):  # a backend built perturbed says so in its results
            built = getattr(physics, "perturbation", None)
            perturbation = None if built is None or built.nominal else built
        self.perturbation = perturbation
        self.physics = (
            physics
            if isinstance(physics, Physics)
            else make_physics(physics, planner, perturbation)
        )

    @property
    def mode(self) -> str:
        """The mode's name."""
        return self.planner.mode

    @property
    def robot(self) -> SwatterRobot:
        """The arm and swatter model every part shares."""
        return self.planner.robot

    def plan(self, scenario: Scenario) -> Planned:
        """Plan ``scenario`` for this system's backend, timed.

        A planner that adapts to its physics (``Planner.adapts_to_physics``)
        plans with the backend's impact law for the scenario's model
        (:meth:`Physics.impact_law`); where that law depends on the arm at the
        touch, it plans a second time with the first plan's arm there, unless
        the planner refuses that (then the first plan stands). The time
        reported is both plans', without the libraries the planner loads on
        first use (:meth:`Planner.warm_up` runs before the clock). Seed mode,
        the report's system, plans with the scenario's model whatever runs it.
        """
        if self._estimated(scenario):
            return self._from_observations(scenario)
        return self._reference(scenario)

    def _reference(self, scenario: Scenario) -> Planned:
        """The plan on the fly's true path (a hovering fly's: its position), as above."""
        if not self.planner.adapts_to_physics:
            return self._timed(scenario, scenario.impact)
        backend = self.physics
        first = self._timed(scenario, backend.impact_law(scenario.impact, scenario.gravity))
        if first.plan is None or not backend.law_depends_on_arm:
            return first
        plan = first.plan
        _, q, qd, qdd = plan.motion.at_time(plan.contact_time + backend.touch_duration / 2)
        law = backend.impact_law(scenario.impact, scenario.gravity, ArmAtTouch(q, qd, qdd))
        second = self._timed(scenario, law)
        best = second if second.plan is not None else first
        return Planned(best.plan, best.refusal, first.time_ms + second.time_ms)

    def run(
        self,
        scenario: Scenario,
        planned: Planned | Plan | None = None,
        *,
        dt: float = WORLD.control_period,
        max_time: float = MAX_EPISODE_TIME,
        safety_filter: bool = True,
        record: bool = True,
    ) -> EpisodeResult:
        """Run one episode of ``scenario``: planned here unless a plan is given.

        Args:
            scenario: the validated inputs.
            planned: a plan already made for ``scenario`` (timed, as
                :meth:`plan` gives it, or a bare :class:`~flyswatter.planning.base.Plan`,
                whose planning time is then reported as 0).
            dt: control period [s].
            max_time: hard end of the episode [s].
            safety_filter: keep every command out of the ground, the base and the
                arm itself. Only for analysis (``bench/seed_analysis.py`` measures
                how deep the report's unconstrained arm would go); the CLI never
                turns it off.
            record: keep the episode record (``EpisodeResult.record``). With or
                without, the held arm's periods of a flight run at once where the
                backend can prove them clear (:meth:`Physics.coast`); without, they
                leave no samples: every number of the result is the same.
        """
        if isinstance(planned, Plan):
            planned = Planned(planned, None, 0.0)
        planned = planned or self.plan(scenario)
        result = run_episode(
            self.planner, self.controller, self.physics, scenario, planned, dt, max_time,
            safety_filter, record,
        )  # fmt: skip
        if self.perturbation is None:
            return result
        return dataclasses.replace(result, perturbation=self.perturbation.values())

    def _estimated(self, scenario: Scenario) -> bool:
        """Whether ``scenario`` is planned from the sensor's observations."""
        from flyswatter.planning.precise.replanning import ESTIMATED_MOTIONS

        reference = getattr(self.planner, "reference", False)
        return self.sensor is not None and reference and scenario.fly_motion in ESTIMATED_MOTIONS

    def _from_observations(self, scenario: Scenario) -> Planned:
        """The plan from the sensor's observations, beside the reference's verdict.

        The sensor observes the fly's true path (the world's side); the planner sees
        only the observations. The plans are made for the backend's impact law for the
        scenario's model (the law at the arm of the first plan, which the reference
        adds where the law depends on it, is not: the arm at the touch is not known
        before the plan). The time reported is the planning calls' total.
        """
        from flyswatter.planning.precise.replanning import HORIZON, Replanning

        motion = scenario.motion
        assert self.sensor is not None and isinstance(motion, FlyMotion)
        reference = self._reference(scenario).plan is not None
        law: ImpactLaw = scenario.impact
        if self.planner.adapts_to_physics:
            law = self.physics.impact_law(scenario.impact, scenario.gravity)
        observations = self.sensor.observe(motion, HORIZON, self.sensor_seed)
        replanning = Replanning(self.planner)  # type: ignore[arg-type]  # a precise planner
        self.planner.warm_up()
        replanned = replanning.plan(scenario, law, observations, self.sensor.noise)
        return Planned(
            replanned.plan, replanned.refusal, sum(replanned.times_ms), reference=reference,
            replans=replanned.replans, replan_times_ms=replanned.times_ms,
            sightings=replanned.sightings,
        )  # fmt: skip

    def _timed(self, scenario: Scenario, law: ImpactLaw) -> Planned:
        self.planner.warm_up()  # loading is not planning
        started = time.perf_counter()
        try:
            plan = self.planner.plan(scenario, law)
        except UnreachableError as refusal:
            return Planned(None, refusal, 1e3 * (time.perf_counter() - started))
        return Planned(plan, None, 1e3 * (time.perf_counter() - started))


def simulate(
    scenario: Scenario,
    mode: str | None = None,
    *,
    physics: str | Physics = DEFAULT_PHYSICS,
    plan: Plan | Planned | None = None,
    planner: Planner | None = None,
    dt: float = WORLD.control_period,
    max_time: float = MAX_EPISODE_TIME,
    safety_filter: bool = True,
    record: bool = True,
) -> EpisodeResult:
    """Plan (unless a plan is given) and run one swat: ``System(...).run(...)`` in one call.

    Args:
        scenario: the validated inputs.
        mode: "seed" or "precise"; by default the planner's when ``planner``
            is given, else "precise".
        physics: the backend's name or a backend to run the commands in.
        plan: a plan already made for ``scenario`` (see :meth:`System.run`).
        planner: a planner to reuse (building one takes a while).
        dt: control period [s].
        max_time: hard end of the episode [s].
        safety_filter: keep every command clear (see :meth:`System.run`).
        record: keep the episode record.

    Returns:
        The result, with its record unless ``record`` is False.

    Raises:
        InvalidScenarioError: for an unknown mode or physics backend, or a mode
            that is not the given planner's.
    """
    system = System(mode, physics, planner=planner)
    return system.run(
        scenario, plan, dt=dt, max_time=max_time, safety_filter=safety_filter, record=record
    )
