"""Interception from what the sensor sees: the fly's predicted path, replanned while the arm waits.

The perfect-information reference (:mod:`flyswatter.planning.precise.intercept`) plans
on the fly's true path. Here the planner sees only the sensor's observations
(:class:`~flyswatter.flight.sensor.Observations`: late by the latency, noisy, some
lost): an estimator (:mod:`flyswatter.flight.estimators`: the constant-velocity
Kalman filter for a ``constant`` fly, the ballistic one for a ``toss``, the flight IMM
of a straight and a turning mode for a ``levy`` fly) takes them in arrival order, and
its state, traced along its own model, is the *predicted* path (a levy fly's: the
straight line it is on, as if it never turned again).
The same :class:`~flyswatter.planning.precise.intercept.Interception` plans on it in
place of the true one, and proves the motion against the ball on that predicted path.

**Honest timing.** A plan made from the observations that have arrived by t takes
effect only at t + :data:`PLANNING_BUDGET`, the time given to planning: the arm may
not leave its start pose before then (the interception's earliest start). The
measured time of each planning call is reported beside the budget
(:attr:`Replanned.times_ms`).

**The replanning rule.** The first plan is made once :data:`MIN_OBSERVATIONS`
observations have arrived, then one at every :data:`REPLAN_EVERY`-th further arrival
(to bound the cost; at most :data:`MAX_PLANS` calls; see the backoff). While the arm
is still at rest at its start pose when the new plan would take effect (the committed
plan's wait is not over), each step plans anew; a new proven plan is committed in place
of the last one, and a refused one leaves the last committed plan in force.

**Replanning while the arm moves.** Once the arm has left the start pose, a step whose
estimate has drifted from the committed aim (the fly predicted at the committed contact
farther than :data:`REAIM_DISTANCE` from the aim, or :data:`REAIM_SPEED` off the velocity
planned for) plans a continuation: the committed motion until the step's plan takes
effect, then a new approach from the arm's state there
(:meth:`~flyswatter.planning.precise.intercept.Interception.continued`), proven as
every motion is and committed in place of the last plan if it is; the hold's rule does
not apply to it (the arm is moving: a continuation is a correction, committed on the
best estimate there is). No continuation takes effect later than :data:`REPLAN_LEAD`
before the committed contact.

**The hold: leave on a good enough estimate.** Each step plans the earliest contact
the arm can make from the plan's effect, the interception's rule. But a plan that
leaves at once is never replanned, and its estimate may be young: if the prediction's
bound at its contact is wider than :data:`COMMIT_BOUND`, the step plans again, the arm
leaving no sooner than :data:`HOLD_INTERVALS` replanning intervals later (the
sensor's mean arrivals so far), and commits that plan if one is proven: the arm waits
at rest for the next estimate, which replaces it. If no later plan is proven (the fly
would leave the arm's reach) the earliest one is committed: it leaves on what is
known. So a fly met soon is met at once, and one met late, whose prediction reaches
far, waits until its estimate is good enough to aim at, or until waiting would lose
it. Every committed plan holds the arm at the start pose until it departs, so
the executed motion is the last committed plan's from t = 0: the episode runs that
plan against the fly's *true* path, and the promise compares the episode with it as
with any plan; a miss is a miss.

**The backoff.** While no plan is in force, a refused step makes the next one wait twice
as many observations as the last gap (from :data:`REPLAN_EVERY` up to :data:`MAX_GAP`):
a fly no estimate so far could meet seldom becomes one the next estimate meets, and each
refused step scans every aim of the path. Once a plan is committed the steps come every
:data:`REPLAN_EVERY` observations again.

**The scan.** Each step's interception scans its aims from one aim step before the
contact of the last step's earliest plan, not from the plan's effect: the aims before
it were refused on an estimate a few observations younger, which barely differs, and
scanning them again is most of a step's cost when the fly's early path is out of the
arm's reach. A held plan's scan starts at its step's earliest contact. So a step may
miss a contact earlier than the last one's by more than an aim step, which a new
estimate seldom opens, and its fixed point, started later, may settle on a later
contact than a scan from the effect would.

**The prediction's bound.** The plan is proven against the predicted path, and the true
ball is elsewhere by the prediction's error, so the waiting ball's margin before the
final approach is widened by a bound on that error (:func:`prediction_bound`):
:data:`BOUND_SIGMAS` standard deviations along the largest eigenvalue of the predicted
position's covariance, the filter's estimate carried along its own model, at the worse
end of the span from the last observation to the contact (the span the arm moves in). It
is a bound in probability, not a proof: the sensor's noise is Gaussian, so at any
instant the true ball lies outside it with a small probability (at most that of a chi-
square of three degrees beyond nine, about 3 %, for three sigmas), and it covers the
estimate's error only -- a ``constant`` or ``toss`` fly follows its filter's model
exactly, so the model adds none; a fly that leaves the model (a turn, drag) is not
covered: a ``levy`` fly's saccades are not, and one that turns too late for a
continuation is missed, or touched early; the safety
promise (ground, base, self, limits) is the arm's own and holds whatever the fly does.
The plate's final approach keeps its rule: contact itself needs the plate to meet the
ball (its travel grows by the bound, so that it starts as far from the ball as the
widened margin asks), and the promise measures the clearance to the true ball.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from flyswatter.errors import InvalidScenarioError, Refusal, UnreachableError
from flyswatter.flight.base import FlyMotion
from flyswatter.flight.estimators import (
    CONSTANT_ACCELERATION_SIGMA,
    BallisticEstimator,
    ConstantVelocityEstimator,
    Estimator,
    FlightEstimator,
    transition,
)
from flyswatter.flight.motions import ConstantVelocity, Toss
from flyswatter.flight.sensor import Observations
from flyswatter.flight.sightings import PlanningCall, Sightings
from flyswatter.model.scenario import ImpactLaw, Scenario
from flyswatter.planning.base import Plan
from flyswatter.planning.precise.intercept import AIM_STEP, HORIZON, Interception

if TYPE_CHECKING:
    from flyswatter.planning.precise.planner import PrecisePlanner

PLANNING_BUDGET = 0.05  # [s]: from the last observation a plan uses to when it takes effect
# observations the first plan waits for: 0.19 s of a 100 Hz sensor's, over which 3 mm of
# noise leaves the velocity known to about a centimetre per second (fewer: the first,
# earliest plan leaves at once on a velocity nearly ten times worse, and misses)
MIN_OBSERVATIONS = 20
REPLAN_EVERY = 5  # then a plan at every this many further observations
MAX_GAP = 40  # observations: the backoff's longest wait after refused steps
MAX_PLANS = 40  # planning calls before a fly no estimate could plan is refused
NOISE_FLOOR = 1e-4  # [m]: the filter's measurement sigma for a noiseless sensor
ESTIMATED_MOTIONS = ("constant", "levy", "toss")  # the motions an estimator here follows
BOUND_SIGMAS = 3.0  # the prediction's bound: this many standard deviations of its error
# [m]: a plan whose prediction's bound at contact is wider holds the arm for a better estimate
COMMIT_BOUND = 0.01
HOLD_INTERVALS = 1.5  # the hold: this many replanning intervals of the sensor's mean arrivals
# Replanning while the arm moves: a step whose estimate puts the fly, at the committed
# contact, farther than REAIM_DISTANCE [m] from where the committed plan aims, or moving
# faster than REAIM_SPEED [m/s] off the velocity it planned for, plans a continuation; no
# continuation takes effect later than REPLAN_LEAD [s] before the committed contact.
REAIM_DISTANCE = 0.005
REAIM_SPEED = 0.05
REPLAN_LEAD = 0.1


@dataclass(frozen=True)
class Replanned:
    """The interception planned from the observations, and what its planning cost.

    Attributes:
        plan: the last committed plan, in the episode's time (its wait from t = 0);
            None if no plan from the observations was proven.
        refusal: then why (``no interception ... from the sensor's observations``).
        replans: how many plans were committed (the first one included).
        times_ms: the wall time of each planning call [ms], committed or not.
        departure: when the committed plan leaves the start pose [s] (None: no plan).
        sightings: the observations and every planning call's estimate and aim, for
            display (:class:`~flyswatter.flight.sightings.Sightings`).
    """

    plan: Plan | None
    refusal: UnreachableError | None
    replans: int
    times_ms: tuple[float, ...]
    departure: float | None
    sightings: Sightings | None = None


def estimator_for(scenario: Scenario, noise: float) -> Estimator:
    """The estimator of the scenario's motion, for a sensor of sigma ``noise`` [m]."""
    sigma = max(noise, NOISE_FLOOR)
    if scenario.fly_motion == "constant":
        return ConstantVelocityEstimator(sigma, CONSTANT_ACCELERATION_SIGMA)
    if scenario.fly_motion == "toss":
        return BallisticEstimator(sigma, scenario.gravity)
    if scenario.fly_motion == "levy":
        return FlightEstimator(sigma)
    raise InvalidScenarioError(
        f"no estimated interception of a {scenario.fly_motion} fly; it follows "
        f"{' and '.join(ESTIMATED_MOTIONS)} flies"
    )


def predicted_motion(scenario: Scenario, estimator: Estimator) -> FlyMotion:
    """The estimator's path as a motion from t = 0: its state traced back along its model.

    A ``levy`` fly's is the straight line of its estimated position and velocity (the
    flight IMM's mixed state): the segment it is on, as if it never turned again.

    Raises:
        InvalidScenarioError: the traced-back start puts the ball into the ground, or the
            estimated velocity is beyond a fly's bound.
    """
    assert estimator.time is not None
    t = estimator.time
    mean = estimator.mean
    position, velocity = mean[:3], mean[3:]
    if scenario.fly_motion == "toss":
        g = np.array([0.0, 0.0, scenario.gravity])
        start = position - velocity * t + 0.5 * g * t * t
        return Toss(start, velocity - g * t, scenario.gravity)
    return ConstantVelocity(position - velocity * t, velocity)


def prediction_bound(estimator: Estimator, contact: float) -> float:
    """The bound [m] on the true ball's distance from the predicted path until ``contact``.

    :data:`BOUND_SIGMAS` times the square root of the largest eigenvalue of the
    estimate's position covariance carried along its model, F(dt) P F(dt)^T with dt
    from the estimate's time, at the worse end of the span from the last observation
    to the contact (the span in which the arm leaves its start pose and moves): along
    every direction it is a convex quadratic in dt, so its largest eigenvalue over the
    span is greatest at one of its ends. Before the last observation the arm is at rest at
    its start pose; the ball's path there was observed, and the bound does not claim
    to cover the path traced back to it. The filter's process noise over the horizon
    is left out: it allows for a fly that leaves the model, which a ``constant`` or
    ``toss`` fly does not (see the module).
    """
    assert estimator.time is not None
    worst = 0.0
    for dt in (0.0, contact - estimator.time):
        F = transition(dt)
        position = (F @ estimator.covariance @ F.T)[:3, :3]
        worst = max(worst, float(np.linalg.eigvalsh(position)[-1]))
    return BOUND_SIGMAS * math.sqrt(worst)


def _known_acceleration(scenario: Scenario) -> np.ndarray:
    """The acceleration the estimator's model knows [m/s^2]: gravity for a toss, else none."""
    if scenario.fly_motion == "toss":
        return np.array([0.0, 0.0, scenario.gravity])
    return np.zeros(3)


class Replanning:
    """The interception from the sensor's observations (see the module).

    Args:
        planner: the precise planner whose interception plans each predicted path.
    """

    def __init__(self, planner: PrecisePlanner) -> None:
        self.interception = Interception(planner)

    def plan(
        self, scenario: Scenario, law: ImpactLaw, observations: Observations, noise: float
    ) -> Replanned:
        """The last committed plan of the replanning rule, from ``observations``, or why none.

        Args:
            scenario: the scenario; its motion is not read (only its kind, to choose
                the estimator).
            law: the impact law planned for.
            observations: the sensor's observations, in arrival order.
            noise: the sensor's noise sigma [m], the filter's measurement noise.
        """
        estimator = estimator_for(scenario, noise)
        committed: Plan | None = None
        departure = HORIZON
        replans, times_ms = 0, list[float]()
        calls, known = list[PlanningCall](), _known_acceleration(scenario)
        scan_from = 0.0  # [s]: where the last step's earliest plan was found (0: none)
        next_step, gap = MIN_OBSERVATIONS, REPLAN_EVERY  # the observations the next step waits for
        last = f"fewer than {MIN_OBSERVATIONS} observations in time to plan"
        aimed_path: FlyMotion | None = None  # the predicted path the committed plan aims on

        def record(plan: Plan | None, k: int, effect: float) -> None:
            """A planning call's estimate, its aim and whether it was committed."""
            contact = None if plan is None else plan.contact_time
            bound = None if contact is None else prediction_bound(estimator, contact)
            arrival = float(observations.arrives_at[k])
            calls.append(PlanningCall.of(estimator, arrival, effect, known, contact, bound,
                                         committed=plan is not None))  # fmt: skip

        for k in range(observations.arrives_at.size):
            estimator.update(float(observations.measured_at[k]), observations.position[k])
            seen = k + 1
            if seen < next_step:
                continue
            effect = float(observations.arrives_at[k]) + PLANNING_BUDGET
            if len(times_ms) == MAX_PLANS or (committed is None and effect > departure):
                break
            if committed is not None and effect > departure:  # the arm has left
                assert aimed_path is not None
                if effect > committed.contact_time - REPLAN_LEAD:
                    break  # too late to change the hit: the committed plan is kept
                next_step = seen + REPLAN_EVERY
                try:
                    predicted = predicted_motion(scenario, estimator)
                except InvalidScenarioError:  # traced back into the ground: no path to aim on
                    continue
                if not _drifted(predicted, aimed_path, committed):
                    continue
                started = time.perf_counter()
                try:
                    plan = self._continued(scenario, law, estimator, predicted, committed, effect)
                except (InvalidScenarioError, UnreachableError) as refusal:
                    last = f"at t = {effect:.3f} s: {refusal}"
                    plan = None
                times_ms.append(1e3 * (time.perf_counter() - started))
                if plan is not None:
                    committed, replans, aimed_path = plan, replans + 1, predicted
                record(plan, k, effect)
                continue
            started = time.perf_counter()
            hold = effect + HOLD_INTERVALS * REPLAN_EVERY * _mean_interval(observations, k)
            try:
                plan, leaves, scan_from = self._step(
                    scenario, law, estimator, (effect, hold, scan_from)
                )
            except (InvalidScenarioError, UnreachableError) as refusal:
                last = f"at t = {effect:.3f} s: {refusal}"
                plan, scan_from = None, 0.0
            times_ms.append(1e3 * (time.perf_counter() - started))
            if plan is not None:
                committed, departure, replans = plan, leaves, replans + 1
                aimed_path = predicted_motion(scenario, estimator)
            # nothing in force after a refusal: the next step waits twice as long (the backoff)
            gap = REPLAN_EVERY if committed is not None else min(2 * gap, MAX_GAP)
            next_step = seen + gap
            record(plan, k, effect)
        sightings = Sightings(observations, tuple(calls), BOUND_SIGMAS)
        if committed is None:
            none = UnreachableError(
                f"no interception of the {scenario.fly_motion} fly from the sensor's "
                f"observations ({len(times_ms)} plans tried; last {last})",
                Refusal.NO_INTERCEPTION,
                aims=len(times_ms),
            )
            return Replanned(None, none, 0, tuple(times_ms), None, sightings)
        return Replanned(committed, None, replans, tuple(times_ms), departure, sightings)

    def _continued(
        self,
        scenario: Scenario,
        law: ImpactLaw,
        estimator: Estimator,
        predicted: FlyMotion,
        committed: Plan,
        effect: float,
    ) -> Plan:
        """A plan that continues the committed one from ``effect`` [s], on the new estimate.

        ``predicted``: the estimate's path (:func:`predicted_motion`).

        The committed approach until ``effect`` (the arm runs it until the new plan takes
        effect), then the first proven hit on the predicted path, its aims from the
        committed contact on (:meth:`~flyswatter.planning.precise.intercept.Interception.
        continued`).

        Raises:
            InvalidScenarioError, UnreachableError: no continuation is proven.
        """
        return self.interception.continue_plan(
            _aimed_on(scenario, predicted), law, committed, effect,
            uncertainty=lambda contact: prediction_bound(estimator, contact),
        )  # fmt: skip

    def _step(
        self,
        scenario: Scenario,
        law: ImpactLaw,
        estimator: Estimator,
        times: tuple[float, float, float],
    ) -> tuple[Plan, float, float]:
        """One planning step: the earliest plan on the estimate's path, or a held one.

        ``times`` [s]: (effect, hold, scan_from). The earliest plan leaving no sooner than
        ``effect``, its aims scanned from :data:`~flyswatter.planning.precise.intercept.
        AIM_STEP` before ``scan_from`` (see the module); if its prediction's bound at
        contact is wider than :data:`COMMIT_BOUND`, the earliest leaving no sooner than
        ``hold`` instead (the arm waits for the next estimate) where one is proven.
        Returns (the plan, when it leaves the start pose [s], the earliest plan's contact
        time [s]: where the next step's scan starts). An earliest plan that leaves no
        sooner than ``hold`` is held already: it is returned as it is.

        Raises:
            InvalidScenarioError, UnreachableError: no plan leaving at ``effect`` is proven.
        """
        effect, hold, scan_from = times
        predicted = predicted_motion(scenario, estimator)
        aimed = _aimed_on(scenario, predicted)

        def intercept(earliest: float, first_aim: float) -> tuple[Plan, float]:
            return self.interception.intercept(
                aimed, law, earliest_start=earliest,
                uncertainty=lambda contact: prediction_bound(estimator, contact),
                first_aim=first_aim,
            )  # fmt: skip

        plan, leaves = intercept(effect, scan_from - AIM_STEP)
        earliest = plan.contact_time
        if leaves >= hold or prediction_bound(estimator, earliest) <= COMMIT_BOUND:
            return plan, leaves, earliest  # it waits past the hold already, or may leave
        try:
            return (*intercept(hold, earliest), earliest)
        except (InvalidScenarioError, UnreachableError):
            return plan, leaves, earliest  # none later: leave on what is known


def _aimed_on(scenario: Scenario, predicted: FlyMotion) -> Scenario:
    """The scenario of the predicted path: the fly where the path starts, moving along it."""
    return replace(scenario, fly=tuple(predicted.state(0.0)[0]), motion=predicted)


def _drifted(predicted: FlyMotion, aimed: FlyMotion, plan: Plan) -> bool:
    """Whether the estimate now leaves the committed plan's aim.

    At the plan's contact, the fly predicted farther than :data:`REAIM_DISTANCE` from
    where the plan aimed, or its velocity more than :data:`REAIM_SPEED` off the one
    planned for.
    """
    (now, now_velocity), (then, then_velocity) = (
        path.state(plan.contact_time) for path in (predicted, aimed)
    )
    return bool(
        np.linalg.norm(now - then) > REAIM_DISTANCE
        or np.linalg.norm(now_velocity - then_velocity) > REAIM_SPEED
    )


def _mean_interval(observations: Observations, k: int) -> float:
    """The mean time between the arrivals of observations 0..``k`` [s] (``k`` >= 1)."""
    return float(observations.arrives_at[k] - observations.arrives_at[0]) / k
