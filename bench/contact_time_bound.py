"""How soon can any hit happen? A lower bound on precise mode's time to contact.

    python bench/contact_time_bound.py

For each valid report case, the smallest double-integrator lower bound
(``time_bounds.minimum_time_bound``: joint speed and acceleration limits,
jerk ignored) over every candidate hit state of the *fine* search grid
that is within the speed limits and not certainly in the ground, from the
start pose both modes share. No trajectory from that start can reach any of
these hit states sooner. Printed beside precise mode's planned contact time
and seed mode's first contact.

Then the same bound's median with the acceleration limits raised (jerk
unlimited), to show how far from the planning limits a median at half of seed
mode's would lie.
"""

from __future__ import annotations

import contextlib

import numpy as np

from flyswatter.config import LimitsConfig, PreciseConfig
from flyswatter.errors import FlyswatterError, UnreachableError
from flyswatter.evaluation.report import report_cases
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.simulation.system import System, simulate

UNLIMITED = 1e4  # [rad/s^2], as good as no acceleration limit
RELAXED = {  # label: acceleration limits per joint [rad/s^2]
    "all joints 30": (30.0,) * 6,
    "all joints 60": (60.0,) * 6,
    "shoulder_lift 15, others unlimited": (UNLIMITED, 15.0, *(UNLIMITED,) * 4),
    "shoulder_lift 30, others unlimited": (UNLIMITED, 30.0, *(UNLIMITED,) * 4),
    "all joints unlimited": (UNLIMITED,) * 6,
}


def soonest_bound(precise: PrecisePlanner, scenario: Scenario) -> float:
    """The smallest time bound over the fine grid's candidates [s] (inf if none)."""
    q0 = precise.start_configuration(scenario)
    try:
        candidates, _ = precise.candidates(scenario, q0, precise.searches[-1])
    except UnreachableError:
        return np.inf
    return float(np.min(candidates.bounds)) if len(candidates) else np.inf


def main() -> None:
    precise = System("precise").planner
    rows, scenarios = [], []
    print(f"{'fly':<22}{'basket':<10}{'bound [s]':>10}{'precise [s]':>12}{'seed [s]':>10}")
    for case in report_cases():
        with contextlib.suppress(FlyswatterError):
            scenario = Scenario(case.fly, case.basket)
            bound = soonest_bound(precise, scenario)
            try:
                planned = precise.plan(scenario).contact_time
            except UnreachableError:
                planned = np.inf
            seed = simulate(scenario, mode="seed").contact_time or np.inf
            rows.append((bound, planned, seed))
            scenarios.append(scenario)
            fly = "(" + ", ".join(f"{v:g}" for v in case.fly) + ")"
            basket = "(" + ", ".join(f"{v:g}" for v in case.basket[:2]) + ")"
            print(f"{fly:<22}{basket:<10}{bound:>10.3f}{planned:>12.3f}{seed:>10.3f}")
    bound, planned, seed = (np.array(c) for c in zip(*rows, strict=True))
    print(
        f"medians over {len(rows)} valid cases (unreachable / no hit as infinite): "
        f"bound {np.median(bound):.3f} s, precise {np.median(planned):.3f} s, "
        f"seed {np.median(seed):.3f} s; half of seed: {np.median(seed) / 2:.3f} s"
    )
    print("\nmedian bound with raised acceleration limits (planning: 15 rad/s^2 on every joint):")
    for label, acceleration in RELAXED.items():
        config = PreciseConfig(
            limits=LimitsConfig(max_acceleration=acceleration, max_jerk=(1e7,) * 6)
        )
        relaxed = System("precise", robot=precise.robot, config=config).planner
        bounds = [soonest_bound(relaxed, scenario) for scenario in scenarios]
        print(f"  {label:<36}{np.median(bounds):.3f} s")


if __name__ == "__main__":
    main()
