"""Precise (or seed) mode on random scenarios: in-basket rate, errors, limits, timing.

    python bench/bench_random.py [--n 200] [--seed 0] [--mode precise] [--jobs 2]
        [--gravity -1] [--physics kinematic|mujoco]

Scenarios (issue 3): fly 0.45-1.05 m from the base axis, z 0.35-1.1 m, basket
1.5-4.5 m away on the ground, uniform azimuths. Prints one summary table,
then the scenarios not in the basket.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from flyswatter.evaluation.generators import random_scenarios
from flyswatter.evaluation.runner import run_scenarios
from flyswatter.evaluation.statistics import spread
from flyswatter.simulation.result import Status

LABEL = 28  # characters of a line's label


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mode", default="precise")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--gravity", type=float, default=-1.0)
    parser.add_argument("--physics", default="kinematic", choices=("kinematic", "mujoco"))
    args = parser.parse_args()

    specs = random_scenarios(args.n, seed=args.seed, gravity=args.gravity)
    started = time.perf_counter()
    rows = run_scenarios(specs, args.mode, jobs=args.jobs, physics=args.physics)
    wall = time.perf_counter() - started

    n_in = sum(r.in_basket for r in rows)
    outcomes = (Status.LANDED, Status.MISSED, Status.UNREACHABLE)
    statuses = {str(s): sum(r.status == s for r in rows) for s in outcomes}
    print(
        f"mode {args.mode}, {args.physics}, {args.n} random scenarios (seed {args.seed}), "
        f"gravity {args.gravity}"
    )
    print(f"{'in the basket':<{LABEL}}{n_in}/{len(rows)} ({100 * n_in / len(rows):.1f}%)")
    print(f"{'statuses':<{LABEL}}{statuses}")
    if errors := spread(r.error for r in rows):
        print(
            f"{'landing error [mm]':<{LABEL}}median {1e3 * errors.median:.3f}, "
            f"p95 {1e3 * errors.p95:.3f}, max {1e3 * errors.max:.3f}"
        )
    if plan := spread(r.plan_time_ms for r in rows):
        print(
            f"{'plan time [ms]':<{LABEL}}median {plan.median:.2f}, "
            f"p90 {plan.percentile(90):.2f}, max {plan.max:.2f}"
        )
    if contact := spread(r.contact_time for r in rows):
        print(f"{'time to contact [s]':<{LABEL}}median {contact.median:.3f}, max {contact.max:.3f}")
    if speed := spread(r.peak_speed_ratio for r in rows):
        print(f"{'peak joint speed / limit':<{LABEL}}max {speed.max:.4f}")
    if torque := spread(r.peak_torque_ratio for r in rows):
        label = "peak joint torque / limit"
        print(f"{label:<{LABEL}}median {torque.median:.3f}, max {torque.max:.3f}")
    if ground := spread(r.min_ground_clearance for r in rows):
        print(f"{'lowest point of the arm [m]':<{LABEL}}min {ground.min:.4f}")
    impacts = [r.impacts for r in rows if r.hit and r.impacts is not None]
    if impacts:
        label = "swatter-ball impacts"
        print(f"{label:<{LABEL}}min {min(impacts)}, max {max(impacts)} per hit episode")
    print(f"{'wall time [s]':<{LABEL}}{wall:.1f} ({args.jobs} jobs)")
    failures = [r for r in rows if not r.in_basket]
    if failures:
        print("not in the basket:")
    for r in failures:
        print(
            f"  {np.round(r.fly, 3)} -> {np.round(r.basket[:2], 2)}: {r.status}, "
            f"error {r.error}, impacts {r.impacts}, filtered {r.filtered_periods}: {r.reason}"
        )


if __name__ == "__main__":
    main()
