"""The promise campaign: precise mode on random scenarios across the whole workspace.

    python bench/campaign.py [--n 10000] [--seed 0] [--jobs 2] [--out FILE.csv]

With ``--out`` every scenario's row is written as it finishes (a progress line
every 500 goes to stderr), so a long run that is stopped keeps what it did.

Scenarios (:func:`flyswatter.evaluation.runs.workspace_scenarios`): the fly
0.3-1.35 m from the base axis at any azimuth and 0.05-1.4 m up; the basket on
the ground 0.6-8 m from the fly in any direction; gravity -0.5 to -12 m/s^2;
half with the transfer impact, half mirror with restitution 0.5-1. Every
accepted plan is run and compared with its promise (``departures``). Prints
accepted, refused (by the kind of their reason, ``EpisodeResult.refusal``) and
broken promises (by kind), and the
scenarios that broke one.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from flyswatter.evaluation.runs import workspace_scenarios
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.result import Status


def run(spec: dict) -> dict:
    from flyswatter.simulation.system import simulate

    scenario = Scenario(spec["fly"], spec["basket"], spec["gravity"], spec["impact"])
    result = simulate(scenario, mode="precise")
    return {
        "spec": spec,
        "status": result.status,
        "reason": result.reason,
        "refusal": result.refusal,
        "departures": list(result.departures or ()),
        "error": result.error,
        "plan_time_ms": result.plan_time_ms,
        "min_self_clearance": result.min_self_clearance,
        "contact_time": result.contact_time,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", help="write every scenario's row to this CSV as it finishes")
    args = parser.parse_args()

    specs = workspace_scenarios(args.n, seed=args.seed)
    started = time.perf_counter()
    rows = []
    with contextlib.ExitStack() as stack:
        writer = None
        if args.out:
            stream = stack.enter_context(open(args.out, "w", newline=""))
            writer = csv.writer(stream)
            writer.writerow(["index", "fly", "basket", "gravity", "impact", "status",
                             "departures", "error", "min_self_clearance", "plan_time_ms",
                             "reason"])  # fmt: skip
        pool = stack.enter_context(ProcessPoolExecutor(max_workers=args.jobs))
        for index, row in enumerate(pool.map(run, specs, chunksize=8)):
            rows.append(row)
            if writer is not None:
                s = row["spec"]
                writer.writerow([index, s["fly"], s["basket"], s["gravity"], s["impact"],
                                 row["status"], " ".join(row["departures"]), row["error"],
                                 row["min_self_clearance"], row["plan_time_ms"],
                                 row["reason"]])  # fmt: skip
                stream.flush()
            if (index + 1) % 500 == 0:
                print(f"{index + 1}/{args.n} in {time.perf_counter() - started:.0f} s",
                      file=sys.stderr, flush=True)  # fmt: skip
    wall = time.perf_counter() - started

    accepted = [r for r in rows if r["status"] != Status.UNREACHABLE]
    refused = Counter(r["refusal"] for r in rows if r["status"] == Status.UNREACHABLE)
    broken = [r for r in accepted if r["departures"]]
    kinds = Counter(kind for r in broken for kind in r["departures"])
    print(f"promise campaign: {args.n} workspace scenarios (seed {args.seed}), {wall:.0f} s")
    print(f"{'accepted':<40}{len(accepted):>7}")
    print(f"{'  kept their promise':<40}{len(accepted) - len(broken):>7}")
    print(f"{'  broke it':<40}{len(broken):>7}")
    for kind, count in kinds.most_common():
        print(f"{'    ' + kind:<40}{count:>7}")
    print(f"{'refused (unreachable)':<40}{sum(refused.values()):>7}")
    for kind, count in refused.most_common():
        print(f"{'    ' + kind:<40}{count:>7}")
    if accepted:
        errors = np.array([r["error"] for r in accepted if r["error"] is not None])
        plan = np.array([r["plan_time_ms"] for r in accepted])
        print(
            f"{'landing error [mm], accepted':<40}median {1e3 * np.median(errors):.4f}, "
            f"max {1e3 * errors.max():.4f}"
        )
        print(
            f"{'plan time [ms], accepted':<40}median {np.median(plan):.2f}, "
            f"p99 {np.percentile(plan, 99):.2f}"
        )
        own = min(r["min_self_clearance"] for r in accepted)
        print(f"{'smallest self-distance [mm], accepted':<40}{1e3 * own:.1f}")
    for r in broken:
        s = r["spec"]
        print(
            f"broken: fly {s['fly']} basket {s['basket']} g {s['gravity']:.3f} "
            f"{s['impact']} -> {r['departures']} error {r['error']}"
        )


if __name__ == "__main__":
    main()
