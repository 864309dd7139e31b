"""How fast flyswatter reacts: the table of the compiled core's targets, from one run.

    python bench/bench_core.py [--n 200] [--repeat 3] [--episodes 12] [--sweep-n 200]
        [--campaign-n 200] [--jobs 2] [--seed 0]

One process times, with ``time.perf_counter``:

* planning, scenario in, plan out (``planner.plan``; a warm-up plan first, each
  plan repeated ``--repeat`` times and its fastest kept): precise mode on the
  README's random scenarios (``random_scenarios(--n)``) and on the report's
  cases, and seed mode on the same random ones for scale; the refusals' p99
  over the refused flies of the random set and of ``--n`` workspace flies
  (``sweep_scenarios``, where most refusals are);
* episodes: the first ``--episodes`` accepted random plans run in each
  backend as ``flyswatter swat`` runs them (with their record), the fastest of
  ``--repeat`` runs: the real-time factor (simulated over wall seconds,
  planning excluded) and the wall time of one control period;
* a sweep (``sweep_scenarios(--sweep-n)``) and the promise campaign
  (``workspace_scenarios(--campaign-n)``), each on ``--jobs`` local workers,
  start-up included; their times are scaled to 1,000 flies and 10,000
  scenarios (the table says over how many they were measured).
"""

from __future__ import annotations

import argparse
import contextlib
import time

import numpy as np

from bench_scale import machine  # this folder's
from flyswatter.config import WORLD
from flyswatter.errors import FlyswatterError, UnreachableError
from flyswatter.evaluation.executors import LocalExecutor
from flyswatter.evaluation.generators import random_scenarios, sweep_scenarios, workspace_scenarios
from flyswatter.evaluation.report import report_cases
from flyswatter.evaluation.runner import run_rows
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.system import System


def plan_times(planner, scenarios: list[Scenario], repeat: int) -> tuple[np.ndarray, np.ndarray]:
    """(fastest plan time of each scenario [ms], whether it was refused as unreachable)."""
    with contextlib.suppress(UnreachableError):
        planner.plan(scenarios[0])  # warm-up
    times, refused = [], []
    for scenario in scenarios:
        best, unreachable = np.inf, False
        for _ in range(repeat):
            started = time.perf_counter()
            try:
                planner.plan(scenario)
            except UnreachableError:
                unreachable = True
            best = min(best, 1e3 * (time.perf_counter() - started))
        times.append(best)
        refused.append(unreachable)
    return np.array(times), np.array(refused, dtype=bool)


def episode_speed(physics: str, scenarios: list[Scenario], count: int, repeat: int):
    """(real-time factor, wall time of one control period [us]) of ``count`` accepted
    episodes run one after the other, the fastest of ``repeat`` runs."""
    system = System("precise", physics=physics)
    runs = []
    for scenario in scenarios:
        planned = system.plan(scenario)
        if planned.plan is not None:
            runs.append((scenario, planned))
        if len(runs) == count:
            break
    system.run(*runs[0])  # warm-up (MuJoCo compiles its model once)
    best, simulated = np.inf, 0.0
    for _ in range(repeat):
        started = time.perf_counter()
        simulated = sum(system.run(scenario, planned).duration for scenario, planned in runs)
        best = min(best, time.perf_counter() - started)
    periods = simulated / WORLD.control_period
    return simulated / best, 1e6 * best / periods


def run_seconds(specs, jobs: int) -> float:
    """Wall seconds of precise mode's rows of ``specs`` on ``jobs`` workers."""
    started = time.perf_counter()
    run_rows(specs, "precise", executor=LocalExecutor(jobs))
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=12)
    parser.add_argument("--sweep-n", type=int, default=200)
    parser.add_argument("--campaign-n", type=int, default=200)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    random_set = [s.scenario() for s in random_scenarios(args.n, args.seed)]
    report = []
    for case in report_cases():
        with contextlib.suppress(FlyswatterError):  # the report's below-ground flies
            report.append(Scenario(case.fly, case.basket))
    workspace = [s.scenario() for s in sweep_scenarios(args.n, args.seed)]

    precise = System("precise").planner
    random_ms, random_refused = plan_times(precise, random_set, args.repeat)
    report_ms, _ = plan_times(precise, report, args.repeat)
    workspace_ms, workspace_refused = plan_times(precise, workspace, args.repeat)
    seed_ms, _ = plan_times(System("seed").planner, random_set, args.repeat)
    refusals = np.concatenate([random_ms[random_refused], workspace_ms[workspace_refused]])
    kinematic = episode_speed("kinematic", random_set, args.episodes, args.repeat)
    mujoco = episode_speed("mujoco", random_set, args.episodes, args.repeat)
    sweep = run_seconds(sweep_scenarios(args.sweep_n, args.seed), args.jobs)
    campaign = run_seconds(workspace_scenarios(args.campaign_n, args.seed), args.jobs)

    def p(values: np.ndarray, q: float) -> str:
        return f"{np.percentile(values, q):.1f}" if len(values) else "-"

    rows = [
        (f"precise planning, random {args.n} [ms]",
         f"median {p(random_ms, 50)}, p99 {p(random_ms, 99)}, max {p(random_ms, 100)}",
         "median <= 2, p99 <= 20"),
        (f"precise planning, report cases ({len(report)}) [ms]",
         f"median {p(report_ms, 50)}, max {p(report_ms, 100)}", "median <= 2"),
        (f"refusals ({len(refusals)}) [ms]", f"p99 {p(refusals, 99)}", "p99 <= 50"),
        (f"seed planning, random {args.n} [ms]", f"median {p(seed_ms, 50)}", "(reference)"),
        (f"kinematic episode, {args.episodes} with their record",
         f"{kinematic[0]:.1f}x real time, {kinematic[1]:.0f} us a period", ">= 200x"),
        (f"MuJoCo episode, {args.episodes} with their record",
         f"{mujoco[0]:.1f}x real time, {mujoco[1]:.0f} us a period", ">= 20x"),
        (f"sweep, {args.jobs} jobs [s per 1,000 flies]",
         f"{1000 * sweep / args.sweep_n:.0f} (over {args.sweep_n})", "<= 10"),
        (f"campaign, {args.jobs} jobs [s per 10,000 scenarios]",
         f"{10000 * campaign / args.campaign_n:.0f} (over {args.campaign_n})", "<= 180"),
    ]  # fmt: skip
    print(f"machine: {machine()}")
    print("| measure | now | target |")
    print("| --- | --- | --- |")
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
