"""Does planning with higher acceleration limits bring the contact sooner?

    python bench/acceleration_sweep.py [--jobs 2] [--cases N]

``bench/contact_time_bound.py`` bounds the time to contact from below for
given acceleration limits. This script plans for real instead: precise mode
on each valid report case, with the acceleration limits of each row of
``LIMIT_SETS`` in place of the configured ones, every other check unchanged
(the inverse-dynamics torques against the UR10's included). It prints, per
limit set, how many cases get a plan and the median planned contact time (a
case without a plan counted as never), then the median of each case's
soonest plan over all the sets: what a planner that tried every set and kept
the soonest torque-feasible hit would reach. It measures Ruckig's timing
under those limits, so the torque-limited re-timing is off
(``torque_timing=False``); ``bench/torque_timing.py`` measures what that adds.
"""

from __future__ import annotations

import argparse
import contextlib
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from flyswatter.config import LimitsConfig, PreciseConfig
from flyswatter.errors import FlyswatterError, UnreachableError
from flyswatter.evaluation.report import report_cases
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.system import System

LIMIT_SETS: dict[str, tuple[float, ...]] = {  # label: acceleration limits per joint [rad/s^2]
    "15 on every joint (planning)": (15.0,) * 6,
    "20 on every joint": (20.0,) * 6,
    "25 on every joint": (25.0,) * 6,
    "30 on every joint": (30.0,) * 6,
    "40 on every joint": (40.0,) * 6,
    "20 / 40 elbow / 80 wrists": (20.0, 20.0, 40.0, 80.0, 80.0, 80.0),
    "30 / 45 elbow / 90 wrists": (30.0, 30.0, 45.0, 90.0, 90.0, 90.0),
}


def contact_times(limits: tuple[float, ...], scenarios: list[Scenario]) -> list[float]:
    """Planned contact time of each scenario under these limits [s], inf if none."""
    config = PreciseConfig(limits=LimitsConfig(max_acceleration=limits), torque_timing=False)
    planner = System("precise", config=config).planner
    times = []
    for scenario in scenarios:
        try:
            times.append(planner.plan(scenario).contact_time)
        except UnreachableError:
            times.append(math.inf)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    parser.add_argument("--cases", type=int, default=None, help="only the first N valid cases")
    parser.add_argument("--sets", type=int, default=None, help="only the first N limit sets")
    args = parser.parse_args()
    scenarios = []
    for case in report_cases():
        with contextlib.suppress(FlyswatterError):
            scenarios.append(Scenario(case.fly, case.basket))
    scenarios = scenarios[: args.cases]
    sets = dict(list(LIMIT_SETS.items())[: args.sets])
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(contact_times, sets.values(), [scenarios] * len(sets)))
    print(f"precise mode on {len(scenarios)} valid report cases (no plan counted as never)")
    print(f"{'acceleration limits [rad/s^2]':<32}{'planned':>9}{'median contact [s]':>20}")
    for label, times in zip(sets, results, strict=True):
        planned = sum(math.isfinite(t) for t in times)
        print(f"{label:<32}{planned:>9}{np.median(times):>20.3f}")
    soonest = np.min(np.array(results), axis=0)
    print(
        f"{'soonest of the sets, per case':<32}{int(np.isfinite(soonest).sum()):>9}"
        f"{np.median(soonest):>20.3f}"
    )


if __name__ == "__main__":
    main()
