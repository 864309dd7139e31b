"""Why seed mode lands where it does: two measurements behind the documentation.

    python bench/seed_analysis.py

1. The report's contact box tested once (the ball takes the paddle's velocity
   the first time the box holds) against the box re-tested every period of
   the hit (seed mode's reading of the report): landing error per case.
2. How far below the ground the report's arm goes without the safety filter.
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.errors import FlyswatterError
from flyswatter.evaluation.report import report_cases
from flyswatter.model.scenario import Scenario, in_basket
from flyswatter.physics.contact import SeedContact
from flyswatter.physics.kinematic import KinematicPhysics
from flyswatter.simulation.system import System, simulate


def _error(result) -> str:
    return f"{result.error:8.3f}" if result.error is not None else "  no hit"


def main() -> None:
    seed = System("seed").planner
    # seed mode with the box tested once, for the waiting ball only
    tolerance = WORLD.ball_radius + seed.config.collision_tolerance
    once = KinematicPhysics(seed.robot, SeedContact(tolerance, restrike=False))
    print(
        f"{'fly':<22}{'basket':<10}{'report':>8}{'once':>9}{'restrike':>9}{'unfiltered z_min':>18}"
    )
    once_errors, restrike_errors = [], []
    for case in report_cases():
        try:
            scenario = Scenario(case.fly, case.basket)
        except FlyswatterError:
            continue
        a = simulate(scenario, planner=seed, physics=once)
        b = simulate(scenario, planner=seed)
        c = simulate(scenario, planner=seed, safety_filter=False)
        report = f"{case.report_error:8.3f}" if case.report_landed else "  no hit"
        fly = "(" + ", ".join(f"{v:g}" for v in case.fly) + ")"
        basket = "(" + ", ".join(f"{v:g}" for v in case.basket[:2]) + ")"
        print(
            f"{fly:<22}{basket:<10}{report}{_error(a):>9}{_error(b):>9}{c.min_ground_clearance:>18.3f}"
        )
        once_errors.append(a.error if a.error is not None else np.inf)
        restrike_errors.append(b.error if b.error is not None else np.inf)
    print(
        f"in the basket: once {sum(in_basket(e) for e in once_errors)}, "
        f"restrike {sum(in_basket(e) for e in restrike_errors)}; median error once "
        f"{np.median(once_errors):.3f} m, restrike {np.median(restrike_errors):.3f} m"
    )


if __name__ == "__main__":
    main()
