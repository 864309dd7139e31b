"""Moving flies against the perfect-information reference, in each backend.

    python bench/moving_flies.py [--constant 100] [--tosses 50] [--levy 0] [--speed 0.3]
        [--levy-speed 1] [--seed 0] [--physics kinematic,mujoco] [--hover] [--estimated]
        [--once-seen]
        [--toss-speeds 0.5,1,2,4]

``--constant`` flies start at a random point in front of the arm (x 0.4..1.0 m,
y -0.6..0.6 m, z 0.3..1.0 m) and fly at ``--speed`` in a random direction;
``--tosses`` balls are thrown from 0.5..1.0 m beyond a random point of the same
box, towards the robot, so as to pass that point ``TOSS_TIME`` after the throw,
under the default gravity; ``--levy`` flies start at a random point of the same box and
fly a levy flight at ``--levy-speed`` (each flight seeded by ``--seed`` + its index).
The sets are drawn from one generator seeded by ``--seed``. Each fly is planned by the
precise planner on its true path (the perfect-information reference of issue 25) for
each backend, and run there; with
``--hover`` the constant flies' starts are also planned and run held still, for
comparison. Per motion and backend: how many flies, how many the reference accepts
(interceptable), how many of those land in the basket, how many keep their plan's
whole promise, how many its safety part (no departure in the joints' speeds and
torques, the ground, base, self and waiting-ball margins, and no protective stop),
the launch's departure from the plan (median, max), and the accepted plans' contact
times (median, max) and planning times (median, p99).

With ``--toss-speeds`` the tosses alone, once for each throw speed (m/s, the throw's
horizontal speed: it passes its point after the horizontal distance over it, not
``TOSS_TIME``), the same throws' starts and points for every speed: the hit rate
against throw speed.

With ``--estimated`` each fly is planned instead from what the default sensor sees of
it (the i-th fly's sensor seeded by ``--seed`` + i; :mod:`flyswatter.planning.precise.
replanning`), and run against its true path. Per motion and backend: how many flies,
how many the reference accepts (interceptable), how many of those the estimate plans,
how many of those land in the basket and keep the promise's safety part, the plans
committed per fly (median, max), and the planning calls' wall times (median, p99 over
every call) beside the planning budget. With ``--once-seen`` also, of the interceptable
flies, those the reference still meets with the arm leaving no sooner than the sensor's
first plan could take effect (no plan from the sensor can leave before then), and how
many of those land in the basket from the sensor.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError, UnreachableError
from flyswatter.flight.motions import make_motion
from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.intercept import Interception
from flyswatter.planning.precise.replanning import MIN_OBSERVATIONS, PLANNING_BUDGET
from flyswatter.safety.promise import Departure
from flyswatter.simulation.system import System

BASKET = (2.0, -2.0, 0.0)
BOX = ((0.4, -0.6, 0.3), (1.0, 0.6, 1.0))  # [m]: where the flies start or pass
TOSS_OFFSET = ((0.5, -0.4, -0.2), (1.0, 0.4, 0.2))  # [m]: a throw's start beyond its point
TOSS_TIME = 0.8  # [s]: a throw passes its point this long after it leaves
SAFETY = {Departure.SPEED, Departure.TORQUE, Departure.GROUND, Departure.BASE, Departure.SELF,
          Departure.WAITING_BALL, Departure.STOPPED}  # fmt: skip


def flies(
    constant: int,
    tosses: int,
    speed: float,
    seed: int,
    hover: bool = False,
    throw_speed: float | None = None,
    levy: int = 0,
    levy_speed: float = 1.0,
) -> list[Scenario]:
    """The ``constant`` flies, then the ``tosses``, then the ``levy`` flies, drawn from one
    seeded generator; with ``hover``, the constant flies' starts held still first; with
    ``throw_speed`` [m/s] each toss passes its point after its horizontal distance over
    that speed."""
    rng = np.random.default_rng(seed)
    out, still = [], []
    for _ in range(constant):
        start = rng.uniform(*BOX)
        heading = rng.normal(size=3)
        velocity = speed * heading / np.linalg.norm(heading)
        motion = make_motion("constant", start, velocity=velocity)
        out.append(Scenario(tuple(start), BASKET, motion=motion))
        still.append(Scenario(tuple(start), BASKET))
    g = WORLD.default_gravity
    for _ in range(tosses):
        target = rng.uniform(*BOX)
        start = target + rng.uniform(*TOSS_OFFSET)
        t = TOSS_TIME if throw_speed is None else np.hypot(*(start - target)[:2]) / throw_speed
        drop = np.array([0.0, 0.0, 0.5 * g * t**2])
        velocity = (target - start - drop) / t
        motion = make_motion("toss", start, velocity=velocity, gravity=g)
        out.append(Scenario(tuple(start), BASKET, gravity=g, motion=motion))
    for i in range(levy):
        start = rng.uniform(*BOX)
        motion = make_motion("levy", start, speed=levy_speed, seed=seed + i)
        out.append(Scenario(tuple(start), BASKET, motion=motion))
    return still + out if hover else out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--constant", type=int, default=100)
    parser.add_argument("--tosses", type=int, default=50)
    parser.add_argument("--levy", type=int, default=0)
    parser.add_argument("--speed", type=float, default=0.3)
    parser.add_argument("--levy-speed", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--physics", default="kinematic,mujoco")
    parser.add_argument("--hover", action="store_true")
    parser.add_argument("--estimated", action="store_true")
    parser.add_argument("--once-seen", action="store_true",
                        help="with --estimated: the flies met with the arm leaving after "
                        "the sensor's first plan could take effect")  # fmt: skip
    parser.add_argument("--toss-speeds", help="throw speeds [m/s], comma-separated")
    args = parser.parse_args()
    if args.toss_speeds:
        for throw in (float(v) for v in args.toss_speeds.split(",")):
            print(f"\nthrow speed {throw:g} m/s")
            thrown = flies(0, args.tosses, args.speed, args.seed, throw_speed=throw)
            for physics in args.physics.split(","):
                if args.estimated:
                    estimated(thrown, physics, args.seed)
                else:
                    reference(thrown, physics)
        return
    scenarios = flies(args.constant, args.tosses, args.speed, args.seed, args.hover,
                      levy=args.levy, levy_speed=args.levy_speed)  # fmt: skip
    if args.estimated:
        for physics in args.physics.split(","):
            estimated(scenarios, physics, args.seed, args.once_seen)
        return
    for i, physics in enumerate(args.physics.split(",")):
        reference(scenarios, physics, header=i == 0)


def reference(scenarios: list[Scenario], physics: str, header: bool = True) -> None:
    """The flies planned on their true paths (the perfect-information reference), in ``physics``."""
    if header:
        print("| physics | motion | flies | interceptable | in the basket | promise kept "
              "| safety kept | launch off mm/s (median, max) | contact s (median, max) "
              "| plan ms (median, p99) |")  # fmt: skip
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    system = System("precise", physics)
    rows: dict[str, dict[str, list]] = {}
    for scenario in scenarios:
        row = rows.setdefault(scenario.fly_motion, {"n": [], "ok": [], "in": [], "kept": [],
                                                    "safe": [], "launch": [], "contact": [],
                                                    "plan": []})  # fmt: skip
        start = time.perf_counter()
        planned = system.plan(scenario)
        row["n"].append(1)
        if planned.plan is None:
            continue
        row["plan"].append(1e3 * (time.perf_counter() - start))
        result = system.run(scenario, planned, record=False)
        row["ok"].append(1)
        row["in"].append(int(result.in_basket))
        row["kept"].append(int(result.departures == []))
        row["safe"].append(int(not SAFETY & set(result.departures or ())))
        if result.launch_velocity is not None:
            off = np.subtract(result.launch_velocity, result.planned_launch_velocity)
            row["launch"].append(1e3 * float(np.linalg.norm(off)))
        row["contact"].append(planned.plan.contact_time)
    for motion, row in rows.items():
        ok = len(row["ok"])
        contact = _spread(row["contact"], 2)
        plan = _spread(row["plan"], 0, p99=True)
        launch = _spread(row["launch"], 1)
        print(f"| {physics} | {motion} | {len(row['n'])} | {ok} | {sum(row['in'])} of {ok} "
              f"| {sum(row['kept'])} of {ok} | {sum(row['safe'])} of {ok} | {launch} "
              f"| {contact} | {plan} |")  # fmt: skip


def estimated(scenarios: list[Scenario], physics: str, seed: int, once_seen: bool = False) -> None:
    """The flies planned from the default sensor's observations, in ``physics``.

    With ``once_seen``, a second table: of the interceptable flies, those the same
    perfect-information interception still meets with the arm leaving no sooner than the
    sensor's first plan could take effect (its latency, ``MIN_OBSERVATIONS`` at its rate and
    the planning budget), and how many of those land in the basket from the sensor.
    """
    print(f"| physics | motion | flies | interceptable | planned from the sensor "
          f"| in the basket | safety kept | replans (median, max) "
          f"| call ms (median, p99; budget {1e3 * PLANNING_BUDGET:.0f}) |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    planner = System("precise", physics).planner
    rows: dict[str, dict[str, list]] = {}
    for i, scenario in enumerate(scenarios):
        keys = ("n", "ref", "ok", "in", "safe", "replans", "calls", "seen", "seen_in")
        empty: dict[str, list] = {key: [] for key in keys}
        row = rows.setdefault(scenario.fly_motion, empty)
        system = System(physics=physics, planner=planner, sensor=Sensor(), sensor_seed=seed + i)
        planned = system.plan(scenario)
        row["n"].append(1)
        row["calls"].extend(planned.replan_times_ms)
        if not planned.reference:
            continue
        row["ref"].append(1)
        seen = once_seen and _met_once_seen(planner, scenario)
        row["seen"].append(int(seen))
        if planned.plan is None:
            continue
        result = system.run(scenario, planned, record=False)
        row["ok"].append(1)
        row["in"].append(int(result.in_basket))
        row["seen_in"].append(int(seen and result.in_basket))
        row["safe"].append(int(not SAFETY & set(result.departures or ())))
        row["replans"].append(planned.replans)
    for motion, row in rows.items():
        ref, ok = len(row["ref"]), len(row["ok"])
        replans = _spread(row["replans"], 0)
        calls = _spread(row["calls"], 0, p99=True)
        print(f"| {physics} | {motion} | {len(row['n'])} | {ref} | {ok} of {ref} "
              f"| {sum(row['in'])} of {ok} | {sum(row['safe'])} of {ok} | {replans} "
              f"| {calls} |")  # fmt: skip
    if not once_seen:
        return
    first = first_plan_effect(Sensor())
    print(f"\n| physics | motion | interceptable | interceptable once seen (leaving at "
          f"{first:.2f} s or later) | in the basket, of those |")  # fmt: skip
    print("| --- | --- | --- | --- | --- |")
    for motion, row in rows.items():
        seen = sum(row["seen"])
        print(f"| {physics} | {motion} | {len(row['ref'])} | {seen} "
              f"| {sum(row['seen_in'])} of {seen} |")  # fmt: skip


def first_plan_effect(sensor: Sensor) -> float:
    """The soonest a plan from ``sensor`` can take effect [s]: its first ``MIN_OBSERVATIONS``
    at its rate (no dropout), its latency and the planning budget."""
    return sensor.latency + MIN_OBSERVATIONS / sensor.rate + PLANNING_BUDGET


def _met_once_seen(planner, scenario: Scenario) -> bool:
    """Whether the perfect-information interception meets the fly with the arm leaving no
    sooner than the default sensor's first plan could take effect."""
    first = first_plan_effect(Sensor())
    try:
        Interception(planner).intercept(scenario, scenario.impact, earliest_start=first)
    except (InvalidScenarioError, UnreachableError):
        return False
    return True


def _spread(values: list, digits: int, p99: bool = False) -> str:
    """ "median, max" of ``values`` (the 99th percentile for ``p99``), "-" if none."""
    if not values:
        return "-"
    top = np.percentile(values, 99) if p99 else np.max(values)
    return f"{np.median(values):.{digits}f}, {top:.{digits}f}"


if __name__ == "__main__":
    main()
