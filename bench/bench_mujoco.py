"""Both modes in MuJoCo: the report's cases and random scenarios, beside the kinematic backend.

    python bench/bench_mujoco.py [--n 200] [--cases 29] [--seed 0] [--jobs 2] [--impact transfer]
        [--restitution 1.0] [--gravity -1] [--modes precise seed]

For each mode and set (the report's cases, then bench_random's scenarios) it
prints: accepted scenarios and how many of them land in the basket, the
landing error, the swatter's tracking error at the touch (position, velocity,
normal), the peak torque the joint controller asked for over the motors'
limits, and how fast the episodes run against real time (episode duration
over wall time, planning excluded; each worker's first MuJoCo episode also
compiles the model and measures the contact law, about a second).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from flyswatter.evaluation.generators import random_scenarios, report_specs
from flyswatter.evaluation.rows import EpisodeRow
from flyswatter.evaluation.runner import run_scenarios
from flyswatter.evaluation.statistics import spread
from flyswatter.model.scenario import ImpactModel
from flyswatter.simulation.result import Status


def _stats(values, scale: float = 1.0, digits: int = 2) -> str:
    got = spread(None if v is None else scale * v for v in values)
    if got is None:
        return "-"
    return f"median {got.median:.{digits}f}, p95 {got.p95:.{digits}f}, max {got.max:.{digits}f}"


def summarise(label: str, rows: list[EpisodeRow], wall: float) -> None:
    """Print one block of the table."""
    accepted = [r for r in rows if r.status not in (Status.UNREACHABLE, Status.INVALID)]
    landed = [r for r in accepted if r.in_basket]
    share = 100 * len(landed) / len(accepted) if accepted else 0.0
    print(f"{label}")
    print(f"  {'accepted':<30}{len(accepted)}/{len(rows)}")
    print(f"  {'in the basket (of accepted)':<30}{len(landed)}/{len(accepted)} ({share:.1f}%)")
    print(f"  {'landing error [mm]':<30}{_stats([r.error for r in accepted], 1e3, 1)}")
    tracking = (
        ("tracking at touch [mm]", "tracking_position_error", 1e3, 3),
        ("tracking at touch [mm/s]", "tracking_velocity_error", 1e3, 2),
        ("tracking at touch [deg]", "tracking_normal_error", 1.0, 3),
        ("peak torque / limit", "peak_torque_ratio", 1.0, 3),
    )
    for name, key, scale, digits in tracking:
        print(f"  {name:<30}{_stats([getattr(r, key) for r in accepted], scale, digits)}")
    impacts = [r.impacts for r in accepted if r.hit]
    if impacts:
        print(f"  {'impacts per hit episode':<30}min {min(impacts)}, max {max(impacts)}")
    speed = [
        r.duration / r.simulation_s for r in accepted if r.simulation_s and r.duration is not None
    ]
    print(f"  {'real time / wall time':<30}{_stats(speed, 1.0, 1)}")
    print(f"  {'wall time [s]':<30}{wall:.1f}")
    for r in accepted:
        if not r.in_basket:
            error_text = "-" if r.error is None else f"{1e3 * r.error:.0f} mm"
            print(
                f"    not in: {np.round(r.fly, 3)} -> {np.round(r.basket[:2], 2)}: {r.status}, "
                f"error {error_text}, impacts {r.impacts}, torque {r.peak_torque_ratio or 0:.2f}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--cases", type=int, default=None, help="only the first report cases")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--gravity", type=float, default=-1.0)
    parser.add_argument("--impact", default="transfer", choices=("transfer", "mirror"))
    parser.add_argument("--restitution", type=float, default=1.0)
    parser.add_argument("--modes", nargs="+", default=["precise", "seed"])
    parser.add_argument("--physics", nargs="+", default=["mujoco", "kinematic"])
    args = parser.parse_args()
    impact = ImpactModel(args.impact, args.restitution)

    cases = report_specs(args.gravity)[: args.cases]
    randoms = random_scenarios(args.n, seed=args.seed, gravity=args.gravity)
    cases, randoms = (
        [dataclasses.replace(spec, impact=impact) for spec in specs] for specs in (cases, randoms)
    )
    print(f"impact {impact.kind} (restitution {impact.restitution:g}), gravity {args.gravity}")
    for name, specs in (("report cases", cases), (f"{args.n} random scenarios", randoms)):
        for mode in args.modes:
            for physics in args.physics:
                started = time.perf_counter()
                rows = run_scenarios(specs, mode, jobs=args.jobs, physics=physics)
                wall = time.perf_counter() - started
                summarise(f"{mode} mode, {physics} physics, {name}", rows, wall)


if __name__ == "__main__":
    main()
