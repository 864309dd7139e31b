"""How many levy flies one plan from a sensor could meet at best: the straight line known at once.

    python bench/levy_one_shot.py [--n 60] [--speed 1] [--seed 0] [--detection 0,0.05,0.1]
        [--horizon 2] [--jobs 1]

A plan made from a sensor predicts a ``levy`` fly along the straight segment it is
on, and is right only if the fly is still on that segment at the contact. This
bounds what any such plan can do, whatever its estimator, by giving the planner
the segment itself, exactly, as soon as the sensor could first have it:

* the flies are ``bench/moving_flies.py``'s levy flies (the same seed gives the
  same flies: ``--levy N --levy-speed V``); the perfect-information reference
  (contact on the true flight, the arm free to leave at t = 0) says which are
  interceptable;
* for every segment i of a fly's flight that starts before the interception's
  horizon, at s_i and ending at e_i, the same interception is planned on the fly's
  true path with the arm leaving no sooner than the first time a sensor-made plan
  could take effect: for the first segment, the default sensor's first plan
  (its latency, ``MIN_OBSERVATIONS`` at its rate, the planning budget); for a later
  one, s_i plus the latency, ``--detection`` (the time an estimator needs to see
  the new heading; 0 is the most generous) and the budget;
* the fly counts as met by one plan if some segment's earliest contact falls on
  that segment (at or before e_i): a plan made from segment i's line, exact, with
  no noise, would have met it. A contact on a later segment is one that no
  prediction along segment i could have aimed at.

``--horizon`` [s] replaces the interception's ``HORIZON`` (the latest contact it
plans, 2 s) for the reference and the bound alike: a longer one lets a fly fly more
segments before the arm must meet it.

``--ready S`` [s] asks what an arm kept ready near the fly could meet: each segment's
plan starts at rest at a ready pose instead of the start pose. The ready pose is the
hit pose of the plan for the fly held still where it is when that plan could take
effect, moved back along that hit's joint velocity by S seconds (q - S qd: the plate
that far behind the hit, on its swing). How the arm gets there, following the fly,
is not planned: this bounds the design, it does not build it. A segment whose fly
position has no plan, or whose ready pose is outside the joint ranges, is not met.

Continuations (replanning once the arm moves) can shift a committed contact by at
most ``CONTINUATION_DELAY`` and are left out: the bound is for the first
committed plan's contact. Prints, per detection time, the flies met by one plan
among the interceptable ones, and the flights' segment statistics over the horizon.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from flyswatter.errors import InvalidScenarioError, UnreachableError
from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import intercept
from flyswatter.planning.precise.intercept import Interception
from flyswatter.planning.precise.replanning import PLANNING_BUDGET
from moving_flies import first_plan_effect, flies  # this folder's

_PLANNER: list = []


def _planner():
    if not _PLANNER:
        from flyswatter.simulation.system import System

        _PLANNER.append(System("precise").planner)
    return _PLANNER[0]


def segments(motion, horizon: float) -> list[tuple[float, float]]:
    """(start, end) [s] of every segment of the flight that starts before ``horizon``."""
    history = motion.history(horizon)
    return [
        (float(s), float(s + length / motion.speed))
        for s, length in zip(history.segment_start, history.length, strict=True)
        if length > 0.0
    ]


def ready_pose(planner, scenario, at: float, back: float) -> np.ndarray | None:
    """``--ready``'s pose: the hit pose for the fly held still where it is at ``at`` [s],
    moved back by ``back`` [s] along the hit's joint velocity; None if there is none."""
    position = scenario.motion.state(at)[0]
    try:
        plan = planner.plan(Scenario(tuple(position), scenario.basket))
    except (InvalidScenarioError, UnreachableError):
        return None
    q = plan.hit.q - back * plan.hit.qd
    if np.any(q < planner.lower) or np.any(q > planner.upper):
        return None
    return q


def one_fly(job: tuple) -> tuple[bool, dict[float, bool], list[float]]:
    """(interceptable, {detection: met by one plan}, the flight's segment durations [s])."""
    scenario, detections, horizon, ready = job
    intercept.HORIZON = horizon  # this process's interception plans up to it
    planner = _planner()
    interception = Interception(planner)
    law = scenario.impact
    sensor = Sensor()
    first = first_plan_effect(sensor)
    spans = segments(scenario.motion, horizon)
    durations = [end - start for start, end in spans]
    try:
        interception.intercept(scenario, law)
    except (InvalidScenarioError, UnreachableError):
        return False, dict.fromkeys(detections, False), durations
    return True, _met(planner, scenario, spans, detections, first, horizon, ready), durations


def _met(planner, scenario, spans, detections, first, horizon, ready) -> dict[float, bool]:
    """{detection: whether one plan from a segment's exact line meets the fly on it}.

    With ``ready`` [s], each segment's plan starts at rest at its own ready pose
    (:func:`ready_pose` at the time the plan takes effect): the arm kept ready has
    followed the fly until then.
    """
    interception = Interception(planner)
    law = scenario.impact
    sensor = Sensor()
    home = planner.start_configuration
    met = {}
    for detection in detections:
        met[detection] = False
        for i, (start, end) in enumerate(spans):
            earliest = first if i == 0 else start + sensor.latency + detection + PLANNING_BUDGET
            earliest = max(earliest, first)
            if earliest >= min(end, horizon):
                continue
            if ready is not None:
                q_ready = ready_pose(planner, scenario, earliest, ready)
                if q_ready is None:
                    continue
                planner.start_configuration = lambda _scenario, q=q_ready: q
            try:
                plan, _ = interception.intercept(scenario, law, earliest_start=earliest)
            except (InvalidScenarioError, UnreachableError):
                continue
            finally:
                planner.start_configuration = home
            if plan.contact_time <= end:
                met[detection] = True
                break
    return met


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=60)
    parser.add_argument("--speed", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--detection", default="0,0.05,0.1")
    parser.add_argument("--horizon", type=float, default=intercept.HORIZON)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--ready", type=float, default=None)
    args = parser.parse_args()
    detections = [float(d) for d in args.detection.split(",")]
    scenarios = flies(0, 0, 0.3, args.seed, levy=args.n, levy_speed=args.speed)
    jobs = [(scenario, detections, args.horizon, args.ready) for scenario in scenarios]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(one_fly, jobs))
    else:
        rows = [one_fly(job) for job in jobs]
    interceptable = [row for row in rows if row[0]]
    ready = "" if args.ready is None else f", from a ready pose {args.ready:g} s back"
    print(f"levy flies at {args.speed:g} m/s, seed {args.seed}: {len(rows)} flies, "
          f"{len(interceptable)} interceptable (contact within {args.horizon:g} s)"
          f"{ready}")  # fmt: skip
    print("| detection [s] | met by one plan | of the interceptable |")
    print("| --- | --- | --- |")
    for detection in detections:
        met = sum(row[1][detection] for row in interceptable)
        share = 100 * met / max(1, len(interceptable))
        print(f"| {detection:g} | {met} | {share:.0f} % |")
    durations = np.concatenate([row[2] for row in rows])
    print(f"segments starting within {args.horizon:g} s: {len(durations)}, "
          f"{len(durations) / len(rows):.1f} a fly; duration median {np.median(durations):.3f} s, "
          f"p90 {np.percentile(durations, 90):.3f} s, max {durations.max():.3f} s")  # fmt: skip


if __name__ == "__main__":
    main()
