"""Precise (or seed) mode on random scenarios: in-basket rate, errors, limits, timing.

    python bench/bench_random.py [--n 200] [--seed 0] [--mode precise] [--jobs 2]
        [--gravity -1]

Scenarios (issue 3): fly 0.45-1.05 m from the base axis, z 0.35-1.1 m, basket
1.5-4.5 m away on the ground, uniform azimuths. Prints one summary table,
then the scenarios not in the basket.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from flyswatter.evaluation.runs import random_scenarios, run_scenarios
from flyswatter.simulation.result import Status


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mode", default="precise")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--gravity", type=float, default=-1.0)
    args = parser.parse_args()

    specs = random_scenarios(args.n, seed=args.seed, gravity=args.gravity)
    started = time.perf_counter()
    rows = run_scenarios(specs, args.mode, jobs=args.jobs)
    wall = time.perf_counter() - started

    in_basket = [r for r in rows if r["in_basket"]]
    errors = np.array([r["error"] for r in rows if r.get("error") is not None])
    plan_ms = np.array([r["plan_time_ms"] for r in rows])
    contact = np.array([r["contact_time"] for r in rows if r.get("contact_time") is not None])
    speed = np.array([r["peak_speed_ratio"] for r in rows if r.get("peak_speed_ratio") is not None])
    ground = np.array(
        [r["min_ground_clearance"] for r in rows if r.get("min_ground_clearance") is not None]
    )
    outcomes = (Status.LANDED, Status.MISSED, Status.UNREACHABLE)
    statuses = {str(s): sum(r["status"] == s for r in rows) for s in outcomes}
    print(f"mode {args.mode}, {args.n} random scenarios (seed {args.seed}), gravity {args.gravity}")
    share = 100 * len(in_basket) / len(rows)
    print(f"{'in the basket':<28}{len(in_basket)}/{len(rows)} ({share:.1f}%)")
    print(f"{'statuses':<28}{statuses}")
    if len(errors):
        print(
            f"{'landing error [mm]':<28}median {1e3 * np.median(errors):.3f}, "
            f"p95 {1e3 * np.percentile(errors, 95):.3f}, max {1e3 * errors.max():.3f}"
        )
    print(
        f"{'plan time [ms]':<28}median {np.median(plan_ms):.2f}, "
        f"p90 {np.percentile(plan_ms, 90):.2f}, max {plan_ms.max():.2f}"
    )
    if len(contact):
        print(
            f"{'time to contact [s]':<28}median {np.median(contact):.3f}, max {contact.max():.3f}"
        )
    if len(speed):
        print(f"{'peak joint speed / limit':<28}max {speed.max():.4f}")
    torque = np.array(
        [r["peak_torque_ratio"] for r in rows if r.get("peak_torque_ratio") is not None]
    )
    if len(torque):
        label = "peak joint torque / limit"
        print(f"{label:<28}median {np.median(torque):.3f}, max {torque.max():.3f}")
    if len(ground):
        print(f"{'lowest point of the arm [m]':<28}min {ground.min():.4f}")
    impacts = np.array([r["impacts"] for r in rows if r.get("hit")])
    if len(impacts):
        print(
            f"{'swatter-ball impacts':<28}min {impacts.min()}, max {impacts.max()} per hit episode"
        )
    print(f"{'wall time [s]':<28}{wall:.1f} ({args.jobs} jobs)")
    failures = [r for r in rows if not r["in_basket"]]
    if failures:
        print("not in the basket:")
    for r in failures:
        fly = (r["fly_x"], r["fly_y"], r["fly_z"])
        basket = (r["basket_x"], r["basket_y"])
        print(
            f"  {np.round(fly, 3)} -> {np.round(basket, 2)}: {r['status']}, "
            f"error {r.get('error')}, impacts {r.get('impacts')}, "
            f"filtered {r.get('filtered_periods')}: {r['reason']}"
        )


if __name__ == "__main__":
    main()
