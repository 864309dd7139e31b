"""Plans that meet a world that is not their model: precise plans run in perturbed MuJoCo worlds.

    python bench/perturbed_worlds.py [--n 200] [--seed 1] [--worlds NAME,...] [--jobs 2]
        [--torque-headroom 0.15]

Each of ``--n`` random flies (``random_scenarios(--n, --seed)``: seed 1 is
held out from the README's seed 0) is planned once, with the nominal model, and
its plan run in MuJoCo in each world: nominal, then one perturbation at a time
(the joints' friction x0.5 and x1.5, rotor inertia x1.5, the swatter's mass and
inertia x0.8 and x1.2, every torque one period late, 1e-4 rad of encoder
noise), then ``random`` (a world drawn for each episode, as ``--perturb random``
draws it). The planner and the joint controller keep the nominal model; the
planner leaves ``--torque-headroom`` of the motors' torques for feedback
(``PreciseConfig.torque_headroom``, 0.15 by default). Per
world: how many land in the basket, the landing error's median and maximum,
early touches (more than 1 ms before the plan's), flies never touched, second
strikes, episodes whose servo asked for more torque than the motors have, the
largest torque asked for, episodes closer than a margin of the plan's promise to
the ground, the base, themselves or the waiting ball (before the final approach),
and the smallest self-distance and waiting-ball gap.
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing

import numpy as np

from flyswatter.config import PreciseConfig
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.model.scenario import Scenario
from flyswatter.physics.perturbation import Perturbation, PerturbationSpec
from flyswatter.safety.promise import Departure
from flyswatter.simulation.system import System

WORLDS = {
    "nominal": Perturbation(),
    "damping x0.5": Perturbation(damping=0.5),
    "damping x1.5": Perturbation(damping=1.5),
    "armature x1.5": Perturbation(armature=1.5),
    "swatter x0.8": Perturbation(swatter_mass=0.8),
    "swatter x1.2": Perturbation(swatter_mass=1.2),
    "delay 2 ms": Perturbation(torque_delay=0.002),
    "noise 1e-4 rad": Perturbation(joint_noise=1e-4),
    "random": None,  # drawn per episode
}
EARLY = 1e-3  # [s] before the plan's contact: an early touch
EVENTS = ("in_basket", "early", "never", "twice", "margin")  # counted per world
MARGINS = {Departure.GROUND, Departure.BASE, Departure.SELF, Departure.WAITING_BALL}


def _episodes(task: tuple[int, int, list[str], float]) -> list[tuple[str, dict]]:
    """Fly ``index`` of the set, planned once and run in each named world."""
    index, seed, worlds, headroom = task
    spec = random_scenarios(index + 1, seed)[index]
    scenario = Scenario(spec.fly, spec.basket)
    config = dataclasses.replace(PreciseConfig(), torque_headroom=headroom)
    nominal = System("precise", physics="mujoco", config=config)
    planned = nominal.plan(scenario)
    if planned.plan is None:
        return []
    rows = []
    for name in worlds:
        world = WORLDS[name]
        if world is None:
            world = PerturbationSpec(None, seed).draw(index)
        system = System(planner=nominal.planner, physics="mujoco", perturbation=world)
        result = system.run(scenario, planned, record=False)
        rows.append((name, {
            "in_basket": result.in_basket,
            "error": np.inf if result.error is None else result.error,
            "early": result.contact_time is not None
            and result.contact_time < result.planned_contact_time - EARLY,
            "never": not result.hit,
            "twice": result.impacts > 1,
            "torque": result.peak_torque_ratio,
            "self": result.min_self_clearance,
            "ball": result.min_waiting_ball_clearance,
            "margin": bool(MARGINS.intersection(result.departures or ())),
        }))  # fmt: skip
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--worlds", default=",".join(WORLDS), help="comma-separated names")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--torque-headroom", type=float, default=PreciseConfig().torque_headroom)
    args = parser.parse_args()
    worlds = args.worlds.split(",")
    unknown = [name for name in worlds if name not in WORLDS]
    if unknown:
        parser.error(f"unknown worlds {unknown}; choose from {', '.join(WORLDS)}")
    tasks = [(index, args.seed, worlds, args.torque_headroom) for index in range(args.n)]
    with multiprocessing.get_context("spawn").Pool(args.jobs) as pool:
        flies = pool.map(_episodes, tasks, chunksize=1)
    planned = sum(1 for rows in flies if rows)
    print(
        f"precise mode, MuJoCo: {planned} of {args.n} random flies planned (seed {args.seed}, "
        f"torque headroom {args.torque_headroom})"
    )
    print("| world | in the basket | error median / max [mm] | early | never | twice "
          "| torque > 1 | peak torque | inside a margin | min self / ball [mm] |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in worlds:
        rows = [row for fly in flies for world, row in fly if world == name]
        if not rows:
            continue
        errors = np.array([row["error"] for row in rows])
        counts = {key: sum(bool(row[key]) for row in rows) for key in EVENTS}
        over = sum(row["torque"] > 1.0 for row in rows)
        print(
            f"| {name} | {counts['in_basket']}/{len(rows)} "
            f"| {1e3 * np.median(errors):.1f} / {1e3 * errors.max():.1f} "
            f"| {counts['early']} | {counts['never']} | {counts['twice']} | {over} "
            f"| {max(row['torque'] for row in rows):.3f} | {counts['margin']} "
            f"| {1e3 * min(row['self'] for row in rows):.1f} "
            f"/ {1e3 * min(row['ball'] for row in rows):.1f} |"
        )


if __name__ == "__main__":
    main()
