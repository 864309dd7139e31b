"""Planning time: scenario in, trajectory out, for both modes.

    python bench/bench_planning.py [--n 200] [--repeat 3]

Times ``planner.plan(scenario)`` with ``time.perf_counter`` in one process
(one warm-up plan first, so model loading and imports are not counted), over
the report's valid cases and ``--n`` random scenarios of issue 3; each plan
is repeated ``--repeat`` times and the fastest kept (the least disturbed by
other processes). Unreachable scenarios are timed too (the planner works
hardest there: it runs its fine search before giving up); their own p99 is
printed beside the whole set's.
"""

from __future__ import annotations

import argparse
import contextlib

from bench_core import plan_times  # this folder's: the same timing loop as make bench's
from flyswatter.errors import FlyswatterError
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.evaluation.report import report_cases
from flyswatter.evaluation.statistics import spread
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.system import System


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    report = []
    for case in report_cases():
        with contextlib.suppress(FlyswatterError):  # the report's below-ground flies
            report.append(Scenario(case.fly, case.basket))
    rng_set = [Scenario(s.fly, s.basket) for s in random_scenarios(args.n, args.seed)]
    print(
        f"{'mode':<9}{'set':<14}{'n':>5}{'median ms':>11}{'p90 ms':>9}{'p99 ms':>9}"
        f"{'max ms':>9}{'unreach.':>10}{'refusal p99 ms':>16}"
    )
    for mode in ("seed", "precise"):
        for name, scenarios in (("report cases", report), (f"random {args.n}", rng_set)):
            times, refused = plan_times(System(mode).planner, scenarios, args.repeat)
            ms = spread(times)
            assert ms is not None, "no scenario to time"
            refusals = spread(times[refused])
            refusal = f"{refusals.percentile(99):>16.2f}" if refusals else f"{'-':>16}"
            print(
                f"{mode:<9}{name:<14}{ms.count:>5}{ms.median:>11.2f}{ms.percentile(90):>9.2f}"
                f"{ms.percentile(99):>9.2f}{ms.max:>9.2f}{int(refused.sum()):>10}{refusal}"
            )


if __name__ == "__main__":
    main()
