"""Where an episode's wall time goes, by part, in each physics backend.

    python bench/episode_time.py [--n 12] [--seed 0] [--repeat 3]

Plans n random scenarios (bench_random's) once per backend, then runs every
episode ``repeat`` times from its plan and keeps the fastest run, split into
its parts: the
physics backend's periods, the stretches of periods run in the compiled core
(controller, filter certificate and physics), the tracking controller, the
safety filter, the recording, and the episode's closing measurements
(self-distance and clearances over the record); a part called from within
another (the filter's exact checks from a stretch) counts for itself only.
Prints the real-time factor (simulated seconds over wall seconds, planning
excluded) and each part's share.
"""

from __future__ import annotations

import argparse
import collections
import time

from flyswatter.controllers.base import Controller
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.physics.kinematic import KinematicPhysics
from flyswatter.physics.mujoco.backend import MujocoPhysics
from flyswatter.physics.mujoco.stretch import MujocoStretch
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.safety.safety_filter import SafetyFilter
from flyswatter.safety.self_collision import SelfCollision
from flyswatter.simulation import episode as simulation
from flyswatter.simulation.stretch import KinematicStretch
from flyswatter.simulation.system import System

PARTS = (
    (MujocoPhysics, "step", "physics periods"),
    (MujocoPhysics, "hold", "physics periods"),
    (KinematicPhysics, "step", "physics periods"),
    (KinematicStretch, "run", "compiled stretches"),
    (MujocoStretch, "run", "compiled stretches"),
    (Controller, "command", "controller"),
    (SafetyFilter, "__call__", "safety filter"),
    (SelfCollision, "episode_minimum", "closing measurements"),
    (ClearanceMonitor, "smallest_clearances", "closing measurements"),
)


_NESTED: list[float] = []  # the time of the timed calls within each timed call under way


def _timed(spent: collections.Counter, owner, name: str, label: str) -> None:
    """Time ``owner.name`` as ``label``: its own time, less that of timed calls within it."""
    function = getattr(owner, name)

    def wrapper(*args, **kwargs):
        started = time.perf_counter()
        _NESTED.append(0.0)
        try:
            return function(*args, **kwargs)
        finally:
            elapsed = time.perf_counter() - started
            spent[label] += elapsed - _NESTED.pop()
            if _NESTED:
                _NESTED[-1] += elapsed

    setattr(owner, name, wrapper)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=12)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    spent: collections.Counter = collections.Counter()
    record_spent: collections.Counter = collections.Counter()
    for owner, name, label in PARTS:
        _timed(spent, owner, name, label)
    _timed(record_spent, simulation, "_record", "recording")

    planner = System("precise").planner
    specs = random_scenarios(args.n, seed=args.seed)
    scenarios = [s.scenario() for s in specs]
    print(f"precise mode, {args.n} random scenarios (seed {args.seed}), fastest of {args.repeat}")
    for physics in ("mujoco", "kinematic"):
        system = System(planner=planner, physics=physics)
        plans = [system.plan(s) for s in scenarios]
        best: dict[str, float] = {}
        simulated = 0.0
        for _ in range(args.repeat):
            spent.clear()
            record_spent.clear()
            started = time.perf_counter()
            simulated = 0.0
            for scenario, planned in zip(scenarios, plans, strict=True):
                result = System(planner=planner, physics=physics).run(scenario, planned)
                simulated += result.duration
            wall = time.perf_counter() - started
            run = dict(spent) | dict(record_spent) | {"all": wall}
            if not best or wall < best["all"]:  # the fastest run, all its parts together
                best = run
        wall = best.pop("all")
        print(
            f"{physics}: {simulated:.1f} s simulated in {wall:.2f} s: "
            f"{simulated / wall:.1f}x real time"
        )
        for label, seconds in sorted(best.items(), key=lambda kv: -kv[1]):
            print(f"  {label:<24}{seconds:6.2f} s  {100 * seconds / wall:4.0f}%")
        rest = wall - sum(best.values())
        print(f"  {'the loop itself':<24}{rest:6.2f} s  {100 * rest / wall:4.0f}%")


if __name__ == "__main__":
    main()
