"""The promise campaign: precise mode on random scenarios across the whole workspace.

    python bench/campaign.py [--n 10000] [--seed 0] [--jobs 2] [--out FILE.csv]

With ``--out`` every scenario's row (the batch columns) is written as it
finishes, so a long run that is stopped keeps what it did; a progress bar
goes to stderr when it is a terminal.

Scenarios (:func:`flyswatter.evaluation.generators.workspace_scenarios`): the fly
0.3-1.35 m from the base axis at any azimuth and 0.05-1.4 m up; the basket on
the ground 0.6-8 m from the fly in any direction; gravity -0.5 to -12 m/s^2;
half with the transfer impact, half mirror with restitution 0.5-1. Every
accepted plan is run and compared with its promise (``departures``). Prints
accepted, refused (by the kind of their reason) and broken promises (by
kind), and the scenarios that broke one.
"""

from __future__ import annotations

import argparse
import sys
import time

from flyswatter.evaluation.executors import LocalExecutor
from flyswatter.evaluation.generators import workspace_scenarios
from flyswatter.evaluation.rows import RowWriter
from flyswatter.evaluation.runner import run_rows
from flyswatter.evaluation.statistics import counts, spread
from flyswatter.simulation.result import Status

LABEL = 40  # characters of a line's label


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", help="write every scenario's row to this CSV as it finishes")
    args = parser.parse_args()

    specs = workspace_scenarios(args.n, seed=args.seed)
    writer = RowWriter(args.out) if args.out else None
    started = time.perf_counter()
    try:
        rows = run_rows(specs, "precise", executor=LocalExecutor(args.jobs), writer=writer,
                        progress=sys.stderr.isatty())  # fmt: skip
    finally:
        if writer is not None:
            writer.close()
    wall = time.perf_counter() - started

    accepted = [r for r in rows if r.status != Status.UNREACHABLE]
    refused = counts(r.refusal for r in rows if r.status == Status.UNREACHABLE)
    broken = [r for r in accepted if r.departures]
    print(f"promise campaign: {args.n} workspace scenarios (seed {args.seed}), {wall:.0f} s")
    print(f"{'accepted':<{LABEL}}{len(accepted):>7}")
    print(f"{'  kept their promise':<{LABEL}}{len(accepted) - len(broken):>7}")
    print(f"{'  broke it':<{LABEL}}{len(broken):>7}")
    for kind, count in counts(kind for r in broken for kind in r.departures or ()):
        print(f"{'    ' + kind:<{LABEL}}{count:>7}")
    print(f"{'refused (unreachable)':<{LABEL}}{sum(count for _, count in refused):>7}")
    for kind, count in refused:
        print(f"{'    ' + str(kind):<{LABEL}}{count:>7}")
    errors = spread(r.error for r in accepted)
    plan = spread(r.plan_time_ms for r in accepted)
    own = spread(r.min_self_clearance for r in accepted)
    if errors and plan and own:
        print(f"{'landing error [mm], accepted':<{LABEL}}median {1e3 * errors.median:.4f}, "
              f"max {1e3 * errors.max:.4f}")  # fmt: skip
        print(f"{'plan time [ms], accepted':<{LABEL}}median {plan.median:.2f}, "
              f"p99 {plan.percentile(99):.2f}")  # fmt: skip
        print(f"{'smallest self-distance [mm], accepted':<{LABEL}}{1e3 * own.min:.1f}")
    for r in broken:
        s = specs[r.index or 0]
        print(f"broken: fly {s.fly} basket {s.basket} g {s.gravity:.3f} {s.impact} -> "
              f"{list(r.departures or ())} error {r.error}")  # fmt: skip


if __name__ == "__main__":
    main()
