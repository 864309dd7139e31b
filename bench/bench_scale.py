"""Seed and precise side by side at scale: one table, the same workspace flies for both.

    python bench/bench_scale.py [--n 100] [--seed 0] [--sweep-n 40] [--jobs N]

The flies are ``flyswatter sweep``'s (:func:`flyswatter.evaluation.generators.sweep_scenarios`:
drawn over the cylinder that holds the reach, the report's basket, gravity -1,
``transfer``). In this process, for each mode: every fly is planned once
(``perf_counter``; a warm-up plan first), the accepted ones' episodes run
headless (no record, as batches and sweeps run them), and every call of the
tracking controller is timed. Then the first ``--sweep-n`` flies run as a
sweep, worker processes included, at one job and at ``--jobs`` (default every
core): rows a second from the start of the run to its last row.

Rows: planning latency of accepted and refused flies (median, p99); the
controller's step [us]; an episode's wall time [ms] and real-time factor
(simulated over wall seconds, planning excluded); time to contact [s];
landing error [mm]; and the two sweep rates. Wall times are this machine's.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from flyswatter.controllers.base import Controller
from flyswatter.evaluation.executors import LocalExecutor, available_cores
from flyswatter.evaluation.generators import sweep_scenarios
from flyswatter.evaluation.runner import run_rows
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.registry import MODES
from flyswatter.simulation.system import System


def _timed_commands(samples: list[float]):
    """Wrap Controller.command so that every call's wall time lands in ``samples``."""
    original = Controller.command

    def command(self, plan, t, dt, q):
        started = time.perf_counter()
        try:
            return original(self, plan, t, dt, q)
        finally:
            samples.append(time.perf_counter() - started)

    Controller.command = command  # type: ignore[method-assign]
    return original


def measure_mode(mode: str, scenarios: list[Scenario]) -> dict:
    system = System(mode)
    system.plan(scenarios[0])  # warm-up
    accepted, refused, plans = [], [], []
    for scenario in scenarios:
        planned = system.plan(scenario)
        (accepted if planned.plan is not None else refused).append(planned.time_ms)
        plans.append(planned)
    steps: list[float] = []
    original = _timed_commands(steps)
    walls, factors, contacts, errors, in_basket = [], [], [], [], 0
    try:
        for scenario, planned in zip(scenarios, plans, strict=True):
            if planned.plan is None:
                continue
            started = time.perf_counter()
            result = system.run(scenario, planned, record=False)
            wall = time.perf_counter() - started
            walls.append(wall)
            factors.append(result.duration / wall)
            if result.contact_time is not None:
                contacts.append(result.contact_time)
            if result.error is not None:
                errors.append(result.error)
            in_basket += result.in_basket
    finally:
        Controller.command = original  # type: ignore[method-assign]
    return {
        "accepted": np.array(accepted),
        "refused": np.array(refused),
        "steps_us": 1e6 * np.array(steps),
        "episode_ms": 1e3 * np.array(walls),
        "rtf": np.array(factors),
        "contact": np.array(contacts),
        "error_mm": 1e3 * np.array(errors),
        "in_basket": in_basket,
    }


def sweep_rate(mode: str, specs: list[dict], jobs: int) -> float:
    """Rows a second of a sweep's run on ``jobs`` local workers, start-up included."""
    started = time.perf_counter()
    rows = run_rows(specs, mode, executor=LocalExecutor(jobs))
    return len(rows) / (time.perf_counter() - started)


def _stat(values: np.ndarray, q: float, scale: str = "{:.1f}") -> str:
    return scale.format(float(np.percentile(values, q))) if len(values) else "-"


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    cores = f"{os.cpu_count()} cores ({available_cores()} usable)"
    return f"{cpu}, {cores}, Python {platform.python_version()}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sweep-n", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=available_cores())
    args = parser.parse_args()

    specs = sweep_scenarios(args.n, args.seed)
    scenarios = [s.scenario() for s in specs]
    results = {mode: measure_mode(mode, scenarios) for mode in MODES}
    sweep_specs = specs[: args.sweep_n]
    rates = {
        mode: (sweep_rate(mode, sweep_specs, 1), sweep_rate(mode, sweep_specs, args.jobs))
        for mode in MODES
    }
    print(f"{args.n} workspace flies (sweep seed {args.seed}), basket (2, -2, 0), gravity -1")
    print(f"machine: {machine()}")
    rows = [
        ("accepted / refused", lambda r: f"{len(r['accepted'])} / {len(r['refused'])}"),
        ("plan, accepted: median ms", lambda r: _stat(r["accepted"], 50)),
        ("plan, accepted: p99 ms", lambda r: _stat(r["accepted"], 99)),
        ("plan, refused: median ms", lambda r: _stat(r["refused"], 50)),
        ("plan, refused: p99 ms", lambda r: _stat(r["refused"], 99)),
        ("controller step: median us", lambda r: _stat(r["steps_us"], 50, "{:.0f}")),
        ("controller step: p99 us", lambda r: _stat(r["steps_us"], 99, "{:.0f}")),
        ("episode wall: median ms", lambda r: _stat(r["episode_ms"], 50, "{:.0f}")),
        ("real-time factor: median", lambda r: _stat(r["rtf"], 50)),
        ("real-time factor: p10", lambda r: _stat(r["rtf"], 10)),
        ("time to contact: median s", lambda r: _stat(r["contact"], 50, "{:.3f}")),
        ("landing error: median mm", lambda r: _stat(r["error_mm"], 50, "{:.3g}")),
        ("landing error: max mm", lambda r: _stat(r["error_mm"], 100, "{:.3g}")),
        ("in the basket", lambda r: f"{r['in_basket']} of {len(r['accepted'])}"),
    ]
    width = 30
    print(f"{'':<{width}}" + "".join(f"{mode:>14}" for mode in MODES))
    for label, cell in rows:
        print(f"{label:<{width}}" + "".join(f"{cell(results[mode]):>14}" for mode in MODES))
    for k, label in enumerate(("--jobs 1", f"--jobs {args.jobs}")):
        line = f"sweep rows/s, {label} ({len(sweep_specs)})"
        print(f"{line:<{width}}" + "".join(f"{rates[mode][k]:>14.1f}" for mode in MODES))


if __name__ == "__main__":
    main()
